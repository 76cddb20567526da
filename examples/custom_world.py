"""A new world and path of your own: a zig-zag through three walls, then run it.

    python examples/custom_world.py
"""

import numpy as np
from pydrake.geometry.optimization import HPolyhedron

from drake_gov import Scenario, World, simulate

walls = [
    np.array([[2.0, 0.0], [2.5, 0.0], [2.5, 4.0], [2.0, 4.0]]),  # a vertex array
    HPolyhedron.MakeBox([4.5, 2.0], [5.0, 6.0]),  # a Drake HPolyhedron works too
    np.array([[7.0, 0.0], [7.5, 0.0], [7.5, 4.0], [7.0, 4.0]]),
    np.array([[5.5, 0.5], [6.5, 0.8], [6.0, 1.5]]),  # a triangle
]
world = World(walls, robot_radius=0.25, workspace=([0.0, 0.0], [9.5, 6.0]))
path = np.array([[1.0, 1.0], [1.2, 5.0], [3.5, 5.2], [3.6, 1.2], [4.8, 1.0], [5.8, 2.5], [6.2, 5.0],
                 [8.5, 4.8], [8.7, 1.0]])
scenario = Scenario(world, path, name="zigzag")

for prediction in ("lyapunov", "vandermonde"):
    result = simulate(scenario, order=2, prediction=prediction, t_final=200.0)
    s = result.summary()
    print(f"{prediction:11s} reached={s['reached']} travel time {s['travel_time']:.1f} s, "
          f"min clearance {s['min_clearance']:.3f} m, max speed {s['max_speed']:.2f} m/s, "
          f"{s['realtime_factor']:.0f}x real time")
