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


def comparison_robot(scenario, robot, method: str | None = None):
    """The robot a comparison runs, in a 2-D scenario: one that declares the baselines
    (Robot hooks ``baselines``, ``add_open_loop``, ...; ``method`` among them when given)."""
    robot = run_robot(scenario, robot)
    label = f"the {robot.describe().get('robot') or type(robot).__name__} robot"
    if not robot.baselines:
        raise InputError(f"no comparison method can drive {label}: it declares no baselines (the CBF-QP "
                         f"filters are built for x^(n) = u and the unicycle's point ahead of its axle)")
    if method is not None and method not in robot.baselines:
        raise InputError(f"{method} cannot drive {label} (it declares {', '.join(robot.baselines)})")
    if scenario.dim != 2:
        raise InputError(f"the comparison runs 2-D scenarios, {scenario.name or 'this one'} is {scenario.dim}-D")
    return robot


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
    return MethodRun("governor", result, robot.control_inputs(result.states, result.governor), np.array(times))


def run_baseline(scenario, robot, method: str, params: BaselineParams | None = None, *,
                 speed: float | None = None, t_final: float | None = None) -> MethodRun:
    """A baseline run: ``cbf_qp`` or ``constant_speed`` (at ``speed``, or the params' speed).

    Stops ``SETTLE_TIME`` after arrival, after DEADLOCK_TIME stalled, or at t_final
    (constant-speed tracking: at least TRACKING_SLACK after its carrot reaches the goal).
    """
    params = (params or BaselineParams()).check()
    if method not in ("cbf_qp", "constant_speed"):
        raise InputError(f"method must be cbf_qp or constant_speed, got {method!r}")
    robot = comparison_robot(scenario, robot, method)
    t_final = scenario.t_final if t_final is None else float(t_final)
    if speed is None:
        speed = params.cbf_speed if method == "cbf_qp" else params.constant_speed
    if speed is None:
        raise InputError("constant_speed needs a speed (or use fastest_safe_speed)")
    if method == "constant_speed":  # its carrot alone takes L / v: never a timeout by construction
        t_final = max(t_final, path_length(scenario.path) / speed + TRACKING_SLACK)
    builder = DiagramBuilder()
    parts = robot.add_open_loop(builder, scenario.start)
    systems = parts.systems
    if method == "cbf_qp" and params.nominal == "goal":
        target = builder.AddNamedSystem("carrot", ConstantVectorSource(scenario.goal)).get_output_port()
    else:
        carrot = builder.AddNamedSystem("carrot", CarrotReference(
            scenario.path, speed, params.max_lead if method == "cbf_qp" else None, speed * parts.lag))
        builder.Connect(systems.robot_position, carrot.robot_position_input)
        target = carrot.carrot_position_output
    builder.Connect(target, systems.governor_position)
    cbf = None
    step = robot.max_step_size
    if method == "cbf_qp":
        cbf = builder.AddNamedSystem("cbf_qp", _filter(scenario.world, robot, params))
        builder.Connect(parts.u_nominal, cbf.u_nominal_input)
        builder.Connect(systems.robot_state, cbf.robot_state_input)
        builder.Connect(cbf.u_output, parts.u)
        u_port = cbf.u_output
        step = min(step, params.cbf_period)
    else:
        builder.Connect(parts.u_nominal, parts.u)
        u_port = parts.u_nominal
    logged = {"robot_state": systems.robot_state, "robot_position": systems.robot_position, "carrot": target,
              "u": u_port}
    loggers = {k: LogVectorOutput(port, builder, publish_period=LOG_PERIOD) for k, port in logged.items()}
    diagram = builder.Build()
    config = SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=step, use_error_control=False)
    position_port, state_port = systems.robot_position, systems.robot_state
    stall = {"since": 0.0}

    def deadlock(root):  # stalled: the log shows it; stop (not once arrived: it settles)
        state_context = state_port.get_system().GetMyContextFromRoot(root)
        u_context = u_port.get_system().GetMyContextFromRoot(root)

        def check(arrived):
            if arrived:
                return None
            t = root.get_time()
            state, u = state_port.Eval(state_context), u_port.Eval(u_context)
            if robot.input_speeds(state[None, :], u[None, :])[0] >= DEADLOCK_SPEED:
                stall["since"] = t
            elif t - stall["since"] > DEADLOCK_TIME + LOG_PERIOD:
                return "deadlocked"
            return None
        return check

    loop = run_loop(diagram, config, position_port, scenario.start, scenario.goal, t_final,
                    label=f"{scenario.name or 'scenario'} ({method})", stop=deadlock)
    simulator, wall = loop.simulator, loop.wall_time_s
    context = simulator.get_context()
    logs = {k: logger.FindLog(context) for k, logger in loggers.items()}
    times = np.asarray(logs["robot_state"].sample_times()).copy()
    states, positions, targets, inputs = (np.asarray(logs[k].data()).T.copy() for k in logged)
    speeds = robot.input_speeds(states, inputs)
    result = _result(scenario, robot, times, states, positions, targets, speeds, loop.travel_time, wall,
                     simulator, context, method)
    return MethodRun(method, result, inputs, None if cbf is None else np.array(cbf.log.step_times),
                     None if cbf is None else cbf.log, float(speed))


def _filter(world, robot, params):
    """The robot's CBF-QP filter (imported here: OSQP's program, only for this method)."""
    from drake_gov.baselines.cbf_qp import cbf_filter  # OSQP's program: only for this method

    return cbf_filter(world, robot.filter_dynamics(), period=params.cbf_period, cutoff=params.cutoff,
                      max_input=params.max_input, lookahead=params.lookahead)


def _result(scenario, robot, times, states, positions, targets, speeds, travel_time, wall, simulator, context,
            method) -> NavigationResult:
    labels = robot.describe()  # simulate's labels
    return NavigationResult(
        times=times, states=states, positions=positions, governor=targets, safety_level=np.full(times.size, np.nan),
        speeds=speeds, dim=scenario.dim, travel_time=travel_time,
        **clearance_figures(scenario.world, times, positions),  # simulate's rule
        max_speed=float(np.max(speeds)), wall_time_s=wall, steps=int(simulator.get_integrator().get_num_steps_taken()),
        sim_time=context.get_time(), scenario=scenario.name, prediction=method, robot=str(labels.get("robot", "")),
        order=labels.get("order"), headings=None if robot.headings is None else robot.headings(states))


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
           "deadlock_time", "comparison_robot", "DEADLOCK_SPEED", "DEADLOCK_TIME"]
