"""The reference path in an unknown world: planned on what is known, replanned when it is blocked.

Unseen space counts as free (optimistic) and what was seen of each obstacle (the convex hull
of its boundary points the scans met, inside the true convex obstacle) as obstacle. Every
scan period the path still ahead of the governor is checked against those hulls inflated by
the robot radius; when one blocks it, a new path is planned (planners.plan_path, visibility)
from the governor's position. When none exists even with unseen space free, no path exists
at all: the planner says so (``no_path``, naming the seen obstacles that close the way) and
``simulate`` ends the run with that outcome. A path is first sought with MARGIN to spare, then
with less (MARGINS): "no path" means none exists even at NO_PATH_MARGIN, that is, every way to
the goal among what was seen is narrower than the robot's diameter plus 0.2 mm. A planner that
fails (planners.paths.PlanningFailure) stops the governor's reference and ``simulate`` ends the
run with that outcome. The planner decides progress only: safety is the sensed safety level's
(sensing.known).
"""

from __future__ import annotations

import math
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
from drake_gov.planners.hooks import PlannerDefaults
from drake_gov.planners.path_pursuit import PathPursuit, closest_path_segment
from drake_gov.planners.paths import PlanningFailure, plan_path

#: The planner's clearance beyond the robot radius [m], plan_path's default; half the
#: governor's own clearance when it is nearer than that to what it has seen.
MARGIN = 0.05
#: Where no path keeps MARGIN, the margins tried next [m] (a path that hugs what was seen
#: slows the governor, but BARN's gaps are often only 2-5 cm wider than the robot), down to
#: NO_PATH_MARGIN: no path even there is "no path".
NO_PATH_MARGIN = 1e-4
MARGINS = (MARGIN, 0.02, 0.005, NO_PATH_MARGIN)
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
#: An inflated hull this near [m] to the free region's boundary bounds it (GEOS's buffers and
#: differences round at about 1e-12 of the coordinates).
BLOCKING_TOLERANCE = 1e-6
#: At most this many blocking obstacles are named one by one.
NAMED_BLOCKING = 8


def describe_blocking(blocking: tuple) -> str:
    """What closes every way to the goal, in words, from _Plan.blocking."""
    obstacles = [i for i in blocking if i >= 0]
    named = ", ".join(str(i) for i in obstacles[:NAMED_BLOCKING])
    more = f" and {len(obstacles) - NAMED_BLOCKING} more" if len(obstacles) > NAMED_BLOCKING else ""
    parts = ([f"the seen parts of obstacles {named}{more}"] if obstacles else []) \
        + (["the workspace's walls"] if -1 in blocking else [])
    what = " and ".join(parts) if parts else "what was seen"
    return (f"{what} (inflated by the robot radius + {NO_PATH_MARGIN:g} m) close every way to it, "
            "with unseen space counted free")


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
    #: With no_path: the indices of the world's obstacles whose seen parts close the way.
    blocking: tuple = ()
    #: Why the planner failed (a PlanningFailure's message), or None.
    failure: str | None = None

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


class ReplanningPlanner(PlannerDefaults, LeafSystem):
    """Path pursuit (planners.path_pursuit.PathPursuit) along a path replanned on the known map.

    Input ports:
        governor_position: (2,) y [m].
        known_map: the KnownMap (abstract).
    Output ports:
        reference: (2,) r(y) [m/s].

    Args:
        world: the true World (its robot radius and workspace only).
        start, goal: (2,) [m].
        gain: k_P [1/s].
        period: the replanning period [s] (the sensor's).
        extra_radius: grown onto the robot radius for planning [m] (a robust run's margin).
    """

    def __init__(self, world, start, goal, gain: float, period: float, extra_radius: float = 0.0):
        super().__init__()
        self.world, self.gain, self.goal = world, float(gain), np.asarray(goal, float)
        #: rho + a robust run's margin [m]: the paths keep the room the governor's certificates need
        #: (a path planned with less would pass where no grown motion range is clear: a standstill),
        #: at most what the workspace's walls leave the start and the goal (else no path at all).
        self.radius = float(world.robot_radius) + min(float(extra_radius), self._wall_room(world, start, goal))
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

    @staticmethod
    def _wall_room(world, start, goal) -> float:
        """How much more than rho + NO_PATH_MARGIN the start and the goal are from the walls [m]."""
        if world.workspace is None:
            return math.inf
        lower, upper = (np.asarray(c, float) for c in world.workspace)
        points = np.array([start, goal], float)
        walls = float(np.min(np.minimum(points - lower, upper - points)))
        return max(0.0, walls - world.robot_radius - NO_PATH_MARGIN)

    def _pursuit(self, hulls: dict, start: np.ndarray):
        """Path pursuit along a path planned from ``start`` among the seen hulls {obstacle
        index: hull}, with the first of MARGINS that has one; None when none exists even at
        NO_PATH_MARGIN; False when the start is too near what was seen to plan from (keep the
        old). Raises PlanningFailure where the planner fails."""
        planning = self._planning_world(hulls)
        room = 0.5 * planning.point_clearance(self.goal)
        found_none = False
        for margin in sorted({min(m, room) for m in MARGINS}, reverse=True):
            if margin <= 0.0:
                return False
            lead, begin, found_none = [start], start, False
            if planning.point_clearance(start) < margin:
                # The governor is nearer than the margin to what it has seen: step away first, so
                # that the new path keeps the margin instead of hugging the obstacle (where path
                # pursuit's ball, and so the governor's speed, would shrink to nothing).
                begin = _step_away(planning, start, margin)
                if begin is None:  # no clean way out here: keep the old plan, try at the next scan
                    return False
                lead.append(begin)
            try:
                path = plan_path(planning, begin, self.goal, margin=margin, angle_step_deg=ANGLE_STEP_DEG,
                                 polytope_cache=self._polytopes.setdefault(margin, {}))
            except InputError as error:
                if not str(error).startswith("no path"):
                    raise
                found_none = True
                continue
            return PathPursuit(np.vstack(lead[:-1] + [path]), planning, self.gain)
        return None if found_none else False

    def _planning_world(self, hulls: dict) -> World:
        """The World of the seen hulls {obstacle index: hull} as the planner's polygons."""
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
        for cache in self._polytopes.values():  # hulls that grew since
            for key in [key for key in cache if key not in live]:
                del cache[key]
        # merge=False: two seen hulls of different obstacles seldom make one convex piece, and
        # testing every pair for it was a quarter of a corridor replan.
        return World(obstacles, self.radius, self.world.workspace, dim=2, merge=False)

    def _blocking(self, hulls: dict, start: np.ndarray) -> tuple:
        """The indices of the obstacles whose seen hulls, inflated by rho + NO_PATH_MARGIN, bound
        both the free region that holds ``start`` and the one that holds the goal: what separates
        them (-1: the workspace's walls are among it)."""
        inflation = self.radius + NO_PATH_MARGIN
        indices = list(hulls)
        grown = shapely.buffer(np.array([hulls[i] for i in indices], dtype=object), inflation) if indices \
            else np.zeros(0, dtype=object)
        if self.world.workspace is not None:
            lower, upper = (np.asarray(c, float) for c in self.world.workspace)
            box = shapely.box(*lower, *upper).buffer(-inflation, join_style="mitre")
        else:  # no walls: a box around everything is as good as the plane
            points = np.vstack([start, self.goal] + [np.asarray(g.exterior.coords) for g in grown])
            box = shapely.box(*(points.min(axis=0) - 1.0), *(points.max(axis=0) + 1.0))
        free = box.difference(shapely.union_all(grown)) if len(grown) else box
        parts = list(getattr(free, "geoms", [free]))
        if not parts:
            return ()

        def bounding(point) -> set:
            region = min(parts, key=lambda part: part.distance(shapely.Point(point)))
            near = shapely.distance(region.boundary, grown) <= BLOCKING_TOLERANCE if len(grown) else []
            found = {int(i) for i, hit in zip(indices, near, strict=True) if hit}
            if self.world.workspace is not None and region.boundary.distance(box.exterior) <= BLOCKING_TOLERANCE:
                found.add(-1)
            return found

        around_start, around_goal = bounding(start), bounding(self.goal)
        between = around_start & around_goal
        return tuple(sorted(between or around_start, key=lambda i: (i < 0, i)))

    def _update(self, context, state) -> None:
        plan = context.get_abstract_state(self._index).get_value()
        known = self.known_map_input.Eval(context)
        if known is None or plan.no_path or plan.failure is not None:
            return
        count = known.seen_version
        if count == plan.seen_points:
            return
        y = self.governor_position_input.Eval(context)
        new = replace(plan, seen_points=count)
        if self._blocked(plan, known.seen, y):
            try:
                pursuit = self._pursuit(known.seen, y)
            except PlanningFailure as error:
                state.get_mutable_abstract_state(self._index).set_value(
                    replace(plan, seen_points=count, failure=f"the planner failed at t = {context.get_time():.4g} s "
                            f"from y = {np.round(y, 4).tolist()}: {error}"))
                return
            if pursuit is None:
                new = replace(plan, seen_points=count, no_path=True, blocking=self._blocking(known.seen, y))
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
        limit = min(plan.distance, self.radius + BLOCKED_MARGIN)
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

    def stop_reason(self, context) -> str | None:
        """Why the run must end (no path, naming the obstacles that close the way, or the
        planner's failure), or None while a plan is followed."""
        plan = self.plan(context)
        if plan.failure is not None:
            return plan.failure
        if not plan.no_path:
            return None
        return "no path to the goal: " + describe_blocking(plan.blocking)

    def _calc_reference(self, context, output: BasicVector) -> None:
        plan = self.plan(context)
        if plan.no_path or plan.failure is not None:
            output.SetFromVector(np.zeros(2))
            return
        output.SetFromVector(plan.pursuit.reference(self.governor_position_input.Eval(context)))
