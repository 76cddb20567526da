"""The kinematic unicycle (a differential-drive robot) under forward or adaptive headway control.

State (x, y, theta): position [m] and heading [rad]; input u = (v, omega):
x' = v cos theta, y' = v sin theta, theta' = omega. The controllers steer the
position to the goal g (the governor position); with t(a) = (cos a, sin a),
n(a) = (-sin a, cos a), d = ||g - x|| and phi = atan2(n(theta).(g - x),
t(theta).(g - x)) in (-pi, pi], the signed angle from the heading to the goal:

- forward: v = k_v max(0, t(theta).(g - x)), omega = k_omega phi.
- adaptive headway (epsilon in (0, 1)): v = k_r d (cos phi - epsilon) / (1 - epsilon cos phi),
  omega = (k_r / epsilon) sin phi; the headway point x + epsilon d t(theta) moves straight to g.

Isleyen, van de Wouw, Arslan: "Feedback motion prediction for safe unicycle
robot navigation" (arXiv 2209.12648) and "Adaptive headway motion control and
motion prediction for safe unicycle motion design" (arXiv 2304.02760).
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._validation import InputError, as_finite_vector, check_positive_float
from drake_gov.robots.base import OpenLoopSystems, PointAheadDynamics, RobotDefaults, RobotSystems, system_name
from drake_gov.robots.names import BASELINES
from drake_gov.robots.unicycle_kinematics import (  # noqa: F401 (re-exported)
    CONTROLLERS,
    check_controller,
    check_epsilon,
    command,
    goal_geometry,
    limit_speeds,
)
from drake_gov.robots.unicycle_predictions import make_unicycle_prediction

#: Fixed integrator step [s]: the log period. With k_omega <= 4 the heading
#: turns at most 4 pi rad/s, about 0.6 rad per step with RK2's two stages.
UNICYCLE_STEP = 0.05


class UnicyclePlant(LeafSystem):
    """x' = v cos theta, y' = v sin theta, theta' = omega.

    Input ports:
        u: (2,) (v [m/s], omega [rad/s]).
    Output ports:
        robot_state: (3,) (x, y, theta) (no direct feedthrough).
        robot_position: (2,) (x, y) [m] (no direct feedthrough).
    """

    def __init__(self, initial_position=None, initial_heading: float = 0.0):
        super().__init__()
        initial = np.zeros(3)
        if initial_position is not None:
            initial[:2] = as_finite_vector(initial_position, "initial_position", 2)
        initial[2] = float(initial_heading)
        self.u_input = self.DeclareVectorInputPort("u", 2)
        index = self.DeclareContinuousState(BasicVector(initial))
        self.robot_state_output = self.DeclareStateOutputPort("robot_state", index)
        self.robot_position_output = self.DeclareVectorOutputPort(
            "robot_position", 2, self._calc_position, prerequisites_of_calc={self.xc_ticket()})

    def _calc_position(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[:2])

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        theta = context.get_continuous_state_vector().GetAtIndex(2)
        v, omega = self.u_input.Eval(context)
        derivatives.get_mutable_vector().SetFromVector([v * np.cos(theta), v * np.sin(theta), omega])


class WheelSlip(LeafSystem):
    """The wheels' slip: (v, omega) applied as (v (1 + eta_v), omega (1 + eta_omega)).

    Input ports:
        u: (2,) the commanded (v [m/s], omega [rad/s]).
        slip: (2,) (eta_v, eta_omega), each in (-1, 1) (robust.systems.SlipSource).
    Output ports:
        u: (2,) the (v, omega) the wheels realise (direct feedthrough).
    """

    def __init__(self):
        super().__init__()
        self.u_input = self.DeclareVectorInputPort("u", 2)
        self.slip_input = self.DeclareVectorInputPort("slip", 2)
        self.u_output = self.DeclareVectorOutputPort("u", 2, self._calc_u)

    def _calc_u(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.u_input.Eval(context) * (1.0 + self.slip_input.Eval(context)))


class UnicycleController(LeafSystem):
    """Forward or adaptive headway control of a unicycle to the governor position.

    Input ports:
        robot_state: (3,) (x, y, theta).
        governor_position: (2,) the goal g [m].
        turn_rate: (1,) omega [rad/s] of a turn in place, which overrides the control law when
            not 0 (a sensed run's look around, sensing.look_around); may stay unconnected.
    Output ports:
        u: (2,) (v, omega).
    """

    def __init__(self, controller: str = "forward", *, k_v: float = 1.0, k_omega: float = 1.5,
                 k_r: float = 1.0, epsilon: float = 0.5, max_speed: float | None = None,
                 max_turn_rate: float | None = None):
        super().__init__()
        self.controller = check_controller(controller)
        self.max_speed = None if max_speed is None else check_positive_float(max_speed, "max_speed")
        self.max_turn_rate = None if max_turn_rate is None else check_positive_float(max_turn_rate, "max_turn_rate")
        self.k_v, self.k_omega = check_positive_float(k_v, "k_v"), check_positive_float(k_omega, "k_omega")
        self.k_r, self.epsilon = check_positive_float(k_r, "k_r"), check_epsilon(epsilon)
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", 3)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", 2)
        self.turn_rate_input = self.DeclareVectorInputPort("turn_rate", 1)
        self.u_output = self.DeclareVectorOutputPort(
            "u", 2, self._calc_u, prerequisites_of_calc={self.robot_state_input.ticket(),
                                                          self.governor_position_input.ticket(),
                                                          self.turn_rate_input.ticket()})

    def control(self, state: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """(v, omega) for a state (3,) and a goal (2,), within the speed limits (limit_speeds)."""
        return limit_speeds(command(self.controller, state, goal, self.k_v, self.k_omega, self.k_r, self.epsilon),
                            self.max_speed, self.max_turn_rate)

    def _calc_u(self, context, output: BasicVector) -> None:
        if self.turn_rate_input.HasValue(context):
            rate = self.turn_rate_input.Eval(context)[0]
            if rate != 0.0:
                output.SetFromVector([0.0, rate])
                return
        output.SetFromVector(self.control(self.robot_state_input.Eval(context),
                                          self.governor_position_input.Eval(context)))


class Unicycle(RobotDefaults):
    """A differential-drive robot under forward or adaptive headway control (a Robot).

    Args:
        controller: "forward" or "headway".
        prediction: forward control: "ball", "bounded_cone", "icecream"
            (default) or "truncated_icecream"; headway control:
            "headway_circular" (default) or "headway_triangular"; or a Prediction.
        k_v, k_omega: forward-control gains (k_omega >= k_v for the cone predictions).
        k_r, epsilon: headway-control gain and headway ratio, epsilon in (0, 1).
        heading: the initial heading [rad] (the robot starts at rest, facing it).
        dim: must be 2 (a unicycle drives in the plane).
    """

    kind = "unicycle"
    baselines = BASELINES

    def __init__(self, controller: str = "forward", prediction=None, *, k_v: float = 1.0,
                 k_omega: float = 1.5, k_r: float = 1.0, epsilon: float = 0.5, heading: float = 0.0,
                 max_speed: float | None = None, max_turn_rate: float | None = None, dim: int = 2):
        if dim != 2:
            raise InputError(f"a unicycle drives in a 2-D world, got a {dim}-D one")
        self.dim, self.state_size, self.max_step_size = 2, 3, UNICYCLE_STEP
        self.controller = check_controller(controller)
        self.gains = dict(k_v=check_positive_float(k_v, "k_v"), k_omega=check_positive_float(k_omega, "k_omega"),
                          k_r=check_positive_float(k_r, "k_r"), epsilon=check_epsilon(epsilon))
        self.limits = dict(max_speed=None if max_speed is None else check_positive_float(max_speed, "max_speed"),
                           max_turn_rate=None if max_turn_rate is None else
                           check_positive_float(max_turn_rate, "max_turn_rate"))
        try:
            self.heading = float(heading)
        except (TypeError, ValueError):
            raise InputError(f"heading must be a number [rad], got {heading!r}") from None
        if not np.isfinite(self.heading):
            raise InputError(f"heading must be finite, got {heading!r}")
        if prediction is None:
            prediction = "icecream" if self.controller == "forward" else "headway_circular"
        self.prediction = make_unicycle_prediction(prediction, self.controller, **self.gains)

    def __repr__(self) -> str:
        return f"Unicycle(controller={self.controller!r}, prediction={getattr(self.prediction, 'name', 'custom')!r})"

    def add_to_builder(self, builder, start, name: str = "", disturbed: bool = False) -> RobotSystems:
        """Adds the plant (at rest at ``start``, facing ``heading``) and the controller;
        ``disturbed``: the wheels slip (a WheelSlip between them, its ``slip`` input the
        RobotSystems' ``disturbance``)."""
        loop = self.add_open_loop(builder, start, name)
        if not disturbed:
            builder.Connect(loop.u_nominal, loop.u)
            return loop.systems
        wheels = builder.AddNamedSystem(system_name(name, "wheel_slip"), WheelSlip())
        builder.Connect(loop.u_nominal, wheels.u_input)
        builder.Connect(wheels.u_output, loop.u)
        loop.systems.disturbance = wheels.slip_input
        return loop.systems

    def add_open_loop(self, builder, start, name: str = "") -> OpenLoopSystems:
        """The plant (at rest at ``start``, facing ``heading``) and the controller, its (v, omega)
        not wired to the plant."""
        plant = builder.AddNamedSystem(system_name(name, "plant"), UnicyclePlant(start, self.heading))
        controller = builder.AddNamedSystem(system_name(name, "controller"),
                                            UnicycleController(self.controller, **self.gains, **self.limits))
        builder.Connect(plant.robot_state_output, controller.robot_state_input)
        systems = RobotSystems(plant=plant, controller=controller,
                               governor_position=controller.governor_position_input,
                               robot_state=plant.robot_state_output, robot_position=plant.robot_position_output,
                               turn_rate=controller.turn_rate_input, max_turn_rate=controller.max_turn_rate)
        # The controller closes on its goal at its rate: a ramp at v is trailed by v / rate.
        return OpenLoopSystems(systems, controller.u_output, plant.u_input, 1.0 / self._closing_rate())

    def _closing_rate(self) -> float:
        """[1/s]: forward control closes on its goal at k_v, headway control at k_r."""
        return self.gains["k_v"] if self.controller == "forward" else self.gains["k_r"]

    def control_inputs(self, states: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """(N, 2) the controller's (v, omega) at states (N, 3) and goals (N, 2), within its limits."""
        return np.array([limit_speeds(command(self.controller, x, y, **self.gains), self.limits["max_speed"],
                                      self.limits["max_turn_rate"]) for x, y in zip(states, goals, strict=True)])

    def input_speeds(self, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """(N,) |v| [m/s], the plant's forward speed input."""
        return np.abs(np.asarray(inputs)[:, 0])

    def filter_dynamics(self) -> PointAheadDynamics:
        return PointAheadDynamics(self._closing_rate(), **self.limits)

    def moving_future(self, horizon: float, slices: int):
        """Its future with y held, bounded in closed form (futures.UnicycleFuture)."""
        from drake_gov.futures import UnicycleFuture  # scipy.special: only among moving obstacles

        return UnicycleFuture(self, horizon, slices)

    def robust_margin(self, bounds) -> float | None:
        """delta for the ball prediction and a state estimate off by at most delta (position and
        heading): the motion stays in B(g, ||x - g||), inside B(g, ||xhat - g|| + delta), the ball
        predicted from the estimate grown by delta (the heading does not enter the ball). Wheel
        slip below 1 adds nothing under forward control (robust.margins, Unicycles: d never
        grows). None (not proved) for the other predictions and for input disturbances."""
        if bounds.disturbance > 0.0 or getattr(self.prediction, "name", None) != "ball":
            return None
        if bounds.slip > 0.0 and self.controller != "forward":
            return None
        return float(bounds.state_error)

    def rest_state(self, position) -> np.ndarray:
        """(x, y, heading)."""
        return np.r_[as_finite_vector(position, "position", 2), self.heading]

    def headings(self, states: np.ndarray) -> np.ndarray:
        """(N,) headings [rad] of (N, 3) states (for drawing)."""
        return np.asarray(states)[:, 2]

    def speeds(self, states: np.ndarray, governor: np.ndarray) -> np.ndarray:
        """(N,) |v| [m/s], the commanded forward speed."""
        return np.abs(self.control_inputs(states, governor)[:, 0])

    def describe(self) -> dict:
        return {"robot": self.kind, "controller": self.controller,
                "prediction": getattr(self.prediction, "name", type(self.prediction).__name__)}
