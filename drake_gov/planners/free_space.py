"""Free space as both path planners see it: the free box and the obstacles'
circumscribed inflated polytopes, and the visibility path among them.

``plan_path`` (paths) and the Iris + GCS planner (gcs) both build on this module.
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import ClarabelSolver, MathematicalProgram

from drake_gov.planners.sliding import slide
from drake_gov.planners.visibility import (
    VisibilityGraph,
    circle_directions,
    outer_polytope,
    polytope_edges,
    sphere_directions,
)

#: Largest angle between neighbouring support directions of a circumscribed
#: 2-D obstacle [rad]: its corners then lie within r (1/cos(2.25 deg) - 1)
#: = 7.7e-4 r of the true inflated obstacle, which bounds how much longer the
#: path can be than the exact shortest one (see VISIBILITY_TOLERANCE).
ANGLE_STEP_2D = np.deg2rad(4.5)
#: 3-D refinement stops when the length changes by less than this (relative).
REFINE_TOLERANCE = 1e-3
#: Icosphere subdivision level of the extra 3-D directions (42 directions).
SPHERE_LEVEL = 1
#: 3-D refinement rounds: points along the polytope edges at most this
#: fraction of the scene's size apart, halved each round.
FIRST_EDGE_SPACING = 1.0 / 16.0
MAX_ROUNDS = 5

def path_length(waypoints: np.ndarray) -> float:
    """Sum of the segment lengths [m] of an (m, d) polyline."""
    return float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())


def free_box(world, inflation: float):
    """The workspace shrunk by ``inflation`` (lower, upper), or None when unbounded."""
    if world.workspace is None:
        return None
    lower, upper = world.workspace
    return lower + inflation, upper - inflation


def _nearest_point(vertices: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The point of conv(vertices) nearest to ``point`` (a small QP: Drake, Clarabel)."""

    prog = MathematicalProgram()
    weights = prog.NewContinuousVariables(len(vertices), "w")
    prog.AddBoundingBoxConstraint(0.0, 1.0, weights)
    prog.AddLinearEqualityConstraint(np.ones((1, len(vertices))), [1.0], weights)
    gram = vertices @ vertices.T
    prog.AddQuadraticCost(2.0 * gram, -2.0 * vertices @ point, weights, is_convex=True)
    result = ClarabelSolver().Solve(prog)
    return vertices.T @ result.GetSolution(weights)


def inflated_obstacles(world, inflation: float, level: int | None = None, keep_outside=(),
                       angle_step: float = ANGLE_STEP_2D, cache: dict | None = None):
    """(A, b, corners) of every obstacle's circumscribed polytope inflated by ``inflation``
    (3-D corners clipped to the free box; see visibility.outer_polytope). 2-D: support
    directions at most ``angle_step`` [rad] apart.

    ``keep_outside``: points (start, goal) at least ``inflation`` from every
    obstacle. A circumscribed polytope can still hold such a point; then the
    direction from the obstacle's nearest point to it is added, which leaves
    the point outside (any direction keeps the polytope circumscribed).

    ``cache`` (2-D): a dict kept between calls among mostly the same Obstacle objects (a
    replanner's): each obstacle's polytope without extra directions is computed once per
    obstacle object and inflation, and the same arrays are returned again.
    """

    if world.dim == 2:
        count = int(np.ceil(2.0 * np.pi / angle_step))
        directions = circle_directions(count)
    else:
        directions = sphere_directions(SPHERE_LEVEL if level is None else level)
    box = free_box(world, inflation) if world.dim == 3 else None
    if world.dim == 2 and cache is not None:
        return _cached_inflated_obstacles(world, inflation, keep_outside, directions, cache)
    polytopes = []
    for o in world.convex_obstacles:
        extra = directions
        for point in keep_outside:
            # The polytope lies within inflation / cos(half the largest angle between
            # directions) of the obstacle: twice the inflation is a safe cull.
            if o.signed_distance_lower(point) >= 2.0 * inflation:
                continue
            A, b, _ = outer_polytope(o.vertices, o.normals, inflation, extra, None)
            if np.max(A @ point - b) >= 0.0:
                continue
            gap = point - _nearest_point(o.vertices, point)
            extra = np.vstack([extra, gap / np.linalg.norm(gap)])
        polytopes.append(outer_polytope(o.vertices, o.normals, inflation, extra, box))
    return polytopes


def _cached_inflated_obstacles(world, inflation: float, keep_outside, directions: np.ndarray, cache: dict):
    """inflated_obstacles in 2-D with its ``cache``: the same polytopes. Each obstacle's polytope
    with the plain directions (and its corners' box) is computed once per obstacle object and
    inflation; a point of keep_outside needs the exact test only inside a polytope's box."""
    key = (inflation, len(directions))
    entries = []
    for o in world.convex_obstacles:
        # Keyed by the object's id, with the object kept in the entry (so its id is not reused).
        entry = cache.get(id(o))
        if entry is None or entry[0] is not o or entry[1] != key:
            plain = outer_polytope(o.vertices, o.normals, inflation, directions)
            entry = cache[id(o)] = (o, key, plain, plain[2].min(axis=0), plain[2].max(axis=0))
        entries.append(entry)
    if not entries:
        return []
    lows, highs = np.array([e[3] for e in entries]), np.array([e[4] for e in entries])
    inside = np.array([np.all((lows <= point) & (point <= highs), axis=1) for point in keep_outside]).reshape(
        len(keep_outside), len(entries))
    polytopes = []
    for j, (o, _, plain, _, _) in enumerate(entries):
        extra = directions
        for point, near in zip(keep_outside, inside[:, j], strict=True):
            if not near:  # outside the polytope's box, so outside it
                continue
            A, b, _ = plain if extra is directions else outer_polytope(o.vertices, o.normals, inflation, extra)
            if np.max(A @ point - b) >= 0.0:
                continue
            gap = point - _nearest_point(o.vertices, point)
            extra = np.vstack([extra, gap / np.linalg.norm(gap)])
        polytopes.append(plain if extra is directions else outer_polytope(o.vertices, o.normals, inflation, extra))
    return polytopes


def visibility_path(world, start, goal, inflation, angle_step: float = ANGLE_STEP_2D, cache: dict | None = None):
    """The shortest path from start to goal among the circumscribed inflated obstacles
    (2-D: exact on them, their support directions at most ``angle_step`` [rad] apart;
    3-D: refined along the polytope edges), or None. ``cache``: inflated_obstacles'."""

    polytopes = inflated_obstacles(world, inflation, keep_outside=(start, goal), angle_step=angle_step,
                                   cache=cache)
    box = free_box(world, inflation)
    ends = np.vstack([start, goal])
    scale = float(np.abs(ends).max()) + (0.0 if box is None else float(np.abs(box[1]).max()))
    if world.dim == 2:
        return VisibilityGraph(polytopes, box, ends, scale=scale).shortest_path()
    edges = [polytope_edges(corners) if len(corners) else [] for _, _, corners in polytopes]
    corners = np.vstack([ends] + [c for _, _, c in polytopes if len(c)])
    spacing = FIRST_EDGE_SPACING * float(np.ptp(corners, axis=0).max())
    best = None
    for _ in range(MAX_ROUNDS):
        graph = VisibilityGraph(polytopes, box, ends, edges_per_polytope=edges, edge_spacing=spacing,
                                scale=scale)
        found = graph.shortest_node_path()
        if found is None:
            return None
        # Each round's graph path, its nodes slid along their edges (exact for its route).
        path = slide(graph, found)
        if best is not None and abs(path_length(best) - path_length(path)) <= REFINE_TOLERANCE * path_length(path):
            return path if path_length(path) <= path_length(best) else best
        best = path
        spacing /= 2.0
    return best
