"""The n-th order robot x^(n) = u under PhD control, as one plug-in robot.

- ``IntegratorChainPlant``: the integrator chain, state [x; x'; ...] position first.
- ``IntegratorChain``: the plant, the PhD controller (``phd``) and a Lyapunov or
  Vandermonde motion range prediction (``predictions``), implementing
  drake_gov.robots.Robot.

These three modules are the only ones that know the state layout.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, Integrator, LinearSystem, MatrixGain, Multiplexer

from drake_gov._validation import InputError, as_finite_vector, check_positive_int
from drake_gov.robots.base import ChainDynamics, OpenLoopSystems, RobotDefaults, RobotSystems, system_name
from drake_gov.robots.limits import DerivativeLimits, LimitedPrediction
from drake_gov.robots.names import BASELINES
from drake_gov.robots.phd import companion_matrix, default_roots, phd_gains
from drake_gov.robots.predictions import make_prediction

#: The longest fixed integrator step [s]: RK2 at this step keeps travel times
#: within 0.1% of RK5 at 1e-8 for the paper's roots (benchmarks/bench_integrator.py);
#: it equals navigation's LOG_PERIOD, so logging adds no steps.
MAX_STEP = 0.05
#: Largest |h r| for the fixed step h and the fastest PhD root r: RK2 is
#: accurate to 0.1% of travel time there (benchmarks/bench_integrator.py).
STEP_ROOT_PRODUCT = 0.25


#: Highest order a run accepts. The PhD gains are the coefficients of
#: prod(lambda - r_i) and grow combinatorially: with the paper's roots, order 12
#: has gains up to 1.2e4 and a Lyapunov matrix of condition number 1.6e7; by
#: order 20 (gains 1.4e7) P is no longer numerically positive definite and the
#: Vandermonde run's states grow instead of settling, in double precision.
MAX_ORDER = 12


def default_step(roots) -> float:
    """Fixed step [s]: MAX_STEP, shortened for fast PhD roots (|h r| <= 0.25)."""
    return min(MAX_STEP, STEP_ROOT_PRODUCT / float(np.max(np.abs(roots))))


class IntegratorChainPlant(LeafSystem):
    """x^(n) = u in R^d, the n-th order robot. Order 1 is velocity control.

    Continuous state: (n*d,) stacked [x^(0); x^(1); ...; x^(n-1)], position first.

    Input ports:
        u: (d,) the n-th derivative of position.
    Output ports:
        robot_state: (n*d,) the full state (no direct feedthrough).
        robot_position: (d,) x^(0) [m] (no direct feedthrough).
    """

    def __init__(self, order: int, dim: int, initial_position=None):
        """
        Args:
            order: n >= 1, the number of integrators.
            dim: d >= 1, the workspace dimension.
            initial_position: (d,) x(0) [m] of the default state (at rest);
                zeros if None.
        """
        super().__init__()
        self.order = check_positive_int(order, "order")
        self.dim = check_positive_int(dim, "dim")
        self.u_input = self.DeclareVectorInputPort("u", self.dim)
        initial = np.zeros(self.order * self.dim)
        if initial_position is not None:
            initial[:self.dim] = as_finite_vector(initial_position, "initial_position", self.dim)
        # The model vector makes "at rest at initial_position" every context's default.
        state_index = self.DeclareContinuousState(BasicVector(initial))
        self.robot_state_output = self.DeclareStateOutputPort("robot_state", state_index)
        self.robot_position_output = self.DeclareVectorOutputPort(
            "robot_position", self.dim, self._calc_position,
            prerequisites_of_calc={self.xc_ticket()})

    def set_initial_state(self, context, state) -> None:
        """Writes a (n*d,) state into ``context`` (checked for size and finiteness)."""
        context.SetContinuousState(as_finite_vector(state, "state", self.order * self.dim))

    def _calc_position(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[:self.dim])

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        x = context.get_continuous_state_vector().CopyToVector()
        xdot = np.empty_like(x)
        xdot[:-self.dim] = x[self.dim:]
        xdot[-self.dim:] = self.u_input.Eval(context)
        derivatives.get_mutable_vector().SetFromVector(xdot)


def chain_plant_diagram(order: int, dim: int, start):
    """x^(n) = u as a Diagram of n Drake ``Integrator`` s (C++), at rest at ``start``.

    Input ports: u (d,). Output ports: robot_state (n*d,) stacked position
    first, robot_position (d,) [m]. The same system as IntegratorChainPlant.
    """

    builder = DiagramBuilder()
    levels = []
    for i in range(order):  # levels[i] integrates x^(i+1) into x^(i)
        level = builder.AddNamedSystem(f"x{i}", Integrator(dim))
        level.set_default_integral_value(np.asarray(start, float) if i == 0 else np.zeros(dim))
        levels.append(level)
    for lower, upper in zip(levels[:-1], levels[1:], strict=True):
        builder.Connect(upper.get_output_port(), lower.get_input_port())
    stack = builder.AddNamedSystem("state", Multiplexer([dim] * order))
    for i, level in enumerate(levels):
        builder.Connect(level.get_output_port(), stack.get_input_port(i))
    builder.ExportInput(levels[-1].get_input_port(), "u")
    builder.ExportOutput(stack.get_output_port(), "robot_state")
    builder.ExportOutput(levels[0].get_output_port(), "robot_position")
    return builder.Build()


def phd_controller_diagram(gains, dim: int):
    """u = -sum_i kappa_i x^(i) + kappa_0 y as a Diagram of Drake primitives (C++).

    Input ports: robot_state (n*d,), governor_position (d,). Output port: u (d,).
    The same law as PhDController (one gain matrix on the stacked [X; y]).
    """

    gains = np.asarray(gains, float)
    builder = DiagramBuilder()
    inputs = builder.AddNamedSystem("inputs", Multiplexer([gains.size * dim, dim]))
    law = builder.AddNamedSystem("law", MatrixGain(np.hstack([-np.kron(gains, np.eye(dim)),
                                                              gains[0] * np.eye(dim)])))
    builder.Connect(inputs.get_output_port(), law.get_input_port())
    builder.ExportInput(inputs.get_input_port(0), "robot_state")
    builder.ExportInput(inputs.get_input_port(1), "governor_position")
    builder.ExportOutput(law.get_output_port(), "u")
    return builder.Build()


def closed_loop_diagram(gains, dim: int, start, disturbed: bool = False):
    """The chain under PhD control as one continuous Drake ``LinearSystem`` (C++), at rest at ``start``.

    dX/dt = A (X - E y) = A X - A E y, A = K kron I_d (robots.phd), so the closed loop is
    LinearSystem(A, -A E, I, 0): the same equations as chain_plant_diagram fed by
    phd_controller_diagram, in one system (one derivative call per integrator stage, not n + 2).
    ``disturbed``: x^(n) = u + w, dX/dt = A (X - E y) + G w with G the highest-derivative slots,
    w through a second input (robust.margins).

    Input ports: governor_position (d,) [and disturbance (d,)]. Output ports: robot_state
    (n*d,), robot_position (d,).
    """
    gains = np.asarray(gains, float)
    size = gains.size * dim
    closed = np.kron(companion_matrix(gains), np.eye(dim))
    embedding = np.eye(size, dim)  # E: y in the position slots
    builder = DiagramBuilder()
    inputs = -closed @ embedding
    if disturbed:
        inputs = np.hstack([inputs, np.eye(size, dim, k=dim - size)])  # G: w in the last d slots
    loop = builder.AddNamedSystem("closed_loop", LinearSystem(closed, inputs, np.eye(size),
                                                              np.zeros((size, inputs.shape[1]))))
    rest = np.zeros(size)
    rest[:dim] = start
    loop.configure_default_state(rest)
    pick = builder.AddNamedSystem("position", MatrixGain(np.eye(dim, size)))
    builder.Connect(loop.get_output_port(), pick.get_input_port())
    if disturbed:
        stack = builder.AddNamedSystem("inputs", Multiplexer([dim, dim]))
        builder.Connect(stack.get_output_port(), loop.get_input_port())
        builder.ExportInput(stack.get_input_port(0), "governor_position")
        builder.ExportInput(stack.get_input_port(1), "disturbance")
    else:
        builder.ExportInput(loop.get_input_port(), "governor_position")
    builder.ExportOutput(loop.get_output_port(), "robot_state")
    builder.ExportOutput(pick.get_output_port(), "robot_position")
    return builder.Build()


class IntegratorChain(RobotDefaults):
    """An n-th order, fully actuated robot x^(n) = u under PhD control (a Robot).

    Args:
        order: n >= 1 (1 is velocity control, 2 acceleration, ...).
        dim: workspace dimension d (2 or 3 in a World).
        roots: (n,) PhD characteristic roots; None for the paper's n roots
            evenly spaced over [-2, -1].
        prediction: "vandermonde" (default; needs real negative roots),
            "lyapunov", or a Prediction object.
        decay: the Lyapunov prediction's D (see LyapunovEllipsoid); None for I.
        max_speed, max_acceleration: limits on |x'| [m/s] and |x''| [m/s^2] kept along
            the predicted motion by a margin in the safety level (robots.limits; a sampled-data
            governor checks them exactly along the held motion); None for none.
        separate_controller: False (the default) adds plant and PhD controller as one closed-loop
            LinearSystem named ``plant`` (``closed_loop_diagram``: the fastest to integrate);
            True as two systems, ``plant`` (x^(n) = u) and ``controller`` (u), to replace or
            probe the controller.
    """

    kind = "integrator_chain"
    baselines = BASELINES

    def __init__(self, order: int, dim: int, roots=None, prediction="vandermonde", decay=None,
                 max_speed: float | None = None, max_acceleration: float | None = None,
                 separate_controller: bool = False):
        self.order = check_positive_int(order, "order")
        if self.order > MAX_ORDER:
            raise InputError(f"order must be at most {MAX_ORDER}, got {self.order}: the PhD gains of "
                             "higher orders are too ill-conditioned to simulate in double precision")
        self.dim = check_positive_int(dim, "dim")
        roots = default_roots(self.order) if roots is None else np.atleast_1d(np.asarray(roots))
        if roots.size != self.order:
            raise InputError(f"roots must have order = {self.order} entries, got {roots.size}")
        self.roots = roots
        self.gains = phd_gains(roots)
        self.prediction = make_prediction(prediction, self.order, self.dim, roots, decay=decay)
        limits = {k: v for k, v in ((1, max_speed), (2, max_acceleration)) if v is not None}
        if limits:
            self.prediction = LimitedPrediction(self.prediction, DerivativeLimits(self.gains, self.dim, limits),
                                                exact_when_held=True)
        self.state_size = self.order * self.dim
        self.max_step_size = default_step(roots)
        if not isinstance(separate_controller, bool):
            raise InputError(f"separate_controller must be True or False, got {separate_controller!r}")
        self.separate_controller = separate_controller

    def __repr__(self) -> str:
        return (f"IntegratorChain(order={self.order}, dim={self.dim}, "
                f"prediction={getattr(self.prediction, 'name', 'custom')!r})")

    def add_to_builder(self, builder, start, name: str = "", disturbed: bool = False) -> RobotSystems:
        """Adds the plant (at rest at ``start``) and the PhD controller, wired together;
        ``disturbed``: with an input disturbance, x^(n) = u + w (RobotSystems.disturbance).

        Built from Drake's C++ primitives: one closed-loop LinearSystem (``closed_loop_diagram``;
        RobotSystems.controller None), or with ``separate_controller`` the chain of Integrators
        and the gain (``chain_plant_diagram``, ``phd_controller_diagram``). Either follows the
        equations of IntegratorChainPlant and PhDController (tests/test_composition.py compares
        the trajectories), without a Python call at any integrator stage.
        """
        start = as_finite_vector(start, "start", self.dim)
        if not self.separate_controller:
            plant = builder.AddNamedSystem(system_name(name, "plant"),
                                           closed_loop_diagram(self.gains, self.dim, start, disturbed))
            return RobotSystems(plant=plant, controller=None,
                                governor_position=plant.GetInputPort("governor_position"),
                                robot_state=plant.GetOutputPort("robot_state"),
                                robot_position=plant.GetOutputPort("robot_position"),
                                disturbance=plant.GetInputPort("disturbance") if disturbed else None)
        loop = self.add_open_loop(builder, start, name)
        disturbance = None
        if disturbed:  # u + w into the chain
            add = builder.AddNamedSystem(system_name(name, "disturbed_input"), Adder(2, self.dim))
            builder.Connect(loop.u_nominal, add.get_input_port(0))
            builder.Connect(add.get_output_port(), loop.u)
            disturbance = add.get_input_port(1)
        else:
            builder.Connect(loop.u_nominal, loop.u)
        loop.systems.disturbance = disturbance
        return loop.systems

    def add_open_loop(self, builder, start, name: str = "") -> OpenLoopSystems:
        """The chain of Integrators (at rest at ``start``) and the PhD gain, the gain's u not wired
        to the chain (``chain_plant_diagram``, ``phd_controller_diagram``)."""
        start = as_finite_vector(start, "start", self.dim)
        plant = builder.AddNamedSystem(system_name(name, "plant"),
                                       chain_plant_diagram(self.order, self.dim, start))
        controller = builder.AddNamedSystem(system_name(name, "controller"),
                                            phd_controller_diagram(self.gains, self.dim))
        builder.Connect(plant.GetOutputPort("robot_state"), controller.GetInputPort("robot_state"))
        systems = RobotSystems(plant=plant, controller=controller,
                               governor_position=controller.GetInputPort("governor_position"),
                               robot_state=plant.GetOutputPort("robot_state"),
                               robot_position=plant.GetOutputPort("robot_position"))
        # The PhD loop trails a ramp at speed v by kappa_1 v / kappa_0 (order 1: none).
        lag = self.gains[1] / self.gains[0] if self.order > 1 else 0.0
        return OpenLoopSystems(systems, controller.GetOutputPort("u"), plant.GetInputPort("u"), float(lag))

    def control_inputs(self, states: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """(N, d) the PhD law u = kappa_0 y - sum_i kappa_i x^(i) at states (N, n*d) and goals (N, d)."""
        stacked = np.asarray(states).reshape(len(states), self.order, self.dim)
        return self.gains[0] * np.asarray(goals) - np.einsum("i,nid->nd", self.gains, stacked)

    def input_speeds(self, states: np.ndarray, inputs: np.ndarray) -> np.ndarray:
        """(N,) ||x'|| [m/s]; for n = 1 ||u||, the plant's input."""
        if self.order == 1:
            return np.linalg.norm(np.asarray(inputs), axis=1)
        return np.linalg.norm(np.asarray(states)[:, self.dim:2 * self.dim], axis=1)

    def filter_dynamics(self) -> ChainDynamics:
        return ChainDynamics(self.roots)

    def exact_loop(self, period: float):
        """The closed loop stepped exactly at a sampled-data governor's period T
        (robots.exact_chain.ExactChainLoop: X_(k+1) = Ad X_k + Bd y_(k+1))."""
        from drake_gov.robots.exact_chain import exact_chain_loop  # scipy.linalg: only for sampled-data runs

        return exact_chain_loop(tuple(self.gains.tolist()), self.dim, float(period))

    def moving_future(self, horizon: float, slices: int):
        """Its future with y held, slice by slice, in closed form (futures.ChainFuture)."""
        from drake_gov.futures import ChainFuture  # scipy.linalg: only among moving obstacles

        return ChainFuture(self, horizon, slices)

    def robust_margin(self, bounds) -> float | None:
        """wbar gamma + beta delta [m] for these PhD gains (robust.margins: the proof); None with a
        slip (a wheeled robot's bound)."""
        from drake_gov.robust.margins import chain_margin  # scipy.linalg: only for robust runs

        if bounds.slip > 0.0:
            return None  # slip is a wheeled robot's (its disturbance is an input bound)
        return chain_margin(self.gains, bounds.disturbance, bounds.state_error)

    def held_state(self, state, y, duration: float) -> np.ndarray:
        """Y + e^{A s}(X - Y) at s = ``duration`` > 0 [s]: the exact loop at that period is kept per
        process, and its step matrix is e^{A s}."""
        rest = self.rest_state(y)
        return rest + self.exact_loop(duration).step_matrix @ (np.asarray(state, float) - rest)

    def rest_state(self, position) -> np.ndarray:
        """[position; 0; ...; 0], (n*d,)."""
        state = np.zeros(self.state_size)
        state[:self.dim] = as_finite_vector(position, "position", self.dim)
        return state

    def positions(self, states: np.ndarray) -> np.ndarray:
        """(N, d) positions of (N, n*d) states."""
        return np.asarray(states)[:, :self.dim]

    def speeds(self, states: np.ndarray, governor: np.ndarray) -> np.ndarray:
        """(N,) ||x'|| [m/s]; for n = 1 the commanded velocity ||u||."""
        states = np.asarray(states)
        if self.order == 1:
            # u = kappa_0 y - kappa_0 x, as PhDController.control computes it.
            u = self.gains[0] * np.asarray(governor) - self.gains[0] * states[:, :self.dim]
            return np.linalg.norm(u, axis=1)
        return np.linalg.norm(states[:, self.dim:2 * self.dim], axis=1)

    def describe(self) -> dict:
        """{"robot": "integrator_chain", "order": n, "prediction": name}."""
        return {"robot": self.kind, "order": self.order,
                "prediction": getattr(self.prediction, "name", type(self.prediction).__name__)}
