"""The World facade: workspace, convex obstacles and robot radius, exact clearances.

Free space F = {x : B(x, rho) inside the workspace and disjoint from every
obstacle}. A broad phase finds the few obstacles that can matter (a compiled
grid in 2-D, ``grid_2d``; SceneGraph tiles in 3-D, ``scene.BroadPhase``);
set-to-obstacle distances are closed forms where they exist
(balls), compiled exact passes (``narrow_2d`` for 2-D polygons and arc hulls,
``narrow_ellipsoid`` for general ellipsoids), one NNLS least-distance problem
for 3-D polytopes (``narrow_3d``), and a certified QP (``narrow_qp``) as its
fallback. The caches are in ``caches.QueryCaches``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry.optimization import HPolyhedron, Hyperellipsoid, Point, VPolytope

from drake_gov._validation import EntryError, InputError, as_finite_vector, check_positive_float
from drake_gov.geometry import narrow_3d, narrow_qp
from drake_gov.geometry.caches import QueryCaches
from drake_gov.geometry.merge import merge_convex_unions
from drake_gov.geometry.narrow_3d import cull, nearest_first
from drake_gov.geometry.obstacles import parse_obstacle, polygon_obstacles
from drake_gov.geometry.scene import BroadPhase
from drake_gov.geometry.world_like import WorldDefaults, WorldLike  # noqa: F401 (WorldLike re-exported)

TWO_PI = 2.0 * math.pi
#: Half the width [m] of the rectangle a segment obstacle becomes (World.from_convex_polygons).
SEGMENT_HALF_WIDTH = 1e-9


class World(WorldDefaults):
    """Workspace, convex obstacles and robot radius, with exact clearances.

    Args:
        obstacles: list of convex obstacles, each a (k, d) vertex array (the
            obstacle is its convex hull; every listed vertex must be a hull
            vertex, otherwise split the shape into convex pieces), a bounded
            ``HPolyhedron`` or a ``VPolytope``.
        robot_radius: rho > 0 [m].
        workspace: None (unbounded) or an axis-aligned box (lower, upper),
            each (d,); its outside counts as obstacle.
        dim: d, needed only when there are neither obstacles nor a workspace.
        solver: a Drake solver for the distance QPs (default Clarabel).
        broad_phase: how candidate obstacles are found: "auto" (a compiled grid
            in 2-D, ``geometry.grid_2d``; SceneGraph tiles in 3-D) or
            "scenegraph" (SceneGraph tiles in 2-D too). The answers are the same.
        merge: merge 2-D pieces whose union is convex (geometry.merge; the same set,
            fewer candidates); False takes the obstacles as given (a sensed world's
            triangles, rebuilt every scan, where merging would cost more than it saves).
    """

    def __init__(self, obstacles, robot_radius, workspace=None, *, dim: int | None = None,
                 solver=None, broad_phase: str = "auto", merge: bool = True):
        self.robot_radius = check_positive_float(robot_radius, "robot_radius")
        if obstacles is None:
            obstacles = []
        if isinstance(obstacles, np.ndarray) and obstacles.ndim == 2:
            raise InputError("obstacles must be a list of obstacles; wrap a single vertex array in a list")
        if broad_phase not in ("auto", "scenegraph"):
            raise InputError(f"broad_phase must be 'auto' or 'scenegraph', got {broad_phase!r}")
        if dim is not None and dim not in (2, 3):
            raise InputError(f"dim must be 2 or 3, got {dim!r}")
        self.workspace = None
        if workspace is not None:
            try:
                lower, upper = workspace
            except (TypeError, ValueError) as error:
                raise EntryError("workspace", "must be None or a pair (lower, upper) of corner vectors") from error
            lower = as_finite_vector(lower, "workspace lower corner")
            upper = as_finite_vector(upper, "workspace upper corner", lower.size)
            if lower.size not in (2, 3):
                raise EntryError("workspace", f"corners must have 2 or 3 entries, got {lower.size}")
            if np.any(upper - lower <= 2.0 * self.robot_radius):
                raise EntryError(
                    "workspace", f"upper corner {upper} must exceed the lower corner {lower} by more "
                    f"than the robot diameter {2 * self.robot_radius} on every axis")
            if dim is not None and lower.size != dim:
                raise EntryError("workspace", f"has dimension {lower.size} but dim is {dim}")
            dim = lower.size
            self.workspace = (lower, upper)
            self._workspace_lists = (lower.tolist(), upper.tolist())
        parsed = []
        for index, raw in enumerate(obstacles):
            parsed.append(parse_obstacle(raw, index, dim))
            dim = parsed[-1].dim
        if dim is None:
            raise InputError("World needs obstacles, a workspace, or dim= to know its dimension")
        self.dim = int(dim)
        self._given = parsed
        self._corners = None  # from_convex_polygons: the polygons, until Obstacle objects are asked for
        #: What the queries measure: in 2-D, pieces whose union is convex merged
        #: exactly into one (geometry.merge: the same set, fewer candidates).
        self._obstacles = merge_convex_unions(parsed) if merge else list(parsed)
        self._solver = solver if solver is not None else narrow_qp.default_solver()
        self._options = narrow_qp.solver_options(self._solver)
        #: The query caches (see drake_gov.geometry.caches).
        self.caches = QueryCaches()
        #: 2-D: every polygon edge, stacked (narrow_2d); 3-D obstacles are used as they are.
        self._features = self._narrow = None
        self._polytopes = None  # obstacles as narrow_ellipsoid takes them, made by the first ellipsoid query
        if parsed and self.dim == 2:
            # Imported here: narrow_2d loads numba (0.2 s), which only 2-D polygon worlds need.
            from drake_gov.geometry import narrow_2d  # numba: with the first 2-D world

            self._narrow = narrow_2d
            self._features = narrow_2d.EdgeTable.build(self._obstacles)
        if not parsed:
            self._broad = None
        elif self.dim == 2 and broad_phase == "auto":
            from drake_gov.geometry.grid_2d import GridBroadPhase  # numba, as narrow_2d above

            self._broad = GridBroadPhase(self._features)
        else:
            self._broad = BroadPhase(self._obstacles, self._exact_point_distances, self.caches,
                                     reuse_lists=self.dim == 2)
        self._set_grid()

    def _set_grid(self) -> None:
        """The 2-D grid whose compiled kernels answer point and polygon queries whole (walls
        included, as [lo_x, lo_y, hi_x, hi_y], inf for none), or None."""
        self._grid = self._broad if hasattr(self._broad, "world_point_clearance") else None
        if self.workspace is None:
            self._walls = np.array([-math.inf, -math.inf, math.inf, math.inf])
        else:
            self._walls = np.concatenate(self.workspace) if self.dim == 2 else None

    @classmethod
    def from_convex_polygons(cls, corners: np.ndarray, robot_radius: float, workspace=None) -> World:
        """A 2-D World of n convex polygons (n, k, 2), each counter-clockwise with every corner a
        hull vertex, built without an Obstacle per polygon and not merged; k = 2: segments, each
        as the rectangle SEGMENT_HALF_WIDTH about it (more obstacle: the safe side).

        The fast path for a sensed world's boundary, rebuilt every scan (2,000 segments in about
        0.2 ms; the checked constructor takes about 5 us per obstacle). Only the shape is checked:
        the caller guarantees convexity, order and edges of positive length.
        """
        corners = np.asarray(corners, dtype=float)
        if corners.ndim != 3 or corners.shape[1] < 2 or corners.shape[2] != 2:
            raise InputError(f"corners must be an (n, k, 2) array with k >= 2, got shape {corners.shape}")
        world = cls([], robot_radius, workspace, dim=2)
        if len(corners):
            from drake_gov.geometry import narrow_2d  # numba, as in __init__
            from drake_gov.geometry.grid_2d import GridBroadPhase  # numba: with the first 2-D world

            world._narrow = narrow_2d
            if corners.shape[1] == 2:
                world._features, corners = narrow_2d.EdgeTable.from_segments(corners, SEGMENT_HALF_WIDTH)
            else:
                world._features = narrow_2d.EdgeTable.from_corners(corners)
            world._corners = corners
            world._broad = GridBroadPhase(world._features)
            world._set_grid()
        return world

    def _materialize(self) -> None:
        """The Obstacle objects of a World made by from_convex_polygons, on first use."""
        if self._corners is not None:
            self._given = polygon_obstacles(self._corners)
            self._obstacles = list(self._given)
            self._corners = None

    # ------------------------------------------------------------ properties
    @property
    def obstacles(self) -> list[np.ndarray]:
        """Hull vertices (k, d) of each obstacle, as given."""
        self._materialize()
        return [o.vertices.copy() for o in self._given]

    @property
    def convex_obstacles(self) -> list:
        """The obstacles the queries measure (``geometry.Obstacle``: vertices, facet normals,
        offsets): the given ones, with 2-D pieces whose union is convex merged; do not modify."""
        self._materialize()
        return list(self._obstacles)

    @property
    def obstacle_sets(self) -> list[HPolyhedron]:
        """Each given obstacle as a Drake ``HPolyhedron``."""
        self._materialize()
        return [o.hpolyhedron() for o in self._given]

    @property
    def broad_phase(self):
        """What finds the candidate obstacles of a query: a GridBroadPhase (2-D, the
        default) or a SceneGraph BroadPhase (3-D, or ``broad_phase="scenegraph"``),
        each with ``candidates(point, reach, upper)``; None without obstacles."""
        return self._broad

    @property
    def merged_count(self) -> int:
        """How many given obstacles were merged away (2-D pieces whose union is convex)."""
        self._materialize()
        return len(self._given) - len(self._obstacles)

    @property
    def culled_only_count(self) -> int:
        """Obstacles SceneGraph only culls (slivers it refuses; measured here exactly)."""
        return 0 if self._broad is None else len(self._broad.culled_only)

    def __repr__(self) -> str:
        self._materialize()
        return (f"World(dim={self.dim}, obstacles={len(self._given)}, "
                f"robot_radius={self.robot_radius}, workspace={self.workspace})")

    # --------------------------------------------------------------- queries
    def _exact_point_distances(self, point: np.ndarray, ids: tuple) -> np.ndarray:
        """Exact signed distances (len(ids),) of obstacles ``ids`` (sorted) to a point, without SceneGraph."""
        if self.dim == 2:
            return self._narrow.point_distances(point, self._features, ids)
        return np.array([self._polytope_point_distance(point, i) for i in ids])

    def _candidates(self, point: np.ndarray, reach: float, upper: float):
        if self._broad is None:
            return []
        return self._broad.candidates(point, reach, upper)

    def _wall_gap(self, lowest: np.ndarray, highest: np.ndarray) -> float:
        """Signed distance from a box [lowest, highest] to the workspace's outside."""
        if self.workspace is None:
            return math.inf
        # Plain floats: two or three coordinates, where numpy's per-call cost dominates.
        lower, upper = self._workspace_lists
        return min(min(a - b for a, b in zip(lowest.tolist(), lower, strict=False)),
                   min(b - a for a, b in zip(highest.tolist(), upper, strict=False)))

    def clearance(self, p) -> float:
        """Signed distance [m] of point p (d,) to the boundary of free space (positive in F).

        The distance to the nearest obstacle or workspace wall minus rho;
        negative inside an (inflated) obstacle or outside the workspace; +inf
        in an empty, unbounded world.
        """
        return self.point_clearance(as_finite_vector(p, "p", self.dim))

    def point_clearance(self, p: np.ndarray) -> float:
        """:meth:`clearance` without argument checks (p a finite (d,) float array)."""
        if self._grid is not None:  # 2-D: the same steps as below in one compiled call
            return self._grid.world_point_clearance(p, self.robot_radius, self._walls)
        walls = self._wall_gap(p, p)
        nearest = math.inf if self._broad is None else self._broad.nearest(p, max(walls, 0.0))
        return min(walls, nearest) - self.robot_radius

    def point_clearances(self, points: np.ndarray) -> np.ndarray:
        """(N,) point_clearance of each of the points (N, d) (unchecked): in 2-D one compiled call
        for all of them (a run's clearance at thousands of exact positions)."""
        points = np.ascontiguousarray(points, dtype=float).reshape(-1, self.dim)
        if self._grid is not None:
            return self._grid.world_point_clearances(points, self.robot_radius, self._walls)
        if self._broad is None:  # walls alone (or nothing): the same distances, vectorised
            if self.workspace is None:
                return np.full(len(points), math.inf)
            lower, upper = (np.asarray(corner, float) for corner in self.workspace)
            return np.minimum(np.min(points - lower, axis=1), np.min(upper - points, axis=1)) - self.robot_radius
        return np.array([self.point_clearance(p) for p in points], dtype=float)

    def contains(self, p) -> bool:
        """True when p is in the free space F."""
        return self.clearance(p) >= 0.0

    def ball_clearance(self, center: np.ndarray, radius: float) -> float:
        """set_clearance of the ball B(center, radius), in closed form (unchecked)."""
        if self._grid is not None:  # 2-D: the same steps as below in one compiled call
            return self._grid.world_ball_clearance(center, radius, self.robot_radius, self._walls)
        walls = max(0.0, self._wall_gap(center - radius, center + radius))
        # dist(B(c, R), O) = max(0, dist(c, O) - R) grows with dist(c, O): only the
        # nearest obstacle matters, so search as for a point, out to walls + R.
        nearest = math.inf if self._broad is None else self._broad.nearest(center, walls + radius)
        walls = min(walls, max(0.0, nearest - radius))
        return walls - self.robot_radius

    def polytope_clearance(self, vertices: np.ndarray, upper: float = math.inf) -> float:
        """set_clearance of conv(vertices), (p, d) (unchecked).

        ``upper``: the answer is only needed below this clearance [m] (a union's
        other pieces already reach it): min(this set's clearance, upper) is
        returned, with fewer obstacles examined. Exact either way.
        """
        if self._grid is not None:  # 2-D: the walls and the two steps below in one compiled call
            return self._grid.world_polygon_clearance(vertices, upper, self.robot_radius, self._walls)
        best = max(0.0, min(self._wall_gap(vertices.min(axis=0), vertices.max(axis=0)),
                            upper + self.robot_radius))
        if self._broad is None:  # the walls alone (an empty room): nothing more to fetch
            return best - self.robot_radius
        # The vertex mean lies in the set and, unlike y, near its middle: the
        # ball about it that holds the set is small, so few obstacles are fetched.
        anchor = vertices.sum(axis=0) * (1.0 / vertices.shape[0])
        offsets = vertices - anchor
        reach = math.sqrt(float(np.einsum("pd,pd->p", offsets, offsets).max()))
        candidates = self._candidates(anchor, reach, best)
        if not candidates:
            return best - self.robot_radius
        best = min(best, max(0.0, candidates[0][0]))
        if self.dim == 2:
            # One compiled pass, nearest first: it skips a polygon whose
            # separating-axis bound already loses and stops at an overlap.
            ids = [i for d, i, _ in candidates if d - reach < best]
            if ids and best > 0.0:
                best = self._narrow.polygon_distance(vertices, self._features, ids, best)
            return best - self.robot_radius
        # 3-D: each candidate costs a least-distance solve, so cull by the
        # half-space bound and take the nearest first.
        near = cull(candidates, best, reach, lambda w: (offsets @ w.T).min(axis=0), self.dim)
        best = nearest_first(near, best, lambda i: self._polytope_distance(vertices, i))
        return best - self.robot_radius

    def arc_hull_clearance(self, apex: np.ndarray, center: np.ndarray, radius: float, start: float,
                           span: float) -> float:
        """set_clearance of conv({apex} U arc), 2-D only (unchecked), exact.

        The arc is {center + radius (cos a, sin a) : a in [start, start + span]}
        (span in [0, 2 pi), counter-clockwise) and ``apex`` lies on its circle
        outside it: a ball cut by a cone whose apex is on the ball's boundary
        (the unicycle's bounded cone prediction).
        """
        if self.dim != 2:
            raise InputError("arc_hull_clearance is 2-D only")
        # Plain floats: a handful of scalars, where numpy's per-call cost would dominate.
        cx, cy = float(center[0]), float(center[1])
        ax, ay = float(apex[0]), float(apex[1])
        x0, y0 = cx + radius * math.cos(start), cy + radius * math.sin(start)
        x1, y1 = cx + radius * math.cos(start + span), cy + radius * math.sin(start + span)
        low_x, high_x = min(ax, x0, x1), max(ax, x0, x1)
        low_y, high_y = min(ay, y0, y1), max(ay, y0, y1)
        # The circle's extreme points where the arc passes an axis direction
        # (float % takes the divisor's sign, as np.mod does).
        if (0.0 - start) % TWO_PI <= span:
            high_x = max(high_x, cx + radius)
        if (0.5 * math.pi - start) % TWO_PI <= span:
            high_y = max(high_y, cy + radius)
        if (math.pi - start) % TWO_PI <= span:
            low_x = min(low_x, cx - radius)
        if (1.5 * math.pi - start) % TWO_PI <= span:
            low_y = min(low_y, cy - radius)
        best = max(0.0, self._wall_gap(np.array([low_x, low_y]), np.array([high_x, high_y])))
        # Anchor: the midpoint of the apex and the arc's middle (both in K).
        middle = start + 0.5 * span
        px = 0.5 * (ax + cx + radius * math.cos(middle))
        py = 0.5 * (ay + cy + radius * math.sin(middle))
        reach = max(math.hypot(px - ax, py - ay), math.hypot(px - cx, py - cy) + radius)
        candidates = self._candidates(np.array([px, py]), reach, best)
        ids = [i for d, i, _ in candidates if d - reach < best]
        if ids and best > 0.0:
            best = self._narrow.arc_hull_distance(apex, center, radius, start, span, self._features, ids,
                                                  best)
        return best - self.robot_radius

    def ellipsoid_clearance(self, center: np.ndarray, axes: np.ndarray) -> float:
        """set_clearance of {center + axes u : ||u|| <= 1}, axes (d, d) invertible (unchecked), exact."""
        from drake_gov.geometry import narrow_ellipsoid  # numba: loaded by the first ellipsoid

        principal = narrow_ellipsoid.principal_axes(axes)
        extent = np.linalg.norm(axes, axis=1)
        best = max(0.0, self._wall_gap(center - extent, center + extent))
        reach = float(principal[0].max())
        candidates = self._candidates(center, reach, best)
        if candidates:
            best = min(best, max(0.0, candidates[0][0]))
        ids = [i for d, i, _ in candidates if d - reach < best]
        if ids and best > 0.0:
            if self._polytopes is None:
                table = self._features  # 2-D: the edge table already stacks vertices and normals
                self._polytopes = (narrow_ellipsoid.stack_polytopes(self._obstacles) if table is None else
                                   (table.start, table.first, table.count, table.normal, table.first, table.count))
            best = narrow_ellipsoid.ellipsoid_distance(center, axes, self._polytopes, ids, best, principal)
        return best - self.robot_radius

    def set_clearance(self, convex_set) -> float:
        """dist(M, boundary of F) for a convex set M: min over obstacles and walls of dist - rho.

        Args:
            convex_set: a Drake ``Point``, ``Hyperellipsoid``, ``VPolytope`` or
                bounded ``HPolyhedron`` of dimension d, or a list or tuple of
                them (a union: the minimum over its pieces).

        Returns:
            Clearance [m]; <= 0 when M touches or crosses an inflated obstacle.
        """
        if isinstance(convex_set, (list, tuple)):
            if not convex_set:
                raise InputError("convex_set must be a convex set or a non-empty list of them")
            return min(self.set_clearance(piece) for piece in convex_set)
        if not hasattr(convex_set, "ambient_dimension"):
            raise InputError(
                f"convex_set must be a Drake Point, Hyperellipsoid, VPolytope or HPolyhedron, got {convex_set!r}")
        if convex_set.ambient_dimension() != self.dim:
            raise InputError(
                f"convex_set has dimension {convex_set.ambient_dimension()} but the world has dimension {self.dim}")
        if isinstance(convex_set, Point):
            return self.polytope_clearance(np.asarray(convex_set.x(), float).reshape(1, -1))
        if isinstance(convex_set, Hyperellipsoid):
            axes = np.linalg.inv(np.asarray(convex_set.A()))
            center = np.asarray(convex_set.center(), float)
            gram = axes @ axes.T
            if np.allclose(gram, gram[0, 0] * np.eye(self.dim), rtol=1e-12, atol=0.0):
                return self.ball_clearance(center, float(np.sqrt(gram[0, 0])))
            return self.ellipsoid_clearance(center, axes)
        if isinstance(convex_set, HPolyhedron):
            if not convex_set.IsBounded():
                raise InputError("convex_set must be bounded")
            convex_set = VPolytope(convex_set)
        if isinstance(convex_set, VPolytope):
            return self.polytope_clearance(np.asarray(convex_set.vertices(), float).T)
        raise InputError(
            "convex_set must be a Drake Point, Hyperellipsoid, VPolytope or HPolyhedron, "
            f"got {type(convex_set).__name__}")

    # -------------------------------------------------------- narrow phase
    def _polytope_distance(self, vertices: np.ndarray, index: int) -> float:
        """Exact dist(conv(vertices), obstacle ``index``) in 3-D: NNLS, else the QP."""
        value = narrow_3d.polytope_distance(vertices, self._obstacles[index].vertices)
        if math.isnan(value):  # the certificate did not confirm NNLS
            value = self._qp_polytope_distance(vertices, index)
        return value

    def _polytope_point_distance(self, point: np.ndarray, index: int) -> float:
        """Signed distance from a point to obstacle ``index`` without SceneGraph (3-D)."""
        inside = self._obstacles[index].signed_distance_lower(point)
        if inside <= 0.0:
            return inside  # minus the depth: the nearest facet plane
        return self._polytope_distance(point[None, :], index)

    def _qp_polytope_distance(self, vertices: np.ndarray, index: int) -> float:
        """dist(conv(vertices), obstacle ``index``), certified (prebuilt QP)."""
        return narrow_qp.polytope_distance(vertices, self._obstacles[index],
                                           self.caches.programs_of(index), self._solver, self._options)
