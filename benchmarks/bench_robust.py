"""The price of robustness: travel time with each bound against the exact model (issue 36).

For each built-in world and integrator-chain order, runs the sampled-data governor (20 Hz) with
the exact model and with each bound (an input disturbance, a state-estimation error, both),
realised adversarially (at the bound, towards the nearest obstacle), and prints a markdown table:
the margin every certificate keeps, the travel time and its ratio to the exact model's, the
least clearance of the true robot and the holds. Every row's arrival is within ARRIVAL of the
goal (a disturbed run's own tolerance grows by the disturbance's reach wbar gamma: the goal
tolerance given is ARRIVAL less that reach, so that the rows compare the same arrival).

    python benchmarks/bench_robust.py [--worlds corridor cluttered forest3d] [--orders 2 3]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.robots.phd import default_roots, phd_gains
from drake_gov.robust import RobustBounds
from drake_gov.robust.margins import chain_margin
from drake_gov.scenarios import get_scenario

#: (label, disturbance [m/s^n], state error): a centimetre or two of localisation error, gusts.
BOUNDS = [("exact", 0.0, 0.0), ("state error 0.01", 0.0, 0.01), ("state error 0.02", 0.0, 0.02),
          ("state error 0.05", 0.0, 0.05), ("disturbance 0.05", 0.05, 0.0), ("disturbance 0.1", 0.1, 0.0),
          ("disturbance 0.2", 0.2, 0.0), ("both 0.1, 0.02", 0.1, 0.02)]
#: The arrival radius of every row [m]: above the largest reach (0.2 wbar for order 1 is 0.2).
ARRIVAL = 0.25


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", nargs="+", default=["corridor", "cluttered", "forest3d"])
    parser.add_argument("--orders", nargs="+", type=int, default=[2, 3])
    parser.add_argument("--period", type=float, default=0.05)
    parser.add_argument("--simulate", default="adversarial", choices=["adversarial", "random", "none"])
    args = parser.parse_args()
    print("| world | order | bounds | margin (m) | travel (s) | vs exact | min clearance (m) | holds | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for world in args.worlds:
        scenario = get_scenario(world)
        for order in args.orders:
            exact_time = None
            for label, disturbance, state_error in BOUNDS:
                bounds = RobustBounds(disturbance, state_error, args.simulate) if label != "exact" else None
                reach = chain_margin(phd_gains(default_roots(order)), disturbance, 0.0)
                config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=order),
                                             governor_period=args.period, robust=bounds, t_final=300.0,
                                             goal_tolerance=ARRIVAL - reach)
                start = time.perf_counter()
                result = simulate(scenario, config=config)
                wall = time.perf_counter() - start
                travel = result.travel_time
                if label == "exact":
                    exact_time = travel
                margin = 0.0 if result.robust is None else result.robust["robust_margin_m"]
                holds = 0 if result.robust is None else result.robust["holds"]
                ratio = "-" if travel is None or exact_time is None else f"{travel / exact_time:.2f}x"
                shown = "not reached" if travel is None else f"{travel:.2f}"
                print(f"| {world} | {order} | {label} | {margin:.3f} | {shown} | {ratio} | "
                      f"{result.min_clearance:.3f} | {holds} | {wall:.1f} |", flush=True)


if __name__ == "__main__":
    main()
