"""plan_path: a reference path from a start to a goal, clear of the inflated obstacles.

``method="visibility"`` (default) is the shortest path among circumscribed
inflated obstacles (drake_gov.planners.visibility); ``method="gcs"`` is the
shortest path through free-space regions certified by Drake's ``Iris``, found
by ``GraphOfConvexSets`` (drake_gov.planners.gcs). Every returned path is
checked with the World's exact set clearance before it is returned.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.geometry.optimization import VPolytope

from drake_gov._validation import EntryError, InputError, as_finite_vector
from drake_gov.names import PLANNER_METHODS
from drake_gov.planners.free_space import ANGLE_STEP_2D, path_length, visibility_path  # noqa: F401 (re-exported)
from drake_gov.planners.gcs import gcs_path

#: Stated tolerance of 2-D visibility paths: at most this much (relative)
#: longer than the exact shortest path (never shorter: the polygons hold the
#: inflated obstacles). Measured on the analytic cases in tests/test_paths.py.
VISIBILITY_TOLERANCE = 1e-3
METHODS = PLANNER_METHODS
#: The coarsest support-direction step the visibility planner takes [deg]: corners within
#: r (1 / cos(22.5 deg) - 1) = 8% of the inflation out.
MAX_ANGLE_STEP_DEG = 45.0
#: A path short of its margin by at most this [m] (or ROUNDING_SLACK_RELATIVE of the scene's
#: size, where that is more) is searched again this much beyond rho + margin: the visibility
#: graph lets a segment graze a polytope by 1e-9 of the scene's size (planners.visibility.GRAZE),
#: which left a replanned path 1.3e-8 m short of its margin; searched a few grazes farther out,
#: the returned path keeps the margin it was asked for. A path that kept it is returned as found.
ROUNDING_SLACK = 1e-6
ROUNDING_SLACK_RELATIVE = 1e-8


class PlanningFailure(RuntimeError):
    """A planned path that misses its margin by more than the planner's rounding: a planner
    bug, not a missing path. Mid-run (a sensed replan) it ends the run as a stated outcome."""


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


def path_clearance(world, waypoints: np.ndarray) -> float:
    """min over waypoints and segments of the World's exact clearance [m]."""

    best = min(world.point_clearance(p) for p in waypoints)
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=False):
        best = min(best, world.set_clearance(VPolytope(np.column_stack([a, b]))))
    return float(best)


def _rounding_slack(world, start: np.ndarray, goal: np.ndarray) -> float:
    """ROUNDING_SLACK, or ROUNDING_SLACK_RELATIVE of the scene's size where that is more [m]."""
    points = [np.abs(start).max(), np.abs(goal).max()]
    if world.workspace is not None:
        points += [float(np.abs(np.asarray(corner)).max()) for corner in world.workspace]
    return max(ROUNDING_SLACK, ROUNDING_SLACK_RELATIVE * float(max(points)))


def _check_end(world, point, name: str, margin: float) -> np.ndarray:
    point = as_finite_vector(point, name, world.dim)
    if world.workspace is not None:
        lower, upper = world.workspace
        if np.any(point < lower) or np.any(point > upper):
            raise EntryError(name, f"{point.tolist()} is outside the workspace "
                             f"[{lower.tolist()}, {upper.tolist()}]")
    clearance = world.point_clearance(point)
    if clearance < margin:
        where = "in an obstacle or a wall, inflated by the robot radius" if clearance <= 0 else \
            f"closer than margin = {margin} m to the inflated obstacles"
        raise EntryError(name, f"{point.tolist()} is not free: it is {where} (clearance {clearance:.4g} m)")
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
        options: for "visibility": ``angle_step_deg`` (2-D: the largest angle between the
            circumscribed obstacles' support directions, default 4.5; a coarser one plans
            faster, its paths up to r (1 / cos(step / 2) - 1) farther out, r = rho + margin)
            and ``polytope_cache`` (a dict kept between calls among mostly the same Obstacle
            objects, 2-D: each one's inflated polytope is computed once; the same paths);
            for "gcs": ``seed`` (int), ``max_regions`` (int).

    Returns:
        (m, d) waypoints, start and goal exactly as given; or a PathPlan.

    Raises:
        ValueError: a bad argument, a start or goal outside the workspace or not
            free, or no path (the goal walled off, a passage too narrow).
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    try:
        margin = float(margin)
    except (TypeError, ValueError):
        raise InputError(f"margin must be a number >= 0 [m], got {margin!r}") from None
    if not (np.isfinite(margin) and margin >= 0.0):
        raise InputError(f"margin must be a finite number >= 0 [m], got {margin!r}")
    began = time.perf_counter()
    start = _check_end(world, start, "start", margin)
    goal = _check_end(world, goal, "goal", margin)
    slack = _rounding_slack(world, start, goal)
    waypoints, lower_bound = _search(world, start, goal, world.robot_radius + margin, method, options)
    clearance = path_clearance(world, waypoints)
    if margin - slack <= clearance < margin - 1e-9:
        # Short of the margin by the planner's own rounding (a segment that grazes its polytope):
        # searched again that much farther out, the path keeps the margin. (Only then: a path
        # that kept it is returned as found.)
        waypoints, lower_bound = _search(world, start, goal, world.robot_radius + margin + slack, method, options)
        clearance = path_clearance(world, waypoints)
    if clearance < margin - 1e-9:  # beyond the rounding: a bug, said as such
        raise PlanningFailure(f"planned path has clearance {clearance!r} m < margin {margin!r} m")
    if not details:
        return waypoints
    return PathPlan(waypoints, path_length(waypoints), method, lower_bound, clearance,
                    time.perf_counter() - began)


def _search(world, start: np.ndarray, goal: np.ndarray, inflation: float, method: str, options: dict):
    """(waypoints (m, d), lower bound or None) of the method's path among the obstacles inflated
    by ``inflation`` [m]; InputError when there is none. ``options`` is not changed."""
    options = dict(options)
    lower_bound = None
    if method == "visibility":
        step = options.pop("angle_step_deg", math.degrees(ANGLE_STEP_2D))
        cache = options.pop("polytope_cache", None)
        if options:
            raise InputError("method 'visibility' takes only the options angle_step_deg and polytope_cache, "
                             f"got {sorted(options)}")
        if not (isinstance(step, (int, float)) and 0.0 < step <= MAX_ANGLE_STEP_DEG):
            raise InputError(f"angle_step_deg must be a number in (0, {MAX_ANGLE_STEP_DEG:g}] [deg], got {step!r}")
        if cache is not None and not isinstance(cache, dict):
            raise InputError(f"polytope_cache must be a dict (or None), got {type(cache).__name__}")
        waypoints = visibility_path(world, start, goal, inflation, math.radians(step), cache)
    else:
        waypoints, lower_bound = gcs_path(world, start, goal, inflation, **options)
    if waypoints is None and method == "gcs":
        raise InputError(
            f"gcs found no path from start {start.tolist()} to goal {goal.tolist()} through its Iris "
            "regions (they do not join start and goal, or the rounding failed); method visibility "
            "searches every passage exactly and may find one")
    if waypoints is None:
        raise InputError(
            f"no path from start {start.tolist()} to goal {goal.tolist()}: the goal is walled off, or "
            f"every passage is narrower than the robot's diameter plus 2 margin "
            f"({2 * inflation:.4g} m)")
    waypoints[0], waypoints[-1] = start, goal
    return waypoints, lower_bound
