"""Moving obstacles: microseconds per sliced safety level, and the crossing scenario's runs.

Table 1: sigma_T (K = 10 slices, horizon 3 s) of a third-order chain in the cluttered room among
10 people walking looping paths through it, at 300 random states (robot within 0.3 m of its
governor position, speeds up to about 0.5 m/s): the least value, and the governor's check
(``stop_below=0``: it stops at the first pair found unsafe). Table 2: scenarios.moving.crossing
with chains of orders 1-3 (travel time, contacts, real-time factor).

    python benchmarks/bench_moving.py [--samples 300]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_gov import scenarios, simulate
from drake_gov.geometry.moving import KnownPath, MovingObstacle
from drake_gov.robots import IntegratorChain
from drake_gov.scenarios.moving import crossing, person
from drake_gov.sliced_safety import SlicedSafety


def _people(rng, count: int) -> list:
    people = []
    for _ in range(count):
        a, b = rng.uniform(1.0, 9.0, (2, 2))
        walk = float(np.linalg.norm(b - a)) / rng.uniform(0.8, 1.5)
        times = np.array([0.0, walk, 2.0 * walk]) - rng.uniform(0.0, 2.0 * walk)
        people.append(MovingObstacle(KnownPath(person(0.3), times, [a, b, a], loop=True)))
    return people


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=300)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    world = scenarios.get_scenario("cluttered").world
    people = _people(rng, 10)
    print("| prediction | check | us median | us p90 | unsafe |\n|---|---|---|---|---|")
    for prediction in ("vandermonde", "lyapunov"):
        safety = SlicedSafety(IntegratorChain(3, 2, prediction=prediction), world, people, 3.0, 10, rest_speed=None)
        for label, stop in (("least value", None), ("governor's (stop below 0)", 0.0)):
            samples = np.random.default_rng(1)
            times, unsafe = [], 0
            for _ in range(args.samples):
                y = samples.uniform(1.0, 9.0, 2)
                state = np.r_[y + samples.normal(scale=0.3, size=2), samples.normal(scale=0.2, size=4)]
                t0 = float(samples.uniform(0.0, 10.0))
                began = time.perf_counter()
                value = safety.clearance(state, y, t0, stop_below=stop)
                times.append(time.perf_counter() - began)
                unsafe += value is None or value < 0.0
            print(f"| {prediction} | {label} | {1e6 * np.median(times):.0f} | {1e6 * np.percentile(times, 90):.0f} | "
                  f"{unsafe}/{args.samples} |", flush=True)
    print("\n| run | travel (s) | collisions | struck at rest | holds | min clearance to people (m) | RTF |")
    print("|---|---|---|---|---|---|---|")
    scenario = crossing()
    for order, gain, horizon in ((1, 20.0, 2.0), (2, 4.0, 3.0), (3, 8.0, 4.0)):
        result = simulate(scenario, order, "vandermonde",
                          config=scenario.config.replace(governor_gain=gain, horizon=horizon))
        m = result.moving
        travel = f"{result.travel_time:.2f}" if result.reached else "not reached"
        print(f"| crossing, chain n={order}, k_g {gain:g}, T {horizon:g} s | {travel} | {m['collisions']} | "
              f"{m['struck_at_rest']} | {m['holds']} | {m['min_clearance_moving']:.3f} | "
              f"{result.realtime_factor:.0f}x |", flush=True)
    print(f"\n{os.cpu_count()} cores")


if __name__ == "__main__":
    main()
