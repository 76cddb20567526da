"""The WorldLike protocol: what the safety assessment, the planner and the predictions need of a world."""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class WorldLike(Protocol):
    """What the safety assessment, the planner and the predictions need of a world.

    ``World`` is the library's implementation; any object with these members
    can stand in for it (for example a signed-distance field).
    """

    dim: int
    robot_radius: float

    def point_clearance(self, p: np.ndarray) -> float:
        """Signed distance of a point (d,) to the boundary of free space (unchecked)."""

    def set_clearance(self, convex_set) -> float:
        """dist(M, boundary of F) for a Drake convex set M (or a list: their union)."""
