"""A team run's results, measured independently of the certificates.

A robot stepped exactly at the governor period has its state at any time inside a period in
closed form (navigation.exact_samples); a robot integrated between updates (a unicycle) is logged
at CONTINUOUS_SAMPLES per period. The figures use SAMPLES_PER_PERIOD exact positions per period
for every robot when all are exact, else CONTINUOUS_SAMPLES, for all at the same times: the
clearance of each robot to the static world and the least distance between every pair minus
their two radii (at those samples: the certificates cover the times between them).
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from drake_gov.coordination.pairwise import motion_range
from drake_gov.navigation.exact_samples import SAMPLES_PER_PERIOD, exact_arrival, held_references

#: A run with no robot moving this far [m] for DEADLOCK_TIME [s] while some have not arrived
#: is a deadlock; the run stops there (and a robot that has not is "stuck").
DEADLOCK_DISTANCE = 0.01
DEADLOCK_TIME = 10.0
#: Two robots exactly touching (a level rule closes on a pairwise level of 0) have a measured gap
#: of rounding size: positions of about 10 m carry 1e-15 m of it. A gap above -CONTACT_TOLERANCE
#: [m] is touching, not overlap (the guarantee: never closer than rho_i + rho_j).
CONTACT_TOLERANCE = 1e-12
#: Points drawing each robot's motion range in TeamResult.ranges (a playback's dots).
RANGE_POINTS = 16
#: Logged positions per period of a robot integrated between updates (a unicycle; the team's
#: figures then use this many samples per period for every robot).
CONTINUOUS_SAMPLES = 10


@dataclass
class TeamResult:
    """One team run.

    Attributes:
        names: (N,) the agents' names.
        times: (T,) [s], SAMPLES_PER_PERIOD per governor period.
        positions: (T, N, d) [m] exact positions.
        governor: (T, N, d) [m] the references held at those times.
        travel_times: (N,) [s] first time within the goal tolerance, NaN if never.
        min_clearance: (N,) [m] each robot's least clearance to the inflated static obstacles.
        min_gap: (N, N) [m] least distance between robots i and j minus rho_i + rho_j (inf on
            the diagonal); negative means they touched.
        holds: (N,) updates at which the robot proposed a step and none was clear.
        blocked_by: per robot, {name or "world": refusals}: whose range refused its proposals.
        counts: per robot, its coordinator's updates taken whole, halved, held and backed off.
        stop_reason: "arrived", "deadlock" or "t_final".
        stuck: the names of robots that had not arrived and moved less than DEADLOCK_DISTANCE over
            the run's last DEADLOCK_TIME (blocked_by says by whom); at a deadlock, every robot
            that had not arrived.
        wall_time_s: [s] the simulation's wall time; coordination_us: mean [us] of one round.
        range_logs: per robot (prediction, logged times (K,), states (K, n), the y held from each):
            what ``ranges()`` draws the motion ranges from.
    """

    names: list
    times: np.ndarray
    positions: np.ndarray
    governor: np.ndarray
    travel_times: np.ndarray
    min_clearance: np.ndarray
    min_gap: np.ndarray
    holds: np.ndarray
    blocked_by: list
    stop_reason: str
    wall_time_s: float
    coordination_us: float
    sim_time: float
    stuck: list = field(default_factory=list)
    counts: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    range_logs: list = field(default_factory=list, repr=False)

    @property
    def reached(self) -> np.ndarray:
        return np.isfinite(self.travel_times)

    @property
    def collision(self) -> bool:
        """Whether any robot entered an inflated obstacle or came closer to another robot than
        their two radii (by more than CONTACT_TOLERANCE: touching is not a collision)."""
        return bool(np.min(self.min_clearance) < -CONTACT_TOLERANCE or self.touching_pairs > 0)

    @property
    def touching_pairs(self) -> int:
        """How many pairs of robots came closer than their two radii (by more than CONTACT_TOLERANCE)."""
        return int(np.sum(np.triu(self.min_gap, 1) < -CONTACT_TOLERANCE))

    @property
    def makespan(self) -> float:
        """The last robot's travel time [s] (NaN unless every robot arrived)."""
        return float(np.max(self.travel_times)) if self.reached.all() else math.nan

    def ranges(self) -> np.ndarray | None:
        """(T, N, RANGE_POINTS, 2) [m] in 2-D (None in 3-D): points on the boundary of each robot's
        motion range conv(points) + B(radius) (coordination.pairwise.motion_range) from its state
        at the last log at or before each time, towards the y it held from there (the playback's)."""
        if self.positions.shape[2] != 2 or not self.range_logs:
            return None
        drawn = []
        for prediction, logged, states, held in self.range_logs:
            points = _range_outlines(prediction, states, held)
            drawn.append(points[np.clip(np.searchsorted(logged, self.times + 1e-9) - 1, 0, len(points) - 1)])
        return np.stack(drawn, axis=1)

    @property
    def deadlock(self) -> bool:
        return self.stop_reason == "deadlock"

    def rows(self) -> list[dict]:
        """A row per robot (for --json and tables)."""
        return [{"agent": name, "reached": bool(self.reached[i]),
                 "travel_time": None if not self.reached[i] else float(self.travel_times[i]),
                 "min_clearance": float(self.min_clearance[i]),
                 "min_gap_to_robots": float(np.min(self.min_gap[i])), "holds": int(self.holds[i]),
                 "backed_off": int(self.counts[i]["backed_off"]) if self.counts else 0,
                 "blocked_by": self.blocked_by[i]} for i, name in enumerate(self.names)]

    def summary(self) -> dict:
        """The run's figures (JSON-ready)."""
        return {"robots": len(self.names), "stop_reason": self.stop_reason, "collision": self.collision,
                "stuck": list(self.stuck),
                "reached": int(self.reached.sum()), "makespan": None if math.isnan(self.makespan) else self.makespan,
                "sum_of_travel_times": float(np.nansum(self.travel_times)),
                "min_gap": float(np.min(self.min_gap)), "min_clearance": float(np.min(self.min_clearance)),
                "wall_time_s": self.wall_time_s, "coordination_us": self.coordination_us, "sim_time": self.sim_time,
                "agents": self.rows()}

    def save(self, path) -> None:
        """An .npz with ``times`` (T,), ``positions`` (T, N, d), ``governor`` (T, N, d) and ``names``."""
        np.savez_compressed(path, times=self.times, positions=self.positions, governor=self.governor,
                            names=np.array(self.names), travel_times=self.travel_times)


def team_result(team, handles, context, stop_reason: str, wall: float) -> TeamResult:
    """The TeamResult of a finished run (team.simulate_team)."""
    names = [agent.name for agent in team.agents]
    samples = SAMPLES_PER_PERIOD if all(loop is not None for loop in handles.exact_loops) else CONTINUOUS_SAMPLES
    offsets = np.arange(samples) * (team.config.governor_period / samples)
    positions, governor, grids, logs, outlines = [], [], [], [], []  # outlines: TeamResult.range_logs
    for name, loop, safety in zip(names, handles.exact_loops, handles.safeties, strict=True):
        state_log, governor_log, *states_log = (logger.FindLog(context) for logger in handles.loggers[name])
        logged_times = np.asarray(state_log.sample_times())
        data, logged = np.asarray(state_log.data()).T, np.asarray(governor_log.data()).T
        # The y held from each log: the next log's (a log at an update shows the y held before it:
        # held_references), the last one's own.
        after = np.concatenate([held_references(logged), logged[-1:]])
        # An integrated robot's states have their own log (its data: positions).
        outlines.append((safety.prediction, logged_times, np.asarray(states_log[0].data()).T if states_log else data,
                         after))
        if loop is None:  # logged at the samples already: its positions and the held references
            logs.append(None)
            positions.append(data)
            governor.append(np.concatenate([logged[1:], logged[-1:]]))  # a sample shows the y held after it
            grids.append(logged_times)
            continue
        held = held_references(logged)
        logs.append((loop, logged_times, data, logged))
        inner = loop.states_between(data[:-1], held, offsets)  # (K, m, n d): exact inside each period
        positions.append(np.concatenate([inner[:, :, :loop.dim].reshape(-1, loop.dim), data[-1:, :loop.dim]]))
        governor.append(np.concatenate([np.repeat(held, len(offsets), axis=0), held[-1:]]))
        grids.append(np.append((logged_times[:-1, None] + offsets[None, :]).reshape(-1), logged_times[-1]))
    length = min(len(grid) for grid in grids)  # every robot on the same times (j T / samples)
    times = grids[0][:length]
    if any(np.max(np.abs(grid[:length] - times)) > 1e-9 for grid in grids):
        raise RuntimeError("the robots' logs are not on one time grid")  # a bug, not a user's mistake
    positions = np.stack([p[:length] for p in positions], axis=1)
    governor = np.stack([g[:length] for g in governor], axis=1)
    goals = np.array([agent.path[-1] for agent in team.agents])
    tolerance = team.config.goal_tolerance
    near = np.linalg.norm(positions - goals[None], axis=2) <= tolerance  # (T, N)
    travel = np.full(len(names), np.nan)
    for i, log in enumerate(logs):
        if not near[:, i].any():
            continue
        first = float(times[np.argmax(near[:, i])])
        travel[i] = first if log is None else exact_arrival(*log, goals[i], tolerance, first)  # exact: solved
    clearance = np.array([np.min(world.point_clearances(positions[:, i])) for i, world in enumerate(team.worlds)])
    count = len(names)
    gaps = np.full((count, count), np.inf)
    radii = [agent.robot_radius for agent in team.agents]
    for i in range(count):
        for j in range(i + 1, count):
            gaps[i, j] = gaps[j, i] = float(np.min(np.linalg.norm(positions[:, i] - positions[:, j], axis=1))) \
                - radii[i] - radii[j]
    back = np.searchsorted(times, times[-1] - DEADLOCK_TIME)
    moved = np.linalg.norm(positions[-1] - positions[back], axis=1)
    stuck = [name for i, name in enumerate(names)
             if np.isnan(travel[i]) and times[-1] >= DEADLOCK_TIME and moved[i] < DEADLOCK_DISTANCE]
    coordinator = handles.coordinator
    blocked = [dict(Counter(who or "world" for who in refusals)) for refusals in coordinator.blocked_by]
    return TeamResult(names=names, times=times, positions=positions, governor=governor, travel_times=travel,
                      min_clearance=clearance, min_gap=gaps,
                      holds=np.array([c["held"] for c in coordinator.counts]), blocked_by=blocked,
                      stop_reason=stop_reason, wall_time_s=wall, coordination_us=coordinator.mean_round_us,
                      sim_time=context.get_time(), stuck=stuck, counts=[dict(c) for c in coordinator.counts],
                      notes=list(coordinator.warnings), range_logs=outlines)


def _range_outlines(prediction, states: np.ndarray, held: np.ndarray) -> np.ndarray:
    """(K, RANGE_POINTS, 2) the motion range's boundary points at each logged state (K, n) towards
    the y held from there (K, 2)."""
    import shapely  # only for a 2-D team's drawing

    out = np.empty((len(states), RANGE_POINTS, 2))
    for k, (state, y) in enumerate(zip(states, held, strict=True)):
        region = motion_range(prediction, state, y)
        if region.radius > 0.0:
            shape = shapely.buffer(shapely.MultiPoint(region.points).convex_hull, region.radius, quad_segs=8)
        else:
            shape = shapely.MultiPoint(region.points).convex_hull
        if shape.geom_type == "Polygon":
            out[k] = _spread(shapely.get_coordinates(shape.exterior)[:-1])  # (a ring repeats its first point)
        else:  # a segment or a point: the hull of fewer than three distinct points
            out[k] = _spread(shapely.get_coordinates(shape))
    return out


def _spread(polygon: np.ndarray) -> np.ndarray:
    """RANGE_POINTS points on a closed polygon's boundary (k, 2): its vertices (evenly chosen where it
    has more), the rest spread along its edges in proportion to their lengths."""
    count = len(polygon)
    if count >= RANGE_POINTS:
        return polygon[np.linspace(0, count, RANGE_POINTS, endpoint=False).astype(int)]
    ends = np.roll(polygon, -1, axis=0)
    lengths = np.linalg.norm(ends - polygon, axis=1)
    if lengths.sum() <= 0.0:
        return np.repeat(polygon[:1], RANGE_POINTS, axis=0)
    share = (RANGE_POINTS - count) * lengths / lengths.sum()
    extra = np.floor(share).astype(int)
    extra[np.argsort(extra - share)[:RANGE_POINTS - count - extra.sum()]] += 1  # the largest remainders
    points = [a + (b - a) * (np.arange(m + 1) / (m + 1))[:, None] for a, b, m in zip(polygon, ends, extra, strict=True)]
    return np.vstack(points)
