"""The certified second-order cone program for ellipsoid-polytope distances (Clarabel, then
an exact polish on the active face): the library's method before narrow_ellipsoid, kept here as
an independent reference for it."""

from __future__ import annotations

import numpy as np

from drake_gov.geometry.narrow_qp import SolverFailure, certified_distance
from drake_gov.geometry.obstacles import Obstacle

#: Facets with slack below this (relative to the obstacle's size) count as
#: active at the solver's closest point.
ACTIVE_FACET_TOLERANCE = 1e-6


def point_ellipsoid_offset(q: np.ndarray, gram: np.ndarray) -> np.ndarray | None:
    """z - q for the point c + z of {c + z : z^T gram^-1 z <= 1} nearest to c + q.

    The closest point is z = gram (gram + mu I)^-1 q with mu >= 0 the root of
    sum g_i q_i^2 / (g_i + mu)^2 = 1 (eigenbasis of gram), a convex decreasing
    function: Newton from mu = 0 approaches the root from the left, monotonically.
    Returns None when c + q is inside.
    """
    g, vectors = np.linalg.eigh(gram)
    qq = vectors.T @ q
    if np.sum(qq * qq / g) <= 1.0:
        return None
    mu = 0.0
    for _ in range(100):
        ratio = g * qq * qq / (g + mu) ** 2
        value = ratio.sum() - 1.0
        if value <= 1e-15:
            break
        mu += value / (2.0 * np.sum(ratio / (g + mu)))
    return vectors @ (g * qq / (g + mu)) - q


def face_polished_gap(center, axes, obstacle: Obstacle, b: np.ndarray, support_min) -> float:
    """A sharper certified lower bound of dist(ellipsoid, obstacle) than the solver's.

    The facets active at the solver's point b span the normal space of the
    face that holds the true closest point; projected onto that space the face
    is a single point and the ellipsoid an ellipsoid, and their exact distance
    (closed form for a facet, the secular equation otherwise) gives the
    separating direction to machine precision. The returned value is still the
    separating-direction gap, a valid lower bound even if the face was wrong.
    """
    slack = obstacle.offsets - obstacle.normals @ b
    scale = 1.0 + float(np.abs(obstacle.vertices).max())
    active = obstacle.normals[slack <= ACTIVE_FACET_TOLERANCE * scale]
    if active.shape[0] == 0:
        return 0.0
    _, singular, rows = np.linalg.svd(active, full_matrices=False)
    basis = rows[:int(np.sum(singular > 1e-9 * singular[0]))].T  # (d, m) normal space of the face
    projected_axes = basis.T @ axes
    offset = point_ellipsoid_offset(basis.T @ (b - center), projected_axes @ projected_axes.T)
    if offset is None:
        return 0.0
    w = basis @ offset
    norm = float(np.linalg.norm(w))
    if norm < 1e-15:
        return 0.0
    w /= norm
    return max(0.0, support_min(w) - float(np.max(obstacle.vertices @ w)))


def ellipsoid_distance(center: np.ndarray, axes: np.ndarray, obstacle: Obstacle, solver,
                       options) -> float:
    """dist({center + axes u : ||u|| <= 1}, obstacle), certified (a second-order cone program)."""
    from pydrake.solvers import MathematicalProgram

    dim = center.size
    prog = MathematicalProgram()
    u = prog.NewContinuousVariables(dim, "u")
    b = prog.NewContinuousVariables(dim, "b")
    t = prog.NewContinuousVariables(1, "t")
    # ||u|| <= 1
    prog.AddLorentzConeConstraint(np.vstack([np.zeros(dim), np.eye(dim)]),
                                  np.r_[1.0, np.zeros(dim)], u)
    prog.AddLinearConstraint(obstacle.normals, np.full(obstacle.offsets.size, -np.inf),
                             obstacle.offsets, b)
    # ||center + axes u - b|| <= t, minimise t.
    prog.AddLorentzConeConstraint(
        np.vstack([np.r_[np.zeros(2 * dim), 1.0],
                   np.hstack([axes, -np.eye(dim), np.zeros((dim, 1))])]),
        np.r_[0.0, center], np.concatenate([u, b, t]))
    prog.AddLinearCost([1.0], t)
    result = solver.Solve(prog, None, options)
    if not result.is_success():
        raise SolverFailure(f"ellipsoid distance program failed: {result.get_solution_result()}")
    a = center + axes @ result.GetSolution(u)
    b = result.GetSolution(b)
    support_min = lambda w: float(center @ w - np.linalg.norm(axes.T @ w))  # noqa: E731
    return max(certified_distance(a, b, support_min, obstacle),
               face_polished_gap(center, axes, obstacle, b, support_min))
