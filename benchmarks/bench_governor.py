"""The continuous and the sampled-data governor on the paper's 12-run table.

For corridor and cluttered, orders 2-4, both predictions: travel time and
real-time factor of the continuous-time governor (the paper's, fixed-step RK2)
and of the sampled-data governor at 20 Hz (and any other --periods), plus the
totals. The sampled-data governor evaluates sigma once per period (plus its
check of each update) instead of at every integrator stage.

    python benchmarks/bench_governor.py [--periods 0.05 0.1] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os

from drake_gov import scenarios, simulate

CASES = [(s, n, p) for s in ("corridor", "cluttered") for n in (2, 3, 4) for p in ("lyapunov", "vandermonde")]


def best_of(repeat: int, scenario, order, prediction, period):
    """The run with the shortest wall time of ``repeat`` (the machine's noise is one-sided)."""
    runs = [simulate(scenario, order, prediction, governor_period=period) for _ in range(repeat)]
    return min(runs, key=lambda r: r.wall_time_s)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--periods", type=float, nargs="+", default=[0.05])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    worlds = {name: scenarios.get_scenario(name) for name in ("corridor", "cluttered")}
    simulate(worlds["cluttered"], 2, "vandermonde", t_final=1.0)  # numba compiles once, outside the timings
    governors = [None] + list(args.periods)
    header = "| scenario | order | prediction | " + " | ".join(
        "continuous: travel (s), RTF" if g is None else f"sampled {1 / g:g} Hz: travel (s), RTF" for g in governors)
    print(header + " |")
    print("|---|---|---|" + "---|" * len(governors))
    totals = {g: [0.0, 0.0] for g in governors}
    for name, order, prediction in CASES:
        cells = []
        for g in governors:
            result = best_of(args.repeat, worlds[name], order, prediction, g)
            totals[g][0] += result.sim_time
            totals[g][1] += result.wall_time_s
            travel = f"{result.travel_time:.2f}" if result.reached else "not reached"
            cells.append(f"{travel}, {result.realtime_factor:.0f}x")
        print(f"| {name} | {order} | {prediction} | " + " | ".join(cells) + " |")
    print("| all 12 | | | " + " | ".join(
        f"{sim / wall:.0f}x ({wall:.2f} s wall)" for sim, wall in totals.values()) + " |")
    print(f"\n{os.cpu_count()} cores; best of {args.repeat} per run")


if __name__ == "__main__":
    main()
