"""Running each method on the same scenario, robot and controller gains.

- ``governor``: ``drake_gov.simulate`` itself (the rows equal ``drake-gov run``'s).
- ``cbf_qp``: the PhD controller towards a carrot on the path (or the goal), its input
  filtered by the ECBF-QP (baselines.cbf_qp) at its control period.
- ``constant_speed``: the PhD controller tracking a carrot that moves along the path
  at a constant speed, no safety layer.

All three log the same quantities at navigation's LOG_PERIOD and measure clearance
the same way, from the logged positions (``simulate``'s rule), independently of
any method's own safety check.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_gov._validation import InputError
from drake_gov.baselines.carrot import CarrotReference
from drake_gov.baselines.params import BaselineParams, check_methods
from drake_gov.navigation.diagram import LOG_PERIOD
from drake_gov.navigation.result import NavigationResult
from drake_gov.navigation.run_loop import run_loop
from drake_gov.navigation.scenario import run_robot
from drake_gov.navigation.simulate import (
    ARRIVAL_TOLERANCE,
    clearance_figures,
    simulate,
)
from drake_gov.planners.free_space import path_length
from drake_gov.robots.integrator_chain import IntegratorChain, chain_plant_diagram, phd_controller_diagram
from drake_gov.robots.unicycle import Unicycle, UnicycleController, UnicyclePlant, command, limit_speeds

#: A robot slower than this [m/s] for DEADLOCK_TIME [s], away from the goal, is deadlocked.
DEADLOCK_SPEED = 0.01
DEADLOCK_TIME = 10.0
#: Seconds a constant-speed run may take beyond its carrot's L / v (the PhD loop's settling).
TRACKING_SLACK = 30.0
#: The slowest speed the bisection tries [m/s]: below it a run takes hours.
SLOWEST_SPEED = 0.05


@dataclass
class MethodRun:
    """One method's run.

    Attributes:
        method: "governor", "cbf_qp" or "constant_speed".
        result: the NavigationResult (a baseline's ``governor`` field holds its carrot,
            its ``safety_level`` NaN: it has none).
        inputs: (N, d) the plant's input u at the logged samples [m/s^n].
        step_times: seconds per control step of what the method adds to the PhD law:
            the governor's safety level sigma(X, y) (timed again at the logged samples),
            the filter's step (half-spaces and QP, timed as it ran); None for
            constant-speed tracking (it adds nothing).
        filter_log: the CBF filter's FilterLog, else None.
        speed: the carrot's speed [m/s] (baselines), else None.
    """

    method: str
    result: NavigationResult
    inputs: np.ndarray
    step_times: np.ndarray | None = None
    filter_log: object = None
    speed: float | None = None


def comparison_robot(scenario, robot):
    """The robot a comparison runs: an integrator chain or a unicycle, in a 2-D scenario."""
    robot = run_robot(scenario, robot)
    if not isinstance(robot, (IntegratorChain, Unicycle)):
        raise InputError(f"the comparison runs integrator chains and unicycles (the CBF-QP filters are built "
                         f"for x^(n) = u and the unicycle's point ahead of its axle); got {type(robot).__name__}")
    if scenario.dim != 2:
        raise InputError(f"the comparison runs 2-D scenarios, {scenario.name or 'this one'} is {scenario.dim}-D")
    return robot


def robot_inputs(robot, states: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(N, 2) the robot controller's input towards logged goals (N, 2) at logged states: an
    integrator chain's PhD law (chain_inputs), a unicycle's (v, omega)."""
    if isinstance(robot, IntegratorChain):
        return chain_inputs(robot, states, targets)
    return np.array([limit_speeds(command(robot.controller, x, y, **robot.gains), robot.limits["max_speed"],
                                  robot.limits["max_turn_rate"]) for x, y in zip(states, targets, strict=True)])


def chain_inputs(robot: IntegratorChain, states: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """(N, d) the PhD law u = kappa_0 y - sum_i kappa_i x^(i) at logged states (N, n*d) and goals (N, d)."""
    stacked = np.asarray(states).reshape(len(states), robot.order, robot.dim)
    return robot.gains[0] * np.asarray(targets) - np.einsum("i,nid->nd", robot.gains, stacked)


def run_governor(scenario, robot, *, t_final=None, governor_gain=None) -> MethodRun:
    """The governed run (``simulate``), with its inputs and sigma's cost per evaluation."""
    robot = comparison_robot(scenario, robot)
    result = simulate(scenario, robot, t_final=t_final, governor_gain=governor_gain)
    times = []
    world, prediction = scenario.world, robot.prediction
    for state, y in zip(result.states, result.governor, strict=True):
        began = time.perf_counter()
        prediction.set_clearance(world, state, y)
        times.append(time.perf_counter() - began)
    return MethodRun("governor", result, robot_inputs(robot, result.states, result.governor), np.array(times))


def run_baseline(scenario, robot, method: str, params: BaselineParams | None = None, *,
                 speed: float | None = None, t_final: float | None = None) -> MethodRun:
    """A baseline run: ``cbf_qp`` or ``constant_speed`` (at ``speed``, or the params' speed).

    Stops ``SETTLE_TIME`` after arrival, after DEADLOCK_TIME stalled, or at t_final
    (constant-speed tracking: at least TRACKING_SLACK after its carrot reaches the goal).
    """
    params = (params or BaselineParams()).check()
    if method not in ("cbf_qp", "constant_speed"):
        raise InputError(f"method must be cbf_qp or constant_speed, got {method!r}")
    robot = comparison_robot(scenario, robot)
    t_final = scenario.t_final if t_final is None else float(t_final)
    if speed is None:
        speed = params.cbf_speed if method == "cbf_qp" else params.constant_speed
    if speed is None:
        raise InputError("constant_speed needs a speed (or use fastest_safe_speed)")
    if method == "constant_speed":  # its carrot alone takes L / v: never a timeout by construction
        t_final = max(t_final, path_length(scenario.path) / speed + TRACKING_SLACK)
    builder = DiagramBuilder()
    start, dim = scenario.start, scenario.dim
    parts = _robot_blocks(builder, robot, start)
    if method == "cbf_qp" and params.nominal == "goal":
        target = builder.AddNamedSystem("carrot", ConstantVectorSource(scenario.goal)).get_output_port()
    else:
        carrot = builder.AddNamedSystem("carrot", CarrotReference(
            scenario.path, speed, params.max_lead if method == "cbf_qp" else None, speed * parts["lag"]))
        builder.Connect(parts["robot_position"], carrot.robot_position_input)
        target = carrot.carrot_position_output
    builder.Connect(target, parts["goal_in"])
    cbf = None
    step = robot.max_step_size
    if method == "cbf_qp":
        cbf = builder.AddNamedSystem("cbf_qp", _filter(scenario.world, robot, params))
        builder.Connect(parts["u_out"], cbf.u_nominal_input)
        builder.Connect(parts["robot_state"], cbf.robot_state_input)
        builder.Connect(cbf.u_output, parts["u_in"])
        u_port = cbf.u_output
        step = min(step, params.cbf_period)
    else:
        builder.Connect(parts["u_out"], parts["u_in"])
        u_port = parts["u_out"]
    logged = {"robot_state": parts["robot_state"], "robot_position": parts["robot_position"], "carrot": target,
              "u": u_port}
    loggers = {k: LogVectorOutput(port, builder, publish_period=LOG_PERIOD) for k, port in logged.items()}
    diagram = builder.Build()
    config = SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=step, use_error_control=False)
    position_port, state_port = parts["robot_position"], parts["robot_state"]
    chain = isinstance(robot, IntegratorChain)
    stall = {"since": 0.0}

    def deadlock(root):  # stalled: the log shows it; stop (not once arrived: it settles)
        state_context = state_port.get_system().GetMyContextFromRoot(root)
        u_context = u_port.get_system().GetMyContextFromRoot(root)

        def check(arrived):
            if arrived:
                return None
            t = root.get_time()
            state = state_port.Eval(state_context)
            if chain and robot.order > 1:
                moving = np.linalg.norm(state[dim:2 * dim])  # |x'|
            else:  # a velocity-controlled chain's |u|, a unicycle's |v|
                u = u_port.Eval(u_context)
                moving = np.linalg.norm(u) if chain else abs(u[0])
            if moving >= DEADLOCK_SPEED:
                stall["since"] = t
            elif t - stall["since"] > DEADLOCK_TIME + LOG_PERIOD:
                return "deadlocked"
            return None
        return check

    loop = run_loop(diagram, config, position_port, start, scenario.goal, t_final,
                    label=f"{scenario.name or 'scenario'} ({method})", stop=deadlock)
    simulator, wall = loop.simulator, loop.wall_time_s
    context = simulator.get_context()
    logs = {k: logger.FindLog(context) for k, logger in loggers.items()}
    times = np.asarray(logs["robot_state"].sample_times()).copy()
    states, positions, targets, inputs = (np.asarray(logs[k].data()).T.copy() for k in logged)
    if not chain:
        speeds = np.abs(inputs[:, 0])  # |v|
    else:
        speeds = np.linalg.norm(states[:, dim:2 * dim], axis=1) if robot.order > 1 else np.linalg.norm(inputs, axis=1)
    result = _result(scenario, robot, times, states, positions, targets, speeds, loop.travel_time, wall,
                     simulator, context, method)
    return MethodRun(method, result, inputs, None if cbf is None else np.array(cbf.log.step_times),
                     None if cbf is None else cbf.log, float(speed))


def _robot_blocks(builder, robot, start) -> dict:
    """The robot's plant and controller, unwired to any goal: their ports by role, and the lag
    [s] by which the controller trails a goal moving at 1 m/s (the carrot's allowance)."""
    if isinstance(robot, IntegratorChain):
        plant = builder.AddNamedSystem("plant", chain_plant_diagram(robot.order, 2, start))
        controller = builder.AddNamedSystem("controller", phd_controller_diagram(robot.gains, 2))
        builder.Connect(plant.GetOutputPort("robot_state"), controller.GetInputPort("robot_state"))
        # The PhD loop trails a ramp at speed v by kappa_1 v / kappa_0 (order 1: none).
        lag = robot.gains[1] / robot.gains[0] if robot.order > 1 else 0.0
        return {"plant": plant, "robot_state": plant.GetOutputPort("robot_state"),
                "robot_position": plant.GetOutputPort("robot_position"), "u_in": plant.GetInputPort("u"),
                "goal_in": controller.GetInputPort("governor_position"), "u_out": controller.GetOutputPort("u"),
                "lag": lag}
    plant = builder.AddNamedSystem("plant", UnicyclePlant(start, robot.heading))
    controller = builder.AddNamedSystem("controller", UnicycleController(robot.controller, **robot.gains,
                                                                         **robot.limits))
    builder.Connect(plant.robot_state_output, controller.robot_state_input)
    # Forward control closes on its goal at k_v (headway at k_r): a ramp at v is trailed by v / k.
    rate = robot.gains["k_v"] if robot.controller == "forward" else robot.gains["k_r"]
    return {"plant": plant, "robot_state": plant.robot_state_output, "robot_position": plant.robot_position_output,
            "u_in": plant.u_input, "goal_in": controller.governor_position_input, "u_out": controller.u_output,
            "lag": 1.0 / rate}


def _filter(world, robot, params):
    """The robot's CBF-QP filter (imported here: OSQP's program, only for this method)."""
    from drake_gov.baselines.cbf_qp import CbfQpFilter, UnicycleCbfFilter

    if isinstance(robot, IntegratorChain):
        return CbfQpFilter(world, robot.roots, period=params.cbf_period, cutoff=params.cutoff,
                           max_input=params.max_input)
    rate = robot.gains["k_v"] if robot.controller == "forward" else robot.gains["k_r"]
    return UnicycleCbfFilter(world, rate, lookahead=params.lookahead, period=params.cbf_period, cutoff=params.cutoff,
                             **robot.limits)


def _result(scenario, robot, times, states, positions, targets, speeds, travel_time, wall, simulator, context,
            method) -> NavigationResult:
    return NavigationResult(
        times=times, states=states, positions=positions, governor=targets, safety_level=np.full(times.size, np.nan),
        speeds=speeds, dim=scenario.dim, travel_time=travel_time,
        **clearance_figures(scenario.world, times, positions),  # simulate's rule
        max_speed=float(np.max(speeds)), wall_time_s=wall, steps=int(simulator.get_integrator().get_num_steps_taken()),
        sim_time=context.get_time(), scenario=scenario.name, prediction=method, robot=robot.kind,
        order=getattr(robot, "order", None), headings=None if isinstance(robot, IntegratorChain) else states[:, 2])


def deadlock_time(times, speeds, positions, goal, *, speed: float = DEADLOCK_SPEED,
                  duration: float = DEADLOCK_TIME) -> float | None:
    """The start [s] of the first stretch of at least ``duration`` s below ``speed`` [m/s]
    while farther than ARRIVAL_TOLERANCE from the goal, from logged samples; else None."""
    away = np.linalg.norm(np.asarray(positions) - np.asarray(goal), axis=1) > ARRIVAL_TOLERANCE
    slow = (np.asarray(speeds) < speed) & away
    began = None
    for t, s in zip(np.asarray(times).tolist(), slow.tolist(), strict=True):
        if s:
            began = t if began is None else began
            if t - began >= duration - 1e-9:
                return began
        else:
            began = None
    return None


def fastest_safe_speed(scenario, robot, *, high: float = 4.0, tolerance: float = 0.02,
                       t_final: float | None = None) -> tuple[float, int]:
    """(v, runs): the fastest constant speed whose tracking run does not collide, by bisection.

    An after-the-fact best case: found by running the world many times, which a robot
    cannot do before it goes, and assuming a collision-free speed stays collision-free
    when slower (bisection's premise; the tests check the answer's own run).
    ``high`` doubles until it collides (at most 64 m/s). Stops when the bracket is
    within ``tolerance`` (relative). When even SLOWEST_SPEED collides, returns it (its
    run is the comparison's row, a collision).
    """
    runs = 0

    def safe(v):
        nonlocal runs
        runs += 1
        return not run_baseline(scenario, robot, "constant_speed", speed=v, t_final=t_final).result.collision

    low = 0.0
    while safe(high):
        low, high = high, 2.0 * high
        if high > 64.0:
            return low, runs
    while high - low > tolerance * high:
        middle = 0.5 * (low + high)
        if middle < SLOWEST_SPEED:
            return SLOWEST_SPEED, runs
        if safe(middle):
            low = middle
        else:
            high = middle
    return low, runs


def run_methods(scenario, robot=None, methods=("governor", "cbf_qp", "constant_speed"),
                params: BaselineParams | None = None, *, t_final: float | None = None,
                governor_gain: float | None = None) -> list[MethodRun]:
    """Every method on the same scenario and robot (see the module docstring)."""
    methods = check_methods(methods)
    params = (params or BaselineParams()).check()
    robot = comparison_robot(scenario, robot)
    return [run_method(scenario, robot, method, params, t_final=t_final, governor_gain=governor_gain)
            for method in methods]


def run_method(scenario, robot, method: str, params: BaselineParams, *, t_final: float | None = None,
               governor_gain: float | None = None) -> MethodRun:
    """One method's run: the governor (at ``governor_gain``), or a baseline with ``params``
    (constant speed at the bisected fastest safe speed when the params give none)."""
    if method == "governor":
        return run_governor(scenario, robot, t_final=t_final, governor_gain=governor_gain)
    speed = None
    if method == "constant_speed" and params.constant_speed is None:
        speed, _ = fastest_safe_speed(scenario, robot, t_final=t_final)
    return run_baseline(scenario, robot, method, params, speed=speed, t_final=t_final)


__all__ = ["MethodRun", "run_methods", "run_method", "run_governor", "run_baseline", "fastest_safe_speed",
           "deadlock_time", "chain_inputs", "robot_inputs", "comparison_robot", "DEADLOCK_SPEED", "DEADLOCK_TIME"]
