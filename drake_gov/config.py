"""Scenario files: dataclass schemas loaded with ``pydrake.common.yaml.yaml_load_typed``.

A scenario file (2-D or 3-D; the first obstacle kind needs no tag)::

    name: my_room
    robot_radius: 0.25
    workspace: {lower: [0, 0], upper: [12, 8]}      # optional
    obstacles:
      - !Polygon {vertices: [[1, 1], [2, 1], [2, 2]]}  # 2-D: convex hull of the vertices
      - !Polytope {vertices: [[...], ...]}             # 3-D convex hull
      - !Box {lower: [5, 5], upper: [6, 6]}            # axis-aligned, 2-D or 3-D
    path: [[0.5, 0.5], [11, 7]]                        # waypoints; the last is the goal
    # or, instead of path, a start and a goal (the path is planned when loaded):
    # start: [0.5, 0.5]
    # goal: [11, 7]
    # planner: {method: visibility, margin: 0.05}      # optional; method: visibility or gcs
    robot: {order: 3, prediction: vandermonde}         # optional: an integrator chain, or
    # robot: !Unicycle {controller: forward, prediction: icecream, heading: 0.0}
    governor_gain: 4.0                                 # optional
    governor: {period: 0.05}                           # optional: a sampled-data governor at 20 Hz
    sensor: {range: 4.0, fov: 360, beams: 360, period: 0.1, memory: true}  # optional: world unknown
    path_gain: 1.0                                     # optional
    t_final: 300                                       # optional
    simulator: {integration_scheme: runge_kutta3, accuracy: 1e-4}  # optional SimulatorConfig
    robust: {disturbance: 0.2, state_error: 0.02, latency: [0.02, 0.02], range_noise: 0.03, pose_error: 0.02}
    #        optional, needs governor.period; simulate: adversarial (default), random or none;
    #        slip: 0.2 (a unicycle's wheels: forward control, the ball prediction)
    # agents: [{name: a, start: [1, 1], goal: [9, 5]}, {name: b, path: [...], robot: !Unicycle {}}]
    #        many robots instead of path/start/goal (config_team; needs governor.period)

Unknown keys are errors; every error names the file, the entry and the reason.
The schema classes are named by their YAML tags (``Box`` here is a scenario
entry, not ``pydrake.geometry.Box``).
"""

import math
import os
import warnings
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np
from pydrake.common.yaml import yaml_dump_typed
from pydrake.systems.analysis import SimulatorConfig

from drake_gov import yaml_files
from drake_gov._validation import EntryError, InputError
from drake_gov.config_moving import MOVING_TAGS, MovingDisc, MovingPolygon, moving_obstacle
from drake_gov.config_team import AgentEntry, team_from_config
from drake_gov.geometry import World
from drake_gov.geometry.maps import load_map, map_bounds
from drake_gov.geometry.obstacles import box_vertices
from drake_gov.navigation.run_config import DEFAULT_GOVERNOR_GAIN, DEFAULT_PATH_GAIN, DEFAULT_T_FINAL, NavigationConfig
from drake_gov.navigation.scenario import Scenario
from drake_gov.planners.paths import plan_path
from drake_gov.robots import registry

# Re-exported for scripts that write configurations (config.IntegratorChainConfig(order=3)).
from drake_gov.robots.kinds import IntegratorChainConfig, QuadrotorConfig, UnicycleConfig  # noqa: F401
from drake_gov.robust.bounds import RobustBounds
from drake_gov.sensing.params import SensorParams

#: The tags of the obstacle entries, for messages that name them (robots: the registry's).
_OBSTACLE_TAGS = ("Polygon", "Polytope", "Box")
#: Entries that are lists in the schema (a single mapping there is a mistake).
_LIST_ENTRIES = ("obstacles", "path", "start", "goal", "moving_obstacles", "agents")


@dataclass
class Polygon:
    """A 2-D convex obstacle: the convex hull of its (k, 2) vertices."""

    vertices: list[list[float]] = field(default_factory=list)


@dataclass
class Polytope:
    """A 3-D convex obstacle: the convex hull of its (k, 3) vertices."""

    vertices: list[list[float]] = field(default_factory=list)


@dataclass
class Box:
    """An axis-aligned box obstacle [lower, upper], 2-D or 3-D."""

    lower: list[float] = field(default_factory=list)
    upper: list[float] = field(default_factory=list)


@dataclass
class Workspace:
    """The axis-aligned workspace box; its outside counts as obstacle."""

    lower: list[float] = field(default_factory=list)
    upper: list[float] = field(default_factory=list)


@dataclass
class Map:
    """An occupancy-grid map (ROS map_server YAML, relative to the scenario file) whose
    occupied cells are obstacles and whose border is the workspace (drake_gov.geometry.maps).

    unknown: "occupied" (the safe side, default) or "free".
    """

    file: str = ""
    unknown: str = "occupied"


@dataclass
class PathPlanner:
    """How a path is planned from ``start`` to ``goal`` (drake_gov.planners.plan_path)."""

    method: str = "visibility"
    margin: float = 0.05
    seed: int = 0


@dataclass
class Governor:
    """How the governor runs: period None for the paper's continuous-time
    governor, or T > 0 [s] for a sampled-data governor (drake_gov.SampledDataGovernor);
    among moving obstacles the horizon T [s] and its slices K (sliced_safety; None: defaults)."""

    period: Optional[float] = None
    horizon: Optional[float] = None
    slices: Optional[int] = None


@dataclass
class ScenarioConfig:
    """The schema of a scenario file (see the module docstring)."""

    name: str = ""
    robot_radius: Optional[float] = None
    workspace: Optional[Workspace] = None
    map: Optional[Map] = None
    obstacles: list[Union[Polygon, Polytope, Box]] = field(default_factory=list)
    moving_obstacles: list[Union[MovingDisc, MovingPolygon]] = field(default_factory=list)
    path: list[list[float]] = field(default_factory=list)
    start: Optional[list[float]] = None
    goal: Optional[list[float]] = None
    planner: Optional[PathPlanner] = None
    # The built-in kinds, registered when the registry loads (scenario_schema adds later ones).
    robot: registry.schema_union() = field(default_factory=registry.robot_kinds()[0].schema)
    governor_gain: float = DEFAULT_GOVERNOR_GAIN
    governor: Optional[Governor] = None
    sensor: Optional[SensorParams] = None
    path_gain: float = DEFAULT_PATH_GAIN
    t_final: float = DEFAULT_T_FINAL
    simulator: Optional[SimulatorConfig] = None
    robust: Optional[RobustBounds] = None
    agents: list[AgentEntry] = field(default_factory=list)  # many robots (config_team)


class ScenarioFileError(InputError):
    """A scenario file that cannot be loaded: names the file, the entry and the reason."""


def obstacle_points(entry) -> np.ndarray:
    """The (k, d) vertices of an obstacle entry (Polygon, Polytope or Box), checked."""
    if isinstance(entry, Box):
        return box_vertices(*_corners(entry.lower, entry.upper, "Box"))
    return _points(entry.vertices, 2 if isinstance(entry, Polygon) else 3, type(entry).__name__)


def scenario_schema():
    """The ScenarioConfig schema with every registered robot kind in ``robot:``
    (ScenarioConfig itself while only the built-in kinds are registered)."""
    return registry.with_registered_robots(ScenarioConfig)


def _points(vertices, dim: int, kind: str) -> np.ndarray:
    try:
        array = np.asarray(vertices, dtype=float)
    except ValueError:
        raise InputError(f"{kind} vertices must be a list of {dim}-D points") from None
    if array.ndim != 2 or array.shape[1] != dim:
        raise InputError(f"{kind} vertices must be a list of {dim}-D points, got shape {array.shape}")
    return array


def _corners(lower, upper, kind: str):
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    if lower.ndim != 1 or lower.size not in (2, 3) or upper.shape != lower.shape:
        raise InputError(f"{kind} lower and upper must be two points of the same dimension (2 or 3), "
                         f"got {lower.tolist()} and {upper.tolist()}")
    if np.any(upper <= lower):
        raise InputError(f"{kind} upper {upper.tolist()} must exceed lower {lower.tolist()} on every axis")
    return lower, upper


def load_typed(schema, text: str, source: str, error=None):
    """yaml_files.load_typed with the scenario file's list entries and tags (error: default
    ScenarioFileError)."""
    tags = {"obstacles": _OBSTACLE_TAGS, "moving_obstacles": MOVING_TAGS,
            "robot": tuple(k.schema.__name__ for k in registry.robot_kinds())}
    return yaml_files.load_typed(schema, text, source, ScenarioFileError if error is None else error,
                                 list_entries=_LIST_ENTRIES, tags=tags)


def read_text(path, what: str, error=None) -> str:
    """The text of a file, or ``error`` (default ScenarioFileError) "PATH: cannot read the WHAT file"."""
    return yaml_files.read_text(path, what, ScenarioFileError if error is None else error)


def load_config(text: str, source: str = "<scenario>") -> ScenarioConfig:
    """Parses a scenario file's text into a ScenarioConfig (schema checks only).

    Raises:
        ScenarioFileError: "SOURCE: ENTRY (line L): reason".
    """
    return load_typed(scenario_schema(), text, source)


def scenario_from_config(cfg: ScenarioConfig, source: str = "<scenario>", text: Optional[str] = None):
    """Builds the Scenario a ScenarioConfig describes (geometry and path checked); a file with
    ``agents`` builds a coordination.Team instead (config_team).

    Raises:
        ScenarioFileError: "SOURCE: ENTRY (line L): reason" (lines when ``text`` is given).
    """

    def fail(entry: str, reason: str):
        # Line numbers only for an error: composing the file again costs as much as loading it.
        lines = yaml_files.entry_lines(text) if text is not None else {}
        raise ScenarioFileError(f"{source}: {entry}{lines.get(entry, '')}: {reason}") from None

    if cfg.robot_radius is None:
        fail("robot_radius", "missing: expected a number > 0 [m]")
    if not (isinstance(cfg.robot_radius, (int, float)) and cfg.robot_radius > 0
            and math.isfinite(cfg.robot_radius)):
        fail("robot_radius", f"expected a finite number > 0 [m], got {cfg.robot_radius}")
    navigation = _navigation_config(cfg, fail)  # every run setting checked here, once
    obstacles = []
    for i, entry in enumerate(cfg.obstacles):
        try:
            obstacles.append(obstacle_points(entry))
        except ValueError as error:
            fail(f"obstacles[{i}]", str(error))
    workspace = None
    if cfg.workspace is not None:
        try:
            workspace = _corners(cfg.workspace.lower, cfg.workspace.upper, "workspace")
        except ValueError as error:
            fail("workspace", str(error))
    if cfg.map is not None:
        folder = os.path.dirname(os.path.abspath(source)) if os.path.exists(source) else os.getcwd()
        try:
            cells, border = map_bounds(load_map(os.path.join(folder, cfg.map.file), unknown=cfg.map.unknown))
        except InputError as error:
            fail("map", str(error))
        obstacles += cells  # the World below parses them once, with the file's obstacles
        if workspace is None:
            workspace = border
    _check_dimensions(cfg, obstacles, workspace, fail)
    if workspace is not None and np.any(np.subtract(workspace[1], workspace[0]) <= 2.0 * cfg.robot_radius):
        fail("robot_radius", f"{cfg.robot_radius:g} m: the robot's diameter must be less than the workspace's "
             f"every side ({np.round(np.subtract(workspace[1], workspace[0]), 6).tolist()} m)")
    try:
        world = World(obstacles, cfg.robot_radius, workspace)
    except InputError as error:
        fail(*_entry_of(error, "obstacles"))
    if cfg.agents:  # many robots: a coordination.Team
        return team_from_config(cfg, world, navigation, fail)
    plan = None
    if cfg.start is not None or cfg.goal is not None:
        if cfg.path:
            fail("path", "give either path or start and goal, not both")
        for key in ("start", "goal"):
            if getattr(cfg, key) is None:
                fail(key, f"missing: start and goal go together (got only {'goal' if key == 'start' else 'start'})")

        planner = cfg.planner if cfg.planner is not None else PathPlanner()
        options = {"seed": planner.seed} if planner.method == "gcs" else {}
        try:
            plan = plan_path(world, cfg.start, cfg.goal, margin=planner.margin, method=planner.method,
                             details=True, **options)
        except InputError as error:
            fail(*_entry_of(error, "planner"))
        path = plan.waypoints
    else:
        if cfg.planner is not None:
            fail("planner", "a planner needs start and goal (instead of path)")
        if len(cfg.path) < 2:
            fail("path", f"expected at least 2 waypoints (the last is the goal), or start and goal; "
                 f"got {len(cfg.path)} waypoints")
        path = np.asarray(cfg.path, dtype=float)
    try:
        registry.make_robot(cfg.robot, world.dim)  # every robot error here, with the file's line
    except InputError as error:
        fail("robot", str(error))
    if cfg.sensor is not None and world.dim != 2:
        fail("sensor", "a range sensor needs a 2-D scenario")
    moving = []
    for i, entry in enumerate(cfg.moving_obstacles):
        try:
            moving.append(moving_obstacle(entry, i))
        except InputError as error:
            fail(f"moving_obstacles[{i}]", str(error))
    try:
        return Scenario(world, path, cfg.name, plan=plan, config=navigation, moving=moving)
    except InputError as error:
        fail(*_entry_of(error, "path"))


#: The file entry of each NavigationConfig field whose value it refused.
_CONFIG_ENTRIES = {"governor_gain": "governor_gain", "path_gain": "path_gain", "t_final": "t_final",
                   "governor_period": "governor", "simulator": "simulator", "sensor": "sensor",
                   "horizon": "governor", "slices": "governor", "robust": "robust"}


def _navigation_config(cfg: ScenarioConfig, fail) -> NavigationConfig:
    """The file's run settings as a NavigationConfig; ``fail(entry, reason)`` for a bad one."""
    try:
        sliced = {} if cfg.governor is None else {k: v for k, v in (("horizon", cfg.governor.horizon),
                                                                    ("slices", cfg.governor.slices)) if v is not None}
        return NavigationConfig(robot=cfg.robot, governor_gain=cfg.governor_gain,
                                governor_period=None if cfg.governor is None else cfg.governor.period,
                                path_gain=cfg.path_gain, sensor=cfg.sensor, simulator=cfg.simulator,
                                t_final=cfg.t_final, robust=cfg.robust, **sliced)
    except InputError as error:
        text = str(error)
        field = next((f for f in _CONFIG_ENTRIES if text.startswith(f)), "sensor" if text.startswith("sensor")
                     else "governor_gain")
        reason = text.removeprefix("simulator.") if field == "simulator" else text
        fail(_CONFIG_ENTRIES[field], reason)


def _check_dimensions(cfg, obstacles: list, workspace, fail) -> None:
    """Calls ``fail(entry, reason)`` for the first entry whose dimension is not the path's (or
    the start's; the first obstacle's without either)."""
    entries = [(f"path[{j}]", len(p)) for j, p in enumerate(cfg.path)]
    entries += [(key, len(getattr(cfg, key))) for key in ("start", "goal") if getattr(cfg, key) is not None]
    entries += [(f"obstacles[{i}]", getattr(p, "vertices", p).shape[1])  # map cells are Obstacles
                for i, p in enumerate(obstacles[:len(cfg.obstacles)])]
    entries += [("map", getattr(p, "vertices", p).shape[1]) for p in obstacles[len(cfg.obstacles):]]
    entries += [("workspace", len(workspace[0]))] if workspace is not None else []
    if not entries:
        return
    reference, dim = entries[0]
    for entry, size in entries[1:]:
        if size != dim:
            fail(entry.split("[")[0] if entry.startswith("path") else entry,
                 f"{'path[' + entry.split('[')[1] + ' is' if entry.startswith('path') else 'is'} {size}-D but "
                 f"{reference} is {dim}-D: every point of a scenario (workspace, obstacles, path) is 2-D or "
                 "every one is 3-D")


def _entry_of(error, default: str) -> tuple[str, str]:
    """(file entry, reason) of a check's error: the entry an EntryError names (mapped to
    the file's key when it is a top-level one or a list item), else ``default``."""
    if isinstance(error, EntryError):
        return error.entry, error.reason
    return default, str(error)


def load_scenario(path):
    """The Scenario in a scenario file (YAML).

    Raises:
        ScenarioFileError: the file is missing or invalid (names the file, the entry, the reason).
    """
    source = str(path)
    text = read_text(path, "scenario")
    return scenario_from_config(load_config(text, source), source, text)


def dump_config(cfg: ScenarioConfig) -> str:
    """The YAML text of a ScenarioConfig (``yaml_dump_typed``)."""

    return yaml_dump_typed(cfg)


#: The robot schemas' names before they were named for what they configure (0.3; kept one
#: release, with a warning: ``drake_gov.IntegratorChain`` is the robot, this its configuration).
_RENAMED = {"IntegratorChain": "IntegratorChainConfig", "Unicycle": "UnicycleConfig"}


def __getattr__(name: str):
    if name in _RENAMED:
        warnings.warn(f"drake_gov.config.{name} is now drake_gov.config.{_RENAMED[name]} (the YAML tag "
                      f"!{name} is unchanged)", DeprecationWarning, stacklevel=2)
        return globals()[_RENAMED[name]]
    raise AttributeError(f"module 'drake_gov.config' has no attribute {name!r}")
