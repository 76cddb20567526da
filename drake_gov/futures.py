"""The frozen-governor futures: where a robot can be on each slice of a horizon with y held, and
how fast it can still move after it (what the sliced safety level checks against moving
obstacles: sliced_safety).

A future for horizon T and K slices [s_k, s_(k+1)], s_k = k T / K, gives ``ranges(X, y)``, one
set per slice as (points (m, d), radius [m]), conv(points) + B(radius), holding the robot's
position at every t in [t_0 + s_k, infinity) when y is held from t_0 at state X, and
``speed_bound(X, y)``, a bound of its speed at every t >= t_0 + T.

**Integrator chains** (``ChainFuture``; also the quadrotor, a fourth-order chain by feedback
linearization while its limits hold, robots.quadrotor): X(t_0 + s) = E y + e^{A s}(X - E y) exactly
(robots.exact_chain), and from t_0 + s_k on the robot moves from X(t_0 + s_k) towards the same
y, so slice k's set is the motion range M(X(t_0 + s_k), y) (``range_points``). Speed: P solving
A^T P + P A = -I makes ||e^{A t} v||_P non-increasing, so for t >= T, x'(t) = C A e^{A t}(X - E y)
has ||x'(t)|| <= gamma ||e^{A T}(X - E y)||_P, gamma = ||C A L^{-T}||_2 (P = L L^T).

**Unicycles** (``UnicycleFuture``), with no closed form of the path: only bounds in closed form.
Let g = y, d = ||g - x||, phi the angle from the heading to g, s(t) in (0, 1] the common scale of
the speed limits (robots.unicycle_kinematics.limit_speeds: 1 without limits) and tau(t) = the
integral of s, the path time. Each slice's set is the smaller (by area) of two sets that both hold
the robot from s_k on: the motion range M(X, y) (the prediction's defining property, for all
t >= t_0) and the ball B(g, D_k), D_k a bound of d(t) for t >= t_0 + s_k:

- *Forward control* (v = s k_v max(0, d cos phi), omega = s k_omega phi). d' = -v cos phi <= 0,
  and phi' = v sin phi / d - omega (the bearing to g turns at v sin phi / d), so d|phi|/dt =
  s (k_v sin(2|phi|) / 2 [cos phi > 0] - k_omega |phi|) <= -s lam |phi|, lam = k_omega - k_v, and
  with lam > 0, |phi| <= Phi(tau) = |phi_0| e^{-lam tau}. While Phi < pi / 2, cos phi >= cos Phi > 0
  and d' = -s k_v d cos^2 phi, so d <= D(tau) = d_0 exp(-k_v I(tau)), I(tau) the integral over
  [0, tau] of cos^2(min(pi / 2, Phi)): in closed form with u = Phi, from u* = min(|phi_0|, pi / 2)
  (reached at tau* = ln(|phi_0| / u*) / lam) to u_tau = Phi(tau), I = (ln(u* / u_tau) + Ci(2 u*) -
  Ci(2 u_tau)) / (2 lam) (Ci the cosine integral; I = tau where phi_0 = 0). The speed |v| <= k_v d.
- *Adaptive headway control*: the headway point h = x + epsilon d t(theta) obeys h' = -s k_r (h - g)
  exactly (h' = v (1 - epsilon cos phi) t + epsilon d omega n = s k_r d ((cos phi - epsilon) t +
  sin phi n) = -s k_r (h - g)), so ||h - g|| = H_0 e^{-k_r tau}; d <= ||h - g|| / (1 - epsilon) (the
  triangle inequality) and |v| <= s k_r d (|cos phi - epsilon| <= 1 - epsilon cos phi).

In both, every bound is non-increasing in tau, and s >= s_min on [t_0, infinity): s = min(1,
v_max / |v_nominal|, omega_max / |omega_nominal|) with |v_nominal| <= k d_max (k_v, or k_r) and
|omega_nominal| <= k_omega |phi_0| (forward) or k_r / epsilon (headway), d_max = d_0 (forward) or
H_0 / (1 - epsilon) (headway). So tau(t) >= s_min t, D_k = the bound at tau = s_min s_k, and the
speed bound is min(v_max, k D(s_min T)).

*Robust* (forward control, a state error ||Xhat - X|| <= delta, ``robust``): the true d_0 is at most
d_hat + delta and the true |phi_0| at most pi; D and the speed bound grow with d_0 and |phi_0| (I
falls as |phi_0| grows, s_min too), so the bounds at (d_hat + delta, pi) hold for the true robot; the
motion range's ball B(g, d_hat) grown by delta holds the true one (robots.unicycle.robust_margin).
*Wheel slip* (forward control, the ball prediction, ``robust(..., slip)``): the wheels realise v (1 +
eta_v) and omega (1 + eta_omega), |eta| <= eta_bar < 1. Then d' = -(1 + eta_v) s k_v d cos^2 phi <=
-(1 - eta_bar) s k_v d cos^2 phi while cos phi > 0 (d' = 0 otherwise), and d|phi|/dt <= s ((1 + eta_bar)
k_v sin(2|phi|) / 2 - (1 - eta_bar) k_omega |phi|) <= -s lam' |phi| with lam' = (1 - eta_bar) k_omega -
(1 + eta_bar) k_v, which must be > 0 (where v = 0 the bound holds a fortiori). So D and I as above with
k_v (1 - eta_bar) and lam' in place of k_v and lam; s_min is the nominal commands' (d and |phi| still
shrink); the speed is at most (1 + eta_bar) min(v_max, k_v D). The ball M(X, y) holds the slipping
robot for ever (robust.margins, Unicycles: wheel slip).
The closed form is evaluated in floating point and I is
taken ROUNDING smaller (the safe side). Forward control needs k_omega > k_v here (without it |phi|
need not shrink and nothing bounds the speed after the horizon).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import scipy.linalg
import scipy.special

from drake_gov._validation import InputError
from drake_gov.robots.exact_chain import exact_chain_loop
from drake_gov.robots.limits import LimitedPrediction
from drake_gov.robots.unicycle_kinematics import goal_geometry

#: Unicycle predictions whose set is the ball B(g, radius(state, y)) about the goal g = y.
BALL_PREDICTIONS = ("ball", "headway_circular")
#: Unicycle predictions whose set lies in the capsule conv{x, g} + B(d |sin phi|) and in B(g, d).
ICECREAM_PREDICTIONS = ("icecream", "truncated_icecream")
#: The ice cream's range is the capsule below this r / d (where the capsule's area is the ball's).
CAPSULE_RATIO = (math.sqrt(1.0 + math.pi ** 2) - 1.0) / math.pi
#: Every unicycle prediction a range is given for.
UNICYCLE_PREDICTIONS = BALL_PREDICTIONS + ICECREAM_PREDICTIONS + ("bounded_cone", "headway_triangular")
#: The relative amount the closed-form integral I is lowered by (its floating-point rounding is
#: some 1e-15 relative: this is the safe side by far).
ROUNDING = 1e-9
#: Units in the last place allowed for the closed form's sum of three terms (scipy's Ci is
#: accurate to a few; ten is the safe side).
ROUNDING_ULPS = 10.0


def set_of(prediction):
    """The prediction whose set is the motion range: a LimitedPrediction's base (its limits are a
    margin in the static clearance, robots.limits: the set itself is the base's)."""
    return prediction.base if isinstance(prediction, LimitedPrediction) else prediction


def range_points(prediction, state: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """(points (m, d), radius [m]) with M(X, y) inside conv(points) + B(radius), for the chain
    predictions: the Vandermonde simplex exactly (its n + 1 vertices), the Lyapunov ball exactly,
    a general Lyapunov ellipsoid by its enclosing ball about y (a superset: the safe side, larger
    by at most the ratio of its longest to its shortest axis)."""
    name = getattr(prediction, "name", None)
    if name == "vandermonde" and hasattr(prediction, "_vertices"):
        return prediction._vertices(state, y), 0.0
    if name == "lyapunov" and hasattr(prediction, "_level"):
        level = prediction._level(state, y)
        if prediction.is_ball:
            return y[None, :].copy(), level * math.sqrt(float(prediction.shape[0, 0]))
        return y[None, :].copy(), level * prediction._max_axis  # the enclosing ball: the safe side
    raise InputError(f"moving obstacles need a vandermonde or lyapunov chain prediction, got {name!r}")


def unicycle_range_points(prediction, state: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """(points, radius) holding a unicycle prediction's set (x its position, g = y, d = ||g - x||,
    phi the angle from its heading to g): ``ball``, ``headway_circular``: their ball about g;
    ``headway_triangular``: its triangle conv{x, h, g} (its ball where it falls back); ``icecream``,
    ``truncated_icecream`` (the latter's set lies in the former's): the ice cream conv({x} U B(g, r)),
    r = d |sin phi|, lies in the capsule conv{x, g} + B(r) and in B(g, d) (the sets nest,
    robots/unicycle_predictions.py): the capsule where its area 2 d r + pi r^2 is below the ball's
    (r / d below CAPSULE_RATIO), else the ball; ``bounded_cone``: its set lies in B(g, d)."""
    prediction = set_of(prediction)
    name = getattr(prediction, "name", None)
    state, y = np.asarray(state, float), np.asarray(y, float)
    if name in BALL_PREDICTIONS:
        return y[None, :].copy(), float(prediction.radius(state, y))
    d, phi = goal_geometry(state, y)
    if name == "headway_triangular":
        triangle = prediction.shape(state, y)
        if triangle is None:  # its circular fallback
            return y[None, :].copy(), float(prediction.fallback.radius(state, y))
        return np.asarray(triangle, float), 0.0
    if name in ICECREAM_PREDICTIONS and d > 0.0 and abs(phi) < 0.5 * math.pi:
        r = d * abs(math.sin(phi))
        if r < CAPSULE_RATIO * d:
            return np.array([state[:2], y]), r
    if name in ICECREAM_PREDICTIONS or name == "bounded_cone":
        return y[None, :].copy(), d
    raise InputError(f"no range is known for the unicycle prediction {name!r} (one of {UNICYCLE_PREDICTIONS})")


def _area(points: np.ndarray, radius: float) -> float:
    """The area [m^2] of conv(points) + B(radius) for up to three planar points (Steiner's formula:
    the hull's area, its perimeter times the radius, pi radius^2)."""
    area, perimeter = 0.0, 0.0
    if len(points) == 2:  # a segment: its perimeter is both its sides
        perimeter = 2.0 * float(np.linalg.norm(points[1] - points[0]))
    elif len(points) == 3:
        perimeter = float(np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1).sum())
        (ax, ay), (bx, by) = points[1] - points[0], points[2] - points[0]
        area = 0.5 * abs(float(ax * by - ay * bx))
    return area + perimeter * radius + math.pi * radius * radius


class ChainFuture:
    """An integrator chain's future with y held (the module docstring): an IntegratorChain's, or a
    robot whose closed loop is one, like the feedback-linearized quadrotor (robots.quadrotor) while
    its limits hold.

    Args:
        robot: a Robot with ``gains`` (the PhD gains), ``dim`` and ``prediction`` (a chain's, or a
            LimitedPrediction of one: its limits are the static clearance's, its set the base's).
        horizon: T > 0 [s]; slices: K >= 1.
    """

    def __init__(self, robot, horizon: float, slices: int):
        self.prediction = set_of(robot.prediction)
        # e^{A s} at the slices' starts, once (the same loop whether the plant is stepped or integrated).
        self.loop = exact_chain_loop(tuple(np.asarray(robot.gains, float).tolist()), robot.dim, float(horizon))
        self.starts = np.arange(slices) * (horizon / slices)
        closed = self.loop.closed_loop
        lyapunov = scipy.linalg.solve_continuous_lyapunov(closed.T, -np.eye(closed.shape[0]))
        factor = np.linalg.cholesky(0.5 * (lyapunov + lyapunov.T))  # P = L L^T
        #: gamma: ||x'(t)|| <= gamma ||L^T e^{A T}(X - E y)|| for every t >= T.
        self.speed_gain = float(np.linalg.norm(self.loop.embedding.T @ closed @ np.linalg.inv(factor.T), 2))
        self._end = factor.T @ self.loop.step_matrix  # L^T e^{A T}
        self.gains = np.asarray(robot.gains, float)

    def robust(self, disturbance: float, state_error: float, slip: float = 0.0):
        """(this future, its robust_speed_margin): a chain's sets hold from the estimate, grown by
        the margin (sliced_safety, Robust); ``slip`` is a wheeled robot's (a chain's margin refuses it)."""
        return self, self.robust_speed_margin(disturbance, state_error)

    def robust_speed_margin(self, disturbance: float, state_error: float) -> float:
        """[m/s] added to ``speed_bound(Xhat, y)`` to bound the true robot's speed from the horizon on
        when its state is Xhat within ``state_error`` (delta) and an input disturbance is within
        ``disturbance`` (wbar): gamma ||L^T e^{A T}||_2 delta + gamma_v wbar (sliced_safety's proof)."""
        from drake_gov.robust.margins import chain_velocity_gain  # the robust quadratures: only for robust runs

        return (self.speed_gain * float(np.linalg.norm(self._end, 2)) * state_error
                + chain_velocity_gain(self.gains) * disturbance)

    def ranges(self, state: np.ndarray, y: np.ndarray) -> list[tuple[np.ndarray, float]]:
        """Slice k's (points, radius): M(X(t_0 + s_k), y)."""
        futures = self.loop.states_between(state[None, :], y[None, :], self.starts)[0]
        return [range_points(self.prediction, future, y) for future in futures]

    def speed_bound(self, state: np.ndarray, y: np.ndarray) -> float:
        """A bound [m/s] of the robot's speed from the horizon on, y held."""
        return self.speed_gain * float(np.linalg.norm(self._end @ (state - self.loop.embedding @ y)))


#: The least heading rate lam' a slipping unicycle's future accepts, relative to k_omega: a rate
#: that is 0 but for rounding would give bounds that barely decay (sound, but holding for ever).
SLIP_RATE_FLOOR = 1e-9


class UnicycleFuture:
    """A unicycle's future with y held, bounded in closed form (the module docstring).

    Args:
        robot: a drake_gov.robots.Unicycle (its controller, gains, limits and prediction).
        horizon: T > 0 [s]; slices: K >= 1.
    """

    def __init__(self, robot, horizon: float, slices: int):
        self.prediction = robot.prediction
        unicycle_range_points(self.prediction, np.zeros(3), np.ones(2))  # refuses an unknown prediction
        self.forward = robot.controller == "forward"
        gains = robot.gains
        self.k_v, self.k_omega, self.k_r, self.epsilon = gains["k_v"], gains["k_omega"], gains["k_r"], gains["epsilon"]
        self.max_speed, self.max_turn_rate = robot.limits["max_speed"], robot.limits["max_turn_rate"]
        if self.forward and not self.k_omega > self.k_v:
            raise InputError(f"a forward-controlled unicycle among moving obstacles needs k_omega > k_v (its "
                             f"heading error then shrinks, which bounds its speed after the horizon), got k_omega "
                             f"{self.k_omega:g}, k_v {self.k_v:g}")
        self.horizon = float(horizon)
        self.starts = np.arange(slices) * (self.horizon / slices)
        #: delta [m]: a state error the bounds allow for (``robust``), 0 for the exact state.
        self.state_error = 0.0
        #: eta in [0, 1): the wheels' slip the bounds allow for (``robust``), 0 for exact wheels.
        self.slip = 0.0

    def robust(self, disturbance: float, state_error: float, slip: float = 0.0):
        """(a future for the true robot from its estimate, speed margin 0): forward control, a
        state error delta and a wheel slip eta (the module docstring, Robust); an InputError
        otherwise."""
        if disturbance > 0.0 or not self.forward:
            raise InputError("robust bounds among moving obstacles: a unicycle's are proved for a state error "
                             "and a slip under forward control only (no input disturbance)")
        if slip > 0.0 and not (1.0 - slip) * self.k_omega - (1.0 + slip) * self.k_v > SLIP_RATE_FLOOR * self.k_omega:
            raise InputError(f"robust slip {slip:g} among moving obstacles needs (1 - slip) k_omega > (1 + slip) k_v "
                             f"(the heading error then still shrinks), got k_omega {self.k_omega:g}, k_v {self.k_v:g}")
        future = copy.copy(self)
        future.state_error, future.slip = float(state_error), float(slip)
        return future, 0.0

    def _scale(self, reach: float, turn: float) -> float:
        """s_min from the largest nominal speed ``reach`` [m/s] and turn rate ``turn`` [rad/s]."""
        scale = 1.0
        if self.max_speed is not None and reach > self.max_speed:
            scale = self.max_speed / reach
        if self.max_turn_rate is not None and turn > self.max_turn_rate:
            scale = min(scale, self.max_turn_rate / turn)
        return scale

    def _bounds(self, state: np.ndarray, y: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, float]:
        """(bounds (len(times),) of d(t) for t >= t_0 + times, the speed gain k) (the docstring)."""
        d, phi = goal_geometry(state, y)
        if self.state_error > 0.0:  # the true robot's: d_0 <= d_hat + delta, |phi_0| <= pi
            d, phi = d + self.state_error, math.pi
        if self.forward:
            scale = self._scale(self.k_v * d, self.k_omega * abs(phi))
            slower, faster = 1.0 - self.slip, 1.0 + self.slip  # the wheels' least and greatest factors
            rate = slower * self.k_omega - faster * self.k_v
            return d * np.exp(-slower * self.k_v * forward_integral(abs(phi), rate, scale * times)), faster * self.k_v
        heading = np.array([math.cos(state[2]), math.sin(state[2])])
        reach = float(np.linalg.norm(state[:2] + self.epsilon * d * heading - y)) / (1.0 - self.epsilon)
        scale = self._scale(self.k_r * reach, self.k_r / self.epsilon)
        return reach * np.exp(-self.k_r * scale * times), self.k_r

    def ranges(self, state: np.ndarray, y: np.ndarray) -> list[tuple[np.ndarray, float]]:
        """Slice k's (points, radius): the smaller of M(X, y)'s range and B(y, D_k)."""
        state, y = np.asarray(state, float), np.asarray(y, float)
        whole = unicycle_range_points(self.prediction, state, y)
        area = _area(*whole)
        radii, _ = self._bounds(state, y, self.starts)
        return [(y[None, :].copy(), float(r)) if math.pi * r * r < area else whole for r in radii]

    def speed_bound(self, state: np.ndarray, y: np.ndarray) -> float:
        """A bound [m/s] of the robot's speed |v| from the horizon on, y held."""
        radii, gain = self._bounds(np.asarray(state, float), np.asarray(y, float), np.array([self.horizon]))
        bound = gain * float(radii[0])  # gain: k_v (1 + slip) or k_r
        return bound if self.max_speed is None else min(bound, (1.0 + self.slip) * self.max_speed)


def forward_integral(phi0: float, rate: float, taus: np.ndarray) -> np.ndarray:
    """I(tau) (the module docstring) at path times ``taus`` (k,) >= 0 [s] for |phi_0| = ``phi0`` in
    [0, pi] and lam = ``rate`` > 0 [1/s], lowered by ROUNDING (the safe side)."""
    taus = np.asarray(taus, float)
    if phi0 == 0.0:
        return taus * (1.0 - ROUNDING)
    top = min(phi0, 0.5 * math.pi)
    start = math.log(phi0 / top) / rate  # tau*: where Phi reaches pi / 2 (0 if it starts below)
    after = np.maximum(taus - start, 0.0)
    low = top * np.exp(-rate * after)  # Phi(tau), at most pi / 2
    ci_top = scipy.special.sici(2.0 * top)[1]
    ci_low = scipy.special.sici(2.0 * low)[1]
    terms = np.log(top / low), ci_top, ci_low
    value = (terms[0] + ci_top - ci_low) / (2.0 * rate)
    # The sum's rounding: a few units in the last place of its largest term (the difference of
    # the two Ci is small where tau is), below the value's own ROUNDING elsewhere.
    error = ROUNDING_ULPS * np.finfo(float).eps * (np.abs(terms[0]) + abs(ci_top) + np.abs(ci_low)) / (2.0 * rate)
    return np.maximum(value * (1.0 - ROUNDING) - error, 0.0)
