"""Reproducible random worlds: random convex obstacles in a box, a start, a goal, a planned path."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from drake_gov._validation import InputError, check_positive_float, check_positive_int
from drake_gov.geometry import World
from drake_gov.navigation.scenario import Scenario
from drake_gov.planners.paths import plan_path

#: Attempts to place one obstacle before the world is declared too crowded.
PLACEMENT_TRIES = 200
#: Start and goal at least this fraction of the box's diagonal apart.
FAR_APART = 0.6
#: Extra gap [m] kept between obstacles (beyond the robot's diameter plus 2
#: margins), so that every random world has a path.
EXTRA_GAP = 0.05


def _polygon(rng, radius: float) -> np.ndarray:
    count = int(rng.integers(3, 8))
    angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, count))
    while np.max(np.diff(np.r_[angles, angles[0] + 2 * np.pi])) > np.pi - 0.2:  # not a sliver
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, count))
    scale = rng.uniform(0.6, 1.0, 2)
    return radius * np.column_stack([scale[0] * np.cos(angles), scale[1] * np.sin(angles)])


def _polytope(rng, radius: float) -> np.ndarray:
    if rng.uniform() < 0.5:  # a box
        half = radius * rng.uniform(0.4, 0.57, 3)
        corners = np.array(np.meshgrid(*[(-1.0, 1.0)] * 3, indexing="ij")).reshape(3, -1).T
        return corners * half
    points = rng.normal(size=(int(rng.integers(6, 12)), 3))
    points *= radius * rng.uniform(0.6, 1.0) / np.linalg.norm(points, axis=1)[:, None]
    return points[ConvexHull(points).vertices]


#: Default boxes hold their obstacles at most this densely (a cell of side
#: 2 (radius + gap / 2) per obstacle fills this fraction of the box).
DEFAULT_DENSITY = 0.6


def default_size(dim: int, count: int, radius: float, gap: float) -> np.ndarray:
    """10 x 10 (x 5), grown so that ``count`` obstacles fill at most DEFAULT_DENSITY of it."""
    base = np.array([10.0, 10.0, 5.0][:dim])
    need = count * (2.0 * (radius + 0.5 * gap)) ** dim / DEFAULT_DENSITY
    return base * max(1.0, (need / np.prod(base)) ** (1.0 / dim))


def random_world(seed: int, dim: int = 2, *, obstacles: int = 15, size=None, robot_radius: float = 0.2,
                 obstacle_size: tuple = (0.3, 0.8), margin: float = 0.05, method: str = "visibility"):
    """A reproducible random scenario with a planned path.

    Non-overlapping random convex obstacles (2-D polygons; 3-D boxes and
    polytopes) of radius within ``obstacle_size`` in the box [0, size], kept
    apart by more than the robot's diameter plus 2 ``margin`` (so a path always
    exists), a start and a goal far apart, and the path from plan_path.

    Args:
        seed: the random seed (the same seed gives the same world).
        dim: 2 or 3.
        obstacles: how many (>= 0).
        size: the box's (d,) extent [m]; default 10 x 10 (x 5 in 3-D), larger
            when many or large obstacles need room (see default_size).
        robot_radius: rho > 0 [m].
        obstacle_size: (min, max) obstacle radius [m].
        margin, method: as plan_path.

    Returns:
        A Scenario named ``random{dim}d-{seed}`` (with ``plan``).
    """

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0, got {seed!r}")
    if dim not in (2, 3):
        raise InputError(f"dim must be 2 or 3, got {dim!r}")
    count = check_positive_int(obstacles, "obstacles", minimum=0)
    rho = check_positive_float(robot_radius, "robot_radius")
    try:
        low, high = (float(v) for v in obstacle_size)
    except (TypeError, ValueError):
        raise InputError(f"obstacle_size must be (min, max) [m], got {obstacle_size!r}") from None
    if not (0 < low <= high < np.inf):
        raise InputError(f"obstacle_size must be (min, max) with 0 < min <= max, got {obstacle_size}")
    gap = 2.0 * (rho + margin) + EXTRA_GAP
    size = default_size(dim, count, high, gap) if size is None else np.asarray(size, dtype=float)
    if size.shape != (dim,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise InputError(f"size must be {dim} positive numbers, got {np.asarray(size).tolist()}")
    if np.any(size <= 2.0 * gap):
        raise InputError(f"size {size.tolist()} is too small for robot_radius {rho} and margin {margin}")
    rng = np.random.default_rng(seed)
    centres, radii, shapes = [], [], []
    for k in range(count):
        for _ in range(PLACEMENT_TRIES):
            radius = rng.uniform(low, high)
            centre = rng.uniform(radius + gap, size - radius - gap)
            if all(np.linalg.norm(centre - c) > radius + r + gap for c, r in zip(centres, radii, strict=False)):
                break
        else:
            raise InputError(f"cannot place {count} obstacles of radius {obstacle_size} in a box of size "
                             f"{size.tolist()} (placed {k}): lower obstacles or obstacle_size")
        centres.append(centre)
        radii.append(radius)
        shapes.append(centre + (_polygon(rng, radius) if dim == 2 else _polytope(rng, radius)))
    world = World(shapes, rho, workspace=(np.zeros(dim), size))
    diagonal = float(np.linalg.norm(size))
    for _ in range(PLACEMENT_TRIES):
        start, goal = rng.uniform(rho + margin, size - rho - margin, (2, dim))
        if (np.linalg.norm(goal - start) >= FAR_APART * diagonal and world.point_clearance(start) > margin
                and world.point_clearance(goal) > margin):
            break
    else:
        raise InputError("cannot find a free start and goal far apart: lower obstacles or obstacle_size")
    options = {"seed": int(seed)} if method == "gcs" else {}
    plan = plan_path(world, start, goal, margin=margin, method=method, details=True, **options)
    return Scenario(world, plan.waypoints, name=f"random{dim}d-{seed}", plan=plan)


def random_polygons(count: int, rng, side: float | None = None) -> list[np.ndarray]:
    """``count`` random convex polygons (3-7 sides, about 1 m across), uniformly placed in the
    square [0, side]^2 (default one per 9 m^2), overlapping as they fall: clutter for scale
    tests and benchmarks (random_world places obstacles with a path between them)."""
    side = 3.0 * np.sqrt(count) if side is None else side
    obstacles = []
    for _ in range(count):
        centre = rng.uniform(0, side, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 8)))
        obstacles.append(centre + rng.uniform(0.3, 0.6) * np.column_stack([np.cos(angles), np.sin(angles)]))
    return obstacles


def random_boxes(count: int, rng, side: float | None = None) -> list[np.ndarray]:
    """``count`` random axis-aligned boxes (0.3-1 m sides, as (8, 3) corners) in the cube
    [0, side]^3 (default one per 27 m^3), overlapping as they fall."""
    side = 3.0 * count ** (1 / 3) if side is None else side
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    return [rng.uniform(0, side, 3) + corners * rng.uniform(0.3, 1.0, 3) for _ in range(count)]

