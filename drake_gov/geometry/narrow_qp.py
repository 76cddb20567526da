"""Certified distances by convex programs: the 3-D polytope fallback, and SolverFailure.

Each distance comes from a Drake ``MathematicalProgram`` solved with Clarabel;
the answer returned is the lower bound certified by the solver's separating
direction, so solver tolerance can only err on the safe side. (Ellipsoids were
solved here as second-order cone programs until narrow_ellipsoid replaced them.)
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram, SolverOptions

from drake_gov.geometry.obstacles import Obstacle

#: Clarabel tolerances: the certificate is only as sharp as the solver's
#: separating direction, and set clearances must be exact to 1e-6 m.
SOLVER_TOLERANCE = 1e-11


class SolverFailure(RuntimeError):
    """A distance program or geometry query did not return a usable answer.

    The safety assessment turns it (and only it, with non-finite numbers)
    into sigma = 0: a numerical failure fails safe, a bug raises.
    """


def default_solver():
    """Clarabel (open source, bundled with Drake)."""

    return ClarabelSolver()


def solver_options(solver):
    """Tight tolerances for Clarabel (SOLVER_TOLERANCE); none for other solvers."""

    options = SolverOptions()
    if solver.solver_id() == ClarabelSolver.id():
        for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
            options.SetOption(ClarabelSolver.id(), name, SOLVER_TOLERANCE)
    return options


class PolytopeDistanceQP:
    """min ||e||^2 with e = V^T s - b, s in the unit simplex, b in the obstacle.

    Built once per (obstacle, vertex count); each solve only rewrites the
    equality constraint's coefficients with the new vertices V, so the cost
    stays a constant, evidently convex Hessian.
    """

    def __init__(self, obstacle: Obstacle, count: int, solver, options):
        dim = obstacle.vertices.shape[1]
        self.count, self.dim, self.solver, self.options = count, dim, solver, options
        prog = MathematicalProgram()
        self.s = prog.NewContinuousVariables(count, "s")
        self.b = prog.NewContinuousVariables(dim, "b")
        self.e = prog.NewContinuousVariables(dim, "e")
        prog.AddBoundingBoxConstraint(0.0, 1.0, self.s)
        prog.AddLinearEqualityConstraint(np.ones((1, count)), [1.0], self.s)
        prog.AddLinearConstraint(obstacle.normals, np.full(obstacle.offsets.size, -np.inf),
                                 obstacle.offsets, self.b)
        self.variables = np.concatenate([self.s, self.b, self.e])
        self._fixed = np.hstack([-np.eye(dim), -np.eye(dim)])
        self.link = prog.AddLinearEqualityConstraint(
            np.hstack([np.zeros((dim, count)), self._fixed]), np.zeros(dim), self.variables)
        prog.AddQuadraticCost(2.0 * np.eye(dim), np.zeros(dim), self.e, is_convex=True)
        self.prog = prog

    def closest_points(self, vertices: np.ndarray):
        """(a in conv(vertices), b in the obstacle) as solved; raises SolverFailure."""
        self.link.evaluator().UpdateCoefficients(np.hstack([vertices.T, self._fixed]),
                                                 np.zeros(self.dim))
        result = self.solver.Solve(self.prog, None, self.options)
        if not result.is_success():
            raise SolverFailure(f"distance QP failed: {result.get_solution_result()}")
        return vertices.T @ result.GetSolution(self.s), result.GetSolution(self.b)


def certified_distance(a, b, support_min, obstacle: Obstacle) -> float:
    """A lower bound on dist(M, O) from the solver's closest points a in M, b in O.

    The separating direction w = (a - b)/|a - b| gives min_M w.x - max_O w.x,
    a true lower bound whatever the solver's tolerance; at the optimum it equals
    the distance. ``support_min(w)`` is min over M of w.x, in closed form.
    """
    gap = a - b
    norm = float(np.linalg.norm(gap))
    if norm < 1e-12:
        return 0.0
    w = gap / norm
    return max(0.0, float(support_min(w) - np.max(obstacle.vertices @ w)))


def polytope_distance(vertices: np.ndarray, obstacle: Obstacle, programs: dict, solver,
                      options) -> float:
    """dist(conv(vertices), obstacle), certified, by the obstacle's prebuilt QP.

    Args:
        vertices: (p, d) points spanning M.
        obstacle: the obstacle.
        programs: the QP cache for this obstacle, by vertex count (filled here).
        solver, options: as default_solver / solver_options.
    """
    count = vertices.shape[0]
    program = programs.get(count)
    if program is None:
        program = programs[count] = PolytopeDistanceQP(obstacle, count, solver, options)
    a, b = program.closest_points(vertices)
    return certified_distance(a, b, lambda w: float(np.min(vertices @ w)), obstacle)
