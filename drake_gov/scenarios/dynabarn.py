"""DynaBARN (Nair, Jiang, Xiao, "DynaBARN: Benchmarking Metric Ground Navigation in Dynamic
Environments", SSRR 2022): BARN's moving-obstacle worlds, read and made Scenarios.

A DynaBARN world is a 20 x 20 m arena with walls at x = -10 and y = +-10 (open towards +x) and
5-24 cylinders of radius 0.5 m moving on looping piecewise-linear paths; the robot starts at
(11, 0) facing pi (outside the open side) and must come within 1 m of (-9, 0) in 100 s. The
obstacles' motions are read from a keyframe file (``data/dynabarn12.json``, 12 of the 60 worlds,
recovered from the worlds' compiled Gazebo plugins: [t, x, y] keyframes, repeating with the last
keyframe's time as period and a jump back to the first keyframe, on the arena's border); the
walls from the keyframe file or a world file (``read_walls``).

Each cylinder is its circumscribed regular polygon (scenarios.barn.cylinder_polygon: the safe
side, at most 0.5 (1 / cos(pi / 16) - 1) = 9.8 mm beyond the disk). Two ways to know them
(``MODELS``): ``known`` (their paths: model (a)), ``speed`` (their shapes at each governor
update and a speed bound, the world's fastest keyframe segment; each loop's jump is announced:
geometry.moving.MovingObstacle's jumps_announced).

The score: BARN's scorer computes DynaBARN's path length as -31 m, which makes every success score
``OFFICIAL_SCORE``; the intended metric is success x OT / clip(t, 2 OT, 8 OT), OT = 20 m / 2 m/s.
"""

from __future__ import annotations

import json
import math
import os
import re

import numpy as np

from drake_gov._validation import InputError
from drake_gov.names import MOVING_ROBOTS
from drake_gov.robots.kinds import IntegratorChainConfig

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

START = (11.0, 0.0)
GOAL = (-9.0, 0.0)
#: [m]: a run has arrived within this distance of the goal (DynaBARN's).
GOAL_TOLERANCE = 1.0
TIME_LIMIT = 100.0
OBSTACLE_RADIUS = 0.5
#: OT [s]: the 20 m from start to goal at the Jackal's 2 m/s (the intended metric's optimal time).
OPTIMAL_TIME = 10.0
#: What BARN's scorer gives every DynaBARN success (its path length comes out as -31 m).
OFFICIAL_SCORE = 0.125
#: How the robot knows the obstacles (see the module docstring).
MODELS = ("known", "speed")
#: The default robot: velocity controlled, x' = -k (x - y), at most JACKAL_MAX_SPEED (BARN's
#: metric assumes the Jackal's 2 m/s; for a first-order chain the limit is exact: robots.limits;
#: a double integrator's limit bound is conservative enough to hold it near 0.7 m/s). Per model,
#: the rate k [1/s] and the horizon [s] chosen on these 12 worlds (benchmarks/README.md,
#: "DynaBARN and CrowdNav"): a speed bound's covers grow 2 m a second, so its horizon is short and the robot
#: stiffer (it must be below the rest speed by the horizon's end); known paths' do not.
JACKAL_MAX_SPEED = 2.0
ROBOT_RATES = {"known": 2.0, "speed": 4.0}
HORIZONS = {"known": 2.0, "speed": 1.0}
GOVERNOR_GAIN = 40.0
#: The Jackal-like unicycle's gains and horizon [s] per model (``robot_config(model, "unicycle")``),
#: chosen on these 12 worlds as the chain's were: its bound of the speed after the horizon decays
#: at k_v cos^2 of the heading error (futures.UnicycleFuture), so it needs a longer horizon.
UNICYCLE_GAINS = {"known": {"k_v": 4.0, "k_omega": 6.0}, "speed": {"k_v": 4.0, "k_omega": 6.0}}
UNICYCLE_HORIZONS = {"known": 4.0, "speed": 1.0}
#: The workspace reaches this far beyond the walls' outer faces and the start [m] (a bounded
#: box keeps the planner's search finite; it lies outside every wall and obstacle path).
WORKSPACE_PAD = 1.0
#: The world-file parts read: one <model> of a name ending in "_wall", its <pose> and box <size>
#: (the published files are not well-formed XML: ``<pose frame=>``, stray backslashes).
_MODEL = re.compile(r"<model\s+name\s*=\s*[\"']([^\"']*_wall)[\"']\s*>(.*?)</model>", re.S)
_POSE = re.compile(r"<pose[^>]*>([^<]*)</pose>")
_SIZE = re.compile(r"<box>\s*<size>([^<]*)</size>")


class DynaBarnError(InputError):
    """A keyframe or world file that is not DynaBARN's: names the file, the entry and what is wrong."""


def read_walls(path) -> list[dict]:
    """The static walls of a DynaBARN .world file: [{"name", "pose": [x, y, z], "size": [sx, sy, sz]}]
    (boxes centred at pose, axis-aligned: the published walls have no rotation)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as error:
        raise DynaBarnError(f"{path}: cannot read the world file ({error.strerror})") from None
    walls = []
    for name, body in _MODEL.findall(text):
        pose, size = _POSE.search(body), _SIZE.search(body)
        if pose is None or size is None:
            raise DynaBarnError(f"{path}: wall {name!r} has no <pose> or no <box><size>")
        try:
            pose_values = [float(v) for v in pose.group(1).split()]
            size_values = [float(v) for v in size.group(1).split()]
        except ValueError:
            raise DynaBarnError(f"{path}: wall {name!r}: <pose> and <size> must be numbers") from None
        if len(pose_values) < 3 or len(size_values) != 3 or any(abs(v) > 1e-12 for v in pose_values[3:]):
            raise DynaBarnError(f"{path}: wall {name!r}: expected an unrotated pose 'x y z [0 0 0]' and a size "
                                "'sx sy sz'")
        walls.append({"name": name, "pose": pose_values[:3], "size": size_values})
    if not walls:
        raise DynaBarnError(f"{path}: no <model name='..._wall'>: not a DynaBARN world file")
    return walls


def read_keyframes(path) -> dict[int, dict]:
    """The worlds of a DynaBARN keyframe file: {index: {"obstacles": [{"name", "times" (n,),
    "points" (n, 2)}], "walls": [...]}} (each world's entries checked: keyframe times increasing
    from 0, the period the last one's)."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as error:
        raise DynaBarnError(f"{path}: cannot read the keyframe file ({error.strerror})") from None
    except json.JSONDecodeError as error:
        raise DynaBarnError(f"{path}: not a JSON keyframe file ({error.msg}, line {error.lineno})") from None
    if not isinstance(data, dict) or not isinstance(data.get("worlds"), dict) or not data["worlds"]:
        raise DynaBarnError(f"{path}: expected {{'worlds': {{index: {{obstacles, walls}}}}, ...}}")
    radius = data.get("obstacle_radius", OBSTACLE_RADIUS)
    if radius != OBSTACLE_RADIUS:
        raise DynaBarnError(f"{path}: obstacle_radius must be DynaBARN's {OBSTACLE_RADIUS} m, got {radius!r}")
    worlds = {}
    for key, world in data["worlds"].items():
        where = f"{path}: worlds[{key}]"
        if not key.isdigit() or not isinstance(world, dict):
            raise DynaBarnError(f"{where}: expected an integer index and {{obstacles, walls}}")
        obstacles = []
        for j, obstacle in enumerate(world.get("obstacles") or []):
            obstacles.append(_obstacle(obstacle, f"{where}.obstacles[{j}]"))
        if not obstacles:
            raise DynaBarnError(f"{where}: no obstacles")
        walls = world.get("walls") or []
        for j, wall in enumerate(walls):
            if not (isinstance(wall, dict) and len(wall.get("pose", ())) == 3 and len(wall.get("size", ())) == 3):
                raise DynaBarnError(f"{where}.walls[{j}]: expected {{name, pose: [x, y, z], size: [sx, sy, sz]}}")
        worlds[int(key)] = {"obstacles": obstacles, "walls": walls}
    return worlds


def _obstacle(entry, where: str) -> dict:
    frames = np.asarray(entry.get("keyframes") if isinstance(entry, dict) else None, dtype=float)
    if frames.ndim != 2 or frames.shape[1] != 3 or frames.shape[0] < 2 or not np.all(np.isfinite(frames)):
        raise DynaBarnError(f"{where}: keyframes must be at least 2 finite [t, x, y] rows")
    if frames[0, 0] != 0.0 or np.any(np.diff(frames[:, 0]) <= 0.0):
        raise DynaBarnError(f"{where}: keyframe times must start at 0 and increase, got {frames[:, 0].tolist()}")
    period = entry.get("period", frames[-1, 0])
    if not isinstance(period, (int, float)) or abs(period - frames[-1, 0]) > 1e-9:
        raise DynaBarnError(f"{where}: period must be the last keyframe's time {frames[-1, 0]:g} s, got {period!r}")
    return {"name": str(entry.get("plugin", "")), "times": frames[:, 0], "points": frames[:, 1:]}


def max_speed(world: dict) -> float:
    """The world's fastest keyframe segment [m/s] (the speed bound of the ``speed`` model)."""
    return max(float(np.max(np.linalg.norm(np.diff(o["points"], axis=0), axis=1) / np.diff(o["times"])))
               for o in world["obstacles"])


def wall_polygon(wall: dict) -> np.ndarray:
    """(4, 2) the corners of a wall's box in the plane."""
    (x, y, _), (sx, sy, _) = wall["pose"], wall["size"]
    return np.array([[x - sx / 2, y - sy / 2], [x + sx / 2, y - sy / 2], [x + sx / 2, y + sy / 2],
                     [x - sx / 2, y + sy / 2]])


def dynabarn_scenario(world: dict, name: str = "dynabarn", model: str = "known", *, robot=None,
                      robot_radius: float = 0.25, period: float = 0.1, walls: list[dict] | None = None,
                      horizon: float | None = None):
    """The Scenario of one DynaBARN world (an entry of read_keyframes).

    Args:
        world: {"obstacles", "walls"}.
        model: "known" or "speed" (the module docstring).
        robot: a robot configuration; None for ``robot_config(model)``.
        robot_radius: rho [m] (the Jackal's 0.25 m).
        period: the sampled-data governor's [s].
        walls: the walls (read_walls) to use instead of the world's own.
        horizon: the certificate's horizon [s]; None for the model's (HORIZONS).
    """
    from drake_gov.geometry import World
    from drake_gov.geometry.moving import KnownPath, MovingObstacle
    from drake_gov.navigation.run_config import NavigationConfig
    from drake_gov.navigation.scenario import Scenario
    from drake_gov.scenarios.barn import cylinder_polygon

    if model not in MODELS:
        raise InputError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    walls = world["walls"] if walls is None else walls
    if not walls:
        raise InputError("a DynaBARN world needs its walls (none in the keyframe file: give walls=read_walls(...))")
    corners = [wall_polygon(w) for w in walls]
    points = np.vstack([*corners, START, GOAL])
    workspace = (points.min(axis=0) - WORKSPACE_PAD, points.max(axis=0) + WORKSPACE_PAD)
    shape = cylinder_polygon(np.zeros(2), OBSTACLE_RADIUS)
    bound = max_speed(world)
    movers = [MovingObstacle(KnownPath(shape, o["times"], o["points"], loop=True), known=model == "known",
                             max_speed=None if model == "known" else bound, jumps_announced=model == "speed",
                             name=o["name"] or f"obstacle {j}")
              for j, o in enumerate(world["obstacles"])]
    config = NavigationConfig(robot=robot_config(model) if robot is None else robot, governor_gain=GOVERNOR_GAIN,
                              governor_period=period, t_final=TIME_LIMIT,
                              horizon=HORIZONS[model] if horizon is None else horizon,
                              goal_tolerance=GOAL_TOLERANCE)
    return Scenario(World(corners, robot_radius, workspace), np.array([START, GOAL]), name, moving=movers,
                    config=config)


def robot_config(model: str = "known", robot: str = "chain"):
    """The robot's configuration for a model: ``chain``, the default first-order chain
    (config.IntegratorChainConfig), or ``unicycle``, the Jackal-like unicycle of the BARN benchmark
    (scenarios.barn.jackal) facing the goal, with UNICYCLE_GAINS (its horizon: UNICYCLE_HORIZONS)."""
    if robot == "unicycle":
        from drake_gov.scenarios.barn import jackal  # barn's module loads Drake (its World): only for this robot

        return jackal(heading=math.pi, **UNICYCLE_GAINS[model])
    if robot != "chain":
        raise InputError(f"robot must be one of {', '.join(MOVING_ROBOTS)}, got {robot!r}")
    return IntegratorChainConfig(order=1, roots=[-ROBOT_RATES[model]], max_speed=JACKAL_MAX_SPEED)


def metric(reached: bool, travel_time: float | None) -> float:
    """The intended DynaBARN metric: success x OT / clip(t, 2 OT, 8 OT), OT = OPTIMAL_TIME."""
    if not reached or travel_time is None or not math.isfinite(travel_time):
        return 0.0
    return OPTIMAL_TIME / min(max(travel_time, 2.0 * OPTIMAL_TIME), 8.0 * OPTIMAL_TIME)


def data_file() -> str:
    """The shipped keyframe file of 12 worlds (MIT: data/LICENSE-dynabarn)."""
    return os.path.join(os.path.dirname(__file__), "data", "dynabarn12.json")
