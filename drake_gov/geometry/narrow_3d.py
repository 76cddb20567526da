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
