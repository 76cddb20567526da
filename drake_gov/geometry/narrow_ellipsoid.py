"""Exact ellipsoid-to-polytope distances in 2-D and 3-D, compiled (numba).

For E = {c + A u : |u| <= 1} and a convex polytope O, by duality
dist(E, O) = max over unit w of gap(w), gap(w) = min_E w.x - max_O w.x
= w.c - |A^T w| - max over O's vertices of w.v, and every w gives a lower
bound. For disjoint sets the maximiser is the direction from O's closest point
p to E's, and p lies in the relative interior of one face of O:

- a facet: w is the facet's normal;
- a vertex v: w points from v to its nearest point on E (the secular equation
  of a point and an ellipsoid, solved to machine precision);
- an edge (3-D): w is perpendicular to the edge, from its line to E's nearest
  point: along the edge the problem is a point and the ellipse E projects to.

The maximum of gap over these finitely many directions is therefore the
distance (<= 0 exactly when the sets meet), each term a certified lower
bound whatever the rounding in its direction. Why this instead of a
second-order cone program per obstacle (Clarabel, 100-150 us each, then a
face polish): a few dozen directions compiled cost a few microseconds, and the
facet bounds alone skip most candidates. Edges are taken as every vertex pair
(a superset: each pair's direction is a valid bound too).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Newton iterations of the secular equation before its bracket is bisected;
#: the root is bracketed, so the iteration ends within ~60 bisections anyway.
MAX_SECULAR_STEPS = 200


def principal_axes(axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(semi (d,), frame (d, d)): E = {c + axes u} = {c + frame diag(semi) z : |z| <= 1}."""
    squares, frame = np.linalg.eigh(axes @ axes.T)
    return np.sqrt(np.maximum(squares, 0.0)), np.ascontiguousarray(frame)


def stack_polytopes(obstacles) -> tuple:
    """(vertices, vertex_first, vertex_count, normals, normal_first, normal_count) of obstacles."""
    vertex_count = np.array([o.vertices.shape[0] for o in obstacles], dtype=np.int64)
    normal_count = np.array([o.normals.shape[0] for o in obstacles], dtype=np.int64)
    return (np.ascontiguousarray(np.vstack([o.vertices for o in obstacles]), dtype=float),
            np.cumsum(vertex_count) - vertex_count, vertex_count,
            np.ascontiguousarray(np.vstack([o.normals for o in obstacles]), dtype=float),
            np.cumsum(normal_count) - normal_count, normal_count)


def ellipsoid_distance(center: np.ndarray, axes: np.ndarray, polytopes: tuple, ids, best: float = math.inf,
                       principal: tuple | None = None) -> float:
    """min(best, min over obstacles ``ids`` of dist(E, obstacle)), exact; E = {center + axes u : |u| <= 1}.

    Args:
        center: (d,) the ellipsoid's centre, d = 2 or 3.
        axes: (d, d) invertible.
        polytopes: the obstacles as ``stack_polytopes`` gives them.
        ids: obstacle indices to examine (likely nearest first).
        best: an upper bound already known [m].
        principal: ``principal_axes(axes)`` if already computed.

    Returns:
        The distance [m], 0 when E meets one of them.
    """
    semi, frame = principal_axes(axes) if principal is None else principal
    return _ellipsoid_distance(np.ascontiguousarray(center, dtype=float),
                               np.ascontiguousarray(axes, dtype=float), semi, frame, *polytopes,
                               np.asarray(ids, dtype=np.int64), float(best))


@njit(cache=True)
def _nearest_offset(y, semi, out):
    """out = x - y for the point x of {x : sum (x_i / semi_i)^2 <= 1} nearest to y (principal frame).

    Returns False when y is inside. x_i = semi_i^2 y_i / (semi_i^2 + lam), lam > 0 the root of
    |x / semi| = 1; phi(lam) = 1 / |x / semi| is nearly linear in lam (exactly so on one axis),
    so Newton converges in a few steps; a bracket [0, semi_max |y|] guards it.
    """
    d = y.size
    inside = 0.0
    norm2 = 0.0
    for i in range(d):
        inside += (y[i] / semi[i]) ** 2
        norm2 += y[i] * y[i]
    if inside <= 1.0:
        return False
    lo, hi = 0.0, max(semi.max() * math.sqrt(norm2), 1e-300)
    lam = 0.0
    for _ in range(MAX_SECULAR_STEPS):
        h2 = 0.0
        dh = 0.0
        for i in range(d):
            term = semi[i] * y[i] / (semi[i] * semi[i] + lam)
            h2 += term * term
            dh += term * term / (semi[i] * semi[i] + lam)
        h = math.sqrt(h2)
        phi = 1.0 / h
        if phi < 1.0:
            lo = lam
        else:
            hi = lam
        if abs(phi - 1.0) <= 1e-15 or hi - lo <= 1e-16 * hi:
            break
        step = lam + (1.0 - phi) * h2 * h / dh  # Newton on phi: phi' = dh / h^3
        lam = step if lo < step < hi else 0.5 * (lo + hi)
    for i in range(d):
        out[i] = semi[i] * semi[i] * y[i] / (semi[i] * semi[i] + lam) - y[i]
    return True


@njit(cache=True)
def _gap(w, center, axes, vertices, lo, hi):
    """min over E of w.x - max over the obstacle's vertices of w.v."""
    d = w.size
    mine = 0.0
    for i in range(d):
        mine += w[i] * center[i]
    spread = 0.0
    for j in range(d):
        s = 0.0
        for i in range(d):
            s += axes[i, j] * w[i]
        spread += s * s
    mine -= math.sqrt(spread)
    theirs = -np.inf
    for k in range(lo, hi):
        s = 0.0
        for i in range(d):
            s += w[i] * vertices[k, i]
        theirs = max(theirs, s)
    return mine - theirs


@njit(cache=True)
def _normalise(w):
    norm = 0.0
    for i in range(w.size):
        norm += w[i] * w[i]
    norm = math.sqrt(norm)
    if norm <= 0.0:
        return False
    for i in range(w.size):
        w[i] /= norm
    return True


@njit(cache=True)
def _vertex_direction(q, center, frame, semi, w, y, offset):
    """w = the unit direction from q to its nearest point of E; False when q is inside E."""
    d = q.size
    for j in range(d):
        s = 0.0
        for i in range(d):
            s += frame[i, j] * (q[i] - center[i])
        y[j] = s
    if not _nearest_offset(y, semi, offset):
        return False
    for i in range(d):
        s = 0.0
        for j in range(d):
            s += frame[i, j] * offset[j]
        w[i] = s
    return _normalise(w)


@njit(cache=True)
def _edge_direction(a, b, center, axes, w, scratch):
    """w perpendicular to the line a-b (3-D), from the line to E's nearest point; False if it meets E.

    Plain scalars (and ``scratch`` (3, 2) for the planar problem): allocating small arrays per
    vertex pair cost more than the arithmetic.
    """
    ex, ey, ez = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    length = math.sqrt(ex * ex + ey * ey + ez * ez)
    if length <= 0.0:
        return False
    ex, ey, ez = ex / length, ey / length, ez / length
    # A basis (b1, b2) of the plane perpendicular to e: b1 = e x (the axis least along e).
    if abs(ex) <= abs(ey) and abs(ex) <= abs(ez):
        b1x, b1y, b1z = 0.0, ez, -ey
    elif abs(ey) <= abs(ez):
        b1x, b1y, b1z = -ez, 0.0, ex
    else:
        b1x, b1y, b1z = ey, -ex, 0.0
    norm = math.sqrt(b1x * b1x + b1y * b1y + b1z * b1z)
    b1x, b1y, b1z = b1x / norm, b1y / norm, b1z / norm
    b2x, b2y, b2z = ey * b1z - ez * b1y, ez * b1x - ex * b1z, ex * b1y - ey * b1x
    # The projected ellipse {c2 + M u}, M = (b1; b2) axes: its Gram M M^T (2 x 2 symmetric).
    g11 = g22 = g12 = 0.0
    for j in range(3):
        m0 = b1x * axes[0, j] + b1y * axes[1, j] + b1z * axes[2, j]
        m1 = b2x * axes[0, j] + b2y * axes[1, j] + b2z * axes[2, j]
        g11 += m0 * m0
        g22 += m1 * m1
        g12 += m0 * m1
    mean, radius = 0.5 * (g11 + g22), math.hypot(0.5 * (g11 - g22), g12)
    y, semi, offset = scratch[0], scratch[1], scratch[2]
    # Its principal frame: columns (f0x, f0y) for mean + radius, (f1x, f1y) for mean - radius.
    f0x, f0y = g12, radius + mean - g11
    if f0x * f0x + f0y * f0y < (radius + mean - g22) ** 2 + g12 * g12:
        f0x, f0y = radius + mean - g22, g12
    norm = math.hypot(f0x, f0y)
    if norm <= 0.0:  # a multiple of the identity: any orthonormal frame
        f0x, f0y, norm = 1.0, 0.0, 1.0
    f0x, f0y = f0x / norm, f0y / norm
    f1x, f1y = -f0y, f0x
    semi[0] = math.sqrt(max(mean + radius, 0.0))
    semi[1] = math.sqrt(max(mean - radius, 0.0))
    if semi[1] <= 0.0:
        return False  # E is flat along the line's plane: the edge gives no direction (others do)
    rx, ry, rz = a[0] - center[0], a[1] - center[1], a[2] - center[2]
    q0 = b1x * rx + b1y * ry + b1z * rz
    q1 = b2x * rx + b2y * ry + b2z * rz
    y[0] = f0x * q0 + f0y * q1
    y[1] = f1x * q0 + f1y * q1
    if not _nearest_offset(y, semi, offset):
        return False
    w2x = f0x * offset[0] + f1x * offset[1]
    w2y = f0y * offset[0] + f1y * offset[1]
    w[0] = w2x * b1x + w2y * b2x
    w[1] = w2x * b1y + w2y * b2y
    w[2] = w2x * b1z + w2y * b2z
    return _normalise(w)


@njit(cache=True)
def _ellipsoid_distance(center, axes, semi, frame, vertices, vertex_first, vertex_count, normals,
                        normal_first, normal_count, ids, best):
    d = center.size
    w = np.empty(d)
    y = np.empty(d)
    offset = np.empty(d)
    scratch = np.empty((3, 2))
    for n in range(ids.size):
        lo = vertex_first[ids[n]]
        hi = lo + vertex_count[ids[n]]
        distance = -np.inf
        for f in range(normal_first[ids[n]], normal_first[ids[n]] + normal_count[ids[n]]):
            distance = max(distance, _gap(normals[f], center, axes, vertices, lo, hi))
        if distance >= best:
            continue  # the facets' bound already loses
        for k in range(lo, hi):
            if not _vertex_direction(vertices[k], center, frame, semi, w, y, offset):
                return 0.0  # a vertex inside E: they meet
            distance = max(distance, _gap(w, center, axes, vertices, lo, hi))
            if distance >= best:
                break
        if d == 3 and distance < best:
            for i in range(lo, hi):
                for j in range(i + 1, hi):
                    if _edge_direction(vertices[i], vertices[j], center, axes, w, scratch):
                        distance = max(distance, _gap(w, center, axes, vertices, lo, hi))
                if distance >= best:
                    break
        if distance < best:
            best = max(distance, 0.0)
            if best == 0.0:
                return 0.0
    return best
