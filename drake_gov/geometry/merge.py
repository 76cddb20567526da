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

from drake_gov.geometry.obstacles import Obstacle, parse_obstacle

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

    Candidate pairs come from a sweep over the bounding boxes (sorted by their
    lower x), so the cost is about linear in the obstacles for scattered worlds.
    Obstacles of other dimensions are returned as they are.
    """
    if len(obstacles) < 2 or obstacles[0].dim != 2:
        return list(obstacles)
    items = list(obstacles)
    while True:
        lows = np.array([o.vertices.min(axis=0) for o in items])
        highs = np.array([o.vertices.max(axis=0) for o in items])
        slack = MERGE_TOLERANCE * max(1.0, float(np.abs(np.vstack([lows, highs])).max()))
        order = np.argsort(lows[:, 0], kind="stable")
        alive = [True] * len(items)
        merged = False
        for position, i in enumerate(order.tolist()):
            for j in order[position + 1:].tolist():
                if lows[j, 0] > highs[i, 0] + slack:
                    break  # sorted by lower x: no later box reaches i
                if not (alive[i] and alive[j]):
                    continue
                if lows[j, 1] > highs[i, 1] + slack or lows[i, 1] > highs[j, 1] + slack:
                    continue
                union = convex_union(items[i], items[j])
                if union is not None:
                    items[i], alive[j], merged = union, False, True
                    lows[i], highs[i] = union.vertices.min(axis=0), union.vertices.max(axis=0)
        items = [o for o, keep in zip(items, alive, strict=False) if keep]
        if not merged:
            return items
