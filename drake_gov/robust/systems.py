"""Drake systems that realise a robust run's bounds in simulation, so that a run meets what a
real robot meets: an input disturbance and a state estimate with bounded error.

- ``DisturbanceSource``: w(t) (d,), held over each period: ``adversarial`` pushes at full size
  towards the nearest obstacle (the worst case for a governor), ``random`` is band-limited noise.
- ``StateEstimator``: Xhat = X + e (state_size,), e held over each period: ``adversarial`` errs the
  position away from the nearest obstacle (the governor believes the robot farther from it than
  it is), ``random`` is a band-limited random walk.
- ``SlipSource``: a wheeled robot's slip (eta_v, eta_omega): its wheels realise the commanded
  speed and turn rate times (1 + eta_v, 1 + eta_omega) (robots.unicycle.WheelSlip).
- ``SampleHold``: latency: the state the governor reads at each update sampled tau_1 before it,
  the reference the controller follows switched tau_2 after the update that chose it.

Each source is given the bound the governor assumes and the size it realises (bounds.scale times
the bound); one whose size exceeds its bound warns once, with the ratio and the time, and keeps
its worst ratio (``worst``): a collision in such a run is not covered by the guarantee.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import check_positive_float, check_positive_int
from drake_gov.robots.base import system_name

#: Seconds between new values of a simulated disturbance or estimation error: the log period
#: and the integrators' longest step (navigation.diagram.LOG_PERIOD), so they add no steps.
PERIOD = 0.05
#: Correlation time [s] of the random processes: slower than a governor period, faster than a
#: run's manoeuvres (a gust, drifting odometry).
CORRELATION_TIME = 0.5
#: Central-difference step [m] of the adversary's direction, the gradient of the world's point
#: clearance (WorldLike has no nearest-point query; the direction only aims the attack, the
#: guarantee does not depend on it).
GRADIENT_STEP = 1e-6
#: A size above its bound by more than this fraction is reported (rounding is not a violation).
EXCESS = 1e-9


def toward_obstacle(world, position: np.ndarray) -> np.ndarray | None:
    """(d,) the unit direction in which the world's point clearance falls fastest at
    ``position`` (towards the nearest obstacle), or None where it is flat (nothing near)."""
    grad = np.empty(position.size)
    for i in range(position.size):
        step = np.zeros(position.size)
        step[i] = GRADIENT_STEP
        grad[i] = world.point_clearance(position + step) - world.point_clearance(position - step)
    norm = float(np.linalg.norm(grad))
    if not math.isfinite(norm) or norm < 1e-12:
        return None
    return -grad / norm


class _BoundedProcess(LeafSystem):
    """A vector held over each period, within a size, that reports when the size breaks its bound."""

    def __init__(self, size: int, bound: float, scale: float, mode: str, seed: int, what: str):
        super().__init__()
        self.bound = check_positive_float(bound, f"{what} bound")
        self.size = float(scale) * self.bound
        self.mode = mode
        self.what = what
        self.warn = WarnOnce(type(self).__name__)
        #: (worst size / bound, its time [s]) over the run so far.
        self.worst = (0.0, 0.0)
        self._rng = np.random.default_rng(seed)
        self._keep = math.exp(-PERIOD / CORRELATION_TIME)
        self._value = self.DeclareDiscreteState(BasicVector(np.zeros(check_positive_int(size, "size"))))
        self.DeclarePeriodicDiscreteUpdateEvent(PERIOD, 0.0, self._update)

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def _random(self, previous: np.ndarray) -> np.ndarray:
        """An AR(1) step of the correlation time, kept within the size: the bounded disturbance
        a model with this bound allows (its norm is often at the bound)."""
        value = self._keep * previous + math.sqrt(1.0 - self._keep ** 2) * self.size * self._rng.normal(
            size=previous.size)
        norm = float(np.linalg.norm(value))
        return value if norm <= self.size else value * (self.size / norm)

    def _update(self, context, discrete) -> None:
        previous = context.get_discrete_state(self._value).value()
        if self.mode == "random":
            value = self._random(previous)
        else:
            aim = toward_obstacle(self.world, self.robot_position_input.Eval(context))
            value = previous if aim is None else self._aimed(aim)
        self._record(value, context.get_time())
        discrete.get_mutable_vector(self._value).SetFromVector(value)

    def _aimed(self, aim: np.ndarray) -> np.ndarray:
        """The adversary's value, given the unit direction (d,) towards the nearest obstacle."""
        raise NotImplementedError

    def _ratio(self, value: np.ndarray) -> float:
        """The value's size over the bound (a norm; SlipSource: each factor's)."""
        return float(np.linalg.norm(value)) / self.bound

    def _record(self, value: np.ndarray, t: float) -> None:
        ratio = self._ratio(value)
        if ratio > self.worst[0]:
            self.worst = (ratio, t)
        if ratio > 1.0 + EXCESS:
            self.warn("exceeded", self._exceeded(ratio, t))

    def _exceeded(self, ratio: float, t: float) -> str:
        """The warning of a size above its bound (once per run)."""
        return (f"{self.what} {ratio * self.bound:.4g} exceeds the bound {self.bound:.4g} the governor assumes "
                f"({ratio:.2f}x) at t = {t:.2f} s: the safety guarantee does not cover this run")


class DisturbanceSource(_BoundedProcess):
    """An input disturbance w (d,) with ||w|| <= scale * bound, a new value every PERIOD.

    Input ports:
        robot_position: (d,) the true position [m] (the adversary aims from it).
    Output ports:
        disturbance: (d,) w [the robot's input units] (no direct feedthrough).
    """

    def __init__(self, world, bound: float, scale: float = 1.0, mode: str = "adversarial", seed: int = 0):
        """
        Args:
            world: the WorldLike the robot moves in (the adversary's aim).
            bound: wbar > 0, the bound the governor assumes.
            scale: the realised size as a multiple of the bound.
            mode: "adversarial" or "random" (robust.bounds.SIMULATE).
            seed: the random process's seed.
        """
        super().__init__(world.dim, bound, scale, mode, seed, "disturbance")
        self.world = world
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", world.dim)
        self.disturbance_output = self.DeclareStateOutputPort("disturbance", self._value)

    def _aimed(self, aim: np.ndarray) -> np.ndarray:
        return self.size * aim  # at the bound, towards the obstacle


class SlipSource(_BoundedProcess):
    """A wheeled robot's slip (eta_v, eta_omega), each within +-scale * bound, a new value every PERIOD
    (robots.unicycle.WheelSlip applies it): ``adversarial`` drives faster and turns less at the
    bound (eta = (+s, -s): wider, quicker arcs), ``random`` is band-limited noise in the box.

    Output ports:
        slip: (2,) (eta_v, eta_omega) (no direct feedthrough).
    """

    def __init__(self, bound: float, scale: float = 1.0, mode: str = "adversarial", seed: int = 0):
        super().__init__(2, bound, scale, mode, seed, "slip")
        self.slip_output = self.DeclareStateOutputPort("slip", self._value)

    def _ratio(self, value: np.ndarray) -> float:
        return float(np.max(np.abs(value))) / self.bound

    def _exceeded(self, ratio: float, t: float) -> str:
        # The certificate itself needs only eta_v > -1 (robust.margins, Unicycles: wheel slip).
        covered = "still below 1, all the ball's certificate needs" if ratio * self.bound < 1.0 else \
            "a slip of 1 or more: the safety guarantee does not cover this run"
        return (f"slip {ratio * self.bound:.4g} exceeds the configured bound {self.bound:.4g} ({ratio:.2f}x) at "
                f"t = {t:.2f} s ({covered})")

    def _random(self, previous: np.ndarray) -> np.ndarray:
        value = self._keep * previous + math.sqrt(1.0 - self._keep ** 2) * self.size * self._rng.normal(size=2)
        return np.clip(value, -self.size, self.size)

    def _update(self, context, discrete) -> None:
        value = self._random(context.get_discrete_state(self._value).value()) if self.mode == "random" else \
            np.array([self.size, -self.size])
        self._record(value, context.get_time())
        discrete.get_mutable_vector(self._value).SetFromVector(value)


class StateEstimator(_BoundedProcess):
    """The state the governor sees, Xhat = X + e with ||e|| <= scale * bound, e new every PERIOD.

    Input ports:
        robot_state: (state_size,) the true state X.
        robot_position: (d,) the true position [m] (the adversary aims from it).
    Output ports:
        estimated_state: (state_size,) Xhat.
        estimated_position: (d,) the position of Xhat [m] (a sensed check asks whether it is known).
    """

    def __init__(self, world, robot, bound: float, scale: float = 1.0, mode: str = "adversarial", seed: int = 0):
        """
        Args:
            world: the WorldLike (the adversary's aim).
            robot: the Robot (its state size, and how a position offset enters its state:
                rest_state(p) - rest_state(0)).
            bound: delta > 0, the bound the governor assumes.
            scale, mode, seed: as DisturbanceSource.
        """
        super().__init__(robot.state_size, bound, scale, mode, seed + 1, "state error")
        self.world = world
        zero = np.asarray(robot.rest_state(np.zeros(world.dim)), float)
        #: (state_size, d) the state offset of a position offset (the robot's layout, not read here).
        self.embedding = np.stack([np.asarray(robot.rest_state(np.eye(world.dim)[i]), float) - zero
                                   for i in range(world.dim)], axis=1)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", robot.state_size)
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", world.dim)
        #: (d, state_size) the position offset of a state offset (a left inverse of embedding).
        self.position_rows = np.linalg.pinv(self.embedding)
        self.estimated_state_output = self.DeclareVectorOutputPort(
            "estimated_state", robot.state_size, self._calc_estimate,
            prerequisites_of_calc={self.robot_state_input.ticket(), self.xd_ticket()})
        self.estimated_position_output = self.DeclareVectorOutputPort(
            "estimated_position", world.dim, self._calc_position,
            prerequisites_of_calc={self.robot_position_input.ticket(), self.xd_ticket()})

    def _aimed(self, aim: np.ndarray) -> np.ndarray:
        offset = self.embedding @ aim  # the estimate off by the bound, away from the obstacle
        return -self.size / float(np.linalg.norm(offset)) * offset

    def _calc_estimate(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.robot_state_input.Eval(context) + context.get_discrete_state(self._value).value())

    def _calc_position(self, context, output: BasicVector) -> None:
        error = context.get_discrete_state(self._value).value()
        output.SetFromVector(self.robot_position_input.Eval(context) + self.position_rows @ error)


class SampleHold(LeafSystem):
    """A value sampled once a period, at an offset, and held: what a delay does to a signal read
    (or switched) once a governor period. Drake's ZeroOrderHold holds zero until its first sample
    and needs a context to change that; this one starts at ``initial`` (the robot at rest).

    Input ports:
        value: (size,).
    Output ports:
        held_value: (size,) the value at the last sample time k period + offset (no feedthrough).
    """

    def __init__(self, size: int, period: float, offset: float, initial):
        super().__init__()
        self.value_input = self.DeclareVectorInputPort("value", check_positive_int(size, "size"))
        held = self.DeclareDiscreteState(BasicVector(np.asarray(initial, float)))
        self.DeclarePeriodicDiscreteUpdateEvent(check_positive_float(period, "period"), float(offset), self._sample)
        self.held_value_output = self.DeclareStateOutputPort("held_value", held)

    def _sample(self, context, discrete) -> None:
        discrete.get_mutable_vector(0).SetFromVector(self.value_input.Eval(context))


def add_reference_delay(builder, governor_position, bounds, period: float, start, name: str = ""):
    """The port the controller reads its reference from: the governor's output switched tau_2
    after each update (a SampleHold at offset tau_2), or that output itself without latency."""
    tau_2 = bounds.latency[1] if bounds is not None else 0.0
    if tau_2 <= 0.0:
        return governor_position
    hold = builder.AddNamedSystem(system_name(name, "reference_delay"),
                                  SampleHold(len(start), period, tau_2, start))
    builder.Connect(governor_position, hold.value_input)
    return hold.held_value_output


def add_uncertainty(builder, parts, robot, world, bounds, name: str = "", period: float | None = None,
                    start=None) -> tuple:
    """Adds the sources a robust run's simulation realises (none with ``simulate: none`` or
    ``scale: 0``), wired to the robot's true outputs.

    Args:
        builder: the DiagramBuilder.
        parts: the robot's RobotSystems (``disturbance`` set when a disturbance is simulated).
        robot: the Robot.
        world: the WorldLike.
        bounds: the checked RobustBounds.
        name: the navigation's prefix.
        period, start: the governor's period [s] and the start (d,) [m] (for latency).

    Returns:
        (the ports carrying the state and the position the governor sees, [the systems added]).
    """
    added = []
    seen, position = parts.robot_state, parts.robot_position
    tau_1 = bounds.latency[0]
    if tau_1 > 0.0:  # sampled tau_1 before each update (offset T - tau_1 of the period)
        hold = builder.AddNamedSystem(system_name(name, "state_delay"), SampleHold(
            robot.state_size, period, period - tau_1, robot.rest_state(start)))
        builder.Connect(parts.robot_state, hold.value_input)
        seen = hold.held_value_output
        added.append(hold)
    if bounds.simulate == "none" or bounds.scale == 0.0:
        return seen, position, added
    if bounds.disturbance > 0.0:
        source = builder.AddNamedSystem(system_name(name, "disturbance"), DisturbanceSource(
            world, bounds.disturbance, bounds.scale, bounds.simulate, bounds.seed))
        builder.Connect(parts.robot_position, source.robot_position_input)
        builder.Connect(source.disturbance_output, parts.disturbance)
        added.append(source)
    if bounds.slip > 0.0:
        slip = builder.AddNamedSystem(system_name(name, "slip"), SlipSource(
            bounds.slip, bounds.scale, bounds.simulate, bounds.seed))
        builder.Connect(slip.slip_output, parts.disturbance)
        added.append(slip)
    if bounds.state_error > 0.0:
        estimator = builder.AddNamedSystem(system_name(name, "estimator"), StateEstimator(
            world, robot, bounds.state_error, bounds.scale, bounds.simulate, bounds.seed))
        builder.Connect(seen, estimator.robot_state_input)
        builder.Connect(parts.robot_position, estimator.robot_position_input)
        seen, position = estimator.estimated_state_output, estimator.estimated_position_output
        added.append(estimator)
    return seen, position, added
