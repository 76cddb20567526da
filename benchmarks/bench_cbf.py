"""Microseconds per CBF-QP filter step, by the number of half-spaces within the cut-off.

A world of 400 random convex polygons (benchmarks/bench_safety.random_polygon_world);
at each sampled state the cut-off is set between the k-th and (k+1)-th nearest
obstacle, so that exactly k obstacles give a row, and the nominal input pushes
into the nearest one, so that OSQP runs (the shortcut for a feasible nominal is
timed apart). Columns: the whole step (half-spaces and QP), the half-spaces
alone, and the share of steps OSQP found infeasible.

    python benchmarks/bench_cbf.py [--samples N] [--orders 2 3 4]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from bench_safety import random_polygon_world  # noqa: E402

from drake_gov.baselines.cbf_qp import CbfQpFilter  # noqa: E402
from drake_gov.robots.phd import default_roots  # noqa: E402

ROWS = (1, 5, 10, 20, 40)


def samples(world, order, rows, count, rng):
    """(state, cutoff, nominal) with exactly ``rows`` obstacles nearer than the cut-off."""
    lower, upper = world.workspace
    out = []
    while len(out) < count:
        p = rng.uniform(lower + 12.0, upper - 12.0)  # far from the walls: obstacle rows only
        if world.clearance(p) <= 0.05:
            continue
        distances = sorted(d for d, _, _ in world.broad_phase.candidates(p, 12.0, 0.0) if d <= 12.0)
        if len(distances) <= rows:
            continue
        cutoff = 0.5 * (distances[rows - 1] + distances[rows])
        derivatives = rng.uniform(-1.0, 1.0, 2 * (order - 1))
        out.append((np.r_[p, derivatives], cutoff))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000)
    parser.add_argument("--orders", type=int, nargs="+", default=[2, 3, 4])
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    world = random_polygon_world(400, rng)
    print(f"{os.cpu_count()} cores; {args.samples} states per cell; world of 400 random polygons")
    print("| n | rows | step median us | step p95 us | half-spaces median us | infeasible | "
          "shortcut median us |")
    print("|---|---|---|---|---|---|---|")
    for order in args.orders:
        cbf = CbfQpFilter(world, default_roots(order))
        for rows in ROWS:
            total, geometry, shortcut, infeasible = [], [], [], 0
            for state, cutoff in samples(world, order, rows, args.samples, rng):
                cbf.nearby.cutoff = cutoff
                spaces = cbf.nearby.at(state[:2])
                assert spaces.normals.shape[0] == rows, (spaces.normals.shape, rows)
                push = -20.0 * spaces.normals[int(np.argmin(spaces.distances))]  # into the nearest
                began = time.perf_counter()
                step = cbf.solve(state, push)
                total.append(time.perf_counter() - began)
                infeasible += not step.feasible
                began = time.perf_counter()
                cbf.nearby.at(state[:2])
                geometry.append(time.perf_counter() - began)
                began = time.perf_counter()
                cbf.solve(state, -push * 0.0 + 0.01 * spaces.normals.sum(axis=0))  # feasible: no QP
                shortcut.append(time.perf_counter() - began)
            us = 1e6
            print(f"| {order} | {rows} | {np.median(total) * us:.0f} | {np.percentile(total, 95) * us:.0f} | "
                  f"{np.median(geometry) * us:.0f} | {infeasible / len(total):.1%} | "
                  f"{np.median(shortcut) * us:.0f} |", flush=True)


if __name__ == "__main__":
    main()
