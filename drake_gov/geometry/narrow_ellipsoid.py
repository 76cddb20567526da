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
def _edge_direction(a, b, center, axes, w):
    """w perpendicular to the line a-b (3-D), from the line to E's nearest point; False if it meets E."""
    e = b - a
    if not _normalise(e):
        return False
    # A basis (b1, b2) of the plane perpendicular to e.
    k = 0
    for i in range(1, 3):
        if abs(e[i]) < abs(e[k]):
            k = i
    helper = np.zeros(3)
    helper[k] = 1.0
    b1 = np.cross(e, helper)
    _normalise(b1)
    b2 = np.cross(e, b1)
    # The projected ellipse {c2 + M u}: its Gram M M^T in closed form (2 x 2 symmetric).
    m = np.empty((2, 3))
    for j in range(3):
        m[0, j] = b1[0] * axes[0, j] + b1[1] * axes[1, j] + b1[2] * axes[2, j]
        m[1, j] = b2[0] * axes[0, j] + b2[1] * axes[1, j] + b2[2] * axes[2, j]
    g11 = m[0, 0] ** 2 + m[0, 1] ** 2 + m[0, 2] ** 2
    g22 = m[1, 0] ** 2 + m[1, 1] ** 2 + m[1, 2] ** 2
    g12 = m[0, 0] * m[1, 0] + m[0, 1] * m[1, 1] + m[0, 2] * m[1, 2]
    mean, radius = 0.5 * (g11 + g22), math.hypot(0.5 * (g11 - g22), g12)
    frame = np.empty((2, 2))
    semi = np.empty(2)
    for col, mu in enumerate((mean + radius, mean - radius)):
        vx, vy = g12, mu - g11
        ux, uy = mu - g22, g12
        if vx * vx + vy * vy < ux * ux + uy * uy:
            vx, vy = ux, uy
        norm = math.hypot(vx, vy)
        if norm <= 0.0:  # a multiple of the identity: any orthonormal frame
            vx, vy, norm = (1.0, 0.0, 1.0) if col == 0 else (0.0, 1.0, 1.0)
        frame[0, col], frame[1, col] = vx / norm, vy / norm
        semi[col] = math.sqrt(max(mu, 0.0))
    if semi[1] <= 0.0:
        return False  # E is flat along the line's plane: the edge gives no direction (others do)
    rel = a - center
    q2 = np.array([b1[0] * rel[0] + b1[1] * rel[1] + b1[2] * rel[2],
                   b2[0] * rel[0] + b2[1] * rel[1] + b2[2] * rel[2]])
    y = np.array([frame[0, 0] * q2[0] + frame[1, 0] * q2[1], frame[0, 1] * q2[0] + frame[1, 1] * q2[1]])
    offset = np.empty(2)
    if not _nearest_offset(y, semi, offset):
        return False
    w2x = frame[0, 0] * offset[0] + frame[0, 1] * offset[1]
    w2y = frame[1, 0] * offset[0] + frame[1, 1] * offset[1]
    for i in range(3):
        w[i] = w2x * b1[i] + w2y * b2[i]
    return _normalise(w)


@njit(cache=True)
def _ellipsoid_distance(center, axes, semi, frame, vertices, vertex_first, vertex_count, normals,
                        normal_first, normal_count, ids, best):
    d = center.size
    w = np.empty(d)
    y = np.empty(d)
    offset = np.empty(d)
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
                    if _edge_direction(vertices[i], vertices[j], center, axes, w):
                        distance = max(distance, _gap(w, center, axes, vertices, lo, hi))
                if distance >= best:
                    break
        if distance < best:
            best = max(distance, 0.0)
            if best == 0.0:
                return 0.0
    return best
