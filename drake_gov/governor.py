"""The reference governor: a first-order point that moves only as fast as is safe.

Two blocks with the same ports:

- ``ReferenceGovernor``: the paper's continuous-time governor
  dy/dt = k_g min(sigma, ||r||) r/||r||. Integrated by Drake's Simulator, it is
  safe only when the integrator cannot jump past the safety level within one
  step: ``governor_step_limit`` gives the largest step that guarantees it.
- ``SampledDataGovernor``: the discrete-time governor a robot's planning loop
  runs (period T), which checks every update before taking it: safe for any
  gain and any period.

Why the continuous governor needs a step limit (the bound ``governor_step_limit``
uses). Let L bound how fast the safety level can fall per metre of governor
motion, |sigma(X, y') - sigma(X, y)| <= L ||y' - y|| (``governor_lipschitz`` of
the prediction: 1 for the Vandermonde simplex, whose only vertex that depends
on y is y itself; 1 + ||S||^(1/2) ||P_pos||^(1/2) for the Lyapunov ellipsoid).
The robot's own motion towards a fixed y never lowers sigma (the motion ranges
nest along the closed loop). Take q = h k_g L. In an explicit Runge-Kutta stage
the governor moves by at most h k_g sigma, so
- one stage (Euler): sigma_new >= (1 - q) sigma_0;
- two stages (Heun, Drake's runge_kutta2): the middle stage has sigma_1 in
  [(1 - q) sigma_0, (1 + q) sigma_0] and the step moves y by at most
  (h k_g / 2)(sigma_0 + sigma_1), so sigma_new >= (1 - q - q^2/2) sigma_0;
- s stages with non-negative coefficients summing to at most 1:
  sigma_new >= (1 - q (1 + q)^(s-1)) sigma_0.
(Where the robot's own motion raises sigma by D >= 0 within the step, the
two-stage bound becomes (1 - q - q^2/2) sigma_0 + (1 - q/2) D: higher still.)
q = 1/2 for runge_kutta2 keeps sigma_new >= 3/8 sigma_0 > 0, and q = 1/4 keeps
sigma_new > 0.6 sigma_0 for up to three stages (runge_kutta3): a step can
neither reach nor jump past sigma = 0, whatever the gain. Schemes with more
stages or negative coefficients (runge_kutta5) and implicit ones get q = 1/4
too, without this proof; the default and the tests use runge_kutta2. At the paper's gain
(k_g = 4, h = 0.05 s) q <= 0.49 for every integrator-chain prediction up to
order 4, so the limit does not bind and the paper's runs are unchanged.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import InputError, as_finite_vector, check_positive_float, check_positive_int

#: The paper's governor gain k_g [1/s], every governor's and run's default.
DEFAULT_GOVERNOR_GAIN = 4.0

#: q = h k_g L for Drake's two-stage runge_kutta2 (sigma_new >= 3/8 sigma_0; see the module docstring).
STEP_FRACTION_RK2 = 0.5
#: q for every other scheme (three stages or fewer keep sigma_new > 0.6 sigma_0;
#: error-controlled schemes take steps no longer than their maximum step).
STEP_FRACTION = 0.25
#: Halvings of a sampled-data update before the governor holds its position:
#: 2^-12 of the step is below a micrometre for any step a robot takes per period.
MAX_BISECTIONS = 12


def governor_velocity(reference: np.ndarray, safety_level: float, gain: float) -> np.ndarray:
    """dy/dt = k_g min(sigma, ||r||) r/||r||, zero where r = 0 or sigma <= 0.

    Args:
        reference: (d,) r(y) [m/s].
        safety_level: sigma [m].
        gain: k_g > 0 [1/s].
    """
    norm = float(np.linalg.norm(reference))
    if norm == 0.0 or not safety_level > 0.0:
        return np.zeros_like(reference)
    return (gain * min(safety_level, norm) / norm) * reference


def prediction_lipschitz(prediction) -> float:
    """L: how fast the prediction's safety level can fall per metre of governor motion.

    A prediction states it as ``governor_lipschitz``; one that does not is
    taken as 1, the value for a set whose only y-dependent part is y itself.
    """
    value = getattr(prediction, "governor_lipschitz", 1.0)
    return check_positive_float(value, "prediction.governor_lipschitz")


def governor_step_limit(gain: float, prediction, integration_scheme: str = "runge_kutta2",
                        reference_horizon: float | None = None) -> float:
    """The longest integrator step [s] with which the continuous governor stays safe.

    h = q / (k_g L), q = STEP_FRACTION_RK2 for runge_kutta2, else STEP_FRACTION
    (the module docstring derives both). With a planner's ``reference_horizon``
    tau (1/k_P for path pursuit) also h <= q tau / k_g: where ||r|| < sigma the
    governor follows dy/dt = -(k_g / tau)(y - P*), which an explicit step of
    h k_g / tau <= 1/2 approaches without overshoot (a larger step makes the
    governor chatter about the goal instead of settling).

    Args:
        gain: k_g > 0 [1/s].
        prediction: the robot's motion range prediction (for L).
        integration_scheme: a Drake integration scheme name.
        reference_horizon: tau [s] of the planner, or None.
    """
    gain = check_positive_float(gain, "governor_gain")
    fraction = STEP_FRACTION_RK2 if integration_scheme == "runge_kutta2" else STEP_FRACTION
    limit = fraction / (gain * prediction_lipschitz(prediction))
    if reference_horizon is not None:
        limit = min(limit, fraction * check_positive_float(reference_horizon, "reference_horizon") / gain)
    return limit


def checked_step(y: np.ndarray, reference: np.ndarray, sigma: float, clearance, period: float, gain: float,
                 horizon: float | None, warn, probe: bool = False) -> tuple[float, float, tuple | None]:
    """The sampled-data update's step rule (SampledDataGovernor): the step T k_g min(sigma, ||r||)
    along r (at most ``horizon`` ||r||), halved until ``clearance(candidate)`` is >= 0.

    Args:
        y: (d,) the held governor position [m]; reference: (d,) r(y); sigma: the level sizing
            the step [m]; clearance: candidate (d,) -> its checked clearance [m], or None (unsafe);
            period: T [s]; gain: k_g [1/s]; horizon: [s] or None; warn: the caller's WarnOnce;
            probe: when the whole step is refused, check the shortest fraction next and hold at
            once if it is refused too (one check instead of MAX_BISECTIONS where nothing along
            the step is clear; a larger fraction that a refused shortest one hides is given up).

    Returns:
        (||r||, the step's length before halving [m], (candidate, its clearance, halvings) or None
        when no fraction was clear or there was no step).
    """
    # Plain floats for the step's few scalars: numpy's per-call cost would dominate.
    norm = math.sqrt(float(reference @ reference))
    if not math.isfinite(norm):
        warn("nonfinite", "non-finite reference; the governor holds")
        norm = 0.0
    length = period * gain * min(sigma, norm) if norm > 0.0 and sigma > 0.0 else 0.0
    if horizon is not None:
        length = min(length, horizon * norm)
    if length > 0.0:
        step = (length / norm) * reference
        for halvings in range(MAX_BISECTIONS + 1):
            candidate = y + step
            value = clearance(candidate)
            if value is not None and value >= 0.0:
                return norm, length, (candidate, value, halvings)
            if probe and halvings == 0:
                shortest = clearance(y + step * 0.5 ** MAX_BISECTIONS)
                if shortest is None or shortest < 0.0:
                    break
            step = 0.5 * step
    return norm, length, None


class ReferenceGovernor(LeafSystem):
    """Governor y with dy/dt = k_g min(sigma, ||r||) r/||r|| (continuous time).

    Continuous state: y (d,) [m].

    Input ports:
        reference: (d,) r(y) from the reference planner.
        safety_level: (1,) sigma from the safety assessment.
    Output ports:
        governor_position: (d,) y (no direct feedthrough).

    Safe in simulation when the integrator's steps are at most
    ``governor_step_limit(gain, prediction, scheme)`` (``simulate`` sees to it).
    A NaN or non-positive safety level, or a non-finite reference, stops the
    governor (the safe side); NaN and non-finite ones are also logged once.
    sigma = +inf (nothing to hit) moves at the reference's own speed.
    """

    def __init__(self, dim: int, gain: float = DEFAULT_GOVERNOR_GAIN, initial_position=None):
        """
        Args:
            dim: d >= 1.
            gain: k_g > 0 [1/s].
            initial_position: (d,) y(0) [m]; zeros if None.
        """
        super().__init__()
        self.dim = check_positive_int(dim, "dim")
        self.gain = check_positive_float(gain, "gain")
        if initial_position is None:
            initial_position = np.zeros(self.dim)
        initial_position = as_finite_vector(initial_position, "initial_position", self.dim)
        self.warn = WarnOnce("ReferenceGovernor")
        self.reference_input = self.DeclareVectorInputPort("reference", self.dim)
        self.safety_level_input = self.DeclareVectorInputPort("safety_level", 1)
        # The model vector makes y(0) the default state of every new context.
        state_index = self.DeclareContinuousState(BasicVector(initial_position))
        self.governor_position_output = self.DeclareStateOutputPort("governor_position", state_index)

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        sigma = float(self.safety_level_input.Eval(context)[0])
        reference = self.reference_input.Eval(context)
        # +inf is a valid safety level (an empty, unbounded world): only NaN is not.
        if np.isnan(sigma) or not np.all(np.isfinite(reference)):
            self.warn("nonfinite", "non-finite reference or safety level; the governor stops")
            derivatives.get_mutable_vector().SetFromVector(np.zeros(self.dim))
            return
        derivatives.get_mutable_vector().SetFromVector(
            governor_velocity(reference, sigma, self.gain))


class SampledDataGovernor(LeafSystem):
    """The governor of a planning loop with period T: y held between checked updates.

    At t_k = k T the update is y+ = y_k + T k_g min(s_k, ||r_k||) r_k/||r_k||
    with r_k = r(y_k) and s_k the safety level this governor checked at the
    previous update, s_k = clearance(M(X_(k-1), y_k)) (s_0 = sigma(X_0, y_0)),
    shortened to at most ``reference_horizon`` ||r_k|| when a horizon is given
    (1/k_P for path pursuit, whose reference points at P*(y) = y + r/k_P: one
    update never passes the projected path goal, which keeps y in the
    planner's domain at any gain and period). It is taken only if the motion
    range from the current state towards it is clear, s_(k+1) =
    clearance(M(X_k, y+)) >= 0; otherwise the step is halved (at most
    MAX_BISECTIONS times) and, if no fraction is clear, y is held (and s_(k+1)
    is the clearance of holding). One clearance per period, more only when a
    step is halved: s_k <= sigma(X_k, y_k) (the motion ranges nest as the robot
    moves towards y_k), so the step is a little shorter than with a fresh
    sigma, never less safe.

    Why this is safe for every gain and every period (given the robot at rest
    at y_0 with M(X_0, y_0) in F). Claim: on [t_k, t_(k+1)] the robot stays in
    M(X_k, y_(k+1)), which lies in F. If the update was taken, its check says
    M(X_k, y_(k+1)) is in F. Between updates y is held at y_(k+1), so the robot
    moves under its controller from X_k towards a fixed goal, and by the
    defining property of a motion range prediction its whole motion lies in
    M(X_k, y_(k+1)). If y is held (y_(k+1) = y_k), the motion from X_k towards
    y_k continues the motion from X_(k-1) towards the same y_k, which lies in
    M(X_(k-1), y_k), in F by the claim for k - 1. The check is exact (the same
    set distance as the safety assessment); only the integration of the robot's
    own dynamics is numerical.

    Discrete state: y (d,) [m] and s (1,) [m].

    Input ports:
        reference: (d,) r(y).
        robot_state: (state_size,) X, for the check of each update.
    Output ports:
        governor_position: (d,) y (no direct feedthrough).
        safety_level: (1,) s, the safety level of the held y as last checked
            (no direct feedthrough).
    """

    def __init__(self, dim: int, safety, gain: float = DEFAULT_GOVERNOR_GAIN, period: float = 0.05,
                 initial_position=None, reference_horizon: float | None = None, lookahead=None):
        """
        Args:
            dim: d >= 1.
            safety: the SafetyAssessment whose ``clearance_at(state, y, t)`` (or ``clearance(state,
                y)``) checks an update.
            gain: k_g > 0 [1/s].
            period: T > 0 [s], the planning loop's period.
            initial_position: (d,) y(0) [m]; zeros if None.
            reference_horizon: [s] the longest time one update follows the
                reference, or None for no limit.
            lookahead: (state, y) -> the state when a reference chosen now takes effect, with y
                held until then (a robust run with latency: robust.margins), or None (at once).
        """
        super().__init__()
        self.dim = check_positive_int(dim, "dim")
        self.gain = check_positive_float(gain, "gain")
        self.reference_horizon = None if reference_horizon is None else \
            check_positive_float(reference_horizon, "reference_horizon")
        self.period = check_positive_float(period, "governor_period")
        if not callable(getattr(safety, "clearance", None)):
            raise InputError("safety must be a drake_gov.SafetyAssessment (it has no clearance method)")
        self.safety = safety
        # A check at a time (moving obstacles); a safety object with clearance alone is static.
        timed = getattr(safety, "clearance_at", None)
        self._clearance_at = timed if callable(timed) else (lambda state, y, t: safety.clearance(state, y))
        #: evasions(state, y, direction, scale, t) -> candidate references, or None (a static world).
        self._evasions = getattr(safety, "evasions", None)
        #: The inputs a sensed check needs (the known map), declared here and read at each update.
        declare = getattr(safety, "declare_governor_inputs", None)
        self._read_inputs = declare(self) if callable(declare) else None
        if initial_position is None:
            initial_position = np.zeros(self.dim)
        initial_position = as_finite_vector(initial_position, "initial_position", self.dim)
        self.warn = WarnOnce("SampledDataGovernor")
        self._lookahead = lookahead
        #: Updates taken whole, taken after halving, and held (for tables and tests).
        #: "uncertified": held updates whose held y could not be certified at that time either
        #: (with moving obstacles: the last certificate's horizon is then what covers the robot);
        #: "evaded": updates that took one of the world's evasion candidates instead.
        self.counts = {"whole": 0, "halved": 0, "held": 0, "uncertified": 0, "evaded": 0}
        self.reference_input = self.DeclareVectorInputPort("reference", self.dim)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", safety.state_size)
        position = self.DeclareDiscreteState(BasicVector(initial_position))
        # NaN: not yet checked; the first update measures sigma(X_0, y_0).
        level = self.DeclareDiscreteState(BasicVector([np.nan]))
        # An unrestricted update: Drake handles it before a time's discrete updates, so a
        # discrete robot stepped at the same times (robots.exact_chain) moves with the y
        # decided here from its state before that step.
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.period, 0.0, self._update)
        self.governor_position_output = self.DeclareStateOutputPort("governor_position", position)
        self.safety_level_output = self.DeclareStateOutputPort("safety_level", level)

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def next_position(self, state: np.ndarray, y: np.ndarray, reference: np.ndarray,
                      sigma: float, t: float = 0.0) -> tuple[np.ndarray, float]:
        """(y_(k+1), its checked clearance) from X_k (state_size,), y_k (d,), r(y_k) (d,)
        and the safety level s_k the step length uses, checked at time t [s] (which only a
        moving world's assessment reads: SafetyAssessment.clearance_at)."""
        norm, length, taken = checked_step(y, reference, sigma,
                                           lambda candidate: self._clearance_at(state, candidate, t),
                                           self.period, self.gain, self.reference_horizon, self.warn)
        if taken is not None:
            self.counts["whole" if taken[2] == 0 else "halved"] += 1
            return taken[0], taken[1]
        held = self._clearance_at(state, y, t)
        if (held is None or held < 0.0) and self._evasions is not None:
            # Among moving obstacles: the held y has no certificate from now. Other references the
            # world proposes (back along the reference, away from the nearest obstacle, the robot's
            # own position) are checked like any update; the certified one with the largest level
            # is taken (safe as any update is), else y is held on its earlier certificate.
            scale = self.period * self.gain * norm
            if self.reference_horizon is not None:
                scale = min(scale, self.reference_horizon * norm)
            best = None
            for candidate in self._evasions(state, y, reference / norm if norm > 0.0 else None, scale, t):
                value = self._clearance_at(state, candidate, t)
                if value is not None and value >= 0.0 and (best is None or value > best[1]):
                    best = (candidate, value)
            if best is not None:
                self.counts["evaded"] += 1
                return best
        if length > 0.0:
            self.counts["held"] += 1  # no fraction of the step was clear (nor an evasion)
        if held is None or held < 0.0:
            self.counts["uncertified"] += 1  # held without a certificate from now (moving obstacles)
        return y, 0.0 if held is None else max(0.0, held)

    def _update(self, context, state) -> None:
        held = context.get_discrete_state()  # once: each pydrake call costs about 0.5 us
        y = held.value(0)
        robot = self.robot_state_input.Eval(context)
        if self._lookahead is not None:  # the state when this update's reference reaches the robot
            robot = self._lookahead(robot, y)
        level = float(held.value(1)[0])
        t = context.get_time()
        if self._read_inputs is not None:  # this update's checks against what it reads (a known map)
            inputs = self._read_inputs(context)
            self._clearance_at = lambda state, y, t: self.safety.clearance_with(inputs, state, y, t)
        if math.isnan(level):  # the first update: nothing checked yet
            first = self._clearance_at(robot, y, t)
            level = 0.0 if first is None else max(0.0, first)
        new, checked = self.next_position(robot, y, self.reference_input.Eval(context), level, t)
        discrete = state.get_mutable_discrete_state()
        discrete.get_mutable_vector(0).SetFromVector(new)
        discrete.get_mutable_vector(1).SetAtIndex(0, checked)
