"""BARN benchmark worlds (Perille, Truong, Xiao, Stone, "Benchmarking Metric Ground Navigation",
SSRR 2020): the Gazebo ``.world`` files, a BARN-like generator, and the benchmark's metric.

A BARN world is static cylinders of radius 0.075 m: side walls along x = -4.425 and
x = -0.075 from y = 0 to 9.5, a bottom row at y = 0.075, and a 30 x 30 grid of 0.15 m
cells between y = 5 and 9.5 filled by a cellular automaton. The robot starts at (-2, 3)
facing +y; the goal is (-2, 13); the time limit is 100 s. Each cylinder becomes its
circumscribed regular polygon (the safe side): it holds the disk and reaches at most
r (1 / cos(pi / k) - 1) beyond it (k = CIRCLE_SIDES: 1.4 mm for r = 0.075 m).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree

import numpy as np

from drake_gov._validation import InputError
from drake_gov.geometry import World
from drake_gov.robots.kinds import UnicycleConfig

#: Sides of the polygon circumscribing each cylinder.
CIRCLE_SIDES = 16
#: BARN's cylinder radius [m], start, goal and time limit.
CYLINDER_RADIUS = 0.075
START = (-2.0, 3.0)
GOAL = (-2.0, 13.0)
TIME_LIMIT = 100.0
#: The generated obstacle grid: cells, their size [m], the lowest row's lower edge [m] and
#: the left edge [m]; the side walls' x and the walls' top [m].
GRID_CELLS = 30
CELL = 0.15
GRID_BOTTOM = 5.0
GRID_LEFT = -4.5
WALL_TOP = 9.5
#: The Jackal-like default robot: BARN's Clearpath Jackal (radius about 0.25 m, at most
#: 2 m/s, which BARN's metric assumes, and 3.14 rad/s). Its gains and the governor gain
#: were chosen for the metric on generated worlds (benchmarks/README.md, "BARN").
JACKAL_RADIUS = 0.25
JACKAL_MAX_SPEED = 2.0
JACKAL_MAX_TURN_RATE = 3.14
JACKAL_GAINS = {"k_v": 4.0, "k_omega": 6.0}
GOVERNOR_GAIN = 16.0
#: The honest BARN robot (`drake-gov benchmark barn --honest`, examples/campaigns/barn_honest.yaml):
#: a double integrator held to the Jackal's 2 m/s and 2 m/s^2 (a public Jackal configuration's
#: acc_lim_x) exactly along the held motion, PhD roots that keep the robust margin small, an input
#: disturbance (an acceleration the model leaves out) and a localisation error it is certified
#: against, the sampled-data governor at 20 Hz. Why not a unicycle with acceleration limits: no margin is proved for a
#: unicycle's velocity tracking yet (robust.margins covers chains).
HONEST_ROBOT = {"order": 2, "roots": [-3.0, -6.0], "max_speed": 2.0, "max_acceleration": 2.0}
HONEST_BOUNDS = {"disturbance": 0.1, "state_error": 0.02}
HONEST_PERIOD = 0.05
#: The workspace is the box around the cylinders, the start and the goal, this much larger [m]
#: (BARN's world is open beyond them: a bounded box keeps the planner's search finite).
WORKSPACE_PAD = 1.0


class BarnWorldError(InputError):
    """A .world file that is not a BARN world: names the file and what is wrong."""


def cylinder_polygon(centre, radius: float, sides: int = CIRCLE_SIDES) -> np.ndarray:
    """(sides, 2) vertices of the regular polygon circumscribing the disk B(centre, radius)."""
    angles = (np.arange(sides) + 0.5) * 2.0 * math.pi / sides
    outer = radius / math.cos(math.pi / sides)
    return np.asarray(centre, float) + outer * np.column_stack([np.cos(angles), np.sin(angles)])


def read_cylinders(path) -> np.ndarray:
    """(n, 3) x, y, radius of the static cylinders of a BARN .world file (each model once:
    the file lists them again in its <state>)."""
    source = str(path)
    try:
        root = ElementTree.parse(path).getroot()
    except OSError as error:
        raise BarnWorldError(f"{source}: cannot read the world file ({error.strerror})") from None
    except ElementTree.ParseError as error:
        raise BarnWorldError(f"{source}: not an SDF world file ({error})") from None
    world = root.find("world")
    if world is None:
        raise BarnWorldError(f"{source}: not an SDF world file (no <world>)")
    found = []
    for model in world.findall("model"):
        radius = model.find(".//collision/geometry/cylinder/radius")
        pose = model.find("pose")
        if radius is None or pose is None:
            continue
        values = pose.text.split()
        found.append((float(values[0]), float(values[1]), float(radius.text)))
    if not found:
        raise BarnWorldError(f"{source}: no cylinder models: not a BARN world")
    return np.array(found)


def barn_world(cylinders: np.ndarray, robot_radius: float):
    """The World of cylinders (n, 3), with the workspace around them, the start and the goal."""
    obstacles = [cylinder_polygon(c[:2], c[2]) for c in cylinders]
    points = np.vstack([cylinders[:, :2], START, GOAL])
    lower, upper = points.min(axis=0) - WORKSPACE_PAD, points.max(axis=0) + WORKSPACE_PAD
    return World(obstacles, robot_radius, (lower, upper))


def jackal(**overrides):
    """The Jackal-like unicycle configuration (config.UnicycleConfig), facing the goal (+y)."""

    settings = {"heading": math.pi / 2, "max_speed": JACKAL_MAX_SPEED, "max_turn_rate": JACKAL_MAX_TURN_RATE,
                **JACKAL_GAINS, **overrides}
    return UnicycleConfig(**settings)


def barn_scenario(cylinders: np.ndarray, name: str = "barn", *, robot=None, robot_radius: float = JACKAL_RADIUS,
                  margin: float = 0.02):
    """A Scenario on a BARN world: the planned path from the start to the goal, the robot
    (default: the Jackal-like unicycle, ``jackal()``), BARN's time limit and the governor
    gain chosen for its metric."""
    from drake_gov.navigation.scenario import Scenario  # the planner's numba kernels: only when a world is built
    from drake_gov.planners.paths import plan_path  # (as above)

    world = barn_world(cylinders, robot_radius)
    plan = plan_path(world, START, GOAL, margin=margin, details=True)
    return Scenario(world, plan.waypoints, name, plan=plan, t_final=TIME_LIMIT, governor_gain=GOVERNOR_GAIN,
                    robot=robot if robot is not None else jackal())


def load_barn(path, **options):
    """The Scenario of a BARN .world file (see barn_scenario for the options)."""
    return barn_scenario(read_cylinders(path), name=str(path), **options)


def barn_metric(reached: bool, travel_time: float | None, path_length: float) -> float:
    """BARN's score: success x OT / clip(t, 2 OT, 8 OT), OT = path length / 2 (its run.py)."""
    if not reached or travel_time is None:
        return 0.0
    optimal = path_length / 2.0
    return optimal / min(max(travel_time, 2.0 * optimal), 8.0 * optimal)


def barn_like_cylinders(seed: int, fill: float = 0.25, smoothing: int = 1) -> np.ndarray:
    """(n, 3) cylinders of a BARN-like world: the walls and a 30 x 30 grid filled at random
    (``fill``) and smoothed by a cellular automaton (``smoothing`` passes: a cell is
    occupied when at least 5 of the 9 cells around and at it are), as the BARN paper
    generates its worlds. Not every such world has a path: see barn_like."""
    if not 0.0 <= fill <= 1.0:
        raise InputError(f"fill must be in [0, 1], got {fill!r}")
    if isinstance(smoothing, bool) or not isinstance(smoothing, int) or smoothing < 0:
        raise InputError(f"smoothing must be an integer >= 0, got {smoothing!r}")
    rng = np.random.default_rng(seed)
    grid = rng.uniform(size=(GRID_CELLS, GRID_CELLS)) < fill
    for _ in range(smoothing):
        padded = np.pad(grid.astype(int), 1)
        around = sum(padded[1 + i:1 + i + GRID_CELLS, 1 + j:1 + j + GRID_CELLS]
                     for i in (-1, 0, 1) for j in (-1, 0, 1))
        grid = around >= 5
    rows, cols = np.nonzero(grid)
    centres = [(GRID_LEFT + CELL * (c + 0.5), GRID_BOTTOM + CELL * (r + 0.5)) for r, c in zip(rows, cols, strict=True)]
    x_left, x_right = GRID_LEFT + 0.5 * CELL, GRID_LEFT + CELL * (GRID_CELLS - 0.5)
    heights = np.arange(0.5 * CELL, WALL_TOP, CELL)
    centres += [(x, y) for x in (x_left, x_right) for y in heights]
    centres += [(x, 0.5 * CELL) for x in np.arange(x_left + CELL, x_right - 1e-9, CELL)]
    unique = np.unique(np.round(np.array(centres), 9), axis=0)
    return np.column_stack([unique, np.full(len(unique), CYLINDER_RADIUS)])


def barn_like(seed: int, fill: float = 0.25, smoothing: int = 1, *, robot_radius: float = JACKAL_RADIUS,
              tries: int = 50, **options):
    """A BARN-like Scenario with a path for the robot: seeds seed, seed + 1000, ... are
    drawn until one has a path (at most ``tries``), so a seed always names the same world."""
    for k in range(tries):
        cylinders = barn_like_cylinders(seed + 1000 * k, fill, smoothing)
        try:
            return barn_scenario(cylinders, name=f"barn_like-{seed}", robot_radius=robot_radius, **options)
        except InputError as error:
            if "no path" not in str(error):
                raise
    raise InputError(f"no BARN-like world with a path for a robot of radius {robot_radius} m in {tries} draws "
                     f"(fill {fill}, smoothing {smoothing})")
