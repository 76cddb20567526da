"""Exact merging of 2-D obstacles whose union is convex (walls built from pieces, grid cells).

Two convex polygons with disjoint interiors whose convex hull has the area of
the two together are one convex polygon: their hull. Measuring against the
hull instead of the pieces changes no distance (the union is the same set),
and a wall of twenty collinear pieces becomes one candidate instead of twenty.
The tests are tight (MERGE_TOLERANCE relative, for rounding only), and where
they pass with a tiny excess the hull holds the pieces, so an error can only
be on the safe side.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from drake_gov.geometry.obstacles import Obstacle, parse_obstacle, polygon_obstacles

#: Relative slack in the area and touching tests: rounding, not geometry (an
#: accepted hull exceeds the pieces by at most this fraction of their area).
MERGE_TOLERANCE = 1e-12


def _area(vertices: np.ndarray) -> float:
    """Area of a counter-clockwise polygon (k, 2) (shoelace)."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _interiors_disjoint(a: Obstacle, b: Obstacle, slack: float) -> bool:
    """True if an edge normal of a or b separates them (touching allowed): in 2-D two
    convex polygons with disjoint interiors always have such an axis."""
    for normals in (a.normals, b.normals):
        pa, pb = a.vertices @ normals.T, b.vertices @ normals.T
        if np.any(pa.max(axis=0) <= pb.min(axis=0) + slack) or np.any(pb.max(axis=0) <= pa.min(axis=0) + slack):
            return True
    return False


def _axis_boxes(items: list[Obstacle]) -> np.ndarray:
    """(n,) True for the axis-aligned rectangles (four vertices, every normal along an
    axis), tested at once for the quadrilaterals."""
    flags = np.zeros(len(items), bool)
    quads = [i for i, o in enumerate(items) if len(o.vertices) == 4]
    if quads:
        normals = np.stack([items[i].normals for i in quads])
        flags[quads] = np.all(np.abs(normals).max(axis=2) == 1.0, axis=1)
    return flags


def _merge_boxes(lows: np.ndarray, highs: np.ndarray, slack: float) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned boxes (n, 2) lows and highs with disjoint interiors, merged while two
    share a whole side: the closed form of "their union is convex" for two such boxes.

    Grouped by their extent across the side (rounded to ``slack``: a pair split by
    the rounding is only left unmerged, never wrongly merged) and chained along
    it in sorted order: linear after a sort, where a hull per pair of a map's
    tens of thousands of touching cells took seconds.
    """
    changed = True
    while changed:
        changed = False
        for axis in (0, 1):
            other = 1 - axis
            keys = np.round(np.column_stack([lows[:, other], highs[:, other]]) / slack).astype(np.int64)
            order = np.lexsort((lows[:, axis], keys[:, 1], keys[:, 0]))
            keep = np.ones(len(lows), bool)
            key, low, high = [tuple(k) for k in keys.tolist()], lows[:, axis].tolist(), highs[:, axis].tolist()
            head = int(order[0])
            for k in order[1:].tolist():
                if key[k] == key[head] and abs(low[k] - high[head]) <= slack:
                    high[head] = high[k]  # k joins head: one box
                    keep[k] = False
                    changed = True
                else:
                    head = k
            highs[:, axis] = high
            lows, highs = lows[keep], highs[keep]
    return lows, highs


def convex_union(a: Obstacle, b: Obstacle) -> Obstacle | None:
    """conv(a U b) if a U b is convex (and their interiors are disjoint), else None."""
    points = np.vstack([a.vertices, b.vertices])
    scale = max(1.0, float(np.abs(points).max()))
    if not _interiors_disjoint(a, b, MERGE_TOLERANCE * scale):
        return None
    hull = ConvexHull(points)
    if hull.volume > (_area(a.vertices) + _area(b.vertices)) * (1.0 + MERGE_TOLERANCE):
        return None
    return parse_obstacle(points[hull.vertices], 0, 2)


def merge_convex_unions(obstacles: list[Obstacle]) -> list[Obstacle]:
    """2-D obstacles with every pair whose union is convex merged, until none is left.

    Axis-aligned boxes are merged among themselves in closed form (_merge_boxes);
    every pair with another polygon in it whose bounding boxes meet is tested with
    a hull (convex_union). Obstacles of other dimensions are returned as they are.
    """
    if len(obstacles) < 2 or obstacles[0].dim != 2:
        return list(obstacles)

    items = list(obstacles)
    scale = max(1.0, float(np.abs(np.concatenate([o.vertices for o in items])).max()))
    slack = MERGE_TOLERANCE * scale
    while True:
        flags = _axis_boxes(items)
        boxes = [o for o, box in zip(items, flags, strict=True) if box]
        others = [o for o, box in zip(items, flags, strict=True) if not box]
        if len(boxes) > 1:
            corners = np.stack([o.vertices for o in boxes])
            lows, highs = corners.min(axis=1), corners.max(axis=1)
            merged_lows, merged_highs = _merge_boxes(lows, highs, slack)
            if len(merged_lows) < len(boxes):
                x0, y0 = merged_lows.T
                x1, y1 = merged_highs.T
                corners = np.stack([np.column_stack([x0, y0]), np.column_stack([x1, y0]),
                                    np.column_stack([x1, y1]), np.column_stack([x0, y1])], axis=1)
                boxes = polygon_obstacles(corners)
        items = others + boxes
        if not others:
            return items
        lows = np.array([o.vertices.min(axis=0) for o in items])
        highs = np.array([o.vertices.max(axis=0) for o in items])  # (a polygon's vertex count varies)
        alive = np.ones(len(items), bool)
        merged = False
        for i in range(len(others)):  # the polygons come first in items
            if not alive[i]:
                continue
            meets = alive & np.all(lows <= highs[i] + slack, axis=1) & np.all(highs >= lows[i] - slack, axis=1)
            meets[i] = False
            for j in np.flatnonzero(meets).tolist():
                union = convex_union(items[i], items[j])
                if union is not None:
                    items[i], alive[j], merged = union, False, True
                    lows[i], highs[i] = union.vertices.min(axis=0), union.vertices.max(axis=0)
        items = [o for o, keep in zip(items, alive, strict=True) if keep]
        if not merged:
            return items
