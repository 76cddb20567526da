"""Microseconds per safety-level evaluation sigma(X, y).

Prints median and 90th-percentile times for Lyapunov and Vandermonde (n = 2,
3, 4) on (a) the cluttered scenario's world and the corridor, (b) generated
2-D worlds with 10 to 10,000 random convex obstacles at a fixed density, and
(c) a 3-D world with 1,000 boxes. States are random but realistic: the robot
within 0.5 m of the governor, speeds (and higher derivatives) up to 2. A second
table: Lyapunov ellipsoids with a custom decay matrix D (order*dim columns, so
the ellipsoid is not a ball: the general ellipsoid distance).

    python benchmarks/bench_safety.py [--samples N] [--max-obstacles N] [--worlds TEXT ...]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from drake_gov import LyapunovEllipsoid, SafetyAssessment, VandermondeSimplex, World, default_roots, scenarios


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


def free_states(world: World, order: int, count: int, rng, sample_y) -> list:
    """(state, y) pairs with y = sample_y() in free space, x0 within 0.5 m of y,
    and the higher derivatives stacked with norm up to 2."""
    states = []
    while len(states) < count:
        y = sample_y()
        if world.clearance(y) <= 0:
            continue
        x0 = y + rng.uniform(-0.5, 0.5, world.dim)
        derivatives = rng.uniform(-1, 1, (order - 1) * world.dim)
        derivatives *= 2.0 / max(1.0, np.linalg.norm(derivatives)) * rng.uniform(0, 1)
        states.append((np.r_[x0, derivatives], y))
    return states


def box_sampler(rng, lower, upper):
    return lambda: rng.uniform(lower, upper)


def annulus_sampler(rng, inner, outer, start, stop):
    """Governor positions in the corridor: radius inner..outer, angle start..stop."""
    def sample():
        angle, radius = rng.uniform(start, stop), rng.uniform(inner, outer)
        return radius * np.array([np.cos(angle), np.sin(angle)])
    return sample


def time_sigma(world: World, prediction, states) -> tuple[float, float]:
    safety = SafetyAssessment(world, prediction)
    for state, y in states[:200]:
        safety.sigma(state, y)  # warm up (QP construction, caches, CPU clock)
    times = []
    for state, y in states:
        start = time.perf_counter()
        safety.sigma(state, y)
        times.append(time.perf_counter() - start)
    times = np.array(times) * 1e6
    return float(np.median(times)), float(np.percentile(times, 90))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=2000, help="random states per cell (default 2000)")
    parser.add_argument("--max-obstacles", type=int, default=10000,
                        help="largest random 2-D world measured (10, 100, 1000, 10000; default 10000)")
    parser.add_argument("--worlds", nargs="+", default=None,
                        help="measure only the rows whose label contains one of these texts")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    # Worlds are built one at a time, just before their row (a 10,000-obstacle
    # world takes seconds to build), and each row is printed as soon as it is measured.
    worlds = [("cluttered (7 polygons + walls)", lambda: scenarios.cluttered().world,
               lambda: box_sampler(rng, [0, 0], [10, 10])),
              ("corridor (194 wall pieces)", lambda: scenarios.corridor().world,
               lambda: annulus_sampler(rng, 4.4, 5.6, 0.1, 1.5 * np.pi - 0.1))]
    for count in (10, 100, 1000, 10000):
        if count > args.max_obstacles:
            continue
        side = 3.0 * np.sqrt(count)
        worlds.append((f"2-D, {count} random polygons", lambda c=count: random_polygon_world(c, rng),
                       lambda s=side: box_sampler(rng, [0, 0], [s, s])))
    worlds.append(("3-D, 1000 random boxes", lambda: random_box_world(1000, rng),
                   lambda: box_sampler(rng, np.zeros(3), np.full(3, 30.0))))
    print(f"machine: {os.cpu_count()} cores; {args.samples} random states per cell; "
          "microseconds per sigma evaluation, median / 90th percentile\n")
    header = "| world | " + " | ".join(f"{p} n={n}" for p in ("Lyapunov", "Vandermonde") for n in (2, 3, 4)) + " |"
    print(header)
    print("|---" * 7 + "|", flush=True)
    general = []
    for label, make_world, make_sampler in worlds:
        if args.worlds and not any(text in label for text in args.worlds):
            continue
        world, sample_y = make_world(), make_sampler()
        cells = []
        for name in ("lyapunov", "vandermonde"):
            for order in (2, 3, 4):
                roots = default_roots(order)
                prediction = (LyapunovEllipsoid.from_roots(roots, world.dim) if name == "lyapunov"
                              else VandermondeSimplex(roots, world.dim))
                states = free_states(world, order, args.samples, rng, sample_y)
                median, p90 = time_sigma(world, prediction, states)
                cells.append(f"{median:.0f} / {p90:.0f}")
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)
        cells = []
        for order in (2, 3, 4):
            size = order * world.dim
            mixing = np.random.default_rng(order).normal(size=(size, size))
            decay = mixing @ mixing.T / size + np.eye(size)  # fixed, anisotropic, positive definite
            prediction = LyapunovEllipsoid.from_roots(default_roots(order), world.dim, decay=decay)
            median, p90 = time_sigma(world, prediction, free_states(world, order, args.samples, rng, sample_y))
            cells.append(f"{median:.0f} / {p90:.0f}")
        general.append(f"| {label} | " + " | ".join(cells) + " |")
    print("\nGeneral ellipsoids (Lyapunov with a custom decay matrix D):\n")
    print("| world | n=2 | n=3 | n=4 |\n|---|---|---|---|")
    print("\n".join(general))


if __name__ == "__main__":
    main()
