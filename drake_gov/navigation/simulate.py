"""Running a governed robot: Drake's Simulator, an arrival monitor, the result."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.analysis import GetIntegrationSchemes, SimulatorConfig

from drake_gov._log import logger
from drake_gov._validation import InputError, check_positive_float
from drake_gov.governor import ReferenceGovernor, governor_step_limit
from drake_gov.navigation.diagram import LOG_PERIOD, build_navigation_diagram
from drake_gov.navigation.exact_samples import dense_logs, exact_arrival, exact_clearance
from drake_gov.navigation.moving_figures import moving_figures
from drake_gov.navigation.result import NavigationResult
from drake_gov.navigation.run_config import NavigationConfig, with_overrides
from drake_gov.navigation.run_loop import (  # noqa: F401 (re-exported: their home was here)
    ARRIVAL_TOLERANCE,
    MIN_STEP_FRACTION,
    SETTLE_TIME,
    ArrivalClock,
    SimulationError,
    run_loop,
)
from drake_gov.navigation.scenario import Scenario, run_robot
from drake_gov.navigation.simulator_config import check_simulator_config  # noqa: F401 (re-exported)
from drake_gov.planners.hooks import has_stop_reason

#: Integrator chosen with benchmarks/bench_integrator.py (and checked by
#: tests/test_navigation.py::test_travel_time_converged): fixed-step RK2 at the
#: log period keeps travel times within 0.1% of runge_kutta5 at accuracy 1e-8 and
#: costs 0.6x the error-controlled RK3, because logging forces a step every
#: log period anyway. Fastest setting measured that stays within 0.5%.
DEFAULT_INTEGRATOR = "runge_kutta2"
#: Integrator steps a run may take at most. A continuous governor at a high gain
#: needs steps of q / (k_g L) (drake_gov.governor); beyond this many the run would
#: take hours, so it is refused up front and the sampled-data governor offered.
MAX_STEPS = 2_000_000


def _simulator_config(robot, simulator_config, integrator, accuracy, max_step_size):
    """The run's SimulatorConfig: the navigation config's (checked when it was made), or one
    made of integrator, accuracy and max_step_size."""
    if simulator_config is not None:
        if accuracy is not None or max_step_size is not None or integrator != DEFAULT_INTEGRATOR:
            raise InputError("give either simulator_config or integrator/accuracy/max_step_size, "
                             "not both (the scenario's simulator: entry counts as a simulator_config)")
        return simulator_config
    if accuracy is not None:
        accuracy = check_positive_float(accuracy, "accuracy")
    max_step_size = robot.max_step_size if max_step_size is None else \
        check_positive_float(max_step_size, "max_step_size")
    config = SimulatorConfig(  # (accuracy is unused with fixed steps)
        integration_scheme=integrator, accuracy=1e-3 if accuracy is None else accuracy,
        max_step_size=max_step_size, use_error_control=accuracy is not None)
    try:
        return check_simulator_config(config)
    except ValueError:
        raise InputError(f"integrator must be one of {GetIntegrationSchemes()}, got {integrator!r}") from None


def _limit_step(config, governor, robot, planner, t_final: float, notes: list):
    """The config with its step limited so that the continuous governor cannot
    jump past its safety level (drake_gov.governor), or a ValueError when that
    needs more than MAX_STEPS steps."""

    if not isinstance(governor, ReferenceGovernor):
        return config  # a sampled-data governor checks its own updates
    limit = governor_step_limit(governor.gain, robot.prediction, config.integration_scheme,
                                planner.reference_horizon)
    if config.max_step_size <= limit:
        return config
    steps = t_final / limit
    if steps > MAX_STEPS:
        raise InputError(
            f"governor_gain {governor.gain:g}: the continuous governor needs integrator steps of at "
            f"most {limit:.2g} s to stay safe, {steps:.2g} steps for t_final {t_final:g} s "
            f"(more than {MAX_STEPS:,}); use a sampled-data governor (governor_period, "
            f"--governor-period) or a gain of at most {governor.gain * MAX_STEPS / steps:.3g}")
    notes.append(f"simulate: integrator steps limited to {limit:.3g} s (from {config.max_step_size:.3g} s) "
                 f"so that the continuous governor (gain {governor.gain:g} /s, prediction "
                 f"{robot.prediction.name}) cannot jump past its safety level or its "
                 "reference's goal; "
                 "a sampled-data governor (governor_period) runs faster at high gains")

    return SimulatorConfig(
        integration_scheme=config.integration_scheme, max_step_size=limit, accuracy=config.accuracy,
        use_error_control=config.use_error_control, target_realtime_rate=config.target_realtime_rate,
        publish_every_time_step=config.publish_every_time_step)


def simulate(scenario, robot=None, prediction=None, *, config=None, order: int | None = None, planner=None,
             t_final: float | None = None, roots=None, governor_gain: float | None = None,
             path_gain: float | None = None, governor_period: float | None = None, meshcat=None,
             sensor=None, integrator: str = DEFAULT_INTEGRATOR,
             accuracy: float | None = None, max_step_size: float | None = None,
             simulator_config=None, settle_time: float = SETTLE_TIME,
             stop_at_arrival: bool = True) -> NavigationResult:
    """Runs the governed robot along the scenario's path.

    ``simulate(scenario)`` runs the scenario as its config says (its file's settings);
    ``simulate(scenario, config)`` with a NavigationConfig of your own (or ``config=``);
    ``simulate(scenario, robot)`` runs any Robot or robot configuration;
    the short form ``simulate(scenario, 3, "vandermonde")`` runs an integrator
    chain of that order with that prediction. The keyword options are shorthand for the
    config's fields, applied to it once here (``run_config.with_overrides``).
    Stops ``settle_time`` after the robot first comes within the config's
    ``goal_tolerance`` (ARRIVAL_TOLERANCE) of the goal, or at ``t_final``.

    Args:
        scenario: the Scenario.
        robot: a NavigationConfig, a Robot or robot configuration (drake_gov.config), or
            None for the config's; an int is the short form's order.
        config: the NavigationConfig; None for the scenario's (``scenario.config``).
        prediction, order, roots: overrides of the scenario's robot
            configuration (a prediction name or an order picks the kind that
            takes it; see drake_gov.robots.registry.make_robot).
        planner: a reference planner system (see add_navigation); None for path pursuit.
        t_final: simulated seconds at most; None for the scenario's (300 s by default).
        governor_gain, path_gain, governor_period, meshcat, sensor: as add_navigation
            (a sensed run ends early when its planner finds no path to the goal: the
            result's ``sensing["no_path"]``).
            With the continuous governor the integrator's step is limited to
            ``drake_gov.governor.governor_step_limit`` (noted in the result's
            warnings when that shortens it), so that no gain can make it jump
            past the safety level.
        integrator: a Drake integration scheme name.
        accuracy: None for fixed steps of max_step_size; a number for error
            control at that accuracy.
        max_step_size: [s]; None for the robot's ``max_step_size``.
        simulator_config: a Drake ``SimulatorConfig`` used as it is (instead of
            integrator / accuracy / max_step_size); None for the scenario's, if any.
        settle_time: seconds to run on after arrival.
        stop_at_arrival: False to always run to t_final.

    Returns:
        A NavigationResult (``collision`` says whether the robot ever touched
        an inflated obstacle).

    Raises:
        ValueError: a bad argument, or a continuous-governor gain that would
            need more than MAX_STEPS integrator steps.
        SimulationError: the run could not go on (non-finite state, collapsed step).
    """

    if isinstance(robot, NavigationConfig):
        if config is not None:
            raise InputError("give the NavigationConfig once (simulate(scenario, config) or config=)")
        robot, config = None, robot
    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a drake_gov.Scenario, got {type(scenario).__name__} "
                         "(drake_gov.scenarios.get_scenario loads one by name or file)")
    if not (isinstance(settle_time, (int, float)) and 0.0 <= settle_time < math.inf):
        raise InputError(f"settle_time must be a finite number >= 0, got {settle_time!r}")
    navigation = with_overrides(scenario.config if config is None else config, t_final=t_final,
                                governor_gain=governor_gain, path_gain=path_gain, governor_period=governor_period,
                                sensor=sensor, simulator=simulator_config)
    t_final = navigation.t_final
    robot = run_robot(scenario, robot, order=order, prediction=prediction, roots=roots, config=navigation)
    config = _simulator_config(robot, navigation.simulator, integrator, accuracy, max_step_size)
    diagram, handles = build_navigation_diagram(scenario, robot, config=navigation, planner=planner, meshcat=meshcat,
                                                return_handles=True)
    notes = list(handles.notes)
    config = _limit_step(config, handles.governor, robot, handles.planner_hooks, t_final, notes)
    if handles.exact_loop is not None and (navigation.simulator is not None or accuracy is not None
                                           or max_step_size is not None or integrator != DEFAULT_INTEGRATOR):
        notes.append("simulate: the robot is stepped exactly at the governor period (no integrator); "
                     "the integrator settings given are not used (exact_steps=False integrates it)")
    goal_tolerance = navigation.goal_tolerance + handles.goal_slack
    if handles.goal_slack:
        notes.append(f"simulate: arrival within {goal_tolerance:.3g} m of the goal (goal_tolerance "
                     f"{navigation.goal_tolerance:g} m + {handles.goal_slack:.3g} m, how far the bounded disturbance "
                     "may hold the robot from its governor)")
    for note in notes:  # what the run chose for itself, not a problem: the result keeps it
        logger.info(note)
    stop = None
    if has_stop_reason(handles.planner_hooks):  # a planner that may end the run (a sensed run's "no path")
        def stop(root):
            planner_context = handles.planner.GetMyContextFromRoot(root)  # found once, asked every step
            return lambda arrived: handles.planner_hooks.stop_reason(planner_context)

    loop = run_loop(diagram, config, handles.robot_position, scenario.start, scenario.goal, t_final,
                    label=scenario.name or "scenario", stop=stop, settle_time=settle_time,
                    stop_at_arrival=stop_at_arrival, goal_tolerance=goal_tolerance,
                    before=None if meshcat is None else
                    lambda: meshcat.StartRecording(set_visualizations_while_recording=False))
    simulator, wall, compiling = loop.simulator, loop.wall_time_s, loop.compile_time_s
    if meshcat is not None:
        if handles.visualizer is not None:
            handles.visualizer.flush()  # the last keyframes it held back
        meshcat.StopRecording()
        meshcat.PublishRecording()
    context = simulator.get_context()
    logs = {k: logger.FindLog(context) for k, logger in handles.loggers.items()}
    times = np.asarray(logs["robot_state"].sample_times()).copy()
    states, positions, governor = (np.asarray(logs[k].data()).T.copy()
                                   for k in ("robot_state", "robot_position", "governor_position"))
    sigma = np.asarray(logs["safety_level"].data()).reshape(-1).copy()
    extra = {k: np.asarray(logs[k].data()).T.copy() for k in handles.robot_systems.logged}  # the robot's own logs
    travel_time = loop.travel_time
    exact = handles.exact_loop
    if exact is None:
        clearance = clearance_figures(scenario.world, times, positions)
    else:  # logged at the updates: the figures and the samples between them from the exact solution
        travel_time = exact_arrival(exact, times, states, governor, scenario.goal, goal_tolerance,
                                    travel_time)
        clearance = exact_clearance(exact, scenario.world, times, states, governor)
        times, states, governor, sigma = dense_logs(exact, times, states, governor, sigma, LOG_PERIOD)
        positions = states[:, :exact.dim]  # an exact loop's state is position first
    speeds = np.asarray(robot.speeds(states, governor), dtype=float)
    labels = robot.describe()
    headings = None if robot.headings is None else robot.headings(states)
    return NavigationResult(
        times=times, states=states, positions=positions, governor=governor, safety_level=sigma,
        speeds=speeds, dim=scenario.dim, travel_time=travel_time,
        **clearance, max_speed=float(np.max(speeds)), wall_time_s=wall,
        compile_time_s=compiling,
        steps=int(simulator.get_integrator().get_num_steps_taken()), sim_time=context.get_time(),
        scenario=scenario.name, prediction=str(labels.get("prediction", "")),
        robot=str(labels.get("robot", "")), order=labels.get("order"), warnings=list(handles.warnings), notes=notes,
        headings=headings, **_sensing_summary(handles, context),
        robot_figures=robot.figures(states, extra),
        logs=extra or None,
        series=robot.series(states, extra),
        moving=None if not scenario.moving else {
            **moving_figures(scenario, times, positions, speeds),
            "holds": int(handles.governor.counts["held"]), "uncertified": int(handles.governor.counts["uncertified"]),
            "evasions": int(handles.governor.counts["evaded"])},
        robust=_robust_summary(handles))


def _robust_summary(handles) -> dict | None:
    """The result's robust figures (NavigationResult.robust), None for an exact-model run."""
    noisy = handles.sensor is not None and handles.sensor.noise is not None
    if not handles.margin and not handles.uncertainty and not noisy:
        return None
    worst = {source.what: source.worst[0] for source in handles.uncertainty if hasattr(source, "worst")}
    return {"robust_margin_m": float(handles.margin),
            "disturbance_ratio": float(worst.get("disturbance", 0.0)),
            "state_error_ratio": float(worst.get("state error", 0.0)),
            "slip_ratio": float(worst.get("slip", 0.0)),
            "holds": int(handles.governor.counts["held"])}


def clearance_figures(world, times: np.ndarray, positions: np.ndarray) -> dict:
    """A run's NavigationResult fields from its logged positions (N, d) at times (N,):
    min_clearance [m], and the first sample with clearance < 0 (collision_time [s],
    collision_position (d,)), None when there is none."""
    clearances = np.asarray(world.point_clearances(positions), dtype=float)  # one compiled call in 2-D
    hit = np.flatnonzero(clearances < 0.0)
    return {"min_clearance": float(np.min(clearances)),
            "collision_time": float(times[hit[0]]) if hit.size else None,
            "collision_position": positions[hit[0]].copy() if hit.size else None}


def _sensing_summary(handles, context) -> dict:
    """The result's sensing fields: {"replans", "explored_area", "no_path", "planner_failed",
    "stop_reason", "looks"}, the last known map
    and planned path of a sensed run (none for a run in a known world)."""
    if handles.known_space is None:
        return {}
    known = handles.known_space.known_map_output.Eval(handles.known_space.GetMyContextFromRoot(context))
    planner_context = handles.planner.GetMyContextFromRoot(context)
    plan, reason = handles.planner_hooks.plan(planner_context), handles.planner_hooks.stop_reason(planner_context)
    look = handles.look_around
    sensing = {"replans": 0 if plan is None else int(plan.replans), "no_path": bool(plan is not None and plan.no_path),
               "planner_failed": bool(plan is not None and plan.failure is not None), "stop_reason": reason,
               "explored_area": 0.0 if known is None else known.explored_area,
               "looks": 0 if look is None else look.looks(look.GetMyContextFromRoot(context))}
    return {"sensing": sensing, "known_map": known, "planned_path": None if plan is None else plan.pursuit.path}
