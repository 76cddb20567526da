"""The path pursuit reference planner (move-to-projected-path-goal).

r(y) = -k_P (y - P*(y)), where P*(y) is the furthest point along the
piecewise-linear path P that lies inside the ball B(y, dist(y, boundary F)).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry.optimization import VPolytope
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import EntryError, InputError, as_finite_matrix, check_positive_float
from drake_gov.geometry import SolverFailure
from drake_gov.planners.hooks import PlannerDefaults


def _check_world(world) -> None:
    for member in ("dim", "robot_radius", "point_clearance", "set_clearance"):
        if not hasattr(world, member):
            raise InputError(f"world must be a drake_gov.World (or WorldLike); "
                             f"{type(world).__name__} has no {member}")


def check_path(path, world, clear: bool = True) -> np.ndarray:
    """Returns the (m, d) waypoints after checking they form a safe path in ``world``
    (``clear=False``: only that its start and goal are free: a sensed run's path is a prior
    through a world the robot does not know, replanned from its start to its goal).

    Raises:
        ValueError: fewer than 2 waypoints, a dimension mismatch, a waypoint
            outside free space, or a segment that touches an inflated obstacle
            (the message names it, ``path[j]`` or ``path[j]-path[j+1]``, and its clearance).
    """

    _check_world(world)
    path = as_finite_matrix(path, "path")
    if path.shape[0] < 2:
        raise InputError(f"path must have at least 2 waypoints, got {path.shape[0]}")
    if path.shape[1] != world.dim:
        raise InputError(
            f"path has dimension {path.shape[1]} but the world has dimension {world.dim}")
    checked = range(path.shape[0]) if clear else (0, path.shape[0] - 1)
    for j in checked:
        waypoint = path[j]
        clearance = world.point_clearance(waypoint)
        if clearance <= 0.0:
            raise EntryError(
                f"path[{j}]", f"{waypoint.tolist()} is outside free space: its clearance from the "
                f"obstacles and walls, inflated by the robot radius, is {clearance:.4g} m")
    for j in range(path.shape[0] - 1 if clear else 0):
        clearance = world.set_clearance(VPolytope(path[j:j + 2].T))
        if clearance <= 0.0:
            raise EntryError(
                f"path[{j}]", f"starts the segment path[{j}]-path[{j + 1}] from {path[j].tolist()} to "
                f"{path[j + 1].tolist()} crosses an inflated obstacle (clearance {clearance:.4g} m)")
    return path


def projected_path_goal(path: np.ndarray, center: np.ndarray, radius: float) -> np.ndarray | None:
    """P(a_max): the furthest path point inside the closed ball B(center, radius).

    Solved exactly per segment: |a + t (b - a) - c|^2 <= radius^2 is a quadratic
    inequality in t, and the last segment with a solution in [0, 1] holds the
    answer at its largest such t (``pursuit_kernel.last_hit``).

    Args:
        path: (m, d) waypoints.
        center: (d,) ball centre.
        radius: ball radius >= 0.

    Returns:
        (d,) the projected path goal, or None if the ball misses the path.
    """
    from drake_gov.planners.pursuit_kernel import last_hit  # numba: with the first path

    path = np.ascontiguousarray(path, dtype=float)
    starts = path[:-1]
    vectors = path[1:] - starts
    j, t = last_hit(starts, vectors, np.einsum("sd,sd->s", vectors, vectors),
                    np.asarray(center, dtype=float), float(radius))
    return None if j < 0 else starts[j] + t * vectors[j]


def closest_path_segment(path: np.ndarray, point: np.ndarray) -> tuple[int, np.ndarray]:
    """(j, (d,)): the segment path[j]-path[j+1] nearest to ``point`` and its point nearest to it."""
    starts = path[:-1]
    vectors = path[1:] - starts
    lengths2 = np.einsum("sd,sd->s", vectors, vectors)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(lengths2 > 0, np.einsum("sd,sd->s", point - starts, vectors) / lengths2, 0.0)
    t = np.clip(t, 0.0, 1.0)
    candidates = starts + t[:, None] * vectors
    j = int(np.argmin(np.linalg.norm(candidates - point, axis=1)))
    return j, candidates[j]


def closest_path_point(path: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(d,) the point of the piecewise-linear path nearest to ``point``."""
    return closest_path_segment(path, point)[1]


class PathPursuit:
    """r(y) = -k_P (y - P*(y)) for a piecewise-linear path in free space, without ports.

    The planner's law as a plain object (PathPursuitPlanner is this and a LeafSystem): the
    replanner makes one per replan, and a LeafSystem made outside a diagram is never freed
    (its ports hold it alive in pybind), so that would leak a planning World per replan.
    Outside the planner's domain (y farther from the path than from the boundary of F,
    which the closed loop never reaches) the reference points at the nearest path point,
    and a warning is logged once.

    Args:
        path: (m, d) waypoints, m >= 2; the last is the goal x*. Every waypoint and segment
            must be clear of the inflated obstacles.
        world: the World (or any WorldLike).
        gain: k_P > 0 [1/s].
    """

    def __init__(self, path, world, gain: float = 1.0):
        self._setup(path, world, gain)

    def _setup(self, path, world, gain: float) -> None:
        self.path = check_path(path, world)
        self.world = world
        self.gain = check_positive_float(gain, "gain")
        #: 1/k_P [s]: y + (1/k_P) r(y) = P*(y), so a governor update that follows r
        #: for at most this long never passes the projected path goal.
        self.reference_horizon = 1.0 / self.gain
        self.dim = world.dim
        self.goal = self.path[-1].copy()
        # The segments, once: the projected goal is needed at every derivative evaluation.
        self._starts = np.ascontiguousarray(self.path[:-1])
        self._vectors = self.path[1:] - self._starts
        self._lengths2 = np.einsum("sd,sd->s", self._vectors, self._vectors)
        from drake_gov.planners.pursuit_kernel import last_hit, pursuit_reference  # numba: with the first planner

        self._last_hit = last_hit
        self._pursuit_reference = pursuit_reference
        self.warn = WarnOnce("PathPursuitPlanner")

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def path_goal(self, y) -> np.ndarray:
        """P*(y), the projected path goal for a governor position y (d,).

        If the clearance cannot be computed (a geometry query fails), the goal is
        y itself: the reference is zero and the governor stops (the safe side).
        """
        y = np.asarray(y, dtype=float)
        try:
            radius = self.world.point_clearance(y)
        except SolverFailure as error:
            self.warn("query", f"clearance query failed ({error}); the governor stops")
            return y.copy()
        if radius == np.inf:  # nothing to hit: the whole path is in the ball
            return self.goal.copy()
        j, t = -1, 0.0
        if radius > 0.0:
            j, t = self._last_hit(self._starts, self._vectors, self._lengths2, y, radius)
        if j >= 0:
            goal = self._starts[j] + t * self._vectors[j]
        else:
            self.warn("domain", f"governor {y} left the planner's domain (clearance {radius:.3g} m); "
                      "steering to the nearest path point")
            goal = closest_path_point(self.path, y)
        return goal

    def reference(self, y) -> np.ndarray:
        """r(y) (d,) [m/s]."""
        y = np.asarray(y, dtype=float)
        try:
            radius = self.world.point_clearance(y)
        except SolverFailure:
            radius = 0.0  # path_goal below says so, once, and stops the governor
        if 0.0 < radius < math.inf:  # the usual case in one compiled call (path_goal's arithmetic)
            found = self._pursuit_reference(self._starts, self._vectors, self._lengths2, y, radius, self.gain)
            if found.size:
                return found
        return -self.gain * (y - self.path_goal(y))


class PathPursuitPlanner(PathPursuit, PlannerDefaults, LeafSystem):
    """PathPursuit as a Drake system.

    Input ports:
        governor_position: (d,) y [m].
    Output ports:
        reference: (d,) r(y) [m/s] (direct feedthrough from governor_position).
    """

    def __init__(self, path, world, gain: float = 1.0):
        """
        Args:
            path: (m, d) waypoints, m >= 2; the last is the goal x*. Every
                waypoint and segment must be clear of the inflated obstacles.
            world: the World (or any WorldLike).
            gain: k_P > 0 [1/s].
        """
        LeafSystem.__init__(self)
        self._setup(path, world, gain)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", self.dim)
        self.reference_output = self.DeclareVectorOutputPort(
            "reference", self.dim, self._calc_reference,
            prerequisites_of_calc={self.governor_position_input.ticket()})

    def _calc_reference(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.reference(self.governor_position_input.Eval(context)))
