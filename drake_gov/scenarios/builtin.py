"""The built-in scenarios: YAML scenario files shipped in this package, by name."""

from __future__ import annotations

from importlib import resources

from drake_gov._validation import InputError

#: Built-in scenario name -> one-line description.
SCENARIOS = {
    "corridor": "2-D circular corridor (radii 4 to 6, three quarters of a turn), the paper's first scenario",
    "cluttered": "2-D room [0,10]^2 with seven convex polygons, the paper's second scenario",
    "forest3d": "3-D room 10 x 10 x 5 with pillars and floating boxes, corner to corner",
    "office": "2-D office [0,10]^2 with eleven walls for a differential-drive robot (radius 0.35)",
    "drone_warehouse": "3-D warehouse 20 x 12 x 6 with shelving rows and a mezzanine, flown by a quadrotor",
    "crossing": "2-D hallway 16 x 4 crossed by three people (moving obstacles, paths known), sampled-data governor",
    "warehouse_traffic": "2-D warehouse 20 x 12 with shelving rows and two carts driving the aisles (paths known)",
}


def scenario_text(name: str) -> str:
    """The YAML text of the built-in scenario ``name``."""
    if name not in SCENARIOS:
        raise InputError(f"scenario must be one of {sorted(SCENARIOS)}, got {name!r}")
    return resources.files(__package__).joinpath(f"{name}.yaml").read_text(encoding="utf-8")


def scenario_dim(name: str) -> int:
    """The dimension of the built-in scenario ``name``, read from its file (no world built)."""
    from drake_gov import config  # Drake: this module stays light for the CLI

    cfg = config.load_config(scenario_text(name), f"built-in {name}")
    points = cfg.path or [cfg.start]
    return len(points[0])


def load_builtin(name: str):
    """The Scenario of the built-in ``name``."""
    from drake_gov import config  # Drake: this module stays light for the CLI

    text = scenario_text(name)
    return config.scenario_from_config(config.load_config(text, f"built-in {name}"), f"built-in {name}", text)
