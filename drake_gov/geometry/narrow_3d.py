"""Exact 3-D narrow phase: small polytope to convex polytope distance by NNLS, certified.

dist(conv(V), conv(W)) is the norm of the point of the Minkowski difference
conv(D), D = {v - w}, nearest the origin: a least distance problem. Lawson and
Hanson's reduction (Solving Least Squares Problems, ch. 23) solves it exactly
with one non-negative least squares problem in the p k differences:

    u = argmin ||E u - f||, u >= 0,  E = [D^T; 1^T] (4, p k),  f = (0, 0, 0, 1);
    r = E u - f; if r = 0 the sets meet, else x = -r[:3] / r[3] is the least
    norm solution of D x >= 1 and the distance is 1 / |x|.

Lawson and Hanson's active-set NNLS (it ends in finitely many steps), compiled
in ``least_distance`` (scipy.optimize.nnls and the arrays around it cost about
10-15 us per candidate from Python, the compiled loop about 2.5 us), against
about 100 us for one Clarabel QP, whose prebuilt programs stay as the fallback.
The answer is certified as before: w = x / |x| gives the lower bound
min_V w.v - max_W w.w, returned when it confirms 1 / |x| to CERTIFICATE_TOLERANCE.

``cull`` and ``nearest_first`` order the candidates by a half-space lower bound, so that
few of these solves are needed per query.
"""

from __future__ import annotations

import numpy as np

#: The certificate may fall this far [m] below the NNLS distance and still
#: confirm it (both are exact up to rounding, ~1e-15 m per metre).
CERTIFICATE_TOLERANCE = 1e-9
#: A residual |r| below this means the origin is in conv(D): the sets meet
#: (|r|^2 = dist^2 / (1 + dist^2), so this is a distance of 1e-7 m).
TOUCHING_RESIDUAL = 1e-7
#: The compiled solve (least_distance.least_distance: Lawson and Hanson's NNLS
#: and the certificate), loaded on first use: numba costs 0.2 s to import.
solve = None


def polytope_distance(vertices: np.ndarray, obstacle_vertices: np.ndarray) -> float:
    """Certified dist(conv(vertices), conv(obstacle_vertices)) in 3-D, or NaN if unconfirmed.

    Args:
        vertices: (p, 3) points spanning M.
        obstacle_vertices: (k, 3) the obstacle's hull vertices.

    Returns:
        The distance [m] (a certified lower bound within CERTIFICATE_TOLERANCE
        of the exact one), 0 where the sets meet (or are within 1e-7 m), NaN
        where the certificate does not confirm NNLS (the caller then solves a QP).
    """
    global solve
    if solve is None:
        from drake_gov.geometry.least_distance import least_distance as solve  # numba: the first 3-D query
    return solve(np.ascontiguousarray(vertices, dtype=float), obstacle_vertices, TOUCHING_RESIDUAL,
                 CERTIFICATE_TOLERANCE)


def nearest_first(bounds, best: float, distance) -> float:
    """min(best, distance(i)) over (lower bound, i) pairs, smallest bound first,
    stopping at the first bound that cannot win."""
    for bound, index in sorted(bounds):
        if best <= 0.0 or bound >= best:
            break
        best = min(best, distance(index))
    return best


def cull(candidates, best: float, reach: float, support_min, dim: int) -> list[tuple[float, int]]:
    """(lower bound on dist(M, obstacle), index) of the candidates whose bound is below ``best``.

    A candidate whose nearest point to the anchor a (a point of M) is at
    distance d in direction w (unit, from the obstacle to a) lies in the
    half-space w.z <= w.a - d, so dist(M, O) >= d + min over M of w.(x - a):
    far tighter than d - reach for a long, thin set beside a wall. Without a
    direction, d - reach.

    Args:
        candidates: (d, index, Drake result or None), as BroadPhase.candidates.
        best: an upper bound already known [m].
        reach: max |x - a| over M [m].
        support_min: f(W (m, dim)) -> (m,) min over M of w.(x - a) per row.
        dim: the world's dimension d.
    """
    bounds = [item[0] - reach for item in candidates]
    # Directions only where the coarse bound does not already cull (each read converts).
    known = [k for k, item in enumerate(candidates)
             if bounds[k] < best and item[2] is not None and item[0] > 0.0]
    if known:
        directions = np.array([candidates[k][2].grad_W[:dim] for k in known])
        for k, low in zip(known, support_min(directions).tolist(), strict=False):
            bounds[k] = candidates[k][0] + low
    return [(bound, item[1]) for bound, item in zip(bounds, candidates, strict=False) if bound < best]
