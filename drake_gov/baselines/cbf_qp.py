"""CBF quadratic-program safety filters, the baseline users would pick: an exponential CBF for
x^(n) = u (``CbfQpFilter``) and a first-order one for the unicycle's point ahead of its axle
(``UnicycleCbfFilter``, see its docstring), sharing ``QpSafetyFilter``.

For the chain, at every control step (period T, input held in between, as a CBF-QP runs on a
robot) the filter takes the nominal input u_nom and returns

    u = argmin ||u - u_nom||^2  s.t.  n_j . u >= -(c_0 h_j + c_1 n_j . x' + ... + c_(n-1) n_j . x^(n-1))
                                      for every half-space j within the cut-off,
                                      |u_k| <= u_max (optional),

with h_j = n_j . (x - q_j) - rho the supporting half-space of obstacle or wall j
at its current nearest point (baselines.half_spaces), frozen for the step, so
that h_j^(i) = n_j . x^(i) and h_j^(n) = n_j . u: the exponential CBF condition of
Nguyen and Sreenath (ACC 2016; a high-order CBF in Xiao and Belta's terms) is one
linear row per half-space. The ECBF gains c are the PhD gains of the robot's own
roots (lambda^n + c_(n-1) lambda^(n-1) + ... + c_0 = prod(lambda - r_i)), so neither
method gets a tuning advantage.

What it guarantees, and what not: for a fixed half-space in continuous time the
condition keeps h >= 0 from a start with every cascaded barrier positive (at rest
in F). The filter re-freezes the half-space at each step and holds u for T, and
the cut-off admits an obstacle only when it is near: none of these is covered by
that argument, which is what the comparison (baselines.compare) measures.

Solved with Drake's OSQP on one prebuilt program whose coefficients are updated
per step and warm-started from the last input. When u_nom already satisfies every
row (and the bounds) it is the QP's solution and is returned exactly, unsolved.
When OSQP reports the QP infeasible (or fails), the filter brakes: the PhD law
towards the robot's current position, u = -(kappa_1 x' + ... + kappa_(n-1) x^(n-1)),
saturated at the bound, and counts the step (``FilterLog.infeasible``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolutionResult, SolverOptions
from pydrake.systems.framework import LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import InputError, as_finite_vector, check_positive_float, check_positive_int
from drake_gov.baselines.half_spaces import NearbyObstacles
from drake_gov.robots.base import ChainDynamics, PointAheadDynamics
from drake_gov.robots.phd import phd_gains

#: Control period [s] of the filter (100 Hz: a common rate for a CBF-QP on a mobile robot).
DEFAULT_PERIOD = 0.01
#: Obstacles and walls nearer than this [m] give a row. With the paper's slowest root (-1) the
#: first cascaded barrier h' + h >= 0 lets the robot close on an obstacle at up to h m/s, so
#: 2 m admits one while a robot at up to about 2 m/s can still brake (a faster one collides:
#: docs/design.md, "Baselines").
DEFAULT_CUTOFF = 2.0
#: OSQP's absolute and relative tolerances: rows hold to about this [m/s^n].
TOLERANCE = 1e-7
#: Rows the prebuilt program starts with (it is rebuilt, doubled, when more are near).
INITIAL_ROWS = 16


@dataclass
class FilterStep:
    """One filter update: the input and the rows it had to satisfy.

    Attributes:
        u: (d,) the filtered input.
        normals: (k, d) row normals n_j; bounds: (k,) right-hand sides, n_j . u >= bounds_j.
        feasible: False when OSQP found the QP infeasible (or failed) and the filter braked.
        solved: True when OSQP ran (False: u_nom was already feasible, or there were no rows).
        features: (k,) what each row supports (baselines.half_spaces.HalfSpaces.features).
    """

    u: np.ndarray
    normals: np.ndarray
    bounds: np.ndarray
    feasible: bool
    solved: bool
    features: np.ndarray


@dataclass
class FilterLog:
    """What the filter did over a run.

    Attributes:
        steps: control steps taken; solved: steps on which OSQP ran; infeasible: steps on
            which it braked; switches: steps whose set of supported features differed from
            the step before (a half-space switch); max_rows: most rows at one step;
        step_times: (steps,) seconds each step took (half-spaces and QP).
    """

    steps: int = 0
    solved: int = 0
    infeasible: int = 0
    switches: int = 0
    max_rows: int = 0
    step_times: list = field(default_factory=list)


class QpSafetyFilter(LeafSystem):
    """What the CBF-QP filters share: u = argmin (u - u_nom)^T W (u - u_nom) subject to
    ``rows(state)`` (a_j . u >= b_j) and an optional box, held for a control period.

    Input ports:
        robot_state: (state_size,) the robot's state.
        u_nominal: (2,) the nominal input.
    Output ports:
        u: (2,) the filtered input, held between control steps (no direct feedthrough).

    Subclasses give ``rows(state) -> (a (k, 2), b (k,), features (k,))`` and
    ``brake(state) -> (2,)`` (the input of an infeasible step).
    """

    def __init__(self, world, state_size: int, *, weights, box, period: float, cutoff: float, name: str):
        super().__init__()
        self.dim = 2
        self.period = check_positive_float(period, "period")
        self.cutoff = check_positive_float(cutoff, "cutoff")
        self.nearby = NearbyObstacles(world, self.cutoff)
        self.weights = np.asarray(weights, float)
        self.box = box  # None, or (lower (2,), upper (2,))
        self.log = FilterLog()
        self.warn = WarnOnce(name)
        self._last_features = None
        self._solver = OsqpSolver()
        self._options = SolverOptions()
        for option in ("eps_abs", "eps_rel"):
            self._options.SetOption(OsqpSolver.id(), option, TOLERANCE)
        self._build(INITIAL_ROWS)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", state_size)
        self.u_nominal_input = self.DeclareVectorInputPort("u_nominal", self.dim)
        index = self.DeclareDiscreteState(self.dim)  # u, zero: the robot starts at rest
        self.DeclarePeriodicDiscreteUpdateEvent(self.period, 0.0, self._update)
        self.u_output = self.DeclareStateOutputPort("u", index)

    @property
    def warnings(self) -> list[str]:
        return list(self.warn.warnings)

    def _build(self, rows: int) -> None:
        """The program: min u^T W u - 2 (W u_nom) . u over ``rows`` linear rows (unused ones free) and the box."""
        self._program = MathematicalProgram()
        self._u = self._program.NewContinuousVariables(self.dim, "u")
        self._cost = self._program.AddQuadraticCost(2.0 * np.diag(self.weights), np.zeros(self.dim), self._u,
                                                    is_convex=True)
        self._rows = rows
        self._a = np.zeros((rows, self.dim))
        self._constraint = self._program.AddLinearConstraint(self._a, np.full(rows, -np.inf),
                                                             np.full(rows, np.inf), self._u)
        if self.box is not None:
            self._program.AddBoundingBoxConstraint(self.box[0], self.box[1], self._u)

    def solve(self, state: np.ndarray, u_nominal: np.ndarray, initial_guess=None) -> FilterStep:
        """The filtered input for a state and a nominal input (2,)."""
        state = as_finite_vector(state, "robot_state", self.robot_state_input.size())
        u_nominal = as_finite_vector(u_nominal, "u_nominal", self.dim)
        normals, bounds, features = self.rows(state)
        u = u_nominal if self.box is None else np.clip(u_nominal, self.box[0], self.box[1])
        if normals.shape[0] == 0 or np.all(normals @ u >= bounds):
            # The nominal (or its box projection, W diagonal) satisfies every row: the QP's solution.
            return FilterStep(u.copy(), normals, bounds, True, False, features)
        k = normals.shape[0]
        if k > self._rows:
            self._build(2 ** math.ceil(math.log2(k)))
        self._a[:] = 0.0
        self._a[:k] = normals
        lower = np.full(self._rows, -np.inf)
        lower[:k] = bounds
        self._constraint.evaluator().UpdateCoefficients(self._a, lower, np.full(self._rows, np.inf))
        self._cost.evaluator().UpdateCoefficients(2.0 * np.diag(self.weights), -2.0 * self.weights * u_nominal)
        guess = u if initial_guess is None else initial_guess
        result = self._solver.Solve(self._program, guess, self._options)
        if result.get_solution_result() == SolutionResult.kSolutionFound:
            return FilterStep(result.GetSolution(self._u), normals, bounds, True, True, features)
        brake = self.brake(state)
        if self.box is not None:
            brake = np.clip(brake, self.box[0], self.box[1])
        return FilterStep(brake, normals, bounds, False, True, features)

    def _update(self, context, discrete_state) -> None:
        began = time.perf_counter()
        held = discrete_state.get_vector().CopyToVector()
        step = self.solve(self.robot_state_input.Eval(context), self.u_nominal_input.Eval(context), held)
        log = self.log
        log.step_times.append(time.perf_counter() - began)
        log.steps += 1
        log.solved += step.solved
        log.max_rows = max(log.max_rows, step.normals.shape[0])
        if not step.feasible:
            log.infeasible += 1
            self.warn("infeasible", "the QP was infeasible; the robot brakes on such steps (counted)")
        features = frozenset(step.features.tolist())
        if self._last_features is not None and features != self._last_features:
            log.switches += 1
        self._last_features = features
        discrete_state.get_mutable_vector().SetFromVector(step.u)


class CbfQpFilter(QpSafetyFilter):
    """The ECBF-QP safety filter of x^(n) = u in a 2-D world (see the module docstring).

    Ports as QpSafetyFilter's: robot_state (n*d,) [x; x'; ...; x^(n-1)], u_nominal and u (d,)
    [m/s^n].

    Args:
        world: a 2-D drake_gov.World (its robot radius is rho).
        roots: (n,) the robot's PhD roots (the ECBF gains are their polynomial's).
        period: control period T > 0 [s].
        cutoff: obstacles and walls nearer than this [m] give a row.
        max_input: |u_k| <= this [m/s^n] on each axis, or None for no bound.
        margin: extra clearance [m] added to rho, >= 0.
    """

    def __init__(self, world, roots, *, period: float = DEFAULT_PERIOD, cutoff: float = DEFAULT_CUTOFF,
                 max_input: float | None = None, margin: float = 0.0):
        self.gains = phd_gains(roots)
        self.order = check_positive_int(self.gains.size, "order")
        self.max_input = None if max_input is None else check_positive_float(max_input, "max_input")
        self.rho = world.robot_radius + _check_margin(margin)
        box = None if self.max_input is None else (np.full(2, -self.max_input), np.full(2, self.max_input))
        super().__init__(world, 2 * self.order, weights=np.ones(2), box=box, period=period, cutoff=cutoff,
                         name="CbfQpFilter")

    def rows(self, state: np.ndarray) -> tuple:
        derivatives = state.reshape(self.order, self.dim)
        spaces = self.nearby.at(derivatives[0])
        # -(c_0 h + sum_i c_i n . x^(i)): each row's lower bound on n . u.
        bounds = -self.gains[0] * (spaces.distances - self.rho)
        if self.order > 1:
            bounds -= (spaces.normals @ derivatives[1:].T) @ self.gains[1:]
        return spaces.normals, bounds, spaces.features

    def brake(self, state: np.ndarray) -> np.ndarray:
        """The PhD law towards the current position: -(kappa_1 x' + ... + kappa_(n-1) x^(n-1))."""
        derivatives = state.reshape(self.order, self.dim)
        return -(self.gains[1:] @ derivatives[1:]) if self.order > 1 else np.zeros(self.dim)


class UnicycleCbfFilter(QpSafetyFilter):
    """A CBF-QP filter for the kinematic unicycle, by its point ahead of the axle.

    The point p = x + l t(theta) moves as p' = J(theta) (v, omega) with J = [t(theta), l n(theta)]
    (invertible for l > 0), so p is a velocity-controlled point: one row per obstacle or wall
    within the cut-off of p, n_j . p' >= -c h_j with h_j = n_j . (p - q_j) - (rho + l) (the disk of
    radius rho + l about p holds the robot's disk about x), that is (n_j^T J) (v, omega) >= -c h_j,
    and the cost ||p' - p'_nom||^2 = (u - u_nom)^T diag(1, l^2) (u - u_nom). Infeasible: stop
    (v = omega = 0: a kinematic unicycle stops where it is). The CBF gain c defaults to the
    forward controller's k_v, the rate at which the robot closes on its goal.

    Ports as QpSafetyFilter's: robot_state (3,) (x, y, theta), u_nominal and u (2,) (v [m/s],
    omega [rad/s]).

    Args:
        world: a 2-D drake_gov.World (its robot radius is rho).
        gain: c > 0 [1/s].
        lookahead: l > 0 [m].
        period, cutoff, margin: as CbfQpFilter's.
        max_speed, max_turn_rate: bounds on |v| [m/s] and |omega| [rad/s], or None.
    """

    def __init__(self, world, gain: float = 1.0, *, lookahead: float = 0.1, period: float = DEFAULT_PERIOD,
                 cutoff: float = DEFAULT_CUTOFF, margin: float = 0.0, max_speed: float | None = None,
                 max_turn_rate: float | None = None):
        self.gain = check_positive_float(gain, "gain")
        self.lookahead = check_positive_float(lookahead, "lookahead")
        self.rho = world.robot_radius + _check_margin(margin)
        box = None
        if max_speed is not None or max_turn_rate is not None:
            high = np.array([math.inf if max_speed is None else check_positive_float(max_speed, "max_speed"),
                             math.inf if max_turn_rate is None else check_positive_float(max_turn_rate,
                                                                                          "max_turn_rate")])
            box = (-high, high)
        super().__init__(world, 3, weights=np.array([1.0, self.lookahead ** 2]), box=box, period=period,
                         cutoff=cutoff, name="UnicycleCbfFilter")

    def point(self, state: np.ndarray) -> np.ndarray:
        """(2,) the point ahead of the axle."""
        return state[:2] + self.lookahead * np.array([math.cos(state[2]), math.sin(state[2])])

    def rows(self, state: np.ndarray) -> tuple:
        c, s = math.cos(state[2]), math.sin(state[2])
        spaces = self.nearby.at(self.point(state))
        jacobian = np.array([[c, -self.lookahead * s], [s, self.lookahead * c]])
        return (spaces.normals @ jacobian, -self.gain * (spaces.distances - self.rho - self.lookahead),
                spaces.features)

    def brake(self, state: np.ndarray) -> np.ndarray:
        return np.zeros(2)


def cbf_filter(world, dynamics, *, period: float, cutoff: float, max_input: float | None,
               lookahead: float) -> QpSafetyFilter:
    """The filter for a robot's ``filter_dynamics()``: CbfQpFilter for ChainDynamics (its
    roots, ``max_input``), UnicycleCbfFilter for PointAheadDynamics (its rate as the CBF gain,
    ``lookahead``, its speed limits as the input box)."""
    if isinstance(dynamics, ChainDynamics):
        return CbfQpFilter(world, dynamics.roots, period=period, cutoff=cutoff, max_input=max_input)
    if isinstance(dynamics, PointAheadDynamics):
        return UnicycleCbfFilter(world, dynamics.rate, lookahead=lookahead, period=period, cutoff=cutoff,
                                 max_speed=dynamics.max_speed, max_turn_rate=dynamics.max_turn_rate)
    raise InputError(f"no CBF-QP filter is built for {dynamics!r} (ChainDynamics or PointAheadDynamics)")


def _check_margin(margin) -> float:
    if not (isinstance(margin, (int, float)) and 0.0 <= margin < math.inf):
        raise InputError(f"margin must be a finite number >= 0 [m], got {margin!r}")
    return float(margin)


def row_violation(step: FilterStep) -> float:
    """The worst violation max_j (bounds_j - n_j . u) of a step's rows (<= 0, or OSQP's tolerance, when they hold)."""
    if step.normals.shape[0] == 0:
        return -math.inf
    return float(np.max(step.bounds - step.normals @ step.u))


