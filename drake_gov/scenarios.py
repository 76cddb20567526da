"""The paper's scenarios (circular corridor, cluttered room) and a 3-D forest.

Each function returns a fresh :class:`~drake_gov.navigation.Scenario`; the
geometry is exactly as specified in the project's issues (robot radius 0.2).
"""

from __future__ import annotations

import numpy as np

from drake_gov.navigation import Scenario
from drake_gov.world import World

ROBOT_RADIUS = 0.2


def _wall_pieces(points: np.ndarray, outward_sign: float, thickness: float = 0.1):
    """conv(a, b, a + t n, b + t n) for each segment a->b of a polyline.

    ``outward_sign`` picks the normal: +1 away from the origin, -1 towards it.
    """
    pieces = []
    for a, b in zip(points[:-1], points[1:]):
        direction = b - a
        normal = np.array([direction[1], -direction[0]]) / np.linalg.norm(direction)
        if outward_sign * normal @ (0.5 * (a + b)) < 0.0:
            normal = -normal
        pieces.append(np.array([a, b, b + thickness * normal, a + thickness * normal]))
    return pieces


def corridor() -> Scenario:
    """The circular corridor: radii 4 to 6 over three quarters of a turn."""
    t = np.arange(97) * (1.5 * np.pi) / 96
    unit = np.column_stack([np.cos(t), np.sin(t)])
    obstacles = _wall_pieces(4.0 * unit, -1.0) + _wall_pieces(6.0 * unit, +1.0)
    # End caps: out of the corridor is -y at angle 0 and +x at angle 3 pi/2.
    obstacles.append(np.array([[4.0, 0.0], [6.0, 0.0], [6.0, -0.1], [4.0, -0.1]]))
    obstacles.append(np.array([[0.0, -4.0], [0.0, -6.0], [0.1, -6.0], [0.1, -4.0]]))
    p = 0.15 + np.arange(25) * (1.5 * np.pi - 0.3) / 24
    path = 5.0 * np.column_stack([np.cos(p), np.sin(p)])
    return Scenario(World(obstacles, ROBOT_RADIUS), path, name="corridor")


CLUTTERED_OBSTACLES = (
    ((2, 1), (3.5, 1), (3.5, 3.5), (2, 3.5)),
    ((5, 0), (6, 0), (6, 4), (5, 4)),
    ((1, 5), (4, 5), (4, 6), (1, 6)),
    ((6.5, 5.5), (8.5, 5), (8.5, 7), (7, 7.5)),
    ((4.5, 7.5), (5.5, 7.5), (5.5, 10), (4.5, 10)),
    ((8, 1.5), (9, 2.5), (8, 3.5), (7, 2.5)),
    ((2, 7.5), (3, 7.5), (3, 8.5), (2, 8.5)),
)
CLUTTERED_PATH = ((0.7, 0.7), (1.2, 4.3), (4.6, 4.6), (4.4, 6.8), (6.0, 7.0), (6.2, 8.6), (9.2, 9.2))


def cluttered() -> Scenario:
    """The cluttered room: seven convex polygons in the box [0, 10] x [0, 10]."""
    world = World([np.array(o, float) for o in CLUTTERED_OBSTACLES], ROBOT_RADIUS,
                  workspace=([0.0, 0.0], [10.0, 10.0]))
    return Scenario(world, np.array(CLUTTERED_PATH, float), name="cluttered")


def _box(lower, upper) -> np.ndarray:
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    corners = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    return lower + corners * (upper - lower)


FOREST_PILLARS = ((2.0, 2.0), (2.5, 6.0), (4.5, 4.0), (5.5, 8.0), (7.0, 3.0), (7.5, 6.5), (4.0, 1.5))
FOREST_BOXES = (((2.5, 3.5, 2.5), (4.0, 5.0, 3.5)), ((6.0, 4.5, 1.0), (7.0, 5.5, 2.0)),
                ((5.5, 6.0, 3.5), (6.5, 7.5, 4.5)))
FOREST_PATH = ((0.8, 0.8, 1.0), (1.0, 3.5, 1.5), (3.3, 5.2, 1.8), (6.3, 6.6, 2.8), (8.0, 8.6, 3.5), (9.2, 9.2, 4.0))


def forest3d() -> Scenario:
    """A 3-D forest: 0.6 m square pillars and floating boxes in a 10 x 10 x 5 room."""
    obstacles = [_box((x - 0.3, y - 0.3, 0.0), (x + 0.3, y + 0.3, 5.0)) for x, y in FOREST_PILLARS]
    obstacles += [_box(lower, upper) for lower, upper in FOREST_BOXES]
    world = World(obstacles, ROBOT_RADIUS, workspace=([0.0, 0.0, 0.0], [10.0, 10.0, 5.0]))
    return Scenario(world, np.array(FOREST_PATH, float), name="forest3d")


#: Scenario name -> function returning it.
SCENARIOS = {"corridor": corridor, "cluttered": cluttered, "forest3d": forest3d}


def get_scenario(name: str) -> Scenario:
    """The scenario called ``name`` (one of SCENARIOS)."""
    if name not in SCENARIOS:
        raise ValueError(f"scenario must be one of {sorted(SCENARIOS)}, got {name!r}")
    return SCENARIOS[name]()
