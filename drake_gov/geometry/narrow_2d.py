"""Exact 2-D narrow phase: point-polygon, polygon-polygon and arc-hull distances, vectorised.

For disjoint convex polygons the distance is attained between a vertex of one
and an edge of the other, so the minimum over those finitely many
point-segment distances is exact; a separating-axis test finds overlaps. For
the hull of a point and a circular arc (the unicycle's cones) the dual form is
used instead: the maximum of the separating gap over finitely many candidate
directions (see arc_hull_distances).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_gov.geometry.obstacles import Obstacle

_PERP = np.array([-1.0, 1.0])  # (a, b)[::-1] * _PERP = (-b, a), a quarter turn


def point_segment_sq(points, starts, vectors, inverse_lengths2) -> np.ndarray:
    """(p, s) squared point-segment distances; zero-length segments act as points."""
    rel = points[:, None, :] - starts[None, :, :]
    t = np.einsum("psd,sd->ps", rel, vectors)
    t *= inverse_lengths2
    # In place: np.clip's Python wrapper costs more than the clipping here.
    np.maximum(t, 0.0, out=t)
    np.minimum(t, 1.0, out=t)
    gaps = rel - t[:, :, None] * vectors
    return np.einsum("psd,psd->ps", gaps, gaps)


_PAIRS: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def vertex_pairs(count: int) -> tuple[np.ndarray, np.ndarray]:
    """np.triu_indices(count, 1), memoised (the simplex size is fixed per run)."""
    if count not in _PAIRS:
        _PAIRS[count] = np.triu_indices(count, 1)
    return _PAIRS[count]


@dataclass
class EdgeGroup:
    """The stacked edges of a few polygons; polygon g owns rows groups[g]:groups[g+1]."""

    start: np.ndarray  # (e, 2), also the polygons' vertices
    vector: np.ndarray  # (e, 2)
    inverse_length2: np.ndarray  # (e,)
    normal: np.ndarray  # (e, 2) outward unit normals
    offset: np.ndarray  # (e,)
    groups: np.ndarray  # (c,) first row of each polygon
    owner: np.ndarray  # (e,) polygon of each row
    memo: dict = field(default_factory=dict)  # per-group constants of arc_hull_distances


@dataclass
class EdgeTable:
    """All 2-D polygon edges stacked; obstacle i owns rows first[i]:first[i] + count[i]."""

    start: np.ndarray
    vector: np.ndarray
    inverse_length2: np.ndarray
    normal: np.ndarray
    offset: np.ndarray
    first: np.ndarray
    count: np.ndarray

    @classmethod
    def build(cls, obstacles: list[Obstacle]) -> "EdgeTable":
        count = np.array([o.vertices.shape[0] for o in obstacles], dtype=int)
        return cls(start=np.vstack([o.vertices for o in obstacles]),
                   vector=np.vstack([o.edges for o in obstacles]),
                   inverse_length2=1.0 / np.concatenate([o.edge_lengths2 for o in obstacles]),
                   normal=np.vstack([o.normals for o in obstacles]),
                   offset=np.concatenate([o.offsets for o in obstacles]),
                   first=np.cumsum(count) - count, count=count)

    def group(self, ids: tuple) -> EdgeGroup:
        """The stacked edges of obstacles ``ids`` (memoised by QueryCaches.edge_group)."""
        index = np.asarray(ids, dtype=int)
        counts = self.count[index]
        groups = np.cumsum(counts) - counts
        rows = np.arange(int(counts.sum())) + np.repeat(self.first[index] - groups, counts)
        return EdgeGroup(self.start[rows], self.vector[rows], self.inverse_length2[rows],
                         self.normal[rows], self.offset[rows], groups,
                         np.repeat(np.arange(index.size), counts))


def polygon_point_distances(point: np.ndarray, group: EdgeGroup) -> np.ndarray:
    """Exact signed distances (c,) from a 2-D point to each polygon of a group (negative inside)."""
    facet = np.maximum.reduceat(group.normal @ point - group.offset, group.groups)
    nearest = np.minimum.reduceat(
        point_segment_sq(point[None, :], group.start, group.vector, group.inverse_length2)[0],
        group.groups)
    return np.where(facet > 0.0, np.sqrt(nearest), facet)


def facet_lower_bounds(vertices: np.ndarray, group: EdgeGroup) -> np.ndarray:
    """Lower bounds (c,) on dist(conv(vertices), polygon): the widest gap along the polygon's edge normals.

    Each polygon lies behind each of its edges, so min over M of n.x - offset
    bounds the distance from below (separating axis); a handful of numpy calls
    for the whole group, where the exact distance costs about 0.8 us per edge.
    """
    return np.maximum.reduceat((vertices @ group.normal.T).min(axis=0) - group.offset, group.groups)


def polygon_distances(vertices: np.ndarray, group: EdgeGroup) -> np.ndarray:
    """Exact distances between conv(vertices) and each polygon of a group, in 2-D.

    Every pair of ``vertices`` is used as a segment (a superset of the hull
    edges, all inside the set), which avoids a hull per call (at these sizes
    a hull test costs more than the pairs it drops). All polygons of the
    group are done in one vectorised pass.

    Args:
        vertices: (p, 2) points spanning M.
        group: the candidate polygons' stacked edges.

    Returns:
        (c,) distances, 0 where M meets the polygon.
    """
    groups = group.groups
    # Facet axes of the polygons: gap = min over M of n.x - offset.
    facet_gap = (vertices @ group.normal.T).min(axis=0) - group.offset
    separated = np.maximum.reduceat(facet_gap, groups) > 0.0
    one = np.minimum.reduceat(
        point_segment_sq(vertices, group.start, group.vector, group.inverse_length2).min(axis=0), groups)
    count = vertices.shape[0]
    if count == 1:
        return np.where(separated, np.sqrt(one), 0.0)
    first, second = vertex_pairs(count)
    seg_start = vertices[first]
    seg_vector = vertices[second] - seg_start
    if not separated.all():
        # Axes of M: normals of every vertex pair (its hull edges among them).
        axes = seg_vector[:, ::-1] * _PERP
        mine = vertices @ axes.T
        theirs = group.start @ axes.T
        low = np.minimum.reduceat(theirs, groups, axis=0)
        high = np.maximum.reduceat(theirs, groups, axis=0)
        separated |= ((low > mine.max(axis=0)) | (high < mine.min(axis=0))).any(axis=1)
    inverse = 1.0 / np.maximum(np.einsum("sd,sd->s", seg_vector, seg_vector), 1e-300)
    two = np.minimum.reduceat(
        point_segment_sq(group.start, seg_start, seg_vector, inverse).min(axis=1), groups)
    return np.where(separated, np.sqrt(np.minimum(one, two)), 0.0)


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    """Rows scaled to unit length; zero rows become (1, 0) (any unit direction gives a valid bound)."""
    norms = np.sqrt(np.einsum("nd,nd->n", vectors, vectors))
    units = vectors / np.where(norms > 0.0, norms, 1.0)[:, None]
    units[norms <= 0.0] = (1.0, 0.0)
    return units


def arc_hull_distances(apex: np.ndarray, center: np.ndarray, radius: float, start: float, span: float,
                       group: EdgeGroup) -> np.ndarray:
    """Exact distances (c,) from K = conv({apex} U arc) to each polygon of a group (0 where they meet).

    The arc is {center + radius (cos a, sin a) : a in [start, start + span]}.
    By duality dist(K, O) = max over unit w of min_K w.x - max_O w.x, and for
    disjoint sets the maximising w is the direction between a closest pair:
    an edge normal of O (its closest point on an edge), the normal of one of
    K's straight sides, the line from a vertex of O through the arc's centre
    (closest point on the arc), or a vertex of O to a corner of K (apex or an
    arc end). The maximum over these finitely many directions, each a valid
    lower bound, is therefore exact, and <= 0 exactly when the sets meet. One
    vectorised pass for the whole group: K's support is closed form (its
    corners, or centre - radius w where -w points into the arc).
    """
    ends = center + radius * np.array([[math.cos(start), math.sin(start)],
                                       [math.cos(start + span), math.sin(start + span)]])
    corners = np.vstack([apex, ends])  # (3, 2)
    vertices = group.start  # every polygon vertex starts one edge
    count, polygons = vertices.shape[0], group.groups.size
    sides = (ends - apex)[:, ::-1] * _PERP  # normals of K's straight sides apex-end
    raw = np.vstack([center - vertices, (corners[:, None, :] - vertices[None, :, :]).reshape(-1, 2),
                     sides, -sides])
    units = _unit_rows(raw)
    # Rows: O's normals; towards and away from the centre; vertex to each corner
    # (all per vertex, owned by its polygon); K's side normals, for every polygon.
    directions = np.vstack([group.normal, units[:count], -units[:count], units[count:4 * count],
                            np.tile(units[4 * count:], (polygons, 1))])
    if "arc_owner" not in group.memo:
        owner = np.concatenate([np.tile(group.owner, 6), np.repeat(np.arange(polygons), 4)])
        group.memo["arc_owner"] = owner[:, None] == np.arange(polygons)[None, :]  # (rows, c)
        group.memo["arc_foreign"] = owner[:, None] != group.owner[None, :]  # (rows, e)
    theirs = directions @ vertices.T
    theirs[group.memo["arc_foreign"]] = -np.inf
    mine = (directions @ corners.T).min(axis=1)
    on_arc = _in_arc(np.arctan2(-directions[:, 1], -directions[:, 0]), start, span)
    mine = np.where(on_arc, np.minimum(mine, directions @ center - radius), mine)
    gap = mine - theirs.max(axis=1)
    best = np.where(group.memo["arc_owner"], gap[:, None], -np.inf).max(axis=0)
    return np.maximum(best, 0.0)


def _in_arc(angles: np.ndarray, start: float, span: float) -> np.ndarray:
    """Whether each angle lies on the arc from ``start`` counter-clockwise through ``span`` [rad]."""
    return np.mod(angles - start, 2.0 * np.pi) <= span + 1e-12
