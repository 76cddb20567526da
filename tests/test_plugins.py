"""A robot kind and a world source from another installed package, by entry point: the CLI, a
scenario file and a 2-worker Dask campaign see them (each a fresh process, as a user's is)."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

PLUGIN = '''
"""A package of drake_gov's plug-ins, defined only in this test."""
from dataclasses import dataclass

import numpy as np

from drake_gov import Scenario, World
from drake_gov.robots import IntegratorChain
from drake_gov.robots.registry import RobotKind, register_robot
from drake_gov.scenarios.sources import WorldSource, register_world_source


@dataclass
class Hopper:
    """A first-order robot under another name."""
    order: int = 1


register_robot(RobotKind(name="hopper", schema=Hopper, predictions=("vandermonde",),
                         default_prediction="vandermonde",
                         build=lambda config, dim: IntegratorChain(config.order, dim)))


def _wall(entry):
    height = float(entry["height"])
    world = World([np.array([[4.0, 0.0], [5.0, 0.0], [5.0, height], [4.0, height]])], 0.2, ([0, 0], [10, 10]))
    return Scenario(world, [[1.0, 1.0], [1.0, 9.0], [9.0, 9.0], [9.0, 1.0]], f"wall-{height:g}")


register_world_source(WorldSource("wall", _wall, lambda e: f"wall-{e['height']:g}", lambda e: 2,
                                  lambda text: {"kind": "wall", "height": float(text)}, "a wall of some height"))
'''


@pytest.fixture(scope="module")
def plugin_path(tmp_path_factory):
    """A folder with the plug-in module and its distribution's entry points (importlib.metadata
    finds a .dist-info folder on sys.path as it finds an installed package's)."""
    root = tmp_path_factory.mktemp("plugin")
    (root / "dg_test_plugin.py").write_text(PLUGIN)
    info = root / "dg_test_plugin-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: dg-test-plugin\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(textwrap.dedent("""\
        [drake_gov.robots]
        hopper = dg_test_plugin

        [drake_gov.worlds]
        wall = dg_test_plugin
        """))
    return root


def _cli(plugin_path, *args, timeout=240):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(plugin_path), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "drake_gov.cli", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


@pytest.mark.timeout(300)
def test_a_plugin_robot_and_world_run_from_the_cli_and_a_scenario_file(plugin_path, tmp_path):
    out = tmp_path / "run.json"
    result = _cli(plugin_path, "run", "wall:6", "--robot", "hopper", "--json", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads(out.read_text())
    # The hopper builds a first-order chain (the default robot is a second-order one).
    assert summary["reached"] and summary["order"] == 1 and summary["scenario"] == "wall-6"
    room = tmp_path / "room.yaml"
    room.write_text("robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\npath: [[1, 1], [9, 9]]\n"
                    "robot: !Hopper {order: 2}\n")
    result = _cli(plugin_path, "run", str(room), "--json", str(out))
    assert result.returncode == 0 and json.loads(out.read_text())["order"] == 2, result.stderr
    refused = _cli(plugin_path, "run", "wall:high")
    assert refused.returncode == 2 and "Traceback" not in refused.stderr and "high" in refused.stderr


@pytest.mark.timeout(300)
def test_a_plugin_robot_and_world_run_in_a_two_worker_campaign(plugin_path, tmp_path):
    pytest.importorskip("distributed")
    spec = tmp_path / "c.yaml"
    spec.write_text("scenarios: ['wall:4', 'wall:7', cluttered]\nrobots: [{robot: !Hopper {}}, {orders: [1]}]\n")
    out = tmp_path / "rows.parquet"
    result = _cli(plugin_path, "campaign", str(spec), "--workers", "2", "--out", str(out))
    assert result.returncode == 0, result.stderr
    import pandas as pd

    rows = pd.read_parquet(out)
    assert len(rows) == 6 and rows["reached"].all() and not rows["collision"].any()
    assert set(rows["scenario"]) == {"wall-4", "wall-7", "cluttered"} and set(rows["robot"]) == {"hopper",
                                                                                             "integrator_chain"}


def test_cli_name_tables_are_the_library_ones():
    """The command line's choices come from the registries and drake_gov.names, which the
    library checks against: robot kinds, predictions, figures, planner and comparison methods."""
    from drake_gov.baselines.params import METHODS as BASELINE_METHODS
    from drake_gov.cli import build_parser
    from drake_gov.planners.paths import METHODS as PLANNER_METHODS
    from drake_gov.robots import registry
    from drake_gov.visualization.plots import FIGURES

    parser = build_parser()

    def choices(command, option):
        (action,) = [a for a in parser.commands[command]._actions if option in a.option_strings or a.dest == option]
        return tuple(action.choices)

    assert choices("figure", "name") == FIGURES
    assert choices("plan", "--method") == PLANNER_METHODS
    assert choices("run", "--robot") == tuple(k.name for k in registry.robot_kinds()) == choices("compare", "--robot")
    assert set(choices("run", "--prediction")) == {p for k in registry.robot_kinds() for p in k.predictions}
    assert parser.commands["compare"].get_default("methods").split(",") == list(BASELINE_METHODS)


def test_compare_refuses_a_robot_without_baselines_in_one_line():
    result = subprocess.run([sys.executable, "-m", "drake_gov.cli", "compare", "cluttered", "--robot", "quadrotor"],
                            capture_output=True, text=True, timeout=120)
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and "declares no baseline" in lines[0], result.stderr
