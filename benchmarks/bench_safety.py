"""Microseconds per safety-level evaluation sigma(X, y).

Prints median and 90th-percentile times for Lyapunov and Vandermonde (n = 2,
3, 4) on (a) the cluttered scenario's world and the corridor, (b) generated
2-D worlds with 10 to 10,000 random convex obstacles at a fixed density, and
(c) a 3-D world with 1,000 boxes. States are random but realistic: the robot
within 0.5 m of the governor, speeds (and higher derivatives) up to 2.

    python benchmarks/bench_safety.py [--samples N]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_gov import LyapunovEllipsoid, SafetyAssessment, VandermondeSimplex, World, default_roots
from drake_gov import scenarios


def random_polygon_world(count: int, rng) -> World:
    """count random convex polygons (3-7 sides, about 1 m across), one per 9 m^2."""
    side = 3.0 * np.sqrt(count)
    obstacles = []
    for _ in range(count):
        centre = rng.uniform(0, side, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 8)))
        radius = rng.uniform(0.3, 0.6)
        obstacles.append(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)]))
    return World(obstacles, 0.2, workspace=([-1.0, -1.0], [side + 1.0, side + 1.0]))


def random_box_world(count: int, rng) -> World:
    side = 3.0 * count ** (1 / 3)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    obstacles = []
    for _ in range(count):
        lower = rng.uniform(0, side, 3)
        obstacles.append(lower + corners * rng.uniform(0.3, 1.0, 3))
    return World(obstacles, 0.2, workspace=(np.full(3, -1.0), np.full(3, side + 2.0)))


def free_states(world: World, order: int, count: int, rng, box) -> list:
    """(state, y) pairs with y in free space, x0 within 0.5 m of y, derivatives up to 2."""
    states = []
    lower, upper = box
    while len(states) < count:
        y = rng.uniform(lower, upper)
        if world.clearance(y) <= 0:
            continue
        x0 = y + rng.uniform(-0.5, 0.5, world.dim)
        derivatives = rng.uniform(-1, 1, (order - 1) * world.dim)
        derivatives *= 2.0 / max(1.0, np.linalg.norm(derivatives)) * rng.uniform(0, 1)
        states.append((np.r_[x0, derivatives], y))
    return states


def time_sigma(world: World, prediction, states) -> tuple[float, float]:
    safety = SafetyAssessment(world, prediction)
    for state, y in states[:20]:
        safety._sigma(state, y)  # warm up (QP construction, caches)
    times = []
    for state, y in states:
        start = time.perf_counter()
        safety._sigma(state, y)
        times.append(time.perf_counter() - start)
    times = np.array(times) * 1e6
    return float(np.median(times)), float(np.percentile(times, 90))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    worlds = [("cluttered (7 polygons + walls)", scenarios.cluttered().world, ([0, 0], [10, 10])),
              ("corridor (194 wall pieces)", scenarios.corridor().world, None)]
    for count in (10, 100, 1000, 10000):
        world = random_polygon_world(count, rng)
        side = 3.0 * np.sqrt(count)
        worlds.append((f"2-D, {count} random polygons", world, ([0, 0], [side, side])))
    world = random_box_world(1000, rng)
    worlds.append(("3-D, 1000 random boxes", world, (np.zeros(3), np.full(3, 3.0 * 10.0))))
    print(f"machine: {os.cpu_count()} cores; {args.samples} random states per cell; "
          "microseconds per sigma evaluation, median / 90th percentile\n")
    header = "| world | " + " | ".join(f"{p} n={n}" for p in ("Lyapunov", "Vandermonde") for n in (2, 3, 4)) + " |"
    print(header)
    print("|---" * 7 + "|")
    for label, world, box in worlds:
        if box is None:  # corridor: governor positions on the annulus of radius 4.4 to 5.6
            angles = rng.uniform(0.1, 1.5 * np.pi - 0.1, 4 * args.samples)
            radii = rng.uniform(4.4, 5.6, angles.size)
            centres = np.column_stack([radii * np.cos(angles), radii * np.sin(angles)])
        cells = []
        for name in ("lyapunov", "vandermonde"):
            for order in (2, 3, 4):
                roots = default_roots(order)
                prediction = (LyapunovEllipsoid.from_roots(roots, world.dim) if name == "lyapunov"
                              else VandermondeSimplex(roots, world.dim))
                if box is None:
                    states = []
                    for y in centres:
                        if len(states) == args.samples:
                            break
                        if world.clearance(y) > 0:
                            x0 = y + rng.uniform(-0.5, 0.5, 2)
                            d = rng.uniform(-1, 1, (order - 1) * 2)
                            d *= 2.0 / max(1.0, np.linalg.norm(d)) * rng.uniform(0, 1)
                            states.append((np.r_[x0, d], y))
                else:
                    states = free_states(world, order, args.samples, rng, box)
                median, p90 = time_sigma(world, prediction, states)
                cells.append(f"{median:.0f} / {p90:.0f}")
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
