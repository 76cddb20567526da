"""Seconds to build a World: random 2-D polygons and random 3-D boxes, 1,000 to 10,000.

World construction is linear in the number of obstacles when this table's
time per obstacle stays flat. ``--profile N`` prints the top lines of a
cProfile of building N random 2-D polygons instead.

    python benchmarks/bench_build.py [--counts 1000 2000 4000 10000] [--profile N]
"""

from __future__ import annotations

import argparse
import cProfile
import io
import os
import pstats
import time

import numpy as np

from drake_gov import World
from drake_gov.scenarios.random import random_boxes, random_polygons


def build_time(obstacles: list[np.ndarray]) -> float:
    start = time.perf_counter()
    World(obstacles, 0.2)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=int, nargs="+", default=[1000, 2000, 4000, 10000])
    parser.add_argument("--profile", type=int, default=0, help="profile building N 2-D polygons")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    if args.profile:
        obstacles = random_polygons(args.profile, rng)
        profile = cProfile.Profile()
        profile.enable()
        World(obstacles, 0.2)
        profile.disable()
        out = io.StringIO()
        pstats.Stats(profile, stream=out).sort_stats("tottime").print_stats(12)
        print(out.getvalue())
        return
    print(f"machine: {os.cpu_count()} cores; seconds to build World(obstacles) (ms per obstacle)\n")
    print("| obstacles | 2-D polygons | 3-D boxes |")
    print("|---|---|---|", flush=True)
    for count in args.counts:
        cells = []
        for make in (random_polygons, random_boxes):
            seconds = build_time(make(count, rng))
            cells.append(f"{seconds:.2f} s ({1e3 * seconds / count:.2f})")
        print(f"| {count} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
