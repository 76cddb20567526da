"""plan_path: a reference path from a start to a goal, clear of the inflated obstacles.

``method="visibility"`` (default) is the shortest path among circumscribed
inflated obstacles (drake_gov.planners.visibility); ``method="gcs"`` is the
shortest path through free-space regions certified by Drake's ``Iris``, found
by ``GraphOfConvexSets`` (drake_gov.planners.gcs). Every returned path is
checked with the World's exact set clearance before it is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from drake_gov._validation import as_finite_vector

#: Largest angle between neighbouring support directions of a circumscribed
#: 2-D obstacle [rad]: its corners then lie within r (1/cos(2.25 deg) - 1)
#: = 7.7e-4 r of the true inflated obstacle, which bounds how much longer the
#: path can be than the exact shortest one (see VISIBILITY_TOLERANCE).
ANGLE_STEP_2D = np.deg2rad(4.5)
#: Stated tolerance of 2-D visibility paths: at most this much (relative)
#: longer than the exact shortest path (never shorter: the polygons hold the
#: inflated obstacles). Measured on the analytic cases in tests/test_paths.py.
VISIBILITY_TOLERANCE = 1e-3
#: 3-D refinement stops when the length changes by less than this (relative).
REFINE_TOLERANCE = 1e-3
#: Icosphere subdivision level of the extra 3-D directions (42 directions).
SPHERE_LEVEL = 1
#: 3-D refinement rounds: points along the polytope edges at most this
#: fraction of the scene's size apart, halved each round.
FIRST_EDGE_SPACING = 1.0 / 16.0
MAX_ROUNDS = 5
METHODS = ("visibility", "gcs")


@dataclass
class PathPlan:
    """A planned path and how it was found.

    Attributes:
        waypoints: (m, d) from start to goal.
        length: its length [m].
        method: "visibility" or "gcs".
        lower_bound: a lower bound on the shortest path length through the
            regions used (gcs: the convex relaxation's optimum), or None.
        clearance: the path's smallest clearance (World.set_clearance) [m].
        planning_time_s: wall time [s].
    """

    waypoints: np.ndarray
    length: float
    method: str
    lower_bound: float | None
    clearance: float
    planning_time_s: float


def path_length(waypoints: np.ndarray) -> float:
    """Sum of the segment lengths [m] of an (m, d) polyline."""
    return float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())


def path_clearance(world, waypoints: np.ndarray) -> float:
    """min over waypoints and segments of the World's exact clearance [m]."""
    from pydrake.geometry.optimization import VPolytope

    best = min(world.point_clearance(p) for p in waypoints)
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        best = min(best, world.set_clearance(VPolytope(np.column_stack([a, b]))))
    return float(best)


def free_box(world, inflation: float):
    """The workspace shrunk by ``inflation`` (lower, upper), or None when unbounded."""
    if world.workspace is None:
        return None
    lower, upper = world.workspace
    return lower + inflation, upper - inflation


def _check_end(world, point, name: str, margin: float) -> np.ndarray:
    point = as_finite_vector(point, name, world.dim)
    if world.workspace is not None:
        lower, upper = world.workspace
        if np.any(point < lower) or np.any(point > upper):
            raise ValueError(f"{name} {point.tolist()} is outside the workspace "
                             f"[{lower.tolist()}, {upper.tolist()}]")
    clearance = world.point_clearance(point)
    if clearance < margin:
        where = "in an obstacle or a wall, inflated by the robot radius" if clearance <= 0 else \
            f"closer than margin = {margin} m to the inflated obstacles"
        raise ValueError(f"{name} {point.tolist()} is not free: it is {where} (clearance {clearance:.4g} m)")
    return point


def plan_path(world, start, goal, *, margin: float = 0.05, method: str = "visibility",
              details: bool = False, **options):
    """A path from ``start`` to ``goal`` whose waypoints and segments clear the
    obstacles and walls, inflated by the robot radius, by at least ``margin``.

    Args:
        world: the World.
        start, goal: (d,) points in free space (with ``margin`` to spare).
        margin: extra clearance [m] >= 0 beyond the robot radius.
        method: "visibility" (exact shortest path, default) or "gcs" (Iris
            regions and GraphOfConvexSets; needs a workspace or uses the scene's box).
        details: return a PathPlan instead of the waypoints.
        options: for "gcs": ``seed`` (int), ``max_regions`` (int).

    Returns:
        (m, d) waypoints, start and goal exactly as given; or a PathPlan.

    Raises:
        ValueError: a bad argument, a start or goal outside the workspace or not
            free, or no path (the goal walled off, a passage too narrow).
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    try:
        margin = float(margin)
    except (TypeError, ValueError):
        raise ValueError(f"margin must be a number >= 0 [m], got {margin!r}") from None
    if not (np.isfinite(margin) and margin >= 0.0):
        raise ValueError(f"margin must be a finite number >= 0 [m], got {margin!r}")
    began = time.perf_counter()
    start = _check_end(world, start, "start", margin)
    goal = _check_end(world, goal, "goal", margin)
    inflation = world.robot_radius + margin
    lower_bound = None
    if method == "visibility":
        if options:
            raise ValueError(f"method 'visibility' takes no options, got {sorted(options)}")
        waypoints = _visibility(world, start, goal, inflation)
    else:
        from drake_gov.planners.gcs import gcs_path

        waypoints, lower_bound = gcs_path(world, start, goal, inflation, **options)
    if waypoints is None and method == "gcs":
        raise ValueError(
            f"gcs found no path from start {start.tolist()} to goal {goal.tolist()} through its Iris "
            "regions (they do not join start and goal, or the rounding failed); method visibility "
            "searches every passage exactly and may find one")
    if waypoints is None:
        raise ValueError(
            f"no path from start {start.tolist()} to goal {goal.tolist()}: the goal is walled off, or "
            f"every passage is narrower than the robot's diameter plus 2 margin "
            f"({2 * inflation:.4g} m)")
    waypoints[0], waypoints[-1] = start, goal
    clearance = path_clearance(world, waypoints)
    if clearance < margin - 1e-9:  # a bug, not a numerical failure: say so loudly
        raise RuntimeError(f"planned path has clearance {clearance:.6g} m < margin {margin} m")
    if not details:
        return waypoints
    return PathPlan(waypoints, path_length(waypoints), method, lower_bound, clearance,
                    time.perf_counter() - began)


def _nearest_point(vertices: np.ndarray, point: np.ndarray) -> np.ndarray:
    """The point of conv(vertices) nearest to ``point`` (a small QP: Drake, Clarabel)."""
    from pydrake.solvers import ClarabelSolver, MathematicalProgram

    prog = MathematicalProgram()
    weights = prog.NewContinuousVariables(len(vertices), "w")
    prog.AddBoundingBoxConstraint(0.0, 1.0, weights)
    prog.AddLinearEqualityConstraint(np.ones((1, len(vertices))), [1.0], weights)
    gram = vertices @ vertices.T
    prog.AddQuadraticCost(2.0 * gram, -2.0 * vertices @ point, weights, is_convex=True)
    result = ClarabelSolver().Solve(prog)
    return vertices.T @ result.GetSolution(weights)


def inflated_obstacles(world, inflation: float, level: int | None = None, keep_outside=()):
    """(A, b, corners) of every obstacle's circumscribed polytope inflated by ``inflation``
    (3-D corners clipped to the free box; see visibility.outer_polytope).

    ``keep_outside``: points (start, goal) at least ``inflation`` from every
    obstacle. A circumscribed polytope can still hold such a point; then the
    direction from the obstacle's nearest point to it is added, which leaves
    the point outside (any direction keeps the polytope circumscribed).
    """
    from drake_gov.planners.visibility import circle_directions, outer_polytope, sphere_directions

    if world.dim == 2:
        count = int(np.ceil(2.0 * np.pi / ANGLE_STEP_2D))
        directions = circle_directions(count)
    else:
        directions = sphere_directions(SPHERE_LEVEL if level is None else level)
    box = free_box(world, inflation) if world.dim == 3 else None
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


def _visibility(world, start, goal, inflation):
    from drake_gov.planners.sliding import slide
    from drake_gov.planners.visibility import VisibilityGraph, polytope_edges

    polytopes = inflated_obstacles(world, inflation, keep_outside=(start, goal))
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
