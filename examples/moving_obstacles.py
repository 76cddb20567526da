"""Moving obstacles in Python: a room crossed by a person on a known path and a cart known only by
its speed bound, run with an integrator chain, a unicycle and (in 3-D) Drake's quadrotor among
flying boxes. Every update is certified against where the movers can be over the horizon
(drake_gov.sliced_safety; drake_gov.futures for each robot); a contact can only strike a robot
that has stopped.

    python examples/moving_obstacles.py
"""

import numpy as np

from drake_gov import NavigationConfig, Scenario, World, simulate
from drake_gov.geometry.moving import KnownPath, MovingObstacle
from drake_gov.robots import IntegratorChain, Quadrotor, Unicycle
from drake_gov.scenarios.moving import person, random_moving_world

world = World([np.array([[4.0, 0.0], [5.0, 0.0], [5.0, 2.0], [4.0, 2.0]])], 0.25, workspace=([0, 0], [12, 6]))
# A person walking up and down x = 7 (known path, looping) and a 0.6 m cart going back and forth
# along y = 4.5 at most 0.8 m/s (the robot sees it at each update and knows only that bound).
walker = MovingObstacle(KnownPath(person(0.3), [0.0, 6.0, 9.0, 15.0, 18.0],
                                  [[7.0, -1.0], [7.0, 7.0], [7.0, 7.0], [7.0, -1.0], [7.0, -1.0]], loop=True),
                        name="walker")
cart_shape = 0.3 * np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
cart = MovingObstacle(KnownPath(cart_shape, [0.0, 10.0, 20.0], [[1.0, 4.5], [9.0, 4.5], [1.0, 4.5]], loop=True),
                      known=False, max_speed=0.8, name="cart")
room = Scenario(world, [[1.0, 3.0], [11.0, 3.0]], "two_movers", moving=[walker, cart],
                config=NavigationConfig(governor_period=0.1, horizon=3.0, governor_gain=8.0, t_final=120.0))

# The rest-speed condition (nearly at rest by the horizon's end, in case a mover walks into the
# robot) is what limits a certified robot's speed: the second-order chain crawls, the unicycle less so.
for robot in (IntegratorChain(2, 2, prediction="vandermonde"), Unicycle(prediction="icecream")):
    result = simulate(room, robot)
    figures, at = result.moving, result.travel_time or result.sim_time
    print(f"{robot!r}: reached={result.reached} at {at:.1f} s, collisions of a moving robot "
          f"{figures['collisions']}, struck at rest {figures['struck_at_rest']}, least clearance to a mover "
          f"{figures['min_clearance_moving']:.3f} m, evasions {figures['evasions']}")

drones = random_moving_world(1, obstacles=10, movers=3, dim=3)  # 0.5 m cubes flying across the path
drones = drones.replace(config=drones.config.replace(horizon=4.0, governor_gain=8.0))
result = simulate(drones, Quadrotor(roots=[-2.0] * 4))  # faster roots: near rest by the horizon's end
at = result.travel_time or result.sim_time
print(f"quadrotor among {len(drones.moving)} flying boxes: reached={result.reached} at {at:.1f} s, "
      f"collisions {result.moving['collisions']}, max rotor force {result.robot_figures['max_rotor_force']:.2f} "
      f"of {result.robot_figures['rotor_force_limit']:.2f} N")
