"""Scenario files: the built-ins as YAML, user files, and errors that name the entry."""

import json

import numpy as np
import pytest
from cli_run import cli

from drake_gov import config, scenarios, simulate
from drake_gov.config import ScenarioFileError, load_scenario
from drake_gov.scenarios import SCENARIOS, scenario_text


def _cli(*args):
    return cli(*args)  # in this process (tests/cli_run.py: what a shell would see)


def _same_world(a, b):
    assert a.dim == b.dim and a.robot_radius == b.robot_radius
    assert len(a.obstacles) == len(b.obstacles)
    for p, q in zip(a.obstacles, b.obstacles, strict=False):
        np.testing.assert_array_equal(p, q)
    if a.workspace is None:
        assert b.workspace is None
    else:
        for p, q in zip(a.workspace, b.workspace, strict=False):
            np.testing.assert_array_equal(p, q)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_builtin_round_trips_through_show(name, tmp_path):
    shown = _cli("scenario", "show", name)
    assert shown.returncode == 0, shown.stderr
    assert shown.stdout == scenario_text(name)
    path = tmp_path / f"{name}.yaml"
    path.write_text(shown.stdout)
    loaded, builtin = load_scenario(path), scenarios.get_scenario(name)
    _same_world(loaded.world, builtin.world)
    np.testing.assert_array_equal(loaded.path, builtin.path)
    assert loaded.name == name
    # The typed dump of the parsed file loads back to the same configuration.
    parsed = config.load_config(shown.stdout)
    assert config.load_config(config.dump_config(parsed)) == parsed


ROOM_2D = """\
name: my_room
robot_radius: 0.25
workspace: {lower: [0, 0], upper: [12, 8]}
obstacles:
  - !Polygon {vertices: [[3, 1], [4, 1], [4, 5], [3, 5]]}
  - {vertices: [[6, 3], [8, 3], [7, 6]]}
  - !Box {lower: [9, 0], upper: [10, 5]}
path: [[1, 1], [2, 6.5], [5, 6.5], [8.5, 7], [11, 6], [11, 1]]
robot: {order: 3, prediction: lyapunov}
t_final: 200
"""

ROOM_3D = """\
name: my_hall
robot_radius: 0.3
workspace: {lower: [0, 0, 0], upper: [8, 6, 4]}
obstacles:
  - !Polytope {vertices: [[3, 0, 0], [4, 0, 0], [3, 4, 0], [4, 4, 0], [3.5, 2, 4]]}
  - !Box {lower: [5, 2, 0], upper: [6, 6, 3]}
path: [[1, 1, 1], [1.5, 5, 3.6], [7, 5, 3.6], [7, 1, 1]]
"""


@pytest.mark.parametrize("text, order", [(ROOM_2D, 3), (ROOM_3D, 2)])
def test_user_file_with_every_obstacle_kind_runs_from_the_cli(text, order, tmp_path):
    path = tmp_path / "room.yaml"
    path.write_text(text)
    out = tmp_path / "run.json"
    result = _cli("run", str(path), "--json", str(out))
    assert result.returncode == 0, result.stderr
    summary = json.loads(out.read_text())
    assert summary["reached"] and summary["min_clearance"] > 0.0
    assert summary["order"] == order  # the file's robot (default order 2)
    assert f"n={order}" in result.stdout


def test_file_settings_reach_the_run(tmp_path):
    path = tmp_path / "room.yaml"
    path.write_text(ROOM_2D.replace("t_final: 200", "t_final: 3\ngovernor_gain: 2.0\n"
                                    "simulator: {integration_scheme: runge_kutta3, accuracy: 1e-4}"))
    scenario = load_scenario(path)
    assert scenario.governor_gain == 2.0 and scenario.t_final == 3.0
    assert scenario.simulator_config.integration_scheme == "runge_kutta3"
    result = simulate(scenario)
    assert result.sim_time == pytest.approx(3.0) and result.order == 3 and result.prediction == "lyapunov"
    # Arguments override the file.
    assert simulate(scenario, prediction="vandermonde", order=2).order == 2


BAD = [
    ("robot_radius: 0.25\npath: [[1, 1], [2, 2]]\nobstacels: []\n", r"obstacels \(line 3\): .*unknown"),
    ("robot_radius: 0.25\nobstacles:\n  - !Triangle {vertices: [[3, 1], [4, 1], [4, 5]]}\n"
     "path: [[1, 1], [2, 2]]\n", r"obstacles\[0\] \(line 3\): .*Triangle"),
    ("robot_radius: 0.25\nobstacles:\n  - !Box {lower: [1, 1], upper: [2, 2]}\n"
     "  - !Polygon {vertices: [[5, 5], [8, 5], [6, 5.5], [8, 8], [5, 8]]}\npath: [[0, 0], [0, 3]]\n",
     r"obstacles\[1\] \(line 4\): is not convex"),
    ("robot_radius: 0.25\nobstacles:\n  - !Box {lower: [1, 1], upper: [2, 2]}\n"
     "path: [[0, 0], [1.5, 1.5], [3, 3]]\n", r"path\[1\] \(line 4\): .*outside free space"),
    ("robot_radius: 0.25\nobstacles:\n  - !Box {lower: [1, 1], upper: [2, 2]}\n"
     "path: [[0, 0], [3, 3]]\n",
     r"path\[0\] \(line 4\): starts the segment path\[0\]-path\[1\] .*crosses an inflated obstacle"),
    ("robot_radius: 0.25\nobstacles:\n  - !Polygon {vertices: [[1, 1, 1], [2, 1, 1], [2, 2, 1]]}\n"
     "path: [[0, 0], [3, 3]]\n", r"obstacles\[0\] \(line 3\): Polygon vertices must be a list of 2-D"),
    ("obstacles: []\npath: [[0, 0], [3, 3]]\n", r"robot_radius: missing"),
    ("robot_radius: 0.2\nrobot: {order: 2, predicton: lyapunov}\npath: [[0, 0], [3, 3]]\n",
     r"robot \(line 2\): .*predicton"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_bad_files_give_one_line_naming_the_file_and_entry(text, message, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioFileError, match=message):
        load_scenario(path)
    result = _cli("run", str(path))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert lines[0].startswith(f"drake-gov: error: {path}: ")


def test_missing_file_and_unknown_name():
    with pytest.raises(ScenarioFileError, match="nowhere.yaml: cannot read"):
        scenarios.get_scenario("nowhere.yaml")
    with pytest.raises(ValueError, match="one of .*cluttered.*, a scenario file .*random:ARG"):
        scenarios.get_scenario("maze")


def test_list_names_every_builtin():
    result = _cli("list")
    assert result.returncode == 0
    for name in SCENARIOS:
        assert name in result.stdout


def test_one_name_per_type_and_the_tags_unchanged():
    """Schemas are named for what they configure; files keep the robots' names as tags, in and out."""
    import inspect
    import warnings

    import drake_gov
    from drake_gov import config as schemas
    from drake_gov.robots import registry

    runtime = {name for name in drake_gov.__all__ if inspect.isclass(getattr(drake_gov, name))}
    for kind in registry.robot_kinds():
        assert kind.schema.__qualname__ not in runtime or getattr(drake_gov, kind.schema.__qualname__) is kind.schema
    assert [k.schema.__name__ for k in registry.robot_kinds()][:3] == ["IntegratorChain", "Unicycle", "Quadrotor"]
    loaded = schemas.load_config("robot: !Unicycle {controller: headway}\n", "test.yaml")
    assert type(loaded.robot) is schemas.UnicycleConfig and loaded.robot.controller == "headway"
    assert "robot: !Unicycle" in schemas.dump_config(loaded)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert schemas.Unicycle is schemas.UnicycleConfig
    assert len(caught) == 1 and "now drake_gov.config.UnicycleConfig" in str(caught[0].message)
    with pytest.raises(AttributeError):
        schemas.Crawler  # noqa: B018
