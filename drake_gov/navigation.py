"""The closed loop: the five blocks wired into one Drake diagram, and running it.

    planner --r(y)--> governor <--sigma-- safety <--X-- plant <--u-- controller
       ^                 | y                 ^                          ^
       +-----------------+-------------------+--------------------------+
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import (ApplySimulatorConfig, GetIntegrationSchemes, Simulator,
                                      SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import LogVectorOutput

from drake_gov._validation import check_positive_float, check_positive_int
from drake_gov.control import PhDController, default_roots
from drake_gov.governor import ReferenceGovernor
from drake_gov.plant import IntegratorChainPlant
from drake_gov.planner import PathPursuitPlanner, check_path
from drake_gov.prediction import make_prediction
from drake_gov.safety import SafetyAssessment
from drake_gov.world import World

#: Simulated seconds between logged samples.
LOG_PERIOD = 0.05
#: The robot has arrived when ||x - x*|| <= this [m].
ARRIVAL_TOLERANCE = 0.01
#: Simulated seconds to keep running after arrival.
SETTLE_TIME = 1.0
#: Integrator chosen with benchmarks/bench_integrator.py (and checked by
#: tests/test_navigation.py::test_travel_time_converged): fixed-step RK2 at the
#: log period keeps travel times within 0.1% of runge_kutta5 at accuracy 1e-8 and
#: costs 0.6x the error-controlled RK3, because logging forces a step every
#: LOG_PERIOD anyway. Fastest setting measured that stays within 0.5%.
DEFAULT_INTEGRATOR = "runge_kutta2"


def default_step(roots) -> float:
    """Fixed step [s]: the log period, shortened for fast PhD roots (|h r| <= 0.25)."""
    return min(LOG_PERIOD, 0.25 / float(np.max(np.abs(roots))))


class Scenario:
    """A world and a reference path through it (the last waypoint is the goal).

    Args:
        world: the World.
        path: (m, d) waypoints, checked to be clear of inflated obstacles.
        name: a label for tables and files.
    """

    def __init__(self, world: World, path, name: str = ""):
        self.world = world
        self.path = check_path(path, world)
        self.name = str(name)

    @property
    def dim(self) -> int:
        return self.world.dim

    @property
    def start(self) -> np.ndarray:
        return self.path[0].copy()

    @property
    def goal(self) -> np.ndarray:
        return self.path[-1].copy()

    def __repr__(self) -> str:
        return f"Scenario(name={self.name!r}, world={self.world!r}, waypoints={len(self.path)})"


def build_navigation_diagram(scenario: Scenario, order: int, prediction, *, roots=None,
                             governor_gain: float = 4.0, path_gain: float = 1.0,
                             meshcat=None, log_period: float | None = LOG_PERIOD,
                             visualizer_period: float = LOG_PERIOD):
    """Wires planner, governor, safety, controller and plant into a Diagram.

    The robot starts at rest at the path's first waypoint, the governor there too
    (the default context). Subsystems are named ``plant``, ``controller``,
    ``safety``, ``governor``, ``planner`` and, when logging, ``state_logger``,
    ``governor_logger`` and ``safety_logger``.

    Args:
        scenario: the Scenario.
        order: n >= 1.
        prediction: "lyapunov", "vandermonde", or a prediction object.
        roots: (n,) PhD roots; None for n evenly spaced over [-2, -1].
        governor_gain: k_g > 0.
        path_gain: k_P > 0.
        meshcat: a ``pydrake.geometry.Meshcat`` to draw the run in, or None.
        log_period: seconds between logged samples, or None for no loggers.
        visualizer_period: seconds between meshcat frames; the log period by
            default, so that frames add no integrator steps (results do not change).

    Returns:
        The built ``Diagram``.
    """
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario must be a drake_gov.Scenario, got {type(scenario).__name__}")
    order = check_positive_int(order, "order")
    if roots is None:
        roots = default_roots(order)
    roots = np.atleast_1d(np.asarray(roots))
    if roots.size != order:
        raise ValueError(f"roots must have order = {order} entries, got {roots.size}")
    dim = scenario.dim
    prediction = make_prediction(prediction, order, dim, roots)
    builder = DiagramBuilder()
    plant = builder.AddSystem(IntegratorChainPlant(order, dim, initial_position=scenario.start))
    controller = builder.AddSystem(PhDController.from_roots(roots, dim))
    safety = builder.AddSystem(SafetyAssessment(scenario.world, prediction))
    governor = builder.AddSystem(ReferenceGovernor(dim, governor_gain, initial_position=scenario.start))
    planner = builder.AddSystem(PathPursuitPlanner(scenario.path, scenario.world, path_gain))
    builder.Connect(plant.state_output, controller.state_input)
    builder.Connect(plant.state_output, safety.state_input)
    builder.Connect(governor.position_output, controller.goal_input)
    builder.Connect(governor.position_output, safety.governor_input)
    builder.Connect(governor.position_output, planner.governor_input)
    builder.Connect(controller.u_output, plant.u_input)
    builder.Connect(safety.safety_level_output, governor.safety_level_input)
    builder.Connect(planner.reference_output, governor.reference_input)
    if log_period is not None:
        log_period = check_positive_float(log_period, "log_period")
        for name, port in (("state_logger", plant.state_output),
                           ("governor_logger", governor.position_output),
                           ("safety_logger", safety.safety_level_output)):
            LogVectorOutput(port, builder, publish_period=log_period).set_name(name)
    if meshcat is not None:
        from drake_gov.visualization.meshcat import add_meshcat_visualizer

        add_meshcat_visualizer(builder, meshcat, scenario, prediction, plant=plant,
                               governor=governor, safety=safety, period=visualizer_period)
    diagram = builder.Build()
    diagram.set_name(f"navigation_{scenario.name or 'scenario'}_n{order}_{getattr(prediction, 'name', 'custom')}")
    return diagram


@dataclass
class NavigationResult:
    """What one governed run did. Arrays are per logged sample (every LOG_PERIOD s)."""

    times: np.ndarray  # (N,) [s]
    states: np.ndarray  # (N, n*d)
    governor: np.ndarray  # (N, d) [m]
    safety_level: np.ndarray  # (N,) [m]
    speeds: np.ndarray  # (N,) ||x'|| (for n = 1, ||u||) [m/s]
    order: int
    dim: int
    travel_time: float | None  # first time ||x - x*|| <= ARRIVAL_TOLERANCE [s]
    min_clearance: float  # min over samples of world.clearance(x) [m]
    max_speed: float  # max ||x'|| (for n = 1, ||u||) [m/s]
    wall_time_s: float
    steps: int
    sim_time: float  # simulated seconds
    scenario: str = ""
    prediction: str = ""
    warnings: list = field(default_factory=list)

    @property
    def reached(self) -> bool:
        return self.travel_time is not None

    @property
    def positions(self) -> np.ndarray:
        """(N, d) robot positions [m]."""
        return self.states[:, :self.dim]

    @property
    def realtime_factor(self) -> float:
        return self.sim_time / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def summary(self) -> dict:
        """A JSON-serialisable dict of the run's figures."""
        return {
            "travel_time": None if self.travel_time is None else float(self.travel_time),
            "reached": bool(self.reached),
            "min_clearance": float(self.min_clearance),
            "max_speed": float(self.max_speed),
            "wall_time_s": float(self.wall_time_s),
            "steps": int(self.steps),
            "sim_time": float(self.sim_time),
            "realtime_factor": float(self.realtime_factor),
            "samples": int(self.times.size),
            "warnings": list(self.warnings),
        }

    def save(self, path) -> None:
        """Writes the result to an .npz file."""
        meta = {k: getattr(self, k) for k in ("order", "dim", "travel_time", "min_clearance",
                                                "max_speed", "wall_time_s", "steps", "sim_time",
                                                "scenario", "prediction", "warnings")}
        np.savez(path, times=self.times, states=self.states, governor=self.governor,
                 safety_level=self.safety_level, speeds=self.speeds, meta=np.array(json.dumps(meta)))

    @classmethod
    def load(cls, path) -> "NavigationResult":
        """Reads a result written by :meth:`save`."""
        with np.load(path, allow_pickle=False) as data:
            meta = json.loads(str(data["meta"]))
            return cls(times=data["times"], states=data["states"], governor=data["governor"],
                       safety_level=data["safety_level"], speeds=data["speeds"], **meta)


def _prediction_label(prediction) -> str:
    return prediction if isinstance(prediction, str) else getattr(prediction, "name", type(prediction).__name__)


def simulate(scenario: Scenario, order: int, prediction, *, t_final: float = 300.0, roots=None,
             governor_gain: float = 4.0, path_gain: float = 1.0, meshcat=None,
             integrator: str = DEFAULT_INTEGRATOR, accuracy: float | None = None,
             max_step_size: float | None = None, settle_time: float = SETTLE_TIME,
             stop_at_arrival: bool = True) -> NavigationResult:
    """Runs the governed robot along the scenario's path.

    Stops ``settle_time`` after the robot first comes within ARRIVAL_TOLERANCE
    of the goal, or at ``t_final``.

    Args:
        scenario: the Scenario.
        order: n >= 1.
        prediction: "lyapunov", "vandermonde", or a prediction object.
        t_final: simulated seconds at most (> 0).
        roots, governor_gain, path_gain, meshcat: as build_navigation_diagram.
        integrator: a Drake integration scheme name (SimulatorConfig).
        accuracy: None for fixed steps of max_step_size; a number for error
            control at that accuracy.
        max_step_size: [s]; None for default_step(roots).
        settle_time: seconds to run on after arrival.
        stop_at_arrival: False to always run to t_final.

    Returns:
        A NavigationResult.
    """
    t_final = check_positive_float(t_final, "t_final")
    if accuracy is not None:
        accuracy = check_positive_float(accuracy, "accuracy")
    order = check_positive_int(order, "order")
    if roots is None:
        roots = default_roots(order)
    max_step_size = default_step(roots) if max_step_size is None else \
        check_positive_float(max_step_size, "max_step_size")
    schemes = GetIntegrationSchemes()
    if integrator not in schemes:
        raise ValueError(f"integrator must be one of {schemes}, got {integrator!r}")
    if not (isinstance(settle_time, (int, float)) and 0.0 <= settle_time < math.inf):
        raise ValueError(f"settle_time must be a finite number >= 0, got {settle_time!r}")
    diagram = build_navigation_diagram(scenario, order, prediction, roots=roots,
                                       governor_gain=governor_gain, path_gain=path_gain,
                                       meshcat=meshcat)
    plant = diagram.GetSubsystemByName("plant")
    safety = diagram.GetSubsystemByName("safety")
    simulator = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(  # (accuracy is unused with fixed steps)
        integration_scheme=integrator, accuracy=1e-3 if accuracy is None else accuracy,
        max_step_size=max_step_size, use_error_control=accuracy is not None), simulator)
    root = simulator.get_mutable_context()
    plant_context = plant.GetMyContextFromRoot(root)
    goal = scenario.goal
    dim = scenario.dim
    arrival = {"time": None, "previous": (0.0, float(np.linalg.norm(scenario.start - goal)))}

    def monitor(context):
        t = context.get_time()
        x = plant_context.get_continuous_state_vector().CopyToVector()[:dim]
        distance = float(np.linalg.norm(x - goal))
        if arrival["time"] is None:
            if distance <= ARRIVAL_TOLERANCE:
                t0, d0 = arrival["previous"]
                # Linear interpolation of the crossing inside the last step.
                fraction = (d0 - ARRIVAL_TOLERANCE) / (d0 - distance) if d0 > distance else 1.0
                arrival["time"] = t0 + fraction * (t - t0)
            else:
                arrival["previous"] = (t, distance)
        elif stop_at_arrival and t >= arrival["time"] + settle_time:
            return EventStatus.ReachedTermination(diagram, "arrived")
        return EventStatus.DidNothing()

    simulator.set_monitor(monitor)
    if meshcat is not None:
        meshcat.StartRecording(set_visualizations_while_recording=False)
    start = time.perf_counter()
    simulator.Initialize()
    simulator.AdvanceTo(t_final)
    wall = time.perf_counter() - start
    if meshcat is not None:
        meshcat.StopRecording()
        meshcat.PublishRecording()
    context = simulator.get_context()
    state_log = diagram.GetSubsystemByName("state_logger").FindLog(context)
    governor_log = diagram.GetSubsystemByName("governor_logger").FindLog(context)
    safety_log = diagram.GetSubsystemByName("safety_logger").FindLog(context)
    times = np.asarray(state_log.sample_times()).copy()
    states = np.asarray(state_log.data()).T.copy()
    governor = np.asarray(governor_log.data()).T.copy()
    sigma = np.asarray(safety_log.data()).reshape(-1).copy()
    positions = states[:, :dim]
    clearances = [scenario.world.clearance(p) for p in positions]
    if order == 1:
        controller = diagram.GetSubsystemByName("controller")
        speeds = np.array([np.linalg.norm(controller.control(s, g)) for s, g in zip(states, governor)])
    else:
        speeds = np.linalg.norm(states[:, dim:2 * dim], axis=1)
    warnings = safety.warn.warnings + diagram.GetSubsystemByName("governor").warn.warnings \
        + diagram.GetSubsystemByName("planner").warn.warnings
    return NavigationResult(
        times=times, states=states, governor=governor, safety_level=sigma, speeds=speeds,
        order=order, dim=dim,
        travel_time=arrival["time"], min_clearance=float(np.min(clearances)),
        max_speed=float(np.max(speeds)), wall_time_s=wall,
        steps=int(simulator.get_integrator().get_num_steps_taken()), sim_time=context.get_time(),
        scenario=scenario.name, prediction=_prediction_label(prediction), warnings=warnings)
