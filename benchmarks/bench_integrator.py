"""Which integrator setting is cheapest while travel times stay within 0.5%?

Runs corridor and cluttered (orders 2-4, both predictions) with several
Drake integrator settings and prints, per setting, the worst relative travel
time error against runge_kutta5 at accuracy 1e-8 and the total wall time.

    python benchmarks/bench_integrator.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import time

from drake_gov import scenarios, simulate

SETTINGS = [
    ("runge_kutta5", 1e-8, True),
    ("runge_kutta3", 1e-4, True),
    ("runge_kutta3", 1e-3, True),
    ("runge_kutta3", 1e-2, True),
    ("runge_kutta2", 0.05, False),  # fixed step = the log period
    ("explicit_euler", 0.05, False),
    ("explicit_euler", 0.025, False),
]


def run(setting, scenario, order, prediction):
    scheme, value, error_control = setting
    kwargs = dict(integrator=scheme)
    if error_control:
        kwargs.update(accuracy=value, max_step_size=0.1)
    else:
        kwargs.update(accuracy=None, max_step_size=value)
    start = time.perf_counter()
    result = simulate(scenario, order, prediction, **kwargs)
    return result.travel_time, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="orders 2 and 3 only")
    args = parser.parse_args()
    cases = [(name, order, prediction) for name in ("corridor", "cluttered")
             for order in ((2, 3) if args.quick else (2, 3, 4))
             for prediction in ("lyapunov", "vandermonde")]
    worlds = {name: scenarios.get_scenario(name) for name in ("corridor", "cluttered")}
    reference = {case: run(SETTINGS[0], worlds[case[0]], case[1], case[2])[0] for case in cases}
    print(f"machine: {os.cpu_count()} cores; {len(cases)} runs per setting; reference "
          "runge_kutta5 at accuracy 1e-8\n")
    print("| integrator | accuracy / fixed step | worst travel-time error | wall time (s) |")
    print("|---|---|---|---|")
    for setting in SETTINGS[1:]:
        worst, wall = 0.0, 0.0
        for case in cases:
            travel, seconds = run(setting, worlds[case[0]], case[1], case[2])
            worst = max(worst, abs(travel - reference[case]) / reference[case])
            wall += seconds
        label = f"{setting[1]:g}" + ("" if setting[2] else " s (fixed)")
        print(f"| {setting[0]} | {label} | {100 * worst:.3f}% | {wall:.2f} |")


if __name__ == "__main__":
    main()
