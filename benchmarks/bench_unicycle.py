"""The unicycle on the office: every prediction's run and its safety-level cost.

Prints travel time, min clearance, wall time and real-time factor of each
governed run, and the median / 90th percentile of sigma over the states the
run visited (each state evaluated once more, after a warm-up).

    python benchmarks/bench_unicycle.py
"""

from __future__ import annotations

import os
import time

import numpy as np

from drake_gov import SafetyAssessment, Unicycle, scenarios, simulate
from drake_gov.robots.unicycle_predictions import UNICYCLE_PREDICTIONS, controller_of


def main() -> None:
    office = scenarios.office()
    heading = office.robot.heading
    print("| prediction | travel time (s) | min clearance (m) | wall time (s) | real-time factor | "
          "sigma median / p90 (us) |")
    print("|---|---|---|---|---|---|")
    for name in UNICYCLE_PREDICTIONS:
        controller = controller_of(name)
        robot = Unicycle(controller, name, heading=heading)
        result = simulate(office, robot=robot)
        safety = SafetyAssessment(office.world, robot.prediction, robot.state_size)
        pairs = list(zip(result.states, result.governor, strict=False))
        for state, y in pairs[:50]:
            safety.sigma(state, y)
        times = []
        for state, y in pairs:
            began = time.perf_counter()
            safety.sigma(state, y)
            times.append(time.perf_counter() - began)
        times = 1e6 * np.array(times)
        print(f"| {name} | {result.travel_time:.2f} | {result.min_clearance:.3f} | {result.wall_time_s:.2f} | "
              f"{result.realtime_factor:.0f}x | {np.median(times):.0f} / {np.percentile(times, 90):.0f} |",
              flush=True)
    print(f"\n({os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
