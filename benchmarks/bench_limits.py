"""The price of derivative limits: the n = 2 chain with max_speed and max_acceleration against the
unlimited chain, with the continuous governor (the Lyapunov margin) and the sampled-data governor
(the limits checked exactly along the held motion: robots.limits.ExactDerivativeLimits).

Prints a markdown table: travel time, its ratio to the unlimited run with the same governor, the
largest speed and acceleration of the run (finite differences of the logged velocities), wall time.

    python benchmarks/bench_limits.py [--world barn:tests/data/barn/world_0.world] [--limits 2 2]
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.scenarios import get_scenario

#: PhD roots compared: the paper's for n = 2, and twice as fast (the Lyapunov margin's worst).
ROOTS = ([-1.0, -2.0], [-2.0, -4.0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", default="barn:tests/data/barn/world_0.world",
                        help="a scenario name, file or world source (default: BARN's world 0, MIT)")
    parser.add_argument("--limits", nargs=2, type=float, default=[2.0, 2.0], metavar=("SPEED", "ACCELERATION"))
    parser.add_argument("--periods", nargs="+", type=float, default=[0.05, 0.1])
    args = parser.parse_args()
    scenario = get_scenario(args.world)
    speed, acceleration = args.limits
    print("| roots | governor | limits | travel (s) | vs unlimited | max speed (m/s) | max acceleration (m/s^2) "
          "| wall (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for roots in ROOTS:
        for period in [None, *args.periods]:
            free_time = None
            for limited in (False, True):
                limits = {"max_speed": speed, "max_acceleration": acceleration} if limited else {}
                robot = IntegratorChainConfig(order=2, roots=roots, **limits)
                config = dataclasses.replace(scenario.config, robot=robot, governor_period=period, t_final=200.0)
                start = time.perf_counter()
                result = simulate(scenario, config=config)
                wall = time.perf_counter() - start
                velocity = result.states[:, 2:4]
                accel = np.linalg.norm(np.diff(velocity, axis=0), axis=1) / np.diff(result.times)
                travel = result.travel_time
                free_time = travel if not limited else free_time
                ratio = "-" if travel is None or free_time is None else f"{travel / free_time:.2f}x"
                governor = "continuous" if period is None else f"sampled {1 / period:g} Hz"
                print(f"| {roots} | {governor} | {'yes' if limited else 'no'} | "
                      f"{'not reached' if travel is None else f'{travel:.2f}'} | {ratio} | {result.max_speed:.2f} | "
                      f"{accel.max():.2f} | {wall:.1f} |", flush=True)


if __name__ == "__main__":
    main()
