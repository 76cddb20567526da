"""Wiring: the navigation blocks added to a caller's DiagramBuilder, named and connected.

    planner --reference--> governor <--safety_level-- safety <--robot_state-- robot
       ^                      | governor_position       ^                     ^
       +----------------------+-------------------------+---------------------+
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_gov._validation import InputError, check_positive_float
from drake_gov.governor import ReferenceGovernor, SampledDataGovernor
from drake_gov.navigation.run_config import NavigationConfig, with_overrides
from drake_gov.navigation.scenario import Scenario, run_robot
from drake_gov.planners.hooks import planner_hooks
from drake_gov.planners.path_pursuit import PathPursuitPlanner
from drake_gov.robots.base import RobotSystems, system_name
from drake_gov.robots.limits import sampled_data_prediction
from drake_gov.robots.registry import make_robot
from drake_gov.robust.checks import check_robust_start, path_with_room, robust_margin
from drake_gov.safety import SafetyAssessment
from drake_gov.sensing.look_around import LOOK_AROUND_RATE, LookAround
from drake_gov.sensing.replanning import ReplanningPlanner
from drake_gov.sensing.safety import SensedSafetyAssessment

#: Simulated seconds between logged samples: the robots' own fixed steps are
#: this or a divisor of it, so logging adds no integrator steps.
LOG_PERIOD = 0.05
#: Seconds between meshcat frames (visualization.meshcat.FRAME_PERIOD, twice the
#: log period: frames add no integrator steps).
VISUALIZER_PERIOD = 2 * LOG_PERIOD


@dataclass
class NavigationHandles:
    """What ``add_navigation`` added: the systems and the ports to connect or log.

    Attributes:
        name: the prefix of every system's name ("" for none).
        scenario, robot: as given (the robot built if a configuration was given).
        robot_systems: the robot's RobotSystems (plant, controller, ports).
        safety, governor, planner: the blocks.
        planner_hooks: the planner's optional members, with defaults (planners.hooks).
        robot_state, robot_position, governor_position, safety_level, reference:
            the output ports carrying those quantities (safety_level: the safety
            assessment's sigma(X, y), or a sampled-data governor's level of its
            held position as checked at its last update).
        visualizer: the MeshcatNavigationVisualizer, or None.
        sensor, known_space: the RangeSensor and KnownFreeSpace of a run in an unknown
            world (drake_gov.sensing), or None.
        look_around: the LookAround of a sensed run whose field of view is below 360 degrees
            (sensing.look_around), or None.
        exact_loop: the robot's closed loop stepped exactly at the sampled-data governor's
            period (robots.exact_chain.ExactChainLoop), or None for an integrated plant.
        margin: the robust margin [m] every certificate keeps (robust.margins; 0: exact model).
        goal_slack: how far [m] a bounded disturbance may hold the robot from its governor (wbar
            gamma): simulate's arrival tolerance is the goal tolerance plus this.
        uncertainty: the systems realising a robust run's bounds (robust.systems), or [].
    """

    name: str
    scenario: Any
    robot: Any
    robot_systems: RobotSystems
    safety: SafetyAssessment
    governor: ReferenceGovernor
    planner: Any
    robot_state: Any
    robot_position: Any
    governor_position: Any
    safety_level: Any
    reference: Any
    visualizer: Any = None
    loggers: dict = field(default_factory=dict)
    sensor: Any = None
    known_space: Any = None
    look_around: Any = None
    planner_hooks: Any = None
    exact_loop: Any = None
    margin: float = 0.0
    goal_slack: float = 0.0
    uncertainty: list = field(default_factory=list)
    #: What the build chose for itself (a robust run's replanned path), for the result's notes.
    notes: list = field(default_factory=list)

    @property
    def plant(self):
        return self.robot_systems.plant

    @property
    def controller(self):
        return self.robot_systems.controller

    @property
    def systems(self) -> list:
        """Every system added, plant first."""
        found = [s for s in (self.plant, self.controller) if s is not None]  # an exact loop has no controller
        found += [self.safety, self.governor, self.planner]
        found += [s for s in (self.sensor, self.known_space) if s is not None]
        found += self.uncertainty
        if self.visualizer is not None:
            found.append(self.visualizer)
        return found + list(self.loggers.values())

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning the blocks logged (those that keep a ``warnings`` list)."""
        found = []
        for system in self.systems:
            found.extend(getattr(system, "warnings", ()))
        return found


def _check_port(system, kind: str, name: str, size: int):
    has = system.HasInputPort(name) if kind == "input" else system.HasOutputPort(name)
    if not has:
        raise InputError(f"planner must have a {kind} port named {name!r} (size {size}); "
                         f"{system.get_name() or type(system).__name__} has none")
    port = system.GetInputPort(name) if kind == "input" else system.GetOutputPort(name)
    if port.size() != size:
        raise InputError(f"planner port {name!r} has size {port.size()}, expected {size}")
    return port


def add_navigation(builder, scenario, robot=None, config=None, *, planner=None, name: str = "", meshcat=None,
                   visualizer_period: float = VISUALIZER_PERIOD, governor_gain: float | None = None,
                   path_gain: float | None = None, governor_period: float | None = None,
                   sensor=None) -> NavigationHandles:
    """Adds a governed robot (robot, safety, governor, planner) to ``builder``.

    Systems are named ``plant``, ``controller``, ``safety``, ``governor`` and
    ``planner``, each prefixed ``name/`` when ``name`` is given, so that several
    navigations share one builder. The robot and the governor start at rest at
    the path's first waypoint (the default context).

    Args:
        builder: a ``pydrake.systems.framework.DiagramBuilder``.
        scenario: the Scenario (world and path).
        robot: a Robot (e.g. ``drake_gov.robots.IntegratorChain``) or a robot
            configuration from ``drake_gov.config``; None for the config's.
        config: the NavigationConfig (governor gain and period, path gain, sensor, ...);
            None for the scenario's (``scenario.config``).
        planner: a system with a ``governor_position`` input and a
            ``reference`` output (both (d,)); None for the PathPursuitPlanner
            along the scenario's path (with a sensor: a ReplanningPlanner to its goal).
        name: prefix of the systems' names ("" for none).
        meshcat: a ``pydrake.geometry.Meshcat`` to draw the run in, or None.
        visualizer_period: seconds between meshcat frames (VISUALIZER_PERIOD, a
            multiple of the log period, so that frames add no integrator steps).
        governor_gain, path_gain, governor_period, sensor: shorthand for the config's
            fields (run_config.with_overrides; ``sensor=False``: the world known).

    Returns:
        NavigationHandles.
    """

    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a drake_gov.Scenario, got {type(scenario).__name__}")
    name = str(name).strip("/")
    if builder.HasSubsystemNamed(system_name(name, "governor")):
        raise InputError(f"this builder already has a navigation named {name!r}; "
                         "pass a different name= to add another")
    config = with_overrides(scenario.config if config is None else config, governor_gain=governor_gain,
                            path_gain=path_gain, governor_period=governor_period, sensor=sensor)
    dim = scenario.dim
    robot = make_robot(robot=config.robot if robot is None else robot, dim=dim)  # a Robot is only checked
    governor_gain, path_gain, governor_period = config.governor_gain, config.path_gain, config.governor_period
    sensor = config.sensor
    start = scenario.start
    if scenario.moving:
        if governor_period is None:
            raise InputError("moving obstacles need the sampled-data governor: set governor: {period: ...} "
                             "(governor_period=, --governor-period)")
        if sensor is not None:
            raise InputError("moving obstacles run in a known world for now (no sensor)")
        if config.horizon < governor_period:
            raise InputError(f"horizon {config.horizon:g} s is shorter than the governor period "
                             f"{governor_period:g} s: a certificate must last until the next update")
    margin, reach, disturbed = robust_margin(scenario, robot, config)
    delay = 0.0 if config.robust is None else config.robust.delay
    # A disturbance changes inside a period and a delayed sample falls inside one: the plant is integrated.
    exact = None if governor_period is None or not config.exact_steps or disturbed or delay else \
        robot.exact_loop(governor_period)
    if disturbed:
        parts = robot.add_to_builder(builder, start, name, disturbed=True)
    else:
        parts = robot.add_to_builder(builder, start, name) if exact is None else \
            exact.add_to_builder(builder, start, name)
    sensing = None
    if sensor is not None:
        sensing = _add_sensing(builder, scenario, robot, parts, sensor, name, config.robust)
        prediction = robot.prediction if governor_period is None else sampled_data_prediction(robot.prediction)
        safety = SensedSafetyAssessment(scenario.world, prediction, robot.state_size, margin=margin)
        safety.anchor_at_goal = bool(delay)  # its checks start from a predicted state (robust latency)
    elif scenario.moving:
        from drake_gov.sliced_safety import MovingSafetyAssessment  # only among moving obstacles

        safety = MovingSafetyAssessment(robot, scenario.world, scenario.moving, config.horizon, config.slices,
                                        evasion=config.evasion, bounds=config.robust)
        if margin:
            check_robust_start(safety, robot, start, config.robust)
    else:
        prediction = robot.prediction if governor_period is None else sampled_data_prediction(robot.prediction)
        safety = SafetyAssessment(scenario.world, prediction, robot.state_size, margin=margin)
        if margin:
            check_robust_start(safety, robot, start, config.robust)
    builder.AddNamedSystem(system_name(name, "safety"), safety)
    seen, seen_position, uncertainty = parts.robot_state, parts.robot_position, []
    if config.robust is not None and config.robust.active:
        from drake_gov.robust.systems import add_uncertainty  # only for a robust run

        seen, seen_position, uncertainty = add_uncertainty(builder, parts, robot, scenario.world, config.robust, name,
                                                           governor_period, start)
    if sensing is not None:
        builder.Connect(sensing[1].known_map_output, safety.known_map_input)
        builder.Connect(seen_position, safety.robot_position_input)
    look = None if sensor is None else _add_look_around(builder, parts, safety, sensor, start, name)
    if planner is None and sensing is not None:
        # Room for the margin, for the margin again where a disturbance holds the robot that far off
        # its governor (towards an obstacle), and for a noisy sensor's erosion of what it saw: less,
        # and a certificate may never be found there.
        erosion = 0.0 if config.robust is None else config.robust.sensing
        planner = ReplanningPlanner(scenario.world, start, scenario.goal, path_gain, sensor.period,
                                    margin + reach + erosion)
    notes = []
    if planner is None:
        path = scenario.path
        if margin > 0.0:  # a known map: the path needs the room the certificates keep
            path, note = path_with_room(scenario, margin + reach)
            if note:
                notes.append(note)
        planner = PathPursuitPlanner(path, scenario.world, path_gain)
    hooks = planner_hooks(planner)
    if governor_period is None:
        governor = ReferenceGovernor(dim, governor_gain, initial_position=start)
    else:
        lookahead = None if not delay else lambda state, y: robot.held_state(state, y, delay)
        governor = SampledDataGovernor(dim, safety, governor_gain, governor_period, initial_position=start,
                                       reference_horizon=hooks.reference_horizon, lookahead=lookahead)
    builder.AddNamedSystem(system_name(name, "governor"), governor)
    governor_in = _check_port(planner, "input", "governor_position", dim)
    reference = _check_port(planner, "output", "reference", dim)
    builder.AddNamedSystem(system_name(name, "planner"), planner)
    if sensing is not None and isinstance(planner, ReplanningPlanner):
        builder.Connect(sensing[1].known_map_output, planner.known_map_input)
    builder.Connect(seen, safety.robot_state_input)  # the estimate, in a robust run
    if delay:
        from drake_gov.robust.systems import add_reference_delay  # only for a robust run

        builder.Connect(add_reference_delay(builder, governor.governor_position_output, config.robust,
                                            governor_period, start, name), parts.governor_position)
    else:
        builder.Connect(governor.governor_position_output, parts.governor_position)
    builder.Connect(governor.governor_position_output, safety.governor_position_input)
    builder.Connect(governor.governor_position_output, governor_in)
    builder.Connect(reference, governor.reference_input)
    if isinstance(governor, SampledDataGovernor):
        # It checks its own updates, one clearance per period: its held level is the one logged.
        builder.Connect(seen, governor.robot_state_input)
        safety_level = governor.safety_level_output
        if sensing is not None:  # its checks read the known map as the safety assessment does
            builder.Connect(sensing[1].known_map_output, governor.known_map_input)
            builder.Connect(seen_position, governor.robot_position_input)
            if look is not None:
                builder.Connect(look.looking_output, governor.looking_input)
    else:
        builder.Connect(safety.safety_level_output, governor.safety_level_input)
        safety_level = safety.safety_level_output
    handles = NavigationHandles(
        name=name, scenario=scenario, robot=robot, robot_systems=parts, safety=safety,
        governor=governor, planner=planner, robot_state=parts.robot_state,
        robot_position=parts.robot_position, governor_position=governor.governor_position_output,
        safety_level=safety_level, reference=reference,
        sensor=None if sensing is None else sensing[0], known_space=None if sensing is None else sensing[1],
        look_around=look, planner_hooks=hooks, exact_loop=exact, margin=margin, goal_slack=reach,
        uncertainty=uncertainty, notes=notes)
    if meshcat is not None:
        from drake_gov.visualization.meshcat import add_meshcat_visualizer  # only with a meshcat

        handles.visualizer = add_meshcat_visualizer(builder, meshcat, handles, period=visualizer_period)
        if robot.attitudes is not None and scenario.dim == 3:  # a body with its attitude
            from drake_gov.visualization.body import MeshcatBodyVisualizer  # only with a meshcat

            prefix = handles.visualizer.prefix
            body = builder.AddNamedSystem(
                system_name(name, "body_visualizer"),
                MeshcatBodyVisualizer(meshcat, f"{prefix}/body_of_robot", robot.attitudes, robot.state_size,
                                      scenario.world.robot_radius, hide=f"{prefix}/robot"))
            builder.Connect(parts.robot_state, body.robot_state_input)
            builder.Connect(parts.robot_position, body.robot_position_input)
        if sensing is not None:  # what the run knew, growing with the playback
            from drake_gov.visualization.known_space import MeshcatKnownSpaceVisualizer  # only with a meshcat

            known_view = builder.AddNamedSystem(
                system_name(name, "known_space_visualizer"),
                MeshcatKnownSpaceVisualizer(meshcat, f"/drake_gov_known/{name or 'navigation'}", sensor.period,
                                            memory=sensor.memory, obstacles=scenario.world.convex_obstacles,
                                            world_path=handles.visualizer.world_path))
            builder.Connect(sensing[1].known_map_output, known_view.known_map_input)
            builder.Connect(sensing[0].scan_output, known_view.scan_input)
    return handles


def _add_look_around(builder, parts, safety, sensor, start, name: str):
    """The LookAround of a sensed run whose field of view is below 360 degrees, wired to the
    controller's turn-in-place input and the safety level (sensing.look_around); else None."""
    if sensor.fov >= 360.0:
        return None
    if parts.turn_rate is None:
        raise InputError(f"sensor fov {sensor.fov:g} < 360 needs a robot that can turn in place (a unicycle)")
    if not sensor.memory:
        raise InputError(f"sensor fov {sensor.fov:g} < 360 needs memory: without it the robot's own position "
                         "is on the edge of what it knows, and it cannot move")
    rate = LOOK_AROUND_RATE
    limit = parts.max_turn_rate
    if limit is not None:
        rate = min(rate, limit)
    look = builder.AddNamedSystem(system_name(name, "look_around"),
                                  LookAround(start, 2.0 * math.pi - math.radians(sensor.fov), sensor.period, rate))
    builder.Connect(look.turn_rate_output, parts.turn_rate)
    builder.Connect(look.looking_output, safety.looking_input)
    builder.Connect(safety.safety_level_output, look.safety_level_input)
    builder.Connect(parts.robot_position, look.robot_position_input)
    return look


def _add_sensing(builder, scenario, robot, parts, params, name: str, bounds=None) -> tuple:
    """The RangeSensor and KnownFreeSpace of a sensed run, added and fed by the robot (a noisy
    sensor's scans eroded by their bounds: sensing.known)."""
    from drake_gov.sensing.known import KnownFreeSpace  # shapely and the scan kernels: only for a sensed run
    from drake_gov.sensing.sensor import RangeSensor  # (as above)

    if scenario.dim != 2:
        raise InputError("a sensor needs a 2-D scenario (3-D: see docs/design.md, 'Sensing in 3-D')")
    sensor = builder.AddNamedSystem(system_name(name, "sensor"), RangeSensor(scenario.world, params, robot, bounds))
    erosion, placement = (0.0, 0.0) if bounds is None else (bounds.sensing, bounds.pose_error)
    known = builder.AddNamedSystem(system_name(name, "known_space"),
                                   KnownFreeSpace(scenario.world.robot_radius, params, erosion=erosion,
                                                  placement=placement))
    builder.Connect(parts.robot_position, sensor.robot_position_input)
    builder.Connect(parts.robot_state, sensor.robot_state_input)
    builder.Connect(sensor.scan_output, known.scan_input)
    return sensor, known


def add_loggers(builder, handles: NavigationHandles, period: float = LOG_PERIOD) -> dict:
    """Logs robot_state, robot_position, governor_position and safety_level every ``period`` s.

    A robot stepped exactly (``handles.exact_loop``) changes only at the governor's updates
    and is logged at them, whatever ``period`` says; ``simulate`` fills in the samples
    between them from the exact solution (navigation.exact_samples.dense_logs).

    Returns:
        {quantity: VectorLogSink}, also stored in ``handles.loggers``.
    """

    period = check_positive_float(period, "log_period")
    if handles.exact_loop is not None:
        period = handles.exact_loop.period
    for quantity in ("robot_state", "robot_position", "governor_position", "safety_level"):
        logger = LogVectorOutput(getattr(handles, quantity), builder, publish_period=period)
        logger.set_name(system_name(handles.name, f"{quantity}_logger"))
        handles.loggers[quantity] = logger
    for quantity, port in handles.robot_systems.logged.items():  # the robot's own quantities
        logger = LogVectorOutput(port, builder, publish_period=period)
        logger.set_name(system_name(handles.name, f"{quantity}_logger"))
        handles.loggers[quantity] = logger
    return handles.loggers


def build_navigation_diagram(scenario, robot=None, prediction=None, *, config=None, order: int | None = None,
                             roots=None, planner=None, meshcat=None, log_period: float | None = LOG_PERIOD,
                             visualizer_period: float = VISUALIZER_PERIOD, return_handles: bool = False,
                             **shorthand):
    """A Diagram of one governed run (add_navigation in a new builder, plus loggers).

    Args:
        scenario: the Scenario.
        robot, prediction, order, roots: as ``simulate`` (a NavigationConfig, a Robot or
            robot configuration, None for the config's, an int for the short form's order).
        config: the NavigationConfig, or None for the scenario's.
        planner, meshcat, visualizer_period: as add_navigation.
        log_period: seconds between logged samples, or None for no loggers.
        return_handles: also return the NavigationHandles.
        shorthand: governor_gain, path_gain, governor_period, sensor (as add_navigation).

    Returns:
        The built ``Diagram`` (and the handles when asked).
    """

    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a drake_gov.Scenario, got {type(scenario).__name__}")
    if isinstance(robot, NavigationConfig):
        robot, config = None, robot
    config = with_overrides(scenario.config if config is None else config, **shorthand)
    robot = run_robot(scenario, robot, order=order, prediction=prediction, roots=roots, config=config)
    builder = DiagramBuilder()
    handles = add_navigation(builder, scenario, robot, config, planner=planner, meshcat=meshcat,
                             visualizer_period=visualizer_period)
    if log_period is not None:
        add_loggers(builder, handles, log_period)
    diagram = builder.Build()
    label = "_".join(str(v) for v in handles.robot.describe().values())
    diagram.set_name(f"navigation_{scenario.name or 'scenario'}_{label}")
    return (diagram, handles) if return_handles else diagram
