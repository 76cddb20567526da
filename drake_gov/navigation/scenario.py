"""A scenario: a world, a reference path through it, and how to run it."""

from __future__ import annotations

import numpy as np

from drake_gov._validation import InputError, check_positive_float
from drake_gov.planners.path_pursuit import check_path
from drake_gov.robots.registry import make_robot

#: The paper's governor gain k_g [1/s] and path gain k_P [1/s].
DEFAULT_GOVERNOR_GAIN = 4.0
DEFAULT_PATH_GAIN = 1.0
#: Simulated seconds at most, unless the scenario or the caller says otherwise.
DEFAULT_T_FINAL = 300.0


class Scenario:
    """A world and a reference path through it (the last waypoint is the goal).

    Args:
        world: the World (or any WorldLike).
        path: (m, d) waypoints, checked to be clear of inflated obstacles.
        name: a label for tables and files.
        robot: the robot to run when none is given to ``simulate``: a robot
            configuration from ``drake_gov.config`` (e.g. ``config.IntegratorChain``),
            or None for the default (a second-order integrator chain, Vandermonde).
        governor_gain: k_g > 0 [1/s].
        path_gain: k_P > 0 [1/s].
        simulator_config: a Drake ``SimulatorConfig``, or None for the library's
            default (fixed-step RK2 at the robot's step).
        t_final: simulated seconds at most.
        governor_period: None for the continuous-time governor, or the period
            T > 0 [s] of a sampled-data governor.
        sensor: None (the world is known), or a ``sensing.SensorParams``: the robot
            navigates the world unknown, seeing it through that sensor.
    """

    def __init__(self, world, path, name: str = "", *, robot=None,
                 governor_gain: float = DEFAULT_GOVERNOR_GAIN, path_gain: float = DEFAULT_PATH_GAIN,
                 simulator_config=None, t_final: float = DEFAULT_T_FINAL,
                 governor_period: float | None = None, sensor=None):
        self.world = world
        self.path = check_path(path, world)
        self.name = str(name)
        self.robot = robot
        self.governor_gain = check_positive_float(governor_gain, "governor_gain")
        self.path_gain = check_positive_float(path_gain, "path_gain")
        self.simulator_config = simulator_config
        self.t_final = check_positive_float(t_final, "t_final")
        self.governor_period = None if governor_period is None else \
            check_positive_float(governor_period, "governor_period")
        self.sensor = None if sensor is None else sensor.check()
        #: The PathPlan the path came from, when it was planned from a start and a goal.
        self.plan = None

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


def run_robot(scenario, robot=None, *, order=None, prediction=None, roots=None, kind=None):
    """The Robot of a run on ``scenario``, resolved once (drake_gov.robots.registry.make_robot).

    Args:
        scenario: the Scenario (its ``robot`` configuration is the default).
        robot: a Robot or a robot configuration, or None for the scenario's;
            an int is the short form's order.
        order, prediction, roots, kind: overrides; a prediction name or an
            order picks the robot kind that takes it (see make_robot).
    """

    if not isinstance(scenario, Scenario):
        raise InputError(f"scenario must be a drake_gov.Scenario, got {type(scenario).__name__} "
                         "(drake_gov.scenarios.get_scenario loads one by name or file)")
    if isinstance(robot, (int, np.integer)) and not isinstance(robot, bool):
        if order is not None:
            raise InputError("give the order once (simulate(scenario, 3, ...) or order=3)")
        robot, order = None, int(robot)
    if robot is not None:
        if order is not None or prediction is not None or roots is not None or kind is not None:
            raise InputError("give either robot= or order/prediction/roots, not both")
        return make_robot(robot=robot, dim=scenario.dim)
    return make_robot(scenario.robot, scenario.dim, kind=kind, order=order, prediction=prediction, roots=roots)
