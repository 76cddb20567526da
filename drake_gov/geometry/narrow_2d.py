"""Exact 2-D narrow phase: point-polygon, polygon-polygon and arc-hull distances, compiled.

For disjoint convex polygons the distance is attained between a vertex of one
and an edge of the other, so the minimum over those finitely many
point-segment distances is exact; a separating-axis test finds overlaps. For
the hull of a point and a circular arc (the unicycle's cones) the dual form is
used instead: the maximum of the separating gap over finitely many candidate
directions (see arc_hull_distance).

Why compiled (numba): a safety level meets a few to a few dozen polygons of a
handful of edges each. In numpy every pass cost about fifty calls of ~1 us
whatever the sizes (the corridor's twelve wall pieces: 80 us, bench_safety.py);
the same loops compiled cost well under a microsecond per polygon, and can stop
at the first overlap or skip a polygon whose separating-axis bound already
loses. numba compiles on first use and caches the machine code beside this file
(about 0.3 s to load in a new process; a few seconds to compile the first time).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from drake_gov.geometry.obstacles import Obstacle, polygon_facets

#: Arc membership tolerance [rad]: an angle this close past an arc end counts as
#: on the arc (either answer is exact there: the arc end is also a corner of K).
ARC_TOLERANCE = 1e-12
_TWO_PI = 2.0 * math.pi


@dataclass
class EdgeTable:
    """All 2-D polygon edges stacked; obstacle i owns rows first[i]:first[i] + count[i].

    Row j: the edge from start[j] (a vertex, counter-clockwise) along vector[j],
    its outward unit normal and offset (the polygon is n . x <= offset on every row).
    """

    start: np.ndarray  # (e, 2)
    vector: np.ndarray  # (e, 2)
    inverse_length2: np.ndarray  # (e,)
    normal: np.ndarray  # (e, 2)
    offset: np.ndarray  # (e,)
    first: np.ndarray  # (c,) int64
    count: np.ndarray  # (c,) int64

    @classmethod
    def build(cls, obstacles: list[Obstacle]) -> EdgeTable:
        count = np.array([o.vertices.shape[0] for o in obstacles], dtype=np.int64)
        return cls(start=np.ascontiguousarray(np.vstack([o.vertices for o in obstacles]), float),
                   vector=np.ascontiguousarray(np.vstack([o.edges for o in obstacles]), float),
                   inverse_length2=1.0 / np.concatenate([o.edge_lengths2 for o in obstacles]),
                   normal=np.ascontiguousarray(np.vstack([o.normals for o in obstacles]), float),
                   offset=np.ascontiguousarray(np.concatenate([o.offsets for o in obstacles]), float),
                   first=np.cumsum(count) - count, count=count)

    @classmethod
    def from_corners(cls, corners: np.ndarray) -> EdgeTable:
        """The table of n convex polygons of k >= 3 corners each, (n, k, 2) counter-clockwise,
        without an Obstacle per polygon (obstacles.polygon_facets; unchecked, no edge of length 0)."""
        corners, edges, lengths2, normals, offsets = polygon_facets(corners)
        n, k = corners.shape[:2]
        return cls(start=corners.reshape(-1, 2), vector=edges.reshape(-1, 2),
                   inverse_length2=1.0 / lengths2.reshape(-1), normal=normals.reshape(-1, 2),
                   offset=offsets.reshape(-1), first=np.arange(n, dtype=np.int64) * k,
                   count=np.full(n, k, dtype=np.int64))

    @classmethod
    def from_segments(cls, segments: np.ndarray, half_width: float) -> tuple[EdgeTable, np.ndarray]:
        """(the table, (n, 4, 2) corners) of n segments (n, 2, 2), each as the rectangle of
        ``half_width`` about it, counter-clockwise, its normals exact (along and across the
        segment). A 2-gon has no interior, so the polygon tests would take a point on a
        segment's line, beyond its ends, as inside it; the rectangle's end caps bound it."""
        # Compiled: rebuilt at every scan of a sensed run, where numpy's two dozen passes over
        # a few hundred segments cost about 60 us.
        corners, vector, inverse_length2, normal, offset = _segment_rectangles(
            np.ascontiguousarray(segments, dtype=float), float(half_width))
        n = len(segments)
        table = cls(start=corners.reshape(-1, 2), vector=vector, inverse_length2=inverse_length2, normal=normal,
                    offset=offset, first=np.arange(n, dtype=np.int64) * 4, count=np.full(n, 4, dtype=np.int64))
        return table, corners

    def arrays(self) -> tuple:
        """The arrays the kernels take, in their order."""
        return (self.start, self.vector, self.inverse_length2, self.normal, self.offset,
                self.first, self.count)


@njit(cache=True)
def _segment_rectangles(segments, half_width):
    """(corners (n, 4, 2), vector, inverse_length2, normal, offset (4 n rows)) of the rectangles
    of ``half_width`` about n segments (n, 2, 2): corners a - w, b - w, b + w, a + w with w
    half_width times the unit normal to the left; normals -across, along, across, -along."""
    n = segments.shape[0]
    corners = np.empty((n, 4, 2))
    vector = np.empty((4 * n, 2))
    inverse_length2 = np.empty(4 * n)
    normal = np.empty((4 * n, 2))
    offset = np.empty(4 * n)
    cap = 1.0 / (2.0 * half_width) ** 2
    for i in range(n):
        ax, ay = segments[i, 0, 0], segments[i, 0, 1]
        bx, by = segments[i, 1, 0], segments[i, 1, 1]
        length = math.sqrt((bx - ax) * (bx - ax) + (by - ay) * (by - ay))
        ux, uy = (bx - ax) / length, (by - ay) / length  # along
        cx, cy = -uy, ux  # across, to the left
        wx, wy = half_width * cx, half_width * cy
        corners[i, 0, 0], corners[i, 0, 1] = ax - wx, ay - wy
        corners[i, 1, 0], corners[i, 1, 1] = bx - wx, by - wy
        corners[i, 2, 0], corners[i, 2, 1] = bx + wx, by + wy
        corners[i, 3, 0], corners[i, 3, 1] = ax + wx, ay + wy
        normals = ((-cx, -cy), (ux, uy), (cx, cy), (-ux, -uy))
        for k in range(4):
            row = 4 * i + k
            nxt = (k + 1) % 4
            vector[row, 0] = corners[i, nxt, 0] - corners[i, k, 0]
            vector[row, 1] = corners[i, nxt, 1] - corners[i, k, 1]
            inverse_length2[row] = 1.0 / (length * length) if k % 2 == 0 else cap
            normal[row, 0], normal[row, 1] = normals[k]
            offset[row] = normals[k][0] * corners[i, k, 0] + normals[k][1] * corners[i, k, 1]
    return corners, vector, inverse_length2, normal, offset


def _ids(ids) -> np.ndarray:
    return np.asarray(ids, dtype=np.int64)


# ----------------------------------------------------------------- public API
def point_distances(point: np.ndarray, table: EdgeTable, ids) -> np.ndarray:
    """Exact signed distances (c,) from a 2-D point to obstacles ``ids`` (negative inside)."""
    return _point_distances(np.asarray(point, float), *table.arrays(), _ids(ids))


def polygon_distance(vertices: np.ndarray, table: EdgeTable, ids, best: float = math.inf) -> float:
    """min(best, min over obstacles ``ids`` of dist(conv(vertices), obstacle)), exact.

    Every pair of ``vertices`` is used as a segment and as a separating axis (a
    superset of the hull edges, all inside the set), so no hull is needed.
    Obstacles whose separating-axis bound is already >= best are skipped; put
    the likely nearest first.

    Args:
        vertices: (p, 2) points spanning M.
        table: the world's edges.
        ids: obstacle indices to examine.
        best: an upper bound already known [m] (e.g. a wall's distance).

    Returns:
        The distance [m], 0 when M meets one of them.
    """
    return _polygon_distance(np.asarray(vertices, float), *table.arrays(), _ids(ids), float(best))


def polygon_distances(vertices: np.ndarray, table: EdgeTable, ids) -> np.ndarray:
    """Exact distances (c,) from conv(vertices) to each obstacle of ``ids`` (0 where they meet)."""
    vertices, arrays = np.asarray(vertices, float), table.arrays()
    return np.array([_polygon_distance(vertices, *arrays, _ids([i]), math.inf) for i in ids])


def arc_hull_distance(apex: np.ndarray, center: np.ndarray, radius: float, start: float, span: float,
                      table: EdgeTable, ids, best: float = math.inf) -> float:
    """min(best, min over obstacles ``ids`` of dist(K, obstacle)) for K = conv({apex} U arc), exact.

    The arc is {center + radius (cos a, sin a) : a in [start, start + span]}.
    By duality dist(K, O) = max over unit w of min_K w.x - max_O w.x, and for
    disjoint sets the maximising w is the direction between a closest pair:
    an edge normal of O (its closest point on an edge), the normal of one of
    K's straight sides, the line from a vertex of O through the arc's centre
    (closest point on the arc), or a vertex of O to a corner of K (apex or an
    arc end). The maximum over these finitely many directions, each a valid
    lower bound, is therefore exact, and <= 0 exactly when the sets meet.
    K's support is closed form: its corners, or centre - radius w where -w
    points into the arc.
    """
    return _arc_hull_distance(np.asarray(apex, float), np.asarray(center, float), float(radius),
                              float(start), float(span), *table.arrays(), _ids(ids), float(best))


# -------------------------------------------------------------------- kernels
@njit(cache=True)
def _segment_sq(px, py, ax, ay, vx, vy, inverse_length2):
    """Squared distance from (px, py) to the segment from (ax, ay) along (vx, vy)."""
    rx, ry = px - ax, py - ay
    t = (rx * vx + ry * vy) * inverse_length2
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    gx, gy = rx - t * vx, ry - t * vy
    return gx * gx + gy * gy


@njit(cache=True)
def point_distance_kernel(px, py, start, vector, inverse_length2, normal, offset, lo, hi):
    """Signed distance from (px, py) to the polygon of edge rows lo:hi (negative inside: minus the depth)."""
    facet = -np.inf
    nearest = np.inf
    for j in range(lo, hi):
        facet = max(facet, normal[j, 0] * px + normal[j, 1] * py - offset[j])
        nearest = min(nearest, _segment_sq(px, py, start[j, 0], start[j, 1], vector[j, 0], vector[j, 1],
                                           inverse_length2[j]))
    return math.sqrt(nearest) if facet > 0.0 else facet


@njit(cache=True)
def _point_distances(point, start, vector, inverse_length2, normal, offset, first, count, ids):
    out = np.empty(ids.size)
    for n in range(ids.size):
        lo = first[ids[n]]
        out[n] = point_distance_kernel(point[0], point[1], start, vector, inverse_length2, normal, offset,
                                       lo, lo + count[ids[n]])
    return out


@njit(cache=True)
def _polygon_distance(points, start, vector, inverse_length2, normal, offset, first, count, ids, best):
    p = points.shape[0]
    for n in range(ids.size):
        lo = first[ids[n]]
        hi = lo + count[ids[n]]
        # The polygon's own axes: a lower bound, and a separation when positive.
        bound = -np.inf
        for j in range(lo, hi):
            gap = np.inf
            for i in range(p):
                gap = min(gap, normal[j, 0] * points[i, 0] + normal[j, 1] * points[i, 1] - offset[j])
            bound = max(bound, gap)
        if bound >= best:
            continue
        if bound <= 0.0:
            # M's axes: the normal of every vertex pair (its hull edges among them).
            separated = False  # (a single point has no pairs: inside, so they meet)
            for a in range(p):
                for b in range(a + 1, p):
                    ux, uy = points[a, 1] - points[b, 1], points[b, 0] - points[a, 0]
                    mine_lo, mine_hi = np.inf, -np.inf
                    for i in range(p):
                        s = ux * points[i, 0] + uy * points[i, 1]
                        mine_lo, mine_hi = min(mine_lo, s), max(mine_hi, s)
                    theirs_lo, theirs_hi = np.inf, -np.inf
                    for j in range(lo, hi):
                        s = ux * start[j, 0] + uy * start[j, 1]
                        theirs_lo, theirs_hi = min(theirs_lo, s), max(theirs_hi, s)
                    if theirs_lo > mine_hi or theirs_hi < mine_lo:
                        separated = True
                        break
                if separated:
                    break
            if not separated:
                return 0.0
        # Disjoint: vertices of M to edges of O, and vertices of O to M's pair segments.
        nearest = best * best
        for j in range(lo, hi):
            for i in range(p):
                nearest = min(nearest, _segment_sq(points[i, 0], points[i, 1], start[j, 0], start[j, 1],
                                                   vector[j, 0], vector[j, 1], inverse_length2[j]))
        for a in range(p):
            for b in range(a + 1, p):
                vx, vy = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1]
                inverse = 1.0 / max(vx * vx + vy * vy, 1e-300)
                for j in range(lo, hi):
                    nearest = min(nearest, _segment_sq(start[j, 0], start[j, 1], points[a, 0], points[a, 1],
                                                       vx, vy, inverse))
        best = min(best, math.sqrt(nearest))
    return best


@njit(cache=True)
def _unit(x, y):
    """(x, y) scaled to unit length; (1, 0) for zero (any unit direction gives a valid bound)."""
    norm = math.sqrt(x * x + y * y)
    if norm > 0.0:
        return x / norm, y / norm
    return 1.0, 0.0


@njit(cache=True)
def _arc_gap(wx, wy, corners, cx, cy, radius, start, span, vertices_lo, vertices_hi, start_xy):
    """min over K of w.x - max over O of w.x for one unit direction w."""
    mine = np.inf
    for c in range(3):
        mine = min(mine, wx * corners[c, 0] + wy * corners[c, 1])
    # -w points into the arc: K's support is on the circle there.
    angle = (math.atan2(-wy, -wx) - start) % _TWO_PI
    if angle <= span + ARC_TOLERANCE:
        mine = min(mine, wx * cx + wy * cy - radius)
    theirs = -np.inf
    for j in range(vertices_lo, vertices_hi):
        theirs = max(theirs, wx * start_xy[j, 0] + wy * start_xy[j, 1])
    return mine - theirs


@njit(cache=True)
def _arc_hull_distance(apex, center, radius, start, span, vertices, vector, inverse_length2, normal,
                       offset, first, count, ids, best):
    corners = np.empty((3, 2))
    corners[0, 0], corners[0, 1] = apex[0], apex[1]
    corners[1, 0], corners[1, 1] = center[0] + radius * math.cos(start), center[1] + radius * math.sin(start)
    corners[2, 0] = center[0] + radius * math.cos(start + span)
    corners[2, 1] = center[1] + radius * math.sin(start + span)
    cx, cy = center[0], center[1]
    # K's straight sides apex -> end: their normals, both signs.
    sides = np.empty((4, 2))
    for e in range(2):
        sx, sy = _unit(-(corners[e + 1, 1] - apex[1]), corners[e + 1, 0] - apex[0])
        sides[2 * e, 0], sides[2 * e, 1] = sx, sy
        sides[2 * e + 1, 0], sides[2 * e + 1, 1] = -sx, -sy
    for n in range(ids.size):
        lo = first[ids[n]]
        hi = lo + count[ids[n]]
        distance = -np.inf
        for j in range(lo, hi):
            distance = max(distance, _arc_gap(normal[j, 0], normal[j, 1], corners, cx, cy, radius, start,
                                              span, lo, hi, vertices))
            vx, vy = vertices[j, 0], vertices[j, 1]
            ux, uy = _unit(cx - vx, cy - vy)
            distance = max(distance, _arc_gap(ux, uy, corners, cx, cy, radius, start, span, lo, hi, vertices))
            distance = max(distance, _arc_gap(-ux, -uy, corners, cx, cy, radius, start, span, lo, hi,
                                              vertices))
            for c in range(3):
                ux, uy = _unit(corners[c, 0] - vx, corners[c, 1] - vy)
                distance = max(distance, _arc_gap(ux, uy, corners, cx, cy, radius, start, span, lo, hi,
                                                  vertices))
            if distance >= best:
                break
        if distance < best:
            for s in range(4):
                distance = max(distance, _arc_gap(sides[s, 0], sides[s, 1], corners, cx, cy, radius, start,
                                                  span, lo, hi, vertices))
        if distance < best:
            best = max(distance, 0.0)
            if best == 0.0:
                return 0.0
    return best
