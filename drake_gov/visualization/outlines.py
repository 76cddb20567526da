"""Boundary points of motion ranges and meshes of obstacles, for drawing (meshcat and figures)."""

from __future__ import annotations

import numpy as np
from pydrake.geometry.optimization import HPolyhedron, Hyperellipsoid, Point, VPolytope
from pydrake.math import RigidTransform, RotationMatrix
from scipy.spatial import ConvexHull, QhullError

from drake_gov._validation import InputError


def circle(count: int) -> np.ndarray:
    angles = np.linspace(0.0, 2.0 * np.pi, count, endpoint=False)
    return np.column_stack([np.cos(angles), np.sin(angles)])


def _outline_points(polyline: np.ndarray, count: int) -> np.ndarray:
    """``count`` points spread evenly along a closed polyline (k, d)."""
    closed = np.vstack([polyline, polyline[:1]])
    lengths = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    total = lengths.sum()
    if total <= 0.0:
        return np.repeat(polyline[:1], count, axis=0)
    s = np.linspace(0.0, total, count, endpoint=False)
    cumulative = np.r_[0.0, np.cumsum(lengths)]
    segment = np.clip(np.searchsorted(cumulative, s, side="right") - 1, 0, len(lengths) - 1)
    t = (s - cumulative[segment]) / np.maximum(lengths[segment], 1e-300)
    return closed[segment] + t[:, None] * (closed[segment + 1] - closed[segment])


def _edge_points(vertices: np.ndarray, edges: list[tuple[int, int]], count: int) -> np.ndarray:
    """``count`` points spread along a set of edges in proportion to their lengths."""
    lengths = np.array([np.linalg.norm(vertices[j] - vertices[i]) for i, j in edges])
    if lengths.sum() <= 0.0:
        return np.repeat(vertices[:1], count, axis=0)
    shares = np.maximum(1, np.round(count * lengths / lengths.sum()).astype(int))
    points = []
    for (i, j), k in zip(edges, shares, strict=False):
        t = np.linspace(0.0, 1.0, k, endpoint=False)[:, None]
        points.append(vertices[i] + t * (vertices[j] - vertices[i]))
    points = np.vstack(points)
    return points[np.linspace(0, len(points) - 1, count).astype(int)]


def _set_outline(convex_set, count: int) -> np.ndarray:
    """(count, d) points on the boundary of one Drake convex set."""
    if isinstance(convex_set, Point):
        return np.repeat(np.asarray(convex_set.x(), float)[None, :], count, axis=0)
    if isinstance(convex_set, Hyperellipsoid):
        # {c + A^-1 u : ||u|| <= 1}
        axes = np.linalg.inv(np.asarray(convex_set.A()))
        return _ellipsoid_outline(np.asarray(convex_set.center(), float), axes, count)
    if isinstance(convex_set, HPolyhedron):
        convex_set = VPolytope(convex_set)
    if isinstance(convex_set, VPolytope):
        return _polytope_outline(np.asarray(convex_set.vertices(), float).T, count)
    raise InputError(f"cannot outline a {type(convex_set).__name__}: expected a Drake Point, "
                     "Hyperellipsoid, VPolytope or HPolyhedron")


def _polytope_outline(vertices: np.ndarray, count: int) -> np.ndarray:
    dim = vertices.shape[1]
    try:
        hull = ConvexHull(vertices)
    except (QhullError, ValueError):  # flat or degenerate: outline its extreme pair
        spread = np.linalg.norm(vertices[:, None] - vertices[None], axis=2)
        i, j = np.unravel_index(np.argmax(spread), spread.shape)
        return _edge_points(vertices, [(i, j)], count)
    if dim == 2:
        return _outline_points(vertices[hull.vertices], count)
    edges = sorted({tuple(sorted((int(a), int(b)))) for s in hull.simplices
                    for a, b in ((s[0], s[1]), (s[1], s[2]), (s[0], s[2]))})
    return _edge_points(vertices, edges, count)


def _ellipsoid_outline(centre: np.ndarray, axes: np.ndarray, count: int) -> np.ndarray:
    if centre.size == 2:
        return centre + circle(count) @ axes.T
    third = count // 3
    ring = circle(third)
    rings = [np.column_stack([ring, np.zeros(third)]), np.column_stack([ring[:, :1], np.zeros(third), ring[:, 1:]]),
             np.column_stack([np.zeros(third), ring])]
    points = np.vstack(rings)
    points = np.vstack([points, points[: count - len(points)]])
    return centre + points @ axes.T


def motion_range_outline(prediction, state: np.ndarray, y: np.ndarray, count: int) -> np.ndarray:
    """(count, d) points on the boundary of the predicted motion range.

    Works for any Prediction: its own ``outline(state, y, count)`` if it has
    one, else its ``motion_range`` (one Drake convex set or a list of them, the
    pieces of a union) outlined piece by piece, the dots shared among the pieces.
    """
    if callable(getattr(prediction, "outline", None)):  # a prediction may draw itself
        return np.asarray(prediction.outline(state, y, count), float)
    sets = prediction.motion_range(state, y)
    if not isinstance(sets, (list, tuple)):
        return _set_outline(sets, count)
    shares = np.full(len(sets), count // len(sets))
    shares[:count - shares.sum()] += 1
    return np.vstack([_set_outline(piece, int(k)) for piece, k in zip(sets, shares, strict=False) if k > 0])


def motion_range_loops(prediction, state: np.ndarray, y: np.ndarray, count: int) -> list[np.ndarray]:
    """The boundary of the predicted motion range as closed loops, one per piece of a union
    ((k_i, d) points, sum k_i = count), so that a drawing joins no two pieces."""
    pieces = getattr(prediction, "_outline_pieces", None)
    if callable(pieces):  # the unicycle's sets: one drawing function per piece
        drawers = pieces(state, y)
    else:
        sets = prediction.motion_range(state, y)
        sets = list(sets) if isinstance(sets, (list, tuple)) else [sets]
        drawers = [lambda k, s=s: _set_outline(s, k) for s in sets]
    shares = np.full(len(drawers), count // len(drawers))
    shares[:count - shares.sum()] += 1
    return [np.asarray(draw(int(k)), float) for draw, k in zip(drawers, shares, strict=True) if k > 0]


def prism_mesh(polygon: np.ndarray, z0: float, z1: float):
    """Vertices (3, 2k) and faces (3, m) of a convex polygon extruded over [z0, z1]."""
    k = polygon.shape[0]
    vertices = np.vstack([np.column_stack([polygon, np.full(k, z0)]),
                          np.column_stack([polygon, np.full(k, z1)])])
    faces = [[0, i, i + 1] for i in range(1, k - 1)] + [[k, k + i + 1, k + i] for i in range(1, k - 1)]
    for i in range(k):
        j = (i + 1) % k
        faces += [[i, j, k + j], [i, k + j, k + i]]
    return vertices.T.copy(), np.array(faces, dtype=np.int32).T.copy()


def inflated_polygon(polygon: np.ndarray, radius: float) -> np.ndarray:
    """Vertices of conv(polygon + circle(radius)) (the drawing of an inflated obstacle)."""
    # 12 directions per vertex: a drawing only (the distances are exact elsewhere).
    points = (polygon[:, None, :] + radius * circle(12)[None]).reshape(-1, 2)
    hull = ConvexHull(points)
    return points[hull.vertices]


def key_segment(meshcat, path: str, a: np.ndarray, b: np.ndarray, z: float, t: float,
                shortest: float = 1e-6) -> None:
    """Keyframes a unit box along x at ``path`` to lie on the segment a-b (2-D, at height z) at
    time t: its pose, and its length as a "scale" (a recording animates transforms and
    properties, not shapes; a zero scale would make the transform singular: at least ``shortest``)."""
    delta = b - a
    pose = RigidTransform(RotationMatrix.MakeZRotation(float(np.arctan2(delta[1], delta[0]))), np.r_[0.5 * (a + b), z])
    meshcat.SetTransform(path, pose, t)
    meshcat.SetProperty(path, "scale", [max(float(np.hypot(*delta)), shortest), 1.0, 1.0], t)
