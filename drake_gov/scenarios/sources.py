"""World sources: every kind of world a run is made on, in one registry (as robots are).

A run's scenario is a plain entry, a dict ``{"kind": SOURCE, ...}`` (picklable: campaigns send
it to Dask workers, which build the world there); a source turns it into a Scenario, labels it
for tables, tells its dimension before any world is built, and reads the ``SOURCE:ARG`` text of
the command line and of campaign files (``random:7``, ``barn_like:3``, ``barn:world_0.world``).
The built-in sources are registered here; a package adds its own with ``register_world_source``
in a module named by an entry point of the group ``drake_gov.worlds`` (drake_gov.plugins).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

from drake_gov._validation import InputError
from drake_gov.plugins import load_plugins
from drake_gov.scenarios.builtin import load_builtin, scenario_dim

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


@dataclass(frozen=True)
class WorldSource:
    """A kind of world.

    Attributes:
        name: the entries' ``kind`` and the ``NAME:`` of ``NAME:ARG``.
        build: entry (dict) -> Scenario.
        label: entry -> a short label for rows and tables.
        dim: entry -> the world's dimension, without building it (runs are checked first).
        parse: ARG (text) -> entry, for ``NAME:ARG``; None for a source that has no such form.
        describe: one line for ``drake-gov list``.
    """

    name: str
    build: Callable
    label: Callable
    dim: Callable
    parse: Callable | None = None
    describe: str = ""


_SOURCES: dict[str, WorldSource] = {}


def register_world_source(source: WorldSource) -> WorldSource:
    """Registers a world source (public API: a package's own register the same way).

    Raises:
        ValueError: a name already registered, or one with a ':' (it separates NAME:ARG).
    """
    if not isinstance(source, WorldSource):
        raise InputError(f"register_world_source takes a WorldSource, got {type(source).__name__}")
    if not source.name or ":" in source.name or source.name in _SOURCES:
        raise InputError(f"world source name {source.name!r} is empty, has a ':' or is already registered")
    for member in ("build", "label", "dim"):
        if not callable(getattr(source, member)):
            raise InputError(f"world source {source.name!r}: {member} must be callable (entry) -> ...")
    _SOURCES[source.name] = source
    return source


def unregister_world_source(name: str) -> None:
    """Removes a registered world source (tests)."""
    _SOURCES.pop(name, None)


def world_sources() -> list[WorldSource]:
    """Every registered world source, the built-in ones first (plug-ins loaded on first use)."""
    load_plugins("drake_gov.worlds")
    return list(_SOURCES.values())


def world_source(name: str) -> WorldSource:
    """The registered world source ``name``; a clear error naming the registered ones."""
    load_plugins("drake_gov.worlds")
    if name not in _SOURCES:
        raise InputError(f"world source must be one of {', '.join(_SOURCES)}, got {name!r}")
    return _SOURCES[name]


def parse_source(text: str) -> dict | None:
    """The entry of ``NAME:ARG`` for a registered source NAME that reads an ARG; None when
    ``text`` is not of that form (a built-in name, a file path: C:\\ or ./a:b is a path)."""
    name, colon, argument = text.partition(":")
    if not colon or os.path.exists(text):
        return None
    load_plugins("drake_gov.worlds")
    source = _SOURCES.get(name)
    if source is None or source.parse is None:
        return None
    return source.parse(argument)


def build_scenario(entry: dict):
    """The Scenario of a plain entry (its source's build)."""
    return world_source(entry["kind"]).build(entry)


# ------------------------------------------------------------------ built-in sources
def _builtin(entry):
    return load_builtin(entry["name"])


def _builtin_dim(entry):
    return scenario_dim(entry["name"])


def _file(entry):
    from drake_gov.config import load_scenario

    return load_scenario(entry["path"])


def _barn(entry):
    from drake_gov.scenarios import barn

    return barn.load_barn(entry["path"], robot_radius=entry.get("robot_radius", barn.JACKAL_RADIUS))


def _barn_like(entry):
    from drake_gov.scenarios import barn

    return barn.barn_like(entry["seed"], entry.get("fill", 0.25), entry.get("smoothing", 1),
                          robot_radius=entry.get("robot_radius", barn.JACKAL_RADIUS))


def _random(entry):
    from drake_gov.scenarios.random import random_world  # Drake: loaded where used

    options = {k: entry[k] for k in ("obstacles", "robot_radius", "margin", "method") if k in entry}
    return random_world(entry["seed"], entry.get("dim", 2), **options)


def _random_moving(entry):
    from drake_gov.scenarios.moving import random_moving_world  # Drake: loaded where used

    options = {k: entry[k] for k in ("obstacles", "movers", "known", "dim") if k in entry}
    if "speed" in entry:
        options["speed"] = tuple(entry["speed"])
    return random_moving_world(entry["seed"], **options)


def _integer(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise InputError(f"{what}: expected an integer seed after the ':', got {text!r}") from None


def _random_parse(text: str, kind: str = "random") -> dict:
    seed, _, dim = text.partition(",")
    what = f"{kind}:SEED[,DIM]"
    dim = _integer(dim, what) if dim else 2
    if dim not in (2, 3):
        raise InputError(f"{what}: the dimension after the seed must be 2 or 3, got {dim}")
    return {"kind": kind, "seed": _integer(seed, what), "dim": dim}


for _source in (
        WorldSource("builtin", _builtin, lambda e: e["name"], _builtin_dim,
                    lambda text: {"kind": "builtin", "name": text},
                    "a built-in scenario by name (builtin:cluttered, or just cluttered)"),
        WorldSource("file", _file, lambda e: e["path"], lambda e: _file(e).dim,
                    lambda text: {"kind": "file", "path": os.path.abspath(text)},
                    "a scenario file (file:room.yaml, or just room.yaml)"),
        WorldSource("barn", _barn, lambda e: os.path.splitext(os.path.basename(e["path"]))[0], lambda e: 2,
                    lambda text: {"kind": "barn", "path": os.path.abspath(text)},
                    "a BARN Gazebo world file (barn:world_0.world)"),
        WorldSource("barn_like", _barn_like, lambda e: f"barn_like-{e['seed']}", lambda e: 2,
                    lambda text: {"kind": "barn_like", "seed": _integer(text, "barn_like:SEED")},
                    "a generated BARN-like world (barn_like:SEED)"),
        WorldSource("random", _random, lambda e: f"random{e.get('dim', 2)}d-{e['seed']}", lambda e: e.get("dim", 2),
                    _random_parse, "a reproducible random world (random:SEED or random:SEED,3)"),
        WorldSource("random_moving", _random_moving,
                    lambda e: f"random_moving{'_3d' if e.get('dim', 2) == 3 else ''}-{e['seed']}",
                    lambda e: e.get("dim", 2), lambda text: _random_parse(text, "random_moving"),
                    "a random world with people (3-D: flying cubes) crossing its path (random_moving:SEED[,3])")):
    register_world_source(_source)
