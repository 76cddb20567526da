"""Shortening a 3-D visibility-graph path by sliding its nodes along polytope edges.

A 3-D shortest path among polytopes bends only on their edges, but the graph
only knows points at fixed places on them; sliding each node along its edge
is a second-order cone program (Drake MathematicalProgram, Clarabel).
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram


def shortest_on_segments(points, segments):
    """The shortest polyline whose interior points x_j lie on given segments.

    min sum_j ||x_{j+1} - x_j|| with x_j = s_j + t_j (e_j - s_j), t_j in [0, 1]
    (a second-order cone program; Drake MathematicalProgram with Clarabel).

    Args:
        points: (m, d) the current polyline (the ends stay fixed).
        segments: for each interior point, (s_j, e_j).

    Returns:
        (m, d) the optimised polyline, or None if the solver failed.
    """

    m, dim = points.shape
    prog = MathematicalProgram()
    t = prog.NewContinuousVariables(m - 2, "t")
    lengths = prog.NewContinuousVariables(m - 1, "length")
    prog.AddBoundingBoxConstraint(0.0, 1.0, t)
    prog.SetInitialGuess(t, np.zeros(m - 2))

    def affine(j):
        """(coefficients of t (d, m-2), offset (d,)) of point j."""
        coefficients = np.zeros((dim, m - 2))
        if j == 0 or j == m - 1:
            return coefficients, points[j]
        start, end = segments[j - 1]
        coefficients[:, j - 1] = end - start
        return coefficients, start

    for j in range(m - 1):
        (ca, oa), (cb, ob) = affine(j), affine(j + 1)
        # [length_j; x_{j+1} - x_j] in the Lorentz cone.
        A = np.zeros((dim + 1, 2 * m - 3))
        A[0, m - 2 + j] = 1.0
        A[1:, :m - 2] = cb - ca
        prog.AddLorentzConeConstraint(A, np.r_[0.0, ob - oa], np.concatenate([t, lengths]))
    prog.AddLinearCost(np.ones(m - 1), 0.0, lengths)
    result = ClarabelSolver().Solve(prog)
    if not result.is_success():
        return None
    values = result.GetSolution(t)
    out = points.copy()
    for j in range(1, m - 1):
        start, end = segments[j - 1]
        out[j] = start + float(np.clip(values[j - 1], 0.0, 1.0)) * (end - start)
    return out


def slide(graph, node_path: np.ndarray) -> np.ndarray:
    """The path through ``node_path`` shortened by sliding its nodes along polytope edges.

    A 3-D shortest path among polytopes bends only on their edges; the graph
    only knows points at fixed places on them. Each interior node may slide
    along its edge (a corner: along one of its edges, tried in turn); the
    lengths are a second-order cone program. A result that enters a
    polytope is discarded.
    """
    best = graph.nodes[node_path]
    if len(node_path) < 3 or graph.edges is None:
        return best
    options = []
    for j in node_path[1:-1]:
        i, corners = graph.owner[j], None
        if i < 0:
            options.append([(graph.nodes[j], graph.nodes[j])])
            continue
        corners = graph.polytopes[i][2]
        if graph.edge_of[j, 0] >= 0:
            a, c = graph.edge_of[j]
            options.append([(corners[a], corners[c])])
        else:
            k = graph.corner[j]
            options.append([(corners[k], corners[c if a == k else a])
                             for a, c in graph.edges[i] if k in (a, c)] or [(corners[k], corners[k])])
    choice = [0] * len(options)
    best_length = np.inf
    for j in range(len(options)):
        for option in range(len(options[j])):
            trial = choice.copy()
            trial[j] = option
            path = shortest_on_segments(best, [options[k][trial[k]] for k in range(len(options))])
            if path is None or not graph.is_clear(path):
                continue
            length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())
            if length < best_length - 1e-12:
                best_length, choice, best = length, trial, path
    return best
