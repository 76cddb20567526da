"""The sliced safety level: a held reference checked against obstacles that move (issue 34).

With the governor position y held from t_0 at state X, the robot's future is bounded slice by
slice (drake_gov.futures): split the horizon T into K slices [s_k, s_(k+1)], s_k = k T / K; a
future gives sets R_k(X, y) holding the robot's position at every t >= t_0 + s_k (an
integrator chain: R_k = M(X(t_0 + s_k), y), its state there known in closed form; a unicycle:
the smaller of M(X, y) and a ball about y whose radius bounds its distance to y from s_k on).
Then

    sigma_T(X, y, t_0) = min( clearance_static(M(X, y)),  min_k min_j dist(R_k, C_jk) - rho ),

C_jk a cover of moving obstacle j over [t_0 + s_k, t_0 + s_(k+1)] (geometry.moving).

**Claim.** If sigma_T >= 0, the robot (a disk or ball of radius rho about x) touches neither
a static obstacle at any time after t_0 nor a moving one on [t_0, t_0 + T], while y is held.
*Proof.* Static: the motion from X towards the fixed y lies in M(X, y) (the defining property of
a motion range prediction), whose clearance is >= 0. Moving, slice k: on the slice the robot's
position lies in R_k; the obstacle lies in C_jk; the two sets are at least rho apart, so the
robot's disk does not meet the obstacle. The slices cover [t_0, t_0 + T]. (Beyond t_0 + T
nothing is claimed: a moving obstacle may drive into a robot that has stopped.)

**Passive safety beyond the horizon.** Nothing can promise more against obstacles that may
drive into a robot that has stopped; what can be promised is that it has stopped. A future
bounds the robot's speed at every t >= t_0 + T with y held (``speed_bound``: a chain's from the
Lyapunov function of its closed loop, a unicycle's from its distance bound; futures proves
both). A reference is certified only when this bound is at most the rest speed epsilon as well
(``rest_speed``; otherwise ``clearance`` is negative: not certified). **Theorem.** While the
governor holds a reference certified at t_c: (i) no contact on [t_c, t_c + T]; (ii) after
t_c + T the robot moves no faster than epsilon, so any contact then is an obstacle striking a
robot that has all but stopped. y changes only to a newly certified reference.

**Robust** (an integrator chain, robust.margins: an input disturbance ||w|| <= wbar and a state
error ||Xhat - X|| <= delta, and latency below; a forward-controlled unicycle's ball prediction with a
state error and a wheel slip: futures.UnicycleFuture bounds the true robot from Xhat, r = delta). The governor
checks from Xhat. For the chain, the true position from t_0 on is the nominal one from Xhat plus
at most r = wbar gamma + beta delta (robust.margins), so it lies in R_k(Xhat, y) + B(r) on slice
k and in M(Xhat, y) + B(r) for ever: the static clearance and every slice's distance are taken
with rho + r. Its speed for t >= T is at most the nominal speed from the true X plus the
disturbance's: ||x'_nom(t; X)|| <= gamma_s (||L^T e^{A T}(Xhat - E y)|| + ||L^T e^{A T}||_2 delta)
(the triangle inequality in the P-norm bound above), and the disturbance's part of x' is at most
gamma_v wbar (robust.margins.velocity_disturbance_gain); the rest-speed condition is checked on
their sum (``speed_margin``: futures.ChainFuture.robust_speed_margin). So (i) and (ii) hold for
the true robot. A persistent disturbance keeps it moving at up to gamma_v wbar: above epsilon no
reference is certified (the governor holds, safely).

**Latency** (an integrator chain; robust.margins, Latency: the state reaches the governor tau_1
late, the reference reaches the controller tau_2 late, tau_1 + tau_2 <= the period). At t_k the
governor predicts Xtilde = E y_k + e^{A (tau_1 + tau_2)}(Xhat(t_k - tau_1) - E y_k), the nominal
state at t_0 = t_k + tau_2, when a reference chosen now takes effect, and checks sigma_T(Xtilde,
y', t_0) with the moving obstacles known as of t_k - tau_1 (a speed bound's cover grows from the
shape seen then: ``covers(t_a, t_b, now)`` with now = t_k - tau_1; a known path's is the same).
*Proof.* After t_0 the controller follows y' from the true state X(t_0); the nominal motion from
Xhat(t_k - tau_1) with y_k until t_0 and y' after is the nominal motion from Xtilde with y' (the
closed loop is linear), and the true position differs from it by the state error's e^{A (t -
t_k + tau_1)} term and one disturbance convolution from t_k - tau_1, at most r = wbar gamma + beta
delta together (robust.margins: both bounds hold at every time after the measurement). So slice k
of [t_0, t_0 + T] holds the true robot in R_k(Xtilde, y') + B(r), and the speed bound after t_0 + T
keeps its margin (the error's term C A e^{A (t + tau)} z has P-norm at most its value at t, which
is non-increasing: the same gamma ||L^T e^{A T}||_2 delta bounds it). On [t_k, t_0] the robot
still follows y_k, which its own certificate (from t_(k-1) + tau_2) or, past that certificate's
horizon, its rest speed covers, as without latency.

Each R_k is (points, radius), conv(points) + B(radius) (futures.range_points,
futures.unicycle_range_points): exact for the Vandermonde simplex, the Lyapunov ball and the
headway triangle, a superset elsewhere (the safe side). Every distance is exact or a certified
lower bound (geometry.moving.range_distance); an uncertified one makes sigma_T None (unsafe: the
caller holds), never a guess.
"""

from __future__ import annotations

import math

import numpy as np

from drake_gov._validation import InputError, check_positive_float, check_positive_int
from drake_gov.geometry.moving import range_distance
from drake_gov.safety import SafetyAssessment

#: The shortest evasion step, in robot radii (MovingSafetyAssessment.evasions): a step at the
#: goal, where the reference is 0, still moves a robot out of a person's way.
EVASION_STEP = 0.5
#: The evasions' ring in the plane (MovingSafetyAssessment.evasions): its directions, and its
#: radii in clearing widths (the robot's radius plus the widest obstacle's half-width): from a
#: quarter, which a speed-limited robot can still certify, to two, which clears an obstacle.
RING_RADII = np.array([0.25, 0.5, 1.0, 2.0])
_RING = np.column_stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)])
#: epsilon [m/s]: the speed a certified robot is below from its certificate's horizon on (the
#: same as navigation.moving_figures.REST_SPEED, which reports contacts slower than it apart).
DEFAULT_REST_SPEED = 0.05


def robust_margins(robot, future, bounds) -> tuple[object, float, float]:
    """(the future for the true robot, r [m], the speed margin [m/s]) of a robust run among moving
    obstacles (the module docstring, Robust): the future itself and (0, 0) without bounds; an
    InputError where they are not proved for this robot."""
    if bounds is None or not bounds.active:
        return future, 0.0, 0.0
    if bounds.sensing > 0.0:
        raise InputError("robust sensor noise among moving obstacles is not proved yet: keep disturbance, "
                         "state_error, latency and slip only")
    if bounds.delay > 0.0 and getattr(future, "loop", None) is None:
        raise InputError(f"robust latency among moving obstacles is proved for integrator chains (their state "
                         f"predicted across the delay in closed form), not {robot!r}")
    margin = robot.robust_margin(bounds) if callable(getattr(robot, "robust_margin", None)) else None
    robust = getattr(future, "robust", None)
    if margin is None or not callable(robust):
        raise InputError(f"robust bounds among moving obstacles are proved for integrator chains and a "
                         f"unicycle's ball prediction with a state error or a slip, not {robot!r}")
    future, speed = robust(bounds.disturbance, bounds.state_error, bounds.slip)
    return future, float(margin), float(speed)


def moving_future(robot, horizon: float, slices: int):
    """The robot's future for this horizon [s] and slice count (``robot.moving_future``), or an
    InputError naming the robot where it gives none."""
    hook = getattr(robot, "moving_future", None)
    future = hook(horizon, slices) if callable(hook) else None
    if future is None:
        raise InputError(f"moving obstacles need a robot whose future with y held is bounded (an integrator "
                         f"chain, a unicycle, the quadrotor: drake_gov.futures); {robot!r} gives none (moving_future)")
    return future


class SlicedSafety:
    """sigma_T of a robot among static and moving obstacles (the module docstring).

    Args:
        robot: a Robot whose ``moving_future(horizon, slices)`` bounds its future with y held
            (futures: an IntegratorChain, a Unicycle, a Quadrotor).
        world: the static World (or WorldLike).
        obstacles: moving obstacles, each with ``covers(t_a, t_b, now) -> [Cover]`` (geometry.moving:
            a MovingObstacle, a KnownPath, a SpeedBound).
        horizon: T > 0 [s].
        slices: K >= 1.
        rest_speed: epsilon > 0 [m/s], the speed the robot must be below from the horizon on
            (None: no such condition, (ii) of the theorem not claimed).
        bounds: a robust.RobustBounds (an input disturbance, a state error) the certificate keeps
            for the true robot (the module docstring, Robust), or None for an exact model.
    """

    def __init__(self, robot, world, obstacles, horizon: float, slices: int = 10,
                 rest_speed: float | None = DEFAULT_REST_SPEED, bounds=None):
        self.robot = robot
        self.world = world
        self.obstacles = list(obstacles)
        for index, obstacle in enumerate(self.obstacles):
            if not callable(getattr(obstacle, "covers", None)):
                raise InputError(f"moving obstacle {index} has no covers(t_a, t_b) (geometry.moving)")
            if getattr(obstacle, "dim", world.dim) != world.dim:
                raise InputError(f"moving obstacle {index} is {obstacle.dim}-D in a {world.dim}-D world")
        self.horizon = check_positive_float(horizon, "horizon")
        self.slices = check_positive_int(slices, "slices")
        self.future = moving_future(robot, self.horizon, self.slices)
        self.loop = getattr(self.future, "loop", None)  # a chain's exact loop (its states between, for tests)
        self.starts = self.future.starts
        self.rest_speed = None if rest_speed is None else check_positive_float(rest_speed, "rest_speed")
        #: r [m], how far the true robot may be from the ranges predicted from its estimate, and the
        #: speed [m/s] by which it may exceed their speed bound (both 0 for an exact model).
        self.future, self.margin, self.speed_margin = robust_margins(robot, self.future, bounds)
        #: tau_2 and tau_1 [s] of a run with latency (the docstring, Latency): a check at t_k starts
        #: its slices at t_k + tau_2 and knows the moving obstacles as of t_k - tau_1.
        self.ahead, self.behind = (0.0, 0.0) if bounds is None else (float(bounds.latency[1]),
                                                                      float(bounds.latency[0]))
        self._cached_at, self._boxes, self._slices = None, [], []  # _horizon_boxes' last time and covers

    def speed_bound(self, state: np.ndarray, y: np.ndarray) -> float:
        """A bound [m/s] of the robot's speed from the horizon on, y held (the docstring)."""
        return self.future.speed_bound(state, y) + self.speed_margin

    def clearance(self, state: np.ndarray, y: np.ndarray, t0: float, stop_below: float | None = None) -> float | None:
        """sigma_T before the max with 0 [m] (negative: unsafe), or None when a distance could not
        be certified (unsafe). state (n*d,), y (d,), t0 [s] the update's time (with latency: state
        is the one predicted for t0 + tau_2, where the slices start). ``stop_below``: return the
        first value found below it (a check that needs only to know it fails: the governor, with
        0) instead of the least."""
        prediction = self.robot.prediction
        if self.rest_speed is not None:
            excess = self.speed_bound(state, y) - self.rest_speed
            if excess > 0.0:
                return -excess  # not at rest by the horizon's end: not certified
        best = float(prediction.set_clearance(self.world, state, y)) - self.margin
        if not self.obstacles or math.isnan(best):
            return None if math.isnan(best) else best
        rho = self.world.robot_radius + self.margin  # the true robot's disk about a point r from the ranges
        ranges = self.future.ranges(state, y)
        # Boxes first (a cull, exact: a pair whose boxes are farther apart than the least value
        # found so far, plus rho, cannot lower it): the ranges' boxes, and each obstacle's box over
        # the whole horizon; an obstacle whose horizon box is that far from every range is skipped.
        boxes = np.array([[p.min(axis=0) - r, p.max(axis=0) + r] for p, r in ranges])  # (K, 2, d)
        reach = np.array([boxes[:, 0].min(axis=0), boxes[:, 1].max(axis=0)])
        horizon = self._horizon_boxes(t0)
        far = _box_gaps(np.broadcast_to(reach, horizon.shape), horizon) - rho  # (J,): every obstacle at once
        for j in range(len(self.obstacles)):
            if far[j] >= best:
                continue
            slices, slice_boxes = self._slice_covers(j, t0)
            lower = _box_gaps(boxes, slice_boxes) - rho  # (K,): every slice's pairs at once
            for k, (points, radius) in enumerate(ranges):
                if lower[k] >= best:
                    continue
                for cover in slices[k]:
                    if len(slices[k]) > 1 and _box_gap(boxes[k], cover.box) - rho >= best:
                        continue
                    gap = range_distance(points, radius, cover)
                    if math.isnan(gap):
                        return None
                    best = min(best, gap - rho)
                    if stop_below is not None and best < stop_below:
                        return best
        return best

    def _horizon_boxes(self, t0: float) -> np.ndarray:
        """(J, 2, d) each obstacle's box over [t0, t0 + T] from what is known at t0. This and the slices'
        covers are the same for every reference checked at one update (the step, its halvings,
        the held one, the evasions): kept for the last t0, the slices' only for the obstacles
        a check reaches past the boxes."""
        if self._cached_at != t0:
            self._cached_at = t0
            start, now = t0 + self.ahead, t0 - self.behind
            self._boxes = np.array([_cover_box(o.covers(start, start + self.horizon, now)) for o in self.obstacles])
            self._slices = [None] * len(self.obstacles)
        return self._boxes

    def _slice_covers(self, j: int, t0: float) -> tuple[list, np.ndarray]:
        """Obstacle j's covers per slice, [[Cover]] (K lists), and each slice's box (K, 2, d),
        at t0 (after _horizon_boxes(t0))."""
        if self._slices[j] is None:
            obstacle = self.obstacles[j]
            start, now = t0 + self.ahead, t0 - self.behind
            covers = [obstacle.covers(start + self.starts[k], start + self.horizon * (k + 1) / self.slices, now)
                      for k in range(self.slices)]
            self._slices[j] = (covers, np.array([_cover_box(c) for c in covers]))
        return self._slices[j]


def _cover_box(covers) -> np.ndarray:
    """(2, d) [lower, upper] of a union of covers."""
    if len(covers) == 1:
        return covers[0].box
    return np.array([np.min([c.box[0] for c in covers], axis=0), np.max([c.box[1] for c in covers], axis=0)])


def _box_gaps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """_box_gap of each pair of boxes a[k], b[k] ((K, 2, d) each): (K,)."""
    gaps = np.maximum(0.0, np.maximum(a[:, 0] - b[:, 1], b[:, 0] - a[:, 1]))
    return np.sqrt(np.einsum("kd,kd->k", gaps, gaps))


def _box_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The distance between boxes a and b ((2, d) each), 0 where they meet: a lower bound of the
    distance between any sets inside them."""
    gaps = np.maximum(0.0, np.maximum(a[0] - b[1], b[0] - a[1]))
    return float(np.sqrt(gaps @ gaps))


class MovingSafetyAssessment(SafetyAssessment):
    """The safety assessment of a run among moving obstacles: ``clearance_at(state, y, t)`` is
    sigma_T (SlicedSafety) for the sampled-data governor's checks; a failed distance gives None
    (unsafe: the governor holds) and a warning once. Ports as SafetyAssessment's (its
    ``safety_level`` output is the static sigma, for drawing).

    Args:
        robot: an IntegratorChain or a Unicycle (SlicedSafety's robot).
        world: the static World.
        obstacles: MovingObstacles.
        horizon, slices: T [s] and K.
        bounds: a robust.RobustBounds, or None (SlicedSafety).
    """

    def __init__(self, robot, world, obstacles, horizon: float, slices: int,
                 rest_speed: float | None = DEFAULT_REST_SPEED, evasion: bool = True, bounds=None):
        self.sliced = SlicedSafety(robot, world, obstacles, horizon, slices, rest_speed, bounds)
        super().__init__(world, robot.prediction, robot.state_size, margin=self.sliced.margin)
        self.robot = robot
        #: The robot's radius plus the widest moving obstacle's [m]: how far a step aside clears one.
        self._clearing = world.robot_radius + max(
            (0.5 * float(np.ptp(o.shape_at(0.0), axis=0).max()) for o in obstacles), default=0.0)
        if not evasion:
            self.evasions = None  # the governor then only holds

    def evasions(self, state: np.ndarray, y: np.ndarray, direction: np.ndarray | None, scale: float,
                 t: float) -> list:
        """References to try when the held y has no certificate at time t (the governor checks
        each): the robot's own position (it stops soonest), one and two steps back against the
        reference ``direction`` (a unit vector, or None), and a step away from the nearest
        obstacle as seen now; steps of ``scale`` [m], at least EVASION_STEP robot radii."""
        step = max(scale, EVASION_STEP * self.world.robot_radius)
        x = np.asarray(state[:self.dim], float)  # a chain's and a unicycle's state is position first
        candidates = [x.copy()]
        if direction is not None:
            candidates += [y - step * direction, y - 2.0 * step * direction]
        if self.sliced.obstacles:
            centres = [o.shape_at(t).mean(axis=0) for o in self.sliced.obstacles]
            nearest = min(centres, key=lambda c: float(np.linalg.norm(c - y)))
            away = y - nearest
            if float(away @ away) > 0.0:
                candidates.append(y + step * away / float(np.linalg.norm(away)))
        if self.dim == 2:  # a ring about x, a quarter to two clearing widths out: a way out from the side
            for radius in RING_RADII * self._clearing:
                candidates += [x + radius * d for d in _RING]
        return candidates

    def clearance_at(self, state: np.ndarray, y: np.ndarray, t: float) -> float | None:
        """sigma_T at time t [s] (negative: not certified, not necessarily the least value), or
        None (unsafe, said once)."""
        return self._guarded(state, y, self._sliced, t, "the governor holds")

    def _sliced(self, state: np.ndarray, y: np.ndarray, t: float) -> float | None:
        value = self.sliced.clearance(state, y, t, stop_below=0.0)  # a failed check needs no least value
        if value is None:
            self.warn("uncertified", "a distance to a moving obstacle could not be certified; the governor holds")
        return value
