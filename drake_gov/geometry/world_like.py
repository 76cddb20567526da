"""WorldLike: every member the library calls on a world, and defaults for all but four of them.

A world needs only ``dim``, ``robot_radius``, ``point_clearance`` and ``set_clearance``
(``World`` is the library's implementation; a signed-distance field can stand in for it). The
built-in predictions, planners, sensing and drawing call more: each of those has a default in
``WorldDefaults``, expressed through ``set_clearance`` (exact, as set_clearance is) or saying
what is missing. ``as_world`` gives any stand-in those defaults once, where a Scenario is made,
so nothing downstream probes a world for what it has.
"""

from __future__ import annotations

import math
from typing import Protocol, runtime_checkable

import numpy as np

from drake_gov._stand_in import StandIn
from drake_gov._validation import InputError

#: Chords of an arc's circumscribed polygon in arc_hull_clearance's default (its corners lie
#: r (1 / cos(span / (2 k)) - 1) beyond the circle: the hull only grows, the safe side).
ARC_CHORDS = 32


@runtime_checkable
class WorldLike(Protocol):
    """What the safety assessment, the planners, the predictions, sensing and drawing need of a
    world: the four members below. ``WorldDefaults`` lists the others, with their defaults."""

    dim: int
    robot_radius: float

    def point_clearance(self, p: np.ndarray) -> float:
        """Signed distance of a point (d,) to the boundary of free space (unchecked)."""

    def set_clearance(self, convex_set) -> float:
        """dist(M, boundary of F) for a Drake convex set M (or a list: their union)."""


class WorldDefaults:
    """The members a built-in block may call beyond WorldLike's, with defaults through
    ``set_clearance``. A World overrides each with its closed forms."""

    #: (lower (d,), upper (d,)) of the workspace box, or None (unbounded).
    workspace = None

    @property
    def convex_obstacles(self) -> list:
        """The convex obstacles (``geometry.Obstacle``), for a sensor, the visibility planner and
        the drawing: a world that has none to give cannot be seen or drawn."""
        raise InputError(f"{type(self).__name__} has no convex_obstacles: a range sensor, the visibility "
                         "planner and the drawing need the obstacles themselves (give the world a "
                         "convex_obstacles list of drake_gov.geometry.Obstacle)")

    @property
    def obstacles(self) -> list:
        """Hull vertices (k, d) of each obstacle (from convex_obstacles)."""
        return [o.vertices.copy() for o in self.convex_obstacles]

    def point_clearances(self, points: np.ndarray) -> np.ndarray:
        """(N,) point_clearance of each of the points (N, d) (unchecked)."""
        return np.array([self.point_clearance(p) for p in np.asarray(points, float)], dtype=float)

    def clearance(self, p) -> float:
        """point_clearance of a point (d,), checked."""
        return float(self.point_clearance(np.asarray(p, dtype=float)))

    def contains(self, p) -> bool:
        """True when p is in the free space F."""
        return self.clearance(p) >= 0.0

    def ball_clearance(self, center: np.ndarray, radius: float) -> float:
        """set_clearance of the ball B(center, radius)."""
        from pydrake.geometry.optimization import Hyperellipsoid, Point

        center = np.asarray(center, float)
        if radius <= 0.0:  # a ball of radius 0 is its centre (Drake's hypersphere needs radius > 0)
            return self.set_clearance(Point(center))
        return self.set_clearance(Hyperellipsoid.MakeHypersphere(float(radius), center))

    def polytope_clearance(self, vertices: np.ndarray, upper: float = math.inf) -> float:
        """min(set_clearance of conv(vertices) (p, d), upper)."""
        from pydrake.geometry.optimization import VPolytope

        return min(self.set_clearance(VPolytope(np.asarray(vertices, float).T)), upper)

    def ellipsoid_clearance(self, center: np.ndarray, axes: np.ndarray) -> float:
        """set_clearance of {center + axes u : ||u|| <= 1}, axes (d, d) invertible."""
        from pydrake.geometry.optimization import Hyperellipsoid

        return self.set_clearance(Hyperellipsoid(np.linalg.inv(np.asarray(axes, float)), np.asarray(center, float)))

    def arc_hull_clearance(self, apex: np.ndarray, center: np.ndarray, radius: float, start: float,
                           span: float) -> float:
        """A lower bound of the set_clearance of conv({apex} U arc) (2-D; the arc as in
        World.arc_hull_clearance): the hull of the apex and the arc's circumscribed polygon
        (ARC_CHORDS chords' tangent corners), which holds the set: the safe side."""
        if span <= 0.0:
            corners = [np.asarray(center, float) + radius * np.array([math.cos(start), math.sin(start)])]
        else:
            step = span / ARC_CHORDS
            angles = start + step * (np.arange(ARC_CHORDS) + 0.5)
            outer = radius / math.cos(0.5 * step)  # the tangents' corners: the polygon holds the arc
            ends = start + np.array([0.0, span])
            corners = [np.asarray(center, float) + radius * np.column_stack([np.cos(ends), np.sin(ends)]),
                       np.asarray(center, float) + outer * np.column_stack([np.cos(angles), np.sin(angles)])]
        return self.polytope_clearance(np.vstack([np.asarray(apex, float)[None], *corners]))


class _StandIn(StandIn, WorldDefaults):
    """A WorldLike given the defaults: its own members first, WorldDefaults' for the rest."""

    def __repr__(self) -> str:
        return f"WorldLike({object.__getattribute__(self, '_wrapped')!r})"


def as_world(world):
    """``world`` itself when it has every member of WorldLike and WorldDefaults (a World); a
    stand-in given the defaults it lacks otherwise; a clear error when it is not WorldLike."""
    missing = [m for m in ("dim", "robot_radius", "point_clearance", "set_clearance") if not hasattr(world, m)]
    if missing:
        raise InputError(f"world must be a drake_gov.World or WorldLike (dim, robot_radius, point_clearance, "
                         f"set_clearance); {type(world).__name__} has no {missing[0]}")
    if isinstance(world, WorldDefaults):
        return world
    return _StandIn(world)
