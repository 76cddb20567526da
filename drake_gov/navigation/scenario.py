"""A scenario: a world, a reference path through it, and how to run it."""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_gov._validation import InputError
from drake_gov.geometry.moving import KnownPath, MovingObstacle
from drake_gov.geometry.world_like import as_world

# Re-exported: the defaults live with the configuration they are the defaults of.
from drake_gov.navigation.run_config import (  # noqa: E402, F401
    DEFAULT_GOVERNOR_GAIN,
    DEFAULT_PATH_GAIN,
    DEFAULT_T_FINAL,
    NavigationConfig,
)
from drake_gov.planners.path_pursuit import check_path
from drake_gov.robots.registry import make_robot

#: The run settings a Scenario takes as keywords, shorthand for its config's fields
#: ({keyword: NavigationConfig field}).
_SHORTHAND = {"robot": "robot", "governor_gain": "governor_gain", "path_gain": "path_gain",
              "simulator_config": "simulator", "t_final": "t_final", "governor_period": "governor_period",
              "sensor": "sensor"}


class Scenario:
    """A world and a reference path through it (the last waypoint is the goal), and how to run
    it (``config``). Immutable: ``scenario.replace(...)`` makes a changed copy.

    Args:
        world: the World, or any WorldLike (given WorldDefaults for what it lacks: as_world).
        path: (m, d) waypoints, checked to be clear of inflated obstacles (with a sensor, the
            world is unknown to the robot: only checked to be finite and of its dimension).
        name: a label for tables and files.
        plan: the PathPlan the path came from, when it was planned from a start and a goal.
        config: a NavigationConfig (robot, governor gain and period, path gain, sensor,
            simulator settings, t_final), or None for the defaults.
        moving: the moving obstacles (geometry.moving.MovingObstacle), () for none; a run among
            them needs a sampled-data governor (sliced_safety).
        robot, governor_gain, path_gain, simulator_config, t_final, governor_period, sensor:
            shorthand for the config's fields (``simulator_config`` is its ``simulator``),
            applied to ``config`` once here.
    """

    __slots__ = ("world", "path", "name", "plan", "config", "moving")

    def __init__(self, world, path, name: str = "", *, plan=None, config: NavigationConfig | None = None,
                 moving=(), **shorthand):
        unknown = sorted(set(shorthand) - set(_SHORTHAND))
        if unknown:
            raise InputError(f"Scenario takes no keyword {unknown[0]!r} (a NavigationConfig field is one of "
                             f"{', '.join(_SHORTHAND)})")
        config = NavigationConfig() if config is None else config
        if not isinstance(config, NavigationConfig):
            raise InputError(f"config must be a drake_gov.NavigationConfig, got {type(config).__name__}")
        changes = {_SHORTHAND[k]: v for k, v in shorthand.items() if v is not None}
        config = dataclasses.replace(config, **changes) if changes else config
        set_ = object.__setattr__
        world = as_world(world)  # a stand-in gets the defaults of what it lacks, here once
        set_(self, "world", world)
        set_(self, "path", check_path(path, world, clear=config.sensor is None))
        set_(self, "name", str(name))
        set_(self, "plan", plan)
        set_(self, "config", config)
        moving = tuple(moving)
        for index, obstacle in enumerate(moving):
            if not isinstance(obstacle, MovingObstacle):  # its truth, its model and its name are all read
                hint = " (wrap it: MovingObstacle(path, known=...))" if isinstance(obstacle, KnownPath) else ""
                raise InputError(f"moving[{index}] must be a drake_gov.geometry.moving.MovingObstacle, "
                                 f"got {type(obstacle).__name__}{hint}")
            if obstacle.dim != world.dim:
                raise InputError(f"moving[{index}] is {obstacle.dim}-D in a {world.dim}-D world")
        set_(self, "moving", moving)

    def __setattr__(self, name, value):
        raise AttributeError(f"a Scenario is immutable: scenario.replace({name}=...) makes a changed copy")

    def replace(self, **changes) -> Scenario:
        """A copy with ``changes`` to world, path, name, plan, config, moving or the config's shorthand
        fields (checked again, as a new Scenario is)."""
        fields = {key: getattr(self, key) for key in ("world", "path", "name", "plan", "config", "moving")}
        fields.update({k: v for k, v in changes.items() if k in fields})
        shorthand = {k: v for k, v in changes.items() if k not in fields}
        return Scenario(fields["world"], fields["path"], fields["name"], plan=fields["plan"],
                        config=fields["config"], moving=fields["moving"], **shorthand)

    # The config's fields, read-only, under the names a Scenario has always had.
    robot = property(lambda self: self.config.robot)
    governor_gain = property(lambda self: self.config.governor_gain)
    path_gain = property(lambda self: self.config.path_gain)
    simulator_config = property(lambda self: self.config.simulator)
    t_final = property(lambda self: self.config.t_final)
    governor_period = property(lambda self: self.config.governor_period)
    sensor = property(lambda self: self.config.sensor)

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


def run_robot(scenario, robot=None, *, order=None, prediction=None, roots=None, kind=None, config=None):
    """The Robot of a run on ``scenario``, resolved once (drake_gov.robots.registry.make_robot).

    Args:
        scenario: the Scenario (its ``robot`` configuration is the default).
        robot: a Robot or a robot configuration, or None for the scenario's;
            an int is the short form's order.
        order, prediction, roots, kind: overrides; a prediction name or an
            order picks the robot kind that takes it (see make_robot).
        config: the NavigationConfig whose robot is the default; None for the scenario's.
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
    default = (scenario.config if config is None else config).robot
    return make_robot(default, scenario.dim, kind=kind, order=order, prediction=prediction, roots=roots)
