"""Scenario files' moving obstacles: their schemas and how they become MovingObstacles.

    moving_obstacles:
      - !MovingDisc {radius: 0.3, keyframes: [[0, 4, -1], [6, 4, 5]], loop: true}     # [t, x, y] rows
      - !MovingPolygon {vertices: [[-0.5, -0.3], [0.5, -0.3], [0.5, 0.3], [-0.5, 0.3]],
                        keyframes: [[0, 2, 2], [5, 8, 2]], known: false, max_speed: 1.5}
    governor: {period: 0.1, horizon: 3.0, slices: 10}

A MovingDisc is drawn as its circumscribed polygon (scenarios.moving.person: an inscribed one
would be on the unsafe side); a MovingPolygon's vertices (2-D or 3-D) are its shape about its
path point. ``known: false``: the robot sees only its shape at each update and knows
``max_speed`` (default: its path's fastest segment).

(No ``from __future__ import annotations`` here: pydrake's yaml_load_typed reads the fields'
types as objects, not strings.)
"""

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from drake_gov._validation import InputError

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

#: The tags of a moving_obstacles entry.
MOVING_TAGS = ("MovingDisc", "MovingPolygon")


@dataclass
class MovingDisc:
    """A disk of ``radius`` [m] moving through ``keyframes`` ([t, x, y] rows, t increasing)."""

    radius: float = 0.0
    keyframes: list[list[float]] = field(default_factory=list)
    loop: bool = False
    known: bool = True
    max_speed: Optional[float] = None
    name: str = ""


@dataclass
class MovingPolygon:
    """A convex shape (its ``vertices`` about the path point, 2-D or 3-D) moving through ``keyframes``."""

    vertices: list[list[float]] = field(default_factory=list)
    keyframes: list[list[float]] = field(default_factory=list)
    loop: bool = False
    known: bool = True
    max_speed: Optional[float] = None
    name: str = ""


def moving_obstacle(entry, index: int):
    """The MovingObstacle of one ``moving_obstacles`` entry (ValueError: what is wrong with it)."""
    from drake_gov.geometry.moving import KnownPath, MovingObstacle
    from drake_gov.scenarios.moving import person

    frames = np.asarray(entry.keyframes, dtype=float)
    if frames.ndim != 2 or frames.shape[0] < 1 or frames.shape[1] not in (3, 4):
        raise InputError(f"keyframes must be [t, x, y] (or [t, x, y, z]) rows, got shape {frames.shape}")
    if isinstance(entry, MovingDisc):
        if frames.shape[1] != 3:
            raise InputError("a MovingDisc moves in 2-D: keyframes are [t, x, y] rows")
        if not (isinstance(entry.radius, (int, float)) and entry.radius > 0):
            raise InputError(f"radius must be a number > 0 [m], got {entry.radius!r}")
        shape = person(float(entry.radius))
    else:
        shape = np.asarray(entry.vertices, dtype=float)
        if shape.ndim != 2 or shape.shape[1] != frames.shape[1] - 1:
            raise InputError(f"vertices must be {frames.shape[1] - 1}-D points like the keyframes, got shape "
                             f"{shape.shape}")
    path = KnownPath(shape, frames[:, 0], frames[:, 1:], loop=entry.loop)
    return MovingObstacle(path, known=entry.known, max_speed=entry.max_speed, name=entry.name or f"moving {index}")
