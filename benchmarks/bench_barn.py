"""BARN: the Jackal-like robot's gains against BARN's metric, and the benchmark command's wall time.

Table 1: unicycle gains (k_v, k_omega) and governor gains k_g on generated BARN-like worlds
(the whole map known, the Jackal's limits 2 m/s and 3.14 rad/s): success rate, mean metric,
mean travel time, wall time. Table 2: ``drake-gov benchmark barn --worlds 0:N --workers W``
end to end (Dask start-up, planning, runs).

    python benchmarks/bench_barn.py [--worlds 8] [--benchmark-worlds 50] [--workers 2]
"""

from __future__ import annotations

import argparse
import itertools
import logging
import os
import subprocess
import sys
import time

import numpy as np

from drake_gov import simulate
from drake_gov.scenarios import barn

GRID = {"k_v": (1.0, 2.0, 4.0), "k_omega": (1.5, 3.0, 6.0), "governor_gain": (4.0, 8.0, 16.0)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, default=8, help="generated worlds per gain setting (default 8)")
    parser.add_argument("--benchmark-worlds", type=int, default=50, help="worlds of the timed command (default 50)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    logging.getLogger("drake_gov").setLevel(logging.ERROR)  # the step-limit note, once per run
    scenarios = [barn.barn_like(seed) for seed in range(args.worlds)]
    print(f"machine: {os.cpu_count()} cores; {args.worlds} generated worlds per row\n")
    print("| k_v | k_omega | k_g | success | mean metric | mean travel time (s) | wall time (s) |")
    print("|---|---|---|---|---|---|---|", flush=True)
    for k_v, k_omega, gain in itertools.product(*GRID.values()):
        if k_omega < k_v:
            continue  # the icecream prediction needs k_omega >= k_v
        robot = barn.jackal(k_v=k_v, k_omega=k_omega)
        began = time.perf_counter()
        scores, times, success = [], [], 0
        for scenario in scenarios:
            result = simulate(scenario, robot, governor_gain=gain)
            ok = result.reached and not result.collision
            success += ok
            scores.append(barn.barn_metric(ok, result.travel_time, scenario.plan.length))
            if ok:
                times.append(result.travel_time)
        print(f"| {k_v:g} | {k_omega:g} | {gain:g} | {success}/{len(scenarios)} | {np.mean(scores):.3f} | "
              f"{np.mean(times):.2f} | {time.perf_counter() - began:.1f} |", flush=True)
    command = [sys.executable, "-m", "drake_gov.cli", "benchmark", "barn", "--worlds",
               f"0:{args.benchmark_worlds}", "--workers", str(args.workers)]
    began = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - began
    table = [line for line in done.stdout.splitlines() if line.startswith("| unicycle")]
    print(f"\n`{' '.join(command[2:])}`: exit {done.returncode}, {wall:.1f} s wall time\n")
    print("| robot | order | prediction | worlds | success % | collision % | timeout % | error % | mean metric | "
          "travel time (s) |\n|---|---|---|---|---|---|---|---|---|---|")
    print(table[-1] if table else done.stderr)


if __name__ == "__main__":
    main()
