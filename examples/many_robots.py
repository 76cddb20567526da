"""Many robots certified together: three robots of different kinds and radii cross a room.

Each robot's step is taken only if its motion range stays clear of the room and of every other
robot's (drake_gov.coordination); the result's figures come from the robots' exact positions.

    python examples/many_robots.py
"""

import numpy as np

from drake_gov import World, config
from drake_gov.coordination import Agent, Team, simulate_team
from drake_gov.geometry.obstacles import box_vertices
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.planners import plan_path

pillars = [box_vertices([3.0, 3.0], [4.0, 4.0]), box_vertices([6.0, 5.5], [7.0, 6.5])]
room = World(pillars, 0.2, ([0.0, 0.0], [10.0, 10.0]))
agents = [
    Agent("chain", plan_path(room, (1.0, 1.0), (9.0, 9.0)), config.IntegratorChainConfig(order=2)),
    Agent("cart", plan_path(room, (9.0, 1.0), (1.0, 9.0)), config.UnicycleConfig(prediction="ball")),
    Agent("big", np.array([[1.0, 5.0], [9.0, 4.6]]), config.IntegratorChainConfig(order=3), robot_radius=0.35),
]
team = Team(room, agents, "room", NavigationConfig(governor_period=0.05, t_final=60.0))
result = simulate_team(team)
for row in result.rows():
    travel = "-" if row["travel_time"] is None else f"{row['travel_time']:.2f} s"
    print(f"{row['agent']:6s} reached={row['reached']} travel {travel}, least gap to the others "
          f"{row['min_gap_to_robots']:.3f} m")
print(f"makespan {result.makespan:.2f} s, {'COLLISION' if result.collision else 'no contact'}")
