"""Campaign files' scenario entries that expand to many worlds: !RandomWorlds, !BarnWorlds,
!BarnLike and !MovingWorlds (their schemas and expansions; campaign.spec reads them)."""

import math
import os
from dataclasses import dataclass, field

import numpy as np

from drake_gov._validation import InputError


@dataclass
class RandomWorlds:
    """random_world scenarios; each seed draws its obstacle count and robot radius in the ranges."""

    seeds: list[int] = field(default_factory=list)
    count: int = 0
    first_seed: int = 0
    dim: int = 2
    obstacles: list[int] = field(default_factory=lambda: [15, 15])
    robot_radius: list[float] = field(default_factory=lambda: [0.2, 0.2])
    margin: float = 0.05
    method: str = "visibility"


@dataclass
class BarnWorlds:
    """BARN .world files: ``paths`` are files or folders (every ``*.world`` in them, sorted)."""

    paths: list[str] = field(default_factory=list)
    robot_radius: float = 0.25


@dataclass
class BarnLike:
    """Generated BARN-like worlds (scenarios.barn.barn_like), by ``seeds`` or ``count`` from ``first_seed``."""

    seeds: list[int] = field(default_factory=list)
    count: int = 0
    first_seed: int = 0
    fill: float = 0.25
    smoothing: int = 1
    robot_radius: float = 0.25


@dataclass
class MovingWorlds:
    """random_moving worlds (scenarios.moving.random_moving_world): by ``seeds`` or ``count``
    from ``first_seed``; each draws its obstacle and mover counts in the [min, max] ranges;
    ``speed`` [min, max] m/s; ``known``: the robot knows the movers' paths; ``dim`` 2 (people)
    or 3 (flying cubes)."""

    seeds: list[int] = field(default_factory=list)
    count: int = 0
    first_seed: int = 0
    obstacles: list[int] = field(default_factory=lambda: [8, 8])
    movers: list[int] = field(default_factory=lambda: [3, 3])
    speed: list[float] = field(default_factory=lambda: [0.5, 1.5])
    known: bool = True
    dim: int = 2


def moving_scenarios(entry: MovingWorlds, index: int) -> list[dict]:
    """The plain entries of a MovingWorlds item (each seed draws its counts from its own stream)."""
    where = f"scenarios[{index}]"
    seeds = seeds_of(entry, where)
    try:
        obstacles = _range(entry.obstacles, "obstacles", int, 0, 1000)
        movers = _range(entry.movers, "movers", int, 1, 1000)
        speed = _range(entry.speed, "speed", float, 1e-6, 100.0)
    except ValueError as error:
        raise InputError(f"{where}: {error}") from None
    if isinstance(entry.dim, bool) or entry.dim not in (2, 3):
        raise InputError(f"{where}: dim must be 2 or 3, got {entry.dim!r}")
    out = []
    for seed in seeds:
        rng = np.random.default_rng([seed, 6007])
        out.append({"kind": "random_moving", "seed": int(seed),
                    "obstacles": int(rng.integers(obstacles[0], obstacles[1] + 1)),
                    "movers": int(rng.integers(movers[0], movers[1] + 1)),
                    "speed": list(speed), "known": bool(entry.known),
                    **({} if entry.dim == 2 else {"dim": 3})})
    return out


def _range(values, name: str, kind, low, high):
    if len(values) != 2 or any(not isinstance(v, (int, float)) for v in values):
        raise InputError(f"{name} must be [min, max], got {values}")
    a, b = (kind(v) for v in values)
    if not (low <= a <= b <= high):
        raise InputError(f"{name} must be [min, max] with {low} <= min <= max <= {high}, got {values}")
    return a, b


def random_scenarios(entry: RandomWorlds, index: int) -> list[dict]:
    where = f"scenarios[{index}]"
    if entry.dim not in (2, 3):
        raise InputError(f"{where}: dim must be 2 or 3, got {entry.dim}")
    seeds = seeds_of(entry, where)
    try:
        count = _range(entry.obstacles, "obstacles", int, 0, 10_000)
        radius = _range(entry.robot_radius, "robot_radius", float, 1e-6, 10.0)
    except ValueError as error:
        raise InputError(f"{where}: {error}") from None
    if not (math.isfinite(entry.margin) and entry.margin >= 0):
        raise InputError(f"{where}: margin must be >= 0, got {entry.margin}")
    if entry.method not in ("visibility", "gcs"):
        raise InputError(f"{where}: method must be visibility or gcs, got {entry.method!r}")
    out = []
    for seed in seeds:
        # Each world's count and radius come from its own seed: reproducible, and
        # independent of which other seeds the campaign lists.
        rng = np.random.default_rng([seed, 7919])
        out.append({"kind": "random", "seed": int(seed), "dim": entry.dim,
                    "obstacles": int(rng.integers(count[0], count[1] + 1)),
                    "robot_radius": float(rng.uniform(*radius)) if radius[1] > radius[0] else radius[0],
                    "margin": entry.margin, "method": entry.method})
    return out


def seeds_of(entry, where: str) -> list[int]:
    if entry.seeds and entry.count:
        raise InputError(f"{where}: give seeds or count, not both")
    seeds = list(entry.seeds) or list(range(entry.first_seed, entry.first_seed + entry.count))
    if not seeds:
        raise InputError(f"{where}: no seeds (give seeds: [...] or count: N)")
    if any(s < 0 for s in seeds):
        raise InputError(f"{where}: seeds must be >= 0")
    return seeds


def _radius(value: float, where: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{where}: robot_radius must be a number > 0 [m], got {value}")
    return float(value)


def barn_files(paths: list[str], base: str = ".", where: str = "worlds") -> list[str]:
    """Absolute paths of the BARN .world files named by ``paths`` (files, or folders of *.world),
    each read once here (about 16 ms a file) so that a file that is not a BARN world is refused
    before any run, not reported as 100% errors after them."""
    from drake_gov.scenarios.barn import read_cylinders  # the BARN reader: loaded where used

    found = []
    for entry in paths:
        path = entry if os.path.isabs(entry) else os.path.join(base, entry)
        if os.path.isdir(path):
            inside = sorted(f for f in os.listdir(path) if f.endswith(".world"))
            if not inside:
                raise InputError(f"{where}: folder {entry!r} holds no .world files")
            found += [os.path.abspath(os.path.join(path, f)) for f in inside]
        elif os.path.isfile(path):
            found.append(os.path.abspath(path))
        else:
            raise InputError(f"{where}: {entry!r} is neither a .world file nor a folder")
    if not found:
        raise InputError(f"{where}: no paths (give paths: [a file or folder, ...])")
    for path in found:
        stamp = (path, os.stat(path).st_mtime_ns)
        if stamp in _CHECKED_WORLDS:  # read already (the CLI checks --worlds, then expands them)
            continue
        try:
            read_cylinders(path)
        except InputError as error:
            raise InputError(f"{where}: {error}") from None
        _CHECKED_WORLDS.add(stamp)
    return found


#: (path, mtime) of the BARN files barn_files has read.
_CHECKED_WORLDS: set = set()


def barn_scenarios(entry, index: int, base: str) -> list[dict]:
    where = f"scenarios[{index}]"
    radius = _radius(entry.robot_radius, where)
    if isinstance(entry, BarnWorlds):
        return [{"kind": "barn", "path": path, "robot_radius": radius}
                for path in barn_files(entry.paths, base, where)]
    if not 0.0 <= entry.fill <= 1.0:
        raise InputError(f"{where}: fill must be in [0, 1], got {entry.fill}")
    if entry.smoothing < 0:
        raise InputError(f"{where}: smoothing must be an integer >= 0, got {entry.smoothing}")
    return [{"kind": "barn_like", "seed": int(seed), "fill": float(entry.fill), "smoothing": int(entry.smoothing),
             "robot_radius": radius} for seed in seeds_of(entry, where)]
