"""The moving-obstacle benchmarks per case: DynaBARN's 12 shipped worlds and CrowdNav cases,
each run's outcome, travel time and real-time factor, serially in this process (one core: the
per-world speed target; `drake-gov benchmark dynabarn|crowdnav --workers 2` for the tables).

    python benchmarks/bench_dynamic.py [--models known speed] [--crowdnav 20] [--worlds 0 5 ...]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_gov.campaign import moving_bench
from drake_gov.scenarios import dynabarn


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", nargs="+", default=["known", "speed"])
    parser.add_argument("--worlds", type=int, nargs="+")
    parser.add_argument("--crowdnav", type=int, default=20, help="CrowdNav circle-crossing cases per model")
    args = parser.parse_args()
    print(f"{os.cpu_count()} cores; one run at a time\n")
    runs = [r for m in args.models for r in moving_bench.dynabarn_runs(dynabarn.data_file(), m, args.worlds)]
    runs += [r for m in args.models if m in ("known", "speed")
             for r in moving_bench.crowdnav_runs(args.crowdnav, 5, "circle", m)] if args.crowdnav else []
    print("| benchmark | case | model | success | contacts at rest | travel time (s) | simulated (s) | wall (s) | "
          "real-time factor |")
    print("|---|---|---|---|---|---|---|---|---|")
    factors = {}
    for run in runs:
        began = time.perf_counter()
        row = moving_bench.run_case(run)
        wall = time.perf_counter() - began
        factor = row["sim_time"] / row["wall_time_s"]
        factors.setdefault((run["benchmark"], run["model"]), []).append(factor)
        print(f"| {run['benchmark']} | {run['case']} | {run['model']} | {row['success']} | {row['struck_at_rest']} | "
              f"{row['travel_time']:.2f} | {row['sim_time']:.1f} | {wall:.2f} | {factor:.1f}x |", flush=True)
    print("\n| benchmark | model | real-time factor: min / median |\n|---|---|---|")
    for (bench, model), values in factors.items():
        print(f"| {bench} | {model} | {min(values):.1f}x / {float(np.median(values)):.1f}x |")


if __name__ == "__main__":
    main()
