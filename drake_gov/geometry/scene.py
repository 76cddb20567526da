"""Broad phase: the obstacles in Drake SceneGraphs over spatial tiles, queried for nearby candidates.

Every obstacle is registered as an anchored geometry: a ``Box`` when it is one
(Drake's analytic point distance is several times cheaper than the general
convex one), else a ``Convex``; 2-D polygons are extruded prisms queried at
z = 0, where their 3-D distance is the 2-D one. ``ComputeSignedDistanceToPoint``
with a finite radius returns the few obstacles within it through FCL's AABB
tree, with the direction from each one's nearest point (used to cull).

Why tiles: one SceneGraph's registration and context creation grow about
quadratically with its geometries (drake 1.51, 3-D boxes: 1,000 take 0.65 s,
2,000 3.2 s, 4,000 20 s; benchmarks/bench_build.py), so the obstacles are split
by a k-d partition into tiles of at most TILE_SIZE, each its own SceneGraph,
and a query visits only the tiles whose bounding box is within its radius.
Building is then linear in the number of obstacles, and every answer is still
Drake's exact point distance. (Tiles rather than our own spatial index in front
of one SceneGraph: the cost is in SceneGraph itself, and tiles keep its exact
queries for every obstacle.)
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box, Convex, GeometryInstance, ProximityProperties, SceneGraph
from pydrake.math import RigidTransform, RotationMatrix

from drake_gov.geometry.caches import RADIUS_HINT_MARGIN, QueryCaches
from drake_gov.geometry.narrow_qp import SolverFailure
from drake_gov.geometry.obstacles import Obstacle, box_pose, min_interior_angle

#: 2-D polygons with an interior angle below this [rad] are not meshed for
#: SceneGraph (its mesh distance refuses very sharp edges); see BroadPhase.shape.
MIN_MESH_ANGLE = np.deg2rad(5.0)
#: Obstacles per SceneGraph tile: small enough that SceneGraph's superlinear
#: build cost stays small (10,000 polygons build in about 5 s; with 500 per
#: tile 6 s), large enough that a query rarely visits more than two tiles
#: (sigma on 1,000 obstacles within noise of 500 per tile; bench_build.py, bench_safety.py).
TILE_SIZE = 256
#: Set queries with at least this many results are remembered for reuse (see
#: BroadPhase._reuse); below it a fresh SceneGraph query is as cheap.
REUSE_FROM = 8
#: Above this many tiles the tile test is vectorised (numpy's ~7 us per call
#: against ~0.25 us per tile in plain Python).
PYTHON_TILE_TEST = 24


def mesh_distance_works(convex: Convex, points: np.ndarray) -> bool:
    """Whether Drake's point distance accepts this Convex (it refuses slivers).

    Drake builds the mesh's feature normals on the first distance query and
    raises for very sharp edges or pointy needles, so one query against the
    shape alone, in a scratch SceneGraph, tells.
    """
    tile = _Tile([(RigidTransform(), convex)], [0], points.min(axis=0), points.max(axis=0))
    return tile.all_queries_work()


def tile_partition(centres: np.ndarray, size: int) -> list[np.ndarray]:
    """Indices of ``centres`` (N, d) split into groups of at most ``size``, spatially compact.

    A k-d partition: each group over ``size`` is cut at the median of its
    widest axis.
    """
    groups, done = [np.arange(centres.shape[0])], []
    while groups:
        group = groups.pop()
        if group.size <= size:
            done.append(group)
            continue
        points = centres[group]
        axis = int(np.argmax(np.ptp(points, axis=0)))
        order = group[np.argsort(points[:, axis], kind="stable")]
        half = order.size // 2
        groups.extend([order[:half], order[half:]])
    done.sort(key=lambda g: int(g.min()))
    return done


class _Tile:
    """One SceneGraph holding some obstacles: (pose, shape) each, with their obstacle indices."""

    def __init__(self, shapes: list, indices, lower: np.ndarray, upper: np.ndarray):
        self.lower, self.upper = lower, upper  # bounding box of the tile's obstacles (d,)
        self.scene_graph = SceneGraph()
        source = self.scene_graph.RegisterSource("world")
        self.index = {}  # GeometryId value (int) -> obstacle index (ints hash faster than ids)
        for (pose, shape), i in zip(shapes, indices, strict=False):
            instance = GeometryInstance(pose, shape, f"obstacle{i}")
            instance.set_proximity_properties(ProximityProperties())
            self.index[self.scene_graph.RegisterAnchoredGeometry(source, instance).get_value()] = int(i)
        self.context = self.scene_graph.CreateDefaultContext()
        self.query = self.scene_graph.get_query_output_port().Eval(self.context)

    def all_queries_work(self) -> bool:
        """One query reaching every geometry from outside all of them: Drake raises here
        for any shape its mesh distance refuses."""
        far = np.zeros(3)
        far[:self.lower.size] = self.upper
        far[0] += float(np.max(self.upper - self.lower)) + 1.0
        try:
            self.query.ComputeSignedDistanceToPoint(far, np.inf)
        except RuntimeError:
            return False
        return True


class BroadPhase:
    """SceneGraph tiles over a list of obstacles: which are near a point, and how near.

    Args:
        obstacles: the parsed obstacles (all of one dimension d, non-empty).
        exact_point_distances: f(point, ids) -> (len(ids),) exact signed
            distances of obstacles ``ids`` (sorted) to ``point``, used for
            obstacles registered only to be culled (slivers, see :meth:`shape`)
            and for reused lists.
        caches: the World's QueryCaches (the radius hint lives there).
        tile_size: obstacles per SceneGraph (default TILE_SIZE).
        reuse_lists: set queries reuse their last list (see :meth:`_reuse`);
            worth it where exact_point_distances is one compiled pass (2-D).
    """

    def __init__(self, obstacles: list[Obstacle], exact_point_distances, caches: QueryCaches,
                 tile_size: int | None = None, reuse_lists: bool = False):
        self.dim = obstacles[0].dim
        self.caches = caches
        self._exact = exact_point_distances
        self._reuse_lists = reuse_lists
        self.culled_only = set()  # obstacle indices whose SceneGraph distance is only a lower bound
        lows = np.array([o.vertices.min(axis=0) for o in obstacles])
        highs = np.array([o.vertices.max(axis=0) for o in obstacles])
        points = np.vstack([o.vertices for o in obstacles])
        #: Centre and radius of a ball holding every obstacle.
        self.centre = points.mean(axis=0)
        self.radius = float(np.linalg.norm(points - self.centre, axis=1).max())
        self.tiles = []
        #: Set queries answered from the last query's list (see _reuse), for tests and profiles.
        self.reuse_count = 0
        for group in tile_partition(0.5 * (lows + highs), tile_size or TILE_SIZE):
            shapes = [self.shape(obstacles[i]) for i in group]
            tile = _Tile([(pose, shape) for pose, shape, _ in shapes], group,
                         lows[group].min(axis=0), highs[group].max(axis=0))
            if not tile.all_queries_work():
                # Rare: some Convex is a sliver Drake refuses; find it alone, box it.
                shapes = [self._checked(obstacles[i], s) for i, s in zip(group, shapes, strict=False)]
                tile = _Tile([(pose, shape) for pose, shape, _ in shapes], group,
                             tile.lower, tile.upper)
            self.culled_only.update(int(i) for i, s in zip(group, shapes, strict=False) if not s[2])
            self.tiles.append(tile)
        self._lowers = np.array([t.lower for t in self.tiles])
        self._uppers = np.array([t.upper for t in self.tiles])
        self._lower_lists, self._upper_lists = self._lowers.tolist(), self._uppers.tolist()
        self._point3 = np.zeros(3)

    # ------------------------------------------------------------- shapes
    def shape(self, obstacle: Obstacle):
        """(pose, shape, exact) of an obstacle for SceneGraph.

        In 2-D the shape is extruded over z in [-h, h], h = 1 + the polygon's
        extent (deeper than any point inside it, so the signed distance at
        z = 0 is the 2-D one inside too; taller prisms make every SceneGraph
        query slower: corridor, 16 us instead of 4 for an empty one). Drake's mesh
        distance refuses slivers (very sharp edges or pointy needles): a 2-D
        polygon with an interior angle under MIN_MESH_ANGLE gets its bounding
        box instead (and so does any Convex that fails a probe query, see
        :meth:`_checked`), so that SceneGraph only culls it (``exact`` False)
        and its distance comes from the closed form (2-D) or the exact
        polytope distance (3-D).
        """
        v = obstacle.vertices
        height = 1.0 + float(np.ptp(v, axis=0).max())
        box = box_pose(v)
        if box is None:
            if self.dim == 2 and min_interior_angle(v) < MIN_MESH_ANGLE:
                return self._bounding_box(v, height)
            if self.dim == 2:
                k = v.shape[0]
                v = np.vstack([np.column_stack([v, np.full(k, -height)]),
                               np.column_stack([v, np.full(k, height)])])
            return RigidTransform(), Convex(v.T, "obstacle"), True
        size, rotation, centre = box
        if self.dim == 2:
            return self._extruded_box(size, rotation, centre, height, True)
        return RigidTransform(RotationMatrix(rotation), centre), Box(*size), True

    def _checked(self, obstacle: Obstacle, shaped):
        """``shaped`` if Drake's point distance accepts it alone, else the bounding box."""
        pose, shape, exact = shaped
        if exact and isinstance(shape, Convex) and not mesh_distance_works(shape, obstacle.vertices):
            return self._bounding_box(obstacle.vertices, 1.0 + float(np.ptp(obstacle.vertices, axis=0).max()))
        return shaped

    def _bounding_box(self, vertices: np.ndarray, height: float):
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        size, centre = np.maximum(high - low, 1e-9), 0.5 * (low + high)
        if self.dim == 2:
            return self._extruded_box(size, np.eye(2), centre, height, False)
        return RigidTransform(centre), Box(*size), False

    @staticmethod
    def _extruded_box(size, rotation, centre, height, exact):
        rotation = np.block([[rotation, np.zeros((2, 1))], [np.zeros((1, 2)), np.ones((1, 1))]])
        return (RigidTransform(RotationMatrix(rotation), np.r_[centre, 0.0]),
                Box(size[0], size[1], 2.0 * height), exact)

    # ------------------------------------------------------------ queries
    def near(self, point: np.ndarray, threshold: float) -> list[tuple]:
        """(signed distance, obstacle index, result) for every obstacle within threshold of point.

        ``result`` is Drake's SignedDistanceToPoint (its ``grad_W`` (3,) is the
        unit vector from the obstacle's nearest point to ``point``: the
        obstacle lies in the half-space behind it; read it only where needed,
        each read costs a conversion), or None for culled-only obstacles. May
        list a few farther obstacles too (2-D: every polygon whose broad-phase
        box is within threshold); every distance listed is exact.

        Raises:
            SolverFailure: Drake's distance query failed (a numerical failure).
        """
        self._point3[:self.dim] = point
        tiles = self.tiles
        if len(tiles) > 1:
            tiles = self._tiles_within(point, threshold)
        found = []
        for tile in tiles:
            try:
                results = tile.query.ComputeSignedDistanceToPoint(self._point3, threshold)
            except RuntimeError as error:
                raise SolverFailure(f"SceneGraph distance query failed: {error}") from error
            index = tile.index
            found.extend((r.distance, index[r.id_G.get_value()], r) for r in results)
        if self.culled_only:
            # Their SceneGraph boxes only cull: replace the distances by exact ones.
            boxed = tuple(sorted(i for _, i, _ in found if i in self.culled_only))
            if boxed:
                found = [item for item in found if item[1] not in self.culled_only]
                found.extend((d, i, None) for d, i in zip(self._exact(point, boxed).tolist(), boxed, strict=False))
        return found

    def _tiles_within(self, point: np.ndarray, threshold: float) -> list[_Tile]:
        """The tiles whose bounding box is within threshold of point."""
        limit = threshold * threshold
        if len(self.tiles) > PYTHON_TILE_TEST:
            gap = np.maximum(np.maximum(self._lowers - point, point - self._uppers), 0.0)
            reached = np.einsum("ij,ij->i", gap, gap) <= limit
            return [tile for tile, hit in zip(self.tiles, reached.tolist(), strict=False) if hit]
        # A few tiles: plain floats cost a tenth of numpy's per-call overhead here.
        coordinates = point.tolist()
        found = []
        for tile, lower, upper in zip(self.tiles, self._lower_lists, self._upper_lists, strict=False):
            gap2 = 0.0
            for x, low, high in zip(coordinates, lower, upper, strict=False):
                if x < low:
                    gap2 += (low - x) * (low - x)
                elif x > high:
                    gap2 += (x - high) * (x - high)
            if gap2 <= limit:
                found.append(tile)
        return found

    def candidates(self, point: np.ndarray, reach: float, upper: float):
        """Obstacles that can be nearer than ``upper`` to a set inside B(point, reach).

        Returns (distance from point, index, result) (see :meth:`near`)
        sorted by distance, for every obstacle with distance - reach <=
        min(upper, nearest distance): any farther obstacle is farther from the
        set than the nearest one is from ``point`` (which lies in the set).
        The query radius starts at a hint (the last radius needed) and grows,
        because SceneGraph's cost grows with the number of geometries inside it.
        """
        hint = self.caches.radius_hint
        key = reach > 0.0
        cap = upper + reach
        if key and self._reuse_lists:
            reused = self._reuse(point, reach, upper)
            if reused is not None:
                return reused
        threshold = min(hint[key], cap)
        far = None  # the farthest any obstacle can be: only needed when none is found
        while True:
            found = self.near(point, threshold)
            if found:
                nearest = min(item[0] for item in found)
                need = min(upper, max(nearest, 0.0)) + reach
                if threshold >= need:
                    hint[key] = RADIUS_HINT_MARGIN * need + 1e-3
                    if key and len(found) >= REUSE_FROM:
                        self.caches.last_set_query = (point.copy(), threshold, tuple(sorted(i for _, i, _ in found)))
                    found = [item for item in found if item[0] <= need]
                    found.sort(key=_distance_then_index)
                    return found
                threshold = need
            else:
                if far is None:
                    far = math.hypot(*(point - self.centre).tolist()) + self.radius
                if threshold >= cap or threshold > far:
                    return []
                threshold = min(4.0 * threshold, cap, far + 1.0)

    def nearest(self, point: np.ndarray, upper: float) -> float:
        """The smallest signed distance from point to an obstacle, if it is <= upper, else inf."""
        found = self.candidates(point, 0.0, upper)
        return found[0][0] if found else math.inf

    def _reuse(self, point: np.ndarray, reach: float, upper: float):
        """candidates() from the last set query's list, if it must hold them, else None.

        The last query listed every obstacle within ``threshold`` of its point
        p0. With exact distances d_i from the new point (one compiled pass),
        the answer needs every obstacle within need = min(upper, min d_i) + reach;
        all of them are in the list when |p - p0| + need <= threshold. A
        governed robot moves centimetres per step, so in a thin-walled world
        most queries are answered without SceneGraph's twenty-odd results.
        """
        if self.caches.last_set_query is None:
            return None
        origin, threshold, ids = self.caches.last_set_query
        moved = math.hypot(*(point - origin).tolist())
        if moved >= threshold:
            return None
        distances = self._exact(point, ids)
        nearest = float(distances.min())
        need = min(upper, max(nearest, 0.0)) + reach
        if moved + need > threshold:
            return None
        found = [(d, i, None) for d, i in zip(distances.tolist(), ids, strict=True) if d <= need]
        found.sort(key=_distance_then_index)
        self.reuse_count += 1
        return found


def _distance_then_index(item: tuple) -> tuple:
    return item[0], item[1]
