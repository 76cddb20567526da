"""The 3-D least-distance solve of ``narrow_3d``, compiled (numba): Lawson and Hanson's NNLS.

min ||E u - f|| over u >= 0 with E = [D^T; 1^T] (4, p k), D the pairwise
differences v - w, f = (0, 0, 0, 1) (see narrow_3d for why this is the
distance). The active-set method of Lawson and Hanson (Solving Least Squares
Problems, ch. 23, algorithm NNLS), as scipy.optimize.nnls runs it, with the
least-squares subproblem on the passive columns solved by modified
Gram-Schmidt (at most four independent columns of four rows). Why compiled:
scipy's call and the arrays around it cost about 10-15 us per candidate box from
Python (bench_safety.py's 3-D row, profiled); this loop about 2.5 us.
The answer is certified exactly as before (narrow_3d.CERTIFICATE_TOLERANCE).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Optimality tolerance on the dual w = E^T (f - E u), relative to the data's scale.
DUAL_TOLERANCE = 1e-12
#: A passive column whose remainder after projection is below this (relative) is
#: dependent: the solve gives up (NaN) and the caller's QP answers.
DEPENDENT_COLUMN = 1e-12


@njit(cache=True, inline="always")
def _dot4(a, b):
    # Written out: numba's ``@`` on short vectors calls BLAS, which made a solve 10 us, not 2.5.
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]


@njit(cache=True)
def _residual(columns, u, target):
    """columns^T u - target (4,): E u - f with E's columns as rows of ``columns`` (n, 4)."""
    r = -target.copy()
    for j in range(columns.shape[0]):
        if u[j] != 0.0:
            for a in range(4):
                r[a] += u[j] * columns[j, a]
    return r


@njit(cache=True)
def _passive_solution(columns, target, passive, count, solution):
    """solution[passive] = argmin ||E[:, passive] s - f||; False if those columns are dependent."""
    q = np.empty((count, 4))
    r = np.zeros((count, count))
    for c in range(count):
        v = columns[passive[c]].copy()
        scale = math.sqrt(_dot4(v, v))
        for b in range(c):
            r[b, c] = _dot4(q[b], v)
            for a in range(4):
                v[a] -= r[b, c] * q[b, a]
        norm = math.sqrt(_dot4(v, v))
        if norm <= DEPENDENT_COLUMN * max(scale, 1.0):
            return False
        r[c, c] = norm
        for a in range(4):
            q[c, a] = v[a] / norm
    for c in range(count - 1, -1, -1):
        value = _dot4(q[c], target)
        for b in range(c + 1, count):
            value -= r[c, b] * solution[passive[b]]
        solution[passive[c]] = value / r[c, c]
    return True


@njit(cache=True)
def nnls_residual(columns, target):
    """(E u - f at the NNLS solution u, ok), E's columns given as the rows of ``columns`` (n, 4);
    ok is False when the method gave up (dependent columns or the iteration limit)."""
    n = columns.shape[0]
    u = np.zeros(n)
    s = np.zeros(n)
    is_passive = np.zeros(n, dtype=np.bool_)
    passive = np.empty(n, dtype=np.int64)
    count = 0
    scale = 1.0
    for j in range(n):
        scale = max(scale, math.sqrt(_dot4(columns[j], columns[j])))
    tolerance = DUAL_TOLERANCE * scale
    for _ in range(3 * n + 4):
        residual = _residual(columns, u, target)
        best, t = tolerance, -1
        for j in range(n):
            if not is_passive[j]:
                dual = -_dot4(columns[j], residual)  # E^T (f - E u)
                if dual > best:
                    best, t = dual, j
        if t < 0:
            return residual, True
        is_passive[t] = True
        passive[count] = t
        count += 1
        for _ in range(3 * n + 4):
            if not _passive_solution(columns, target, passive, count, s):
                return _residual(columns, u, target), False
            alpha, leaving = 2.0, -1
            for c in range(count):
                j = passive[c]
                if s[j] <= 0.0:
                    step = u[j] / (u[j] - s[j])
                    if step < alpha:
                        alpha, leaving = step, j
            if leaving < 0:  # every passive coefficient positive: accept
                for c in range(count):
                    u[passive[c]] = s[passive[c]]
                break
            # Move towards s until the first coefficient reaches zero; it (and any other at zero) leaves.
            kept = 0
            for c in range(count):
                j = passive[c]
                u[j] += alpha * (s[j] - u[j])
                if j == leaving or u[j] <= 0.0:
                    u[j] = 0.0
                    is_passive[j] = False
                else:
                    passive[kept] = j
                    kept += 1
            count = kept
        else:
            return _residual(columns, u, target), False
    return _residual(columns, u, target), False


@njit(cache=True)
def least_distance(vertices, obstacle_vertices, touching, tolerance):
    """Certified dist(conv(vertices), conv(obstacle_vertices)) in 3-D, 0 when the residual is below
    ``touching``, NaN where the method gave up or the certificate does not confirm it to ``tolerance``."""
    p, k = vertices.shape[0], obstacle_vertices.shape[0]
    columns = np.empty((p * k, 4))
    for i in range(p):
        for j in range(k):
            for a in range(3):
                columns[i * k + j, a] = vertices[i, a] - obstacle_vertices[j, a]
            columns[i * k + j, 3] = 1.0
    target = np.array([0.0, 0.0, 0.0, 1.0])
    residual, ok = nnls_residual(columns, target)
    if not ok:
        return np.nan
    if math.sqrt(_dot4(residual, residual)) < touching:
        return 0.0
    x = residual[:3] * (-1.0 / residual[3])
    norm = math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    distance = 1.0 / norm
    w = x / norm
    mine = np.inf
    for i in range(p):
        mine = min(mine, w[0] * vertices[i, 0] + w[1] * vertices[i, 1] + w[2] * vertices[i, 2])
    theirs = -np.inf
    for j in range(k):
        theirs = max(theirs, w[0] * obstacle_vertices[j, 0] + w[1] * obstacle_vertices[j, 1]
                     + w[2] * obstacle_vertices[j, 2])
    certificate = mine - theirs
    if certificate >= distance - tolerance:
        return max(certificate, 0.0)
    return np.nan


@njit(cache=True)
def least_distance_2d(vertices, obstacle_vertices, touching, tolerance):
    """least_distance of 2-D point sets, in the plane z = 0 of 3-D (the same distance), padded
    here: numpy's padding from Python cost more than the solve."""
    padded = np.zeros((vertices.shape[0], 3))
    padded[:, :2] = vertices
    others = np.zeros((obstacle_vertices.shape[0], 3))
    others[:, :2] = obstacle_vertices
    return least_distance(padded, others, touching, tolerance)
