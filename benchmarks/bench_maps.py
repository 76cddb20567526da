"""Loading a large occupancy-grid map, and sigma on it.

Writes a 2,000 x 2,000-cell map_server map (a 100 m x 100 m floor at 5 cm: a grid of
rooms with 15 cm walls and doorways, desks and shelves, chair legs, and walls whose
edges are ragged by a cell as a SLAM map's are), then times load_map, the obstacles'
rectangles, the World, and sigma (Lyapunov and Vandermonde, n = 2, 3, 4) on it and on
the cluttered scenario for comparison.

    python benchmarks/bench_maps.py [--cells 2000] [--samples 2000]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_safety import box_sampler, free_states, time_sigma  # noqa: E402

from drake_gov import LyapunovEllipsoid, VandermondeSimplex, default_roots, scenarios  # noqa: E402
from drake_gov.geometry import maps  # noqa: E402

#: The floor's cell size [m], a room's side [cells] (6 m), wall thickness (15 cm) and doorway (1 m).
RESOLUTION = 0.05
ROOM = 120
WALL = 3
DOOR = 20


def floor_plan(cells: int, rng) -> np.ndarray:
    """(cells, cells) bool occupancy of a cluttered office floor (True: occupied)."""
    grid = np.zeros((cells, cells), bool)
    for k in range(0, cells, ROOM):  # walls along rows and columns, a doorway in each room side
        grid[k:k + WALL, :] = True
        grid[:, k:k + WALL] = True
    grid[-WALL:, :] = grid[:, -WALL:] = True
    for a in range(0, cells - ROOM + 1, ROOM):
        for b in range(0, cells - ROOM + 1, ROOM):
            door = a + rng.integers(WALL + 5, ROOM - DOOR - 5)
            grid[b:b + WALL, door:door + DOOR] = False  # a doorway in the room's lower wall
            door = b + rng.integers(WALL + 5, ROOM - DOOR - 5)
            grid[door:door + DOOR, a:a + WALL] = False  # and in its left wall
            for _ in range(rng.integers(2, 5)):  # desks and shelves
                h, w = rng.integers(8, 30, 2)
                r, c = rng.integers(WALL + 25, ROOM - 30, 2)
                grid[b + r:b + r + h, a + c:a + c + w] = True
            for _ in range(rng.integers(4, 12)):  # chair legs, 2 x 2 cells
                r, c = rng.integers(WALL + 25, ROOM - 5, 2)
                grid[b + r:b + r + 2, a + c:a + c + 2] = True
    # Ragged edges: a free cell beside an occupied one is occupied with probability 0.3.
    beside = np.zeros_like(grid)
    beside[1:] |= grid[:-1]
    beside[:-1] |= grid[1:]
    beside[:, 1:] |= grid[:, :-1]
    beside[:, :-1] |= grid[:, 1:]
    grid |= beside & (rng.uniform(size=grid.shape) < 0.3)
    return grid


def write_map(grid: np.ndarray, folder: str) -> str:
    from PIL import Image

    Image.fromarray(np.where(grid, 0, 254).astype(np.uint8), mode="L").save(os.path.join(folder, "floor.pgm"))
    path = os.path.join(folder, "floor.yaml")
    with open(path, "w", encoding="utf-8") as f:
        f.write(f"image: floor.pgm\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=2000, help="map side in cells (default 2000)")
    parser.add_argument("--samples", type=int, default=2000, help="random states per sigma cell (default 2000)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    grid = floor_plan(args.cells, rng)
    with tempfile.TemporaryDirectory() as folder:
        path = write_map(grid, folder)
        began = time.perf_counter()
        loaded = maps.load_map(path)
        read = time.perf_counter() - began
        obstacles, workspace = maps.map_bounds(loaded)
        merged = time.perf_counter() - began
        from drake_gov.geometry import World

        world = World(obstacles, 0.25, workspace)
        built = time.perf_counter() - began
    side = args.cells * RESOLUTION
    print(f"machine: {os.cpu_count()} cores; a {args.cells} x {args.cells}-cell map ({side:g} m at "
          f"{RESOLUTION} m), {grid.mean():.1%} occupied\n")
    print("| step | cumulative seconds |\n|---|---|")
    print(f"| load_map (YAML + image) | {read:.2f} |")
    print(f"| rectangles ({len(obstacles)} obstacles) | {merged:.2f} |")
    print(f"| World | {built:.2f} |\n", flush=True)
    print("| world | " + " | ".join(f"{p} n={n}" for p in ("Lyapunov", "Vandermonde") for n in (2, 3, 4)) + " |")
    print("|---" * 7 + "|", flush=True)
    for label, world_, sampler in (("cluttered", scenarios.cluttered().world, box_sampler(rng, [0, 0], [10, 10])),
                                   (f"map {args.cells}^2", world, box_sampler(rng, [0, 0], [side, side]))):
        cells = []
        for name in ("lyapunov", "vandermonde"):
            for order in (2, 3, 4):
                roots = default_roots(order)
                prediction = (LyapunovEllipsoid.from_roots(roots, 2) if name == "lyapunov"
                              else VandermondeSimplex(roots, 2))
                median, p90 = time_sigma(world_, prediction, free_states(world_, order, args.samples, rng, sampler))
                cells.append(f"{median:.0f} / {p90:.0f}")
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
