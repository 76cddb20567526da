"""Built-in scenarios, shipped as YAML scenario files in this package.

``get_scenario(name_or_path)`` loads a built-in by name (``corridor``, ``cluttered``,
``forest3d``, ``office``, ``drone_warehouse``), any scenario file by path, or a world source's
``NAME:ARG`` (``sources``: ``random:7``); ``scenario_text(name)``
is a built-in's file, for a user to start from (``drake-gov scenario show NAME``);
``random_world(seed, dim)`` is a reproducible random world with a planned path.
"""

from __future__ import annotations

import os

from drake_gov._validation import InputError
from drake_gov.scenarios.builtin import SCENARIOS, load_builtin, scenario_dim, scenario_text  # noqa: F401

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


def is_scenario_file(name: str) -> bool:
    """True when ``name`` looks like a path rather than a built-in name."""
    return name.lower().endswith((".yaml", ".yml")) or os.sep in name or os.path.exists(name)


def get_scenario(name: str):
    """The built-in scenario ``name`` (one of SCENARIOS), the scenario file at path ``name``, or
    a registered world source's ``NAME:ARG`` (drake_gov.scenarios.sources: ``random:7``).

    Raises:
        ValueError: an unknown name (lists the built-ins), or an invalid file
            (a ScenarioFileError naming the file, the entry and the reason).
    """
    from drake_gov import config  # Drake: this module stays light for the CLI

    if name in SCENARIOS:
        return load_builtin(name)
    from drake_gov.scenarios.sources import build_scenario, parse_source, world_sources

    sourced = parse_source(name)  # NAME:ARG of a registered world source (random:7, barn_like:3)
    if sourced is not None:
        return build_scenario(sourced)
    if is_scenario_file(name):
        return config.load_scenario(name)
    forms = ", ".join(f"{s.name}:ARG" for s in world_sources() if s.parse is not None
                      and s.name not in ("builtin", "file"))  # (those two are the names and files above)
    raise InputError(f"scenario must be one of {sorted(SCENARIOS)}, a scenario file (.yaml) or a world "
                     f"source's NAME:ARG ({forms}), got {name!r}")


def random_world(seed: int, dim: int = 2, **options):
    """A reproducible random scenario with a planned path (see drake_gov.scenarios.random)."""
    from drake_gov.scenarios.random import random_world as make

    return make(seed, dim, **options)


def office():
    """The office: eleven walls in [0, 10]^2, a unicycle facing down at (3, 9)."""
    return get_scenario("office")


def drone_warehouse():
    """The drone warehouse: shelving rows and a mezzanine in 20 x 12 x 6 m, a quadrotor."""
    return get_scenario("drone_warehouse")


def corridor():
    """The circular corridor: radii 4 to 6 over three quarters of a turn."""
    return get_scenario("corridor")


def cluttered():
    """The cluttered room: seven convex polygons in the box [0, 10] x [0, 10]."""
    return get_scenario("cluttered")


def forest3d():
    """A 3-D forest: 0.6 m square pillars and floating boxes in a 10 x 10 x 5 room."""
    return get_scenario("forest3d")
