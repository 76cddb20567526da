"""Exact 3-D narrow phase: small polytope to convex polytope distance by NNLS, certified.

dist(conv(V), conv(W)) is the norm of the point of the Minkowski difference
conv(D), D = {v - w}, nearest the origin: a least distance problem. Lawson and
Hanson's reduction (Solving Least Squares Problems, ch. 23) solves it exactly
with one non-negative least squares problem in the p k differences:

    u = argmin ||E u - f||, u >= 0,  E = [D^T; 1^T] (4, p k),  f = (0, 0, 0, 1);
    r = E u - f; if r = 0 the sets meet, else x = -r[:3] / r[3] is the least
    norm solution of D x >= 1 and the distance is 1 / |x|.

``scipy.optimize.nnls`` (an active-set method that ends in finitely many
steps) takes about 9 us at these sizes, against about 100 us for one Clarabel
QP, whose prebuilt programs stay as the fallback. The answer is certified as
before: w = x / |x| gives the lower bound min_V w.v - max_W w.w, returned when
it confirms 1 / |x| to CERTIFICATE_TOLERANCE.
"""

from __future__ import annotations

import numpy as np

#: The certificate may fall this far [m] below the NNLS distance and still
#: confirm it (both are exact up to rounding, ~1e-15 m per metre).
CERTIFICATE_TOLERANCE = 1e-9
#: A residual |r| below this means the origin is in conv(D): the sets meet
#: (|r|^2 = dist^2 / (1 + dist^2), so this is a distance of 1e-7 m).
TOUCHING_RESIDUAL = 1e-7
_TARGET = np.array([0.0, 0.0, 0.0, 1.0])
#: scipy.optimize.nnls, imported on first use: scipy.optimize adds about 55 ms
#: to ``import drake_gov``, and 2-D worlds never need it.
nnls = None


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
    global nnls
    if nnls is None:
        from scipy.optimize import nnls
    differences = (vertices[:, None, :] - obstacle_vertices[None, :, :]).reshape(-1, 3)
    system = np.empty((4, differences.shape[0]))
    system[:3] = differences.T
    system[3] = 1.0
    try:
        weights, residual_norm = nnls(system, _TARGET)
    except RuntimeError:  # iteration limit: leave it to the QP
        return float("nan")
    if residual_norm < TOUCHING_RESIDUAL:
        return 0.0
    residual = system @ weights - _TARGET
    x = residual[:3] * (-1.0 / residual[3])
    norm = float(np.sqrt(x @ x))
    distance = 1.0 / norm
    w = x * (1.0 / norm)
    certificate = float((vertices @ w).min() - (obstacle_vertices @ w).max())
    if certificate >= distance - CERTIFICATE_TOLERANCE:
        return max(certificate, 0.0)
    return float("nan")
