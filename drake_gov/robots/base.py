"""What the navigation diagram needs from a robot and from a motion range prediction.

A **robot** is one plug-in part: it adds its plant and controller to a
``DiagramBuilder``, says which ports carry the governor position in and the
robot's state and position out, owns its motion range prediction, and knows
how to start at rest at a point. Nothing outside a robot's own modules reads
its state vector: the state is opaque to the safety assessment, the planner,
the visualizer and the navigation helpers.

A **prediction** maps (robot state, governor position) to a closed set that
contains the robot's whole future motion towards that fixed governor position,
and measures that set's clearance in a world.

``drake_gov.robots.IntegratorChain`` is the library's implementation of both;
tests/test_protocols.py runs a robot and a prediction defined only in a test.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from drake_gov._stand_in import StandIn
from drake_gov._validation import InputError


@runtime_checkable
class Prediction(Protocol):
    """A motion range prediction M(X, y).

    Members:
        name: a short label ("vandermonde", ...), used in tables and files.
        motion_range(state, y): the set M as a Drake convex set
            (``pydrake.geometry.optimization``: Point, Hyperellipsoid,
            VPolytope, HPolyhedron) or a list of them (a union). Drawn by the
            meshcat visualizer; any state and y (checked).
        set_clearance(world, state, y): dist(M, boundary of F) [m], <= 0 when
            M touches an inflated obstacle. Called by the safety assessment at
            every integrator stage with a finite state (state_size,) and y (d,)
            (unchecked fast path); ``world.set_clearance(self.motion_range(state, y))``
            is always a correct implementation. Raise
            ``drake_gov.SolverFailure`` for a numerical failure (the governor
            stops); any other exception is a bug and propagates.
    """

    name: str

    def motion_range(self, state, y) -> Any: ...

    def set_clearance(self, world, state: np.ndarray, y: np.ndarray) -> float: ...


@dataclass
class RobotSystems:
    """The systems a robot added to a builder, and the ports the diagram wires.

    Attributes:
        plant: the robot's plant system.
        controller: the controller system (steers the robot to the governor), or None when the
            plant is the closed loop (robots.integrator_chain.closed_loop_diagram).
        governor_position: the controller's (d,) goal input port [m].
        robot_state: the (state_size,) state output port.
        robot_position: the (d,) position output port [m].
        logged: more output ports to log, {name: port} (a quadrotor's propeller forces);
            a run's result passes their logs to the robot's ``figures``.
        turn_rate: the controller's (1,) turn-in-place input [rad/s] (a unicycle's: a sensed
            run's look around, sensing.look_around), or None for a robot that cannot.
        max_turn_rate: the fastest turn the controller allows [rad/s], or None (no limit).
        update_period: T [s] of a robot whose state changes only at a sampled-data
            governor's updates (robots.exact_chain: the closed loop stepped exactly), or None
            for a continuous plant; its controller is then None (the plant is the closed loop).
        disturbance: the (d,) input port of an input disturbance w (added where the model's
            input enters: x^(n) = u + w for a chain), or None (not built with one).
    """

    plant: Any
    controller: Any
    governor_position: Any
    robot_state: Any
    robot_position: Any
    logged: dict = field(default_factory=dict)
    turn_rate: Any = None
    max_turn_rate: float | None = None
    update_period: float | None = None
    disturbance: Any = None


@dataclass
class OpenLoopSystems:
    """A robot's plant and controller with the controller's input u not wired to the plant: a
    comparison method (drake_gov.baselines) puts its safety filter between them.

    Attributes:
        systems: the RobotSystems (``governor_position``: the controller's (d,) goal input [m]).
        u_nominal: the controller's u output port.
        u: the plant's u input port.
        lag: the time [s] by which the controller trails a goal moving at 1 m/s (a carrot's
            allowance: it leads the robot by speed * lag).
    """

    systems: RobotSystems
    u_nominal: Any
    u: Any
    lag: float


@dataclass(frozen=True)
class ChainDynamics:
    """x^(n) = u under the PhD law with characteristic ``roots`` (n,): a CBF-QP filter's model."""

    roots: np.ndarray


@dataclass(frozen=True)
class PointAheadDynamics:
    """A unicycle's point ahead of its axle, closing on its goal at ``rate`` [1/s], with
    |v| <= ``max_speed`` [m/s] and |omega| <= ``max_turn_rate`` [rad/s] (None: no limit): a
    CBF-QP filter's model."""

    rate: float
    max_speed: float | None = None
    max_turn_rate: float | None = None


@dataclass
class Series:
    """A robot's own quantity over a run, for the run's figure.

    Attributes:
        label: the axis label, with its unit ("rotor forces [N]").
        values: (N, k) values at the logged samples (k lines).
        limits: the bounds the robot keeps it within (drawn dashed).
        names: (k,) a label per line, or empty for one unlabelled line.
    """

    label: str
    values: np.ndarray
    limits: tuple = ()
    names: tuple = ()


@runtime_checkable
class Robot(Protocol):
    """A robot the reference governor can steer.

    Members:
        dim: workspace dimension d.
        state_size: length of the state vector X.
        prediction: its motion range prediction (a Prediction).
        max_step_size: the fixed integrator step [s] its dynamics need.
        add_to_builder(builder, start, name): adds the plant and controller,
            named ``name + "plant"`` and ``name + "controller"`` (or the closed loop as one
            ``name + "plant"``), with the
            robot at rest at ``start`` (d,) in the default context, and
            returns RobotSystems.
        rest_state(position): the (state_size,) state at rest at ``position``.
        speeds(states, governor): (N,) speeds [m/s] for logged states
            (N, state_size) and governor positions (N, d).
        describe(): a dict of plain labels for tables (``robot``,
            ``prediction`` and the robot's parameters).
    """

    dim: int
    state_size: int
    prediction: Prediction
    max_step_size: float

    def add_to_builder(self, builder, start: np.ndarray, name: str = "") -> RobotSystems: ...

    def rest_state(self, position) -> np.ndarray: ...

    def speeds(self, states: np.ndarray, governor: np.ndarray) -> np.ndarray: ...

    def describe(self) -> dict: ...


class RobotDefaults:
    """The optional hooks a run calls on every robot, with their defaults: a robot class may
    derive from this (the built-in ones do) or leave them out (check_robot then gives it these).

    Members:
        headings: a callable giving (N,) headings [rad] of logged states (N, state_size) (drawn
            as a nose; a sensor's scan turns with it), or None for a robot without one.
        attitudes: a callable giving (N, 3, 3) body rotations of logged states (the playback
            poses a body by it, in 3-D), or None.
        figures(states, logs): the robot's own figures of a run (a dict, in its summary), or None.
        series(states, logs): the robot's own quantities over time to plot (``Series``), or None.
        exact_loop(period): for a robot whose closed loop with y held is linear, an object that
            adds it stepped exactly at a sampled-data governor's period and gives the states
            between updates (robots.exact_chain.ExactChainLoop); None (the default) for a robot
            whose plant is integrated.
        robust_margin(bounds): the margin [m] by which the robot's true position may leave the
            motion range predicted from its estimate under a robust.RobustBounds (robust.margins),
            or None (the default) where no margin is proved for this robot. A robot that gives a
            margin for a disturbance bound above 0 builds with ``add_to_builder(builder, start,
            name, disturbed=True)``, whose RobotSystems has the ``disturbance`` port.
        moving_future(horizon, slices): where the robot can be on each slice of a horizon [s] with
            y held and how fast it can move after it (drake_gov.futures: what the sliced safety
            level checks against moving obstacles), or None (the default): no moving obstacles.
        held_state(state, y, duration): the (state_size,) state ``duration`` [s] after ``state``
            with y held, in closed form (a robust run with latency predicts across its delay by
            it), or None (the default) where the robot has no closed form.

    The comparison methods (drake_gov.baselines) drive a robot through four more:
        baselines: the comparison methods that can drive it ("cbf_qp", "constant_speed"), () (the
            default) for none: ``compare`` refuses it.
        add_open_loop(builder, start, name): its plant and controller, the controller's u not
            wired to the plant (OpenLoopSystems).
        control_inputs(states, goals): (N, m) the controller's input u at logged states and goals.
        input_speeds(states, inputs): (N,) speeds [m/s] at logged states and plant inputs u.
        filter_dynamics(): the model a CBF-QP filter of u is built for (ChainDynamics,
            PointAheadDynamics).
    """

    headings = None
    attitudes = None
    baselines: tuple = ()

    def figures(self, states: np.ndarray, logged: dict | None = None) -> dict | None:
        return None

    def series(self, states: np.ndarray, logged: dict | None = None) -> list | None:
        return None

    def exact_loop(self, period: float):
        return None

    def robust_margin(self, bounds) -> float | None:
        return None

    def moving_future(self, horizon: float, slices: int):
        return None

    def held_state(self, state: np.ndarray, y: np.ndarray, duration: float) -> np.ndarray | None:
        return None

    def add_open_loop(self, builder, start: np.ndarray, name: str = "") -> OpenLoopSystems:
        raise InputError(f"no comparison method can drive {self!r} (it declares no baselines)")

    def control_inputs(self, states: np.ndarray, goals: np.ndarray) -> np.ndarray:
        raise InputError(f"{self!r} does not give its controller's inputs (it declares no baselines)")

    def input_speeds(self, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        raise InputError(f"{self!r} does not give its speeds from its inputs (it declares no baselines)")

    def filter_dynamics(self):
        raise InputError(f"no CBF-QP filter is built for {self!r} (it declares no baselines)")


class _RobotStandIn(StandIn, RobotDefaults):
    """A Robot given RobotDefaults' hooks it lacks: its own members first."""


def check_robot(robot, dim: int | None = None):
    """Returns ``robot`` after checking it has every Robot member (and dimension ``dim``);
    a robot that does not derive from RobotDefaults is given its hooks' defaults."""
    for member in ("dim", "state_size", "prediction", "max_step_size", "add_to_builder",
                   "rest_state", "speeds", "describe"):
        if not hasattr(robot, member):
            raise InputError(f"robot must implement drake_gov.robots.Robot; {robot!r} has no {member}")
    check_prediction(robot.prediction)
    if dim is not None and robot.dim != dim:
        raise InputError(f"robot has dimension {robot.dim} but the world has dimension {dim}")
    return robot if isinstance(robot, RobotDefaults) else _RobotStandIn(robot)


def check_prediction(prediction):
    """Returns ``prediction`` after checking it has every Prediction member."""
    for member in ("motion_range", "set_clearance"):
        if not callable(getattr(prediction, member, None)):
            raise InputError(
                f"prediction must implement drake_gov.robots.Prediction (motion_range and "
                f"set_clearance); {prediction!r} has no {member}")
    return prediction


def system_name(prefix: str, block: str) -> str:
    """The builder name of a block: ``block`` alone, or ``prefix/block``."""
    return f"{prefix}/{block}" if prefix else block
