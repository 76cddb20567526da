"""The reference path in an unknown world: planned on what is known, replanned when it is blocked.

Unseen space counts as free (optimistic) and what was seen of each obstacle (the convex hull
of its boundary points the scans met, inside the true convex obstacle) as obstacle. Every
scan period the path still ahead of the governor is checked against those hulls inflated by
the robot radius; when one blocks it, a new path is planned (planners.plan_path, visibility)
from the governor's position. When none exists even with unseen space free, no path exists
at all: the planner says so (``no_path``) and ``simulate`` ends the run with that outcome.
The planner decides progress only: safety is the sensed safety level's (sensing.known).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely
from pydrake.common.value import Value
from pydrake.geometry.optimization import VPolytope
from pydrake.systems.framework import BasicVector, LeafSystem
from shapely.geometry import LineString
from shapely.geometry.polygon import orient

from drake_gov._validation import InputError
from drake_gov.geometry import World
from drake_gov.geometry.obstacles import polygon_obstacles
from drake_gov.planners.path_pursuit import PathPursuit, closest_path_segment
from drake_gov.planners.paths import plan_path

#: The planner's clearance beyond the robot radius [m], plan_path's default; half the
#: governor's own clearance when it is nearer than that to what it has seen.
MARGIN = 0.05
#: A path is blocked where it passes nearer than rho + this [m] to what was seen (and nearer
#: than when it was planned): half the planning margin, so that a path which only grazes a
#: newly seen corner, where the governor would stall, is replanned too.
BLOCKED_MARGIN = 0.5 * MARGIN
#: The finite-difference step of the clearance's gradient [m], and how far past the margin the
#: governor's first waypoint steps when it is nearer than the margin to what it has seen [m].
FINITE_DIFFERENCE = 1e-6
STEP_SLACK = 1e-3
#: The visibility planner's support-direction step [deg] (planners.paths): its corners within
#: r (1 / cos(11.25 deg) - 1) = 2% of r = rho + margin of the inflated hulls (4.5 deg: 0.08%),
#: a path a few millimetres farther out, planned about five times faster (progress only).
ANGLE_STEP_DEG = 22.5
#: Seen hulls are widened by this much [m] to be polygons for the planner even where they are
#: a segment or a point (an edge seen edge-on, one corner): progress only.
THICKNESS = 1e-3


@dataclass
class _Plan:
    """The planner's state, immutable once made."""

    pursuit: PathPursuit
    seen_points: int  # the known map's seen_version it was checked against
    replans: int
    no_path: bool
    #: The path's distance [m] to the hulls it was planned among (inf: none): it counts as
    #: blocked when what is seen comes nearer than this and than rho + BLOCKED_MARGIN.
    distance: float = np.inf

    def __deepcopy__(self, memo):
        return self


def _step_away(world, point: np.ndarray, margin: float) -> np.ndarray | None:
    """A point at clearance >= margin reached from ``point`` straight along the clearance's
    gradient (finite differences of the exact clearance), with the segment clear; else None."""
    step = FINITE_DIFFERENCE
    base = world.point_clearance(point)
    gradient = np.array([world.point_clearance(point + step * e) - base for e in np.eye(2)]) / step
    norm = float(np.linalg.norm(gradient))
    if not np.isfinite(norm) or norm < 0.5:  # not a clean distance gradient (at a ridge): give up
        return None
    target = point + (margin - base + STEP_SLACK) * gradient / norm
    if world.point_clearance(target) < margin or world.set_clearance(VPolytope(np.column_stack([point, target]))) <= 0:
        return None
    return target


class ReplanningPlanner(LeafSystem):
    """Path pursuit (planners.path_pursuit.PathPursuit) along a path replanned on the known map.

    Input ports:
        governor_position: (2,) y [m].
        known_map: the KnownMap (abstract).
    Output ports:
        reference: (2,) r(y) [m/s].
    """

    def __init__(self, world, start, goal, gain: float, period: float):
        super().__init__()
        self.world, self.gain, self.goal = world, float(gain), np.asarray(goal, float)
        #: 1/k_P [s], as path pursuit's (the governor's step limit uses it).
        self.reference_horizon = 1.0 / self.gain
        self.dim = 2
        # Memos, not state: a seen hull's planner obstacles ({index: (hull, obstacles)}) and
        # their inflated polytopes (plan_path's polytope_cache), keyed by object identity, so
        # a replan recomputes only the hulls that grew since the last one (the same paths).
        self._hull_obstacles: dict = {}
        self._polytopes: dict = {}
        # And each hull's distance to the whole current path ({id: (hull, distance)}, for the
        # path in _near_path): a hull at least the blocking distance from all of the path is
        # so from the part ahead too, so only the others are measured against that part.
        self._near_path: object = None
        self._path_distance: dict = {}
        first = self._pursuit({}, np.asarray(start, float))
        if not first:
            raise InputError(f"no path from {list(start)} to the goal {list(goal)} even in the empty workspace")
        self._index = self.DeclareAbstractState(Value[object](_Plan(first, 0, 0, False)))
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", 2)
        self.known_map_input = self.DeclareAbstractInputPort("known_map", Value[object](None))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._update)
        self.reference_output = self.DeclareVectorOutputPort(
            "reference", 2, self._calc_reference,
            prerequisites_of_calc={self.governor_position_input.ticket(), self.abstract_state_ticket(self._index)})

    def _pursuit(self, hulls: dict, start: np.ndarray):
        """Path pursuit along a path planned from ``start`` among the seen hulls {obstacle
        index: hull}; None when no path exists; False when the start is too near what was
        seen to plan from (keep the old)."""
        obstacles = []
        for index, hull in hulls.items():
            entry = self._hull_obstacles.get(index)
            if entry is None or entry[0] is not hull:
                # A polygon even where the hull is a sliver; counter-clockwise and convex, so its
                # facets come from its edges (no hull computed again: polygon_obstacles).
                shape = orient(hull.buffer(THICKNESS, quad_segs=1))
                entry = self._hull_obstacles[index] = (
                    hull, polygon_obstacles(np.asarray(shape.exterior.coords)[None, :-1]))
            obstacles.extend(entry[1])
        live = {id(o) for o in obstacles}
        for key in [key for key in self._polytopes if key not in live]:  # hulls that grew since
            del self._polytopes[key]
        # merge=False: two seen hulls of different obstacles seldom make one convex piece, and
        # testing every pair for it was a quarter of a corridor replan.
        planning = World(obstacles, self.world.robot_radius, self.world.workspace, dim=2, merge=False)
        margin = min(MARGIN, 0.5 * planning.point_clearance(self.goal))
        if margin <= 0.0:
            return False
        lead = [start]
        if planning.point_clearance(start) < margin:
            # The governor is nearer than the margin to what it has seen: step away first, so
            # that the new path keeps the margin instead of hugging the obstacle (where path
            # pursuit's ball, and so the governor's speed, would shrink to nothing).
            start = _step_away(planning, start, margin)
            if start is None:
                return False
            lead.append(start)
        try:
            path = plan_path(planning, start, self.goal, margin=margin, angle_step_deg=ANGLE_STEP_DEG,
                             polytope_cache=self._polytopes)
        except InputError as error:
            if str(error).startswith("no path"):
                return None
            raise
        return PathPursuit(np.vstack(lead[:-1] + [path]), planning, self.gain)

    def _update(self, context, state) -> None:
        plan = context.get_abstract_state(self._index).get_value()
        known = self.known_map_input.Eval(context)
        if known is None or plan.no_path:
            return
        count = known.seen_version
        if count == plan.seen_points:
            return
        y = self.governor_position_input.Eval(context)
        new = replace(plan, seen_points=count)
        if self._blocked(plan, known.seen, y):
            pursuit = self._pursuit(known.seen, y)
            if pursuit is None:
                new = replace(plan, seen_points=count, no_path=True)
            elif pursuit is not False:
                hulls = np.array(list(known.seen.values()), dtype=object)
                distance = float(shapely.distance(LineString(pursuit.path), hulls).min())
                new = _Plan(pursuit, count, plan.replans + 1, False, distance)
            else:  # try again at the next scan, with what it brings
                new = plan
        state.get_mutable_abstract_state(self._index).set_value(new)

    def _blocked(self, plan: _Plan, seen: dict, y: np.ndarray) -> bool:
        """True when a seen hull comes nearer to the path ahead of y than the plan's distance
        and than rho + BLOCKED_MARGIN."""
        limit = min(plan.distance, self.world.robot_radius + BLOCKED_MARGIN)
        path = plan.pursuit.path
        if self._near_path is not path:
            self._near_path, self._path_distance = path, {}
        memo = self._path_distance
        near, fresh = [], []
        for hull in seen.values():  # one pass: the hulls known near, and those new or grown
            entry = memo.get(id(hull))
            if entry is None or entry[0] is not hull:
                fresh.append(hull)
            elif entry[1] < limit:
                near.append(hull)
        if fresh:
            whole = LineString(path) if len(path) >= 2 else shapely.Point(path[0])
            for hull, distance in zip(fresh, shapely.distance(whole, np.array(fresh, dtype=object)).tolist(),
                                      strict=True):
                memo[id(hull)] = (hull, distance)
                if distance < limit:
                    near.append(hull)
            if len(memo) > 2 * len(seen):  # drop the hulls that have grown since (their old objects)
                live = {id(hull) for hull in seen.values()}
                self._path_distance = {key: value for key, value in memo.items() if key in live}
        if not near:
            return False
        segment, here = closest_path_segment(path, y)  # the path ahead: from here on
        ahead = np.vstack([here, path[segment + 1:]])
        line = LineString(ahead) if len(ahead) >= 2 else shapely.Point(ahead[0])
        return float(shapely.distance(line, np.array(near, dtype=object)).min()) < limit

    def plan(self, context) -> _Plan:
        """The planner's current plan (its path: ``plan(context).pursuit.path``)."""
        return context.get_abstract_state(self._index).get_value()

    def no_path(self, context) -> bool:
        """True once no path to the goal exists even with unseen space free."""
        return self.plan(context).no_path

    def _calc_reference(self, context, output: BasicVector) -> None:
        plan = self.plan(context)
        if plan.no_path:
            output.SetFromVector(np.zeros(2))
            return
        output.SetFromVector(plan.pursuit.reference(self.governor_position_input.Eval(context)))
