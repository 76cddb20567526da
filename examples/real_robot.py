"""A robot honest about its hardware: limits, a disturbance, localisation error and latency.

A double integrator limited to 2 m/s and 2 m/s^2 crosses the paper's cluttered room with the
sampled-data governor at 20 Hz, first with an exact model, then certified against an input
disturbance of 0.1 m/s^2 (simulated adversarially: at the bound, towards the nearest obstacle),
2 cm of localisation error and 20 ms of latency each way (drake_gov.robust). It prints the
margin every certificate kept, the travel times and the least clearance of the true robot.
"""

import dataclasses

import drake_gov as dg
from drake_gov.robust import RobustBounds

scenario = dg.get_scenario("cluttered")
robot = dg.config.IntegratorChainConfig(order=2, max_speed=2.0, max_acceleration=2.0)
exact = dataclasses.replace(scenario.config, robot=robot, governor_period=0.05, t_final=120.0)
bounds = RobustBounds(disturbance=0.1, state_error=0.02, latency=[0.02, 0.02], simulate="adversarial")

for label, config in (("exact model", exact), ("robust", dataclasses.replace(exact, robust=bounds))):
    result = dg.simulate(scenario, config=config)
    margin = 0.0 if result.robust is None else result.robust["robust_margin_m"]
    print(f"{label:12s}: travel time {result.travel_time:.2f} s, margin {margin:.3f} m, "
          f"least clearance of the true robot {result.min_clearance:.3f} m, max speed {result.max_speed:.2f} m/s")
    if result.collision or not result.reached:
        raise SystemExit(f"{label}: the run collided or did not arrive")
