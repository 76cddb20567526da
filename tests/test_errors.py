"""Every bad input a new user hit gives one line naming the file, the entry and its line.

Table-driven: each case is a scenario file's text (or CLI arguments) and the
parts the one-line message must contain. Each runs under a time limit: no
input may hang.
"""

import subprocess
import sys

import pytest

from drake_gov.config import ScenarioFileError, load_scenario

ROOM = "robot_radius: 0.2\nworkspace: {lower: [-1, -1], upper: [10, 10]}\npath: [[0, 0], [5, 5]]\n"

FILE_CASES = [
    ("empty", "", ["the file is empty"]),
    ("only a comment", "# nothing here\n", ["the file is empty"]),
    ("a list at the top", "- 1\n- 2\n", ["expected entries (key: value)"]),
    ("mixed dimensions", "robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\n"
     "path: [[1, 1], [5, 5, 1]]\n", ["path (line 3)", "path[1] has 3 coordinates"]),
    ("an obstacle not in a list", "robot_radius: 0.2\nobstacles: !Box {lower: [1, 1], upper: [2, 2]}\n"
     "path: [[0, 0], [5, 5]]\n", ["obstacles (line 2)", "expected a list"]),
    ("an unknown tag", "robot_radius: 0.2\nobstacles:\n  - !Circle {center: [1, 1], radius: 2}\n"
     "path: [[0, 0], [5, 5]]\n", ["obstacles[0] (line 3)", "unknown tag !Circle",
                                  "!Polygon, !Polytope, !Box"]),
    ("an unknown robot tag", ROOM + "robot: !Drone {}\n", ["robot (line 4)", "unknown tag !Drone",
                                                           "!IntegratorChain, !Unicycle"]),
    ("a NaN radius", "robot_radius: .nan\npath: [[0, 0], [5, 5]]\n", ["robot_radius (line 1)", "got nan"]),
    ("a missing radius", "path: [[0, 0], [5, 5]]\n", ["robot_radius", "missing"]),
    ("a syntax error", "robot_radius: 0.2\npath: [[0, 0], [5, 5]\n", ["(line 3, column", "YAML syntax error"]),
    ("a tab", "robot_radius: 0.2\npath:\n\t- [0, 0]\n", ["(line 3, column 1)", "not tabs"]),
    ("order 0", ROOM + "robot: {order: 0}\n", ["robot (line 4)", "order must be an integer >= 1"]),
    ("order 50", ROOM + "robot: {order: 50}\n", ["robot (line 4)", "order must be at most 12"]),
    ("a unicycle prediction for a chain", ROOM + "robot: {order: 2, prediction: icecream}\n",
     ["robot (line 4)", "prediction must be one of"]),
    ("positive roots", ROOM + "robot: {order: 2, roots: [1, -2]}\n", ["robot (line 4)", "strictly negative"]),
    ("roots of another order", ROOM + "robot: {order: 3, roots: [-1, -2]}\n", ["robot (line 4)", "roots must have"]),
    ("a unicycle in 3-D", "robot_radius: 0.2\nworkspace: {lower: [-1, -1, -1], upper: [10, 10, 10]}\n"
     "path: [[0, 0, 0], [5, 5, 5]]\nrobot: !Unicycle {}\n", ["robot (line 4)", "2-D world"]),
    ("k_omega below k_v", ROOM + "robot: !Unicycle {k_v: 2, k_omega: 1, prediction: icecream}\n",
     ["robot (line 4)", "k_omega >= k_v"]),
    ("an unknown integration scheme", ROOM + "simulator: {integration_scheme: rk9}\n",
     ["simulator (line 4)", "integration_scheme: expected one of", "runge_kutta3", "got 'rk9'"]),
    ("accuracy 0", ROOM + "simulator: {accuracy: 0}\n", ["simulator (line 4)", "accuracy: expected"]),
    ("a negative step", ROOM + "simulator: {max_step_size: -1}\n", ["simulator (line 4)", "max_step_size"]),
    ("a governor period of 0", ROOM + "governor: {period: 0}\n", ["governor (line 4)", "period"]),
    ("a path through an obstacle", "robot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\n"
     "obstacles:\n  - !Box {lower: [4, 0], upper: [6, 10]}\npath: [[1, 1], [9, 9]]\n",
     ["path[0] (line 5)", "crosses an inflated obstacle"]),
]


@pytest.mark.timeout(60)
@pytest.mark.parametrize("text, parts", [c[1:] for c in FILE_CASES], ids=[c[0] for c in FILE_CASES])
def test_scenario_file_errors_are_one_line(tmp_path, text, parts):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioFileError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{path}"), message
    for part in parts:
        assert part in message, (part, message)
    assert "drake_gov.config" not in message and "<class" not in message


def _cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "drake_gov.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


CLI_CASES = [
    ("a continuous gain that needs too many steps", ["run", "cluttered", "--governor-gain", "1e9"],
     2, ["governor_gain 1e+09", "sampled-data governor"]),
    ("a chain prediction with --robot unicycle", ["run", "office", "--robot", "unicycle", "--prediction",
                                                   "lyapunov"], 2,
     ["--robot: prediction 'lyapunov' is not one of the unicycle robot's"]),
    ("an order for the unicycle", ["run", "office", "--robot", "unicycle", "--order", "2"], 2,
     ["order does not apply to the unicycle robot"]),
    ("an order above the bound", ["run", "cluttered", "--order", "50"], 2, ["order must be at most 12"]),
    ("a report on a file that is not a campaign's", ["report", "README.md"], 2, ["not a Parquet file"]),
]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("args, code, parts", [c[1:] for c in CLI_CASES], ids=[c[0] for c in CLI_CASES])
def test_cli_errors_are_one_line(args, code, parts):
    result = _cli(*args)
    assert result.returncode == code, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for part in parts:
        assert part in lines[0], (part, lines[0])


@pytest.mark.timeout(120)
def test_report_out_an_existing_file(tmp_path):
    pytest.importorskip("pandas")
    from drake_gov.campaign.run import write_parquet

    import pandas as pd

    from drake_gov.campaign.run import COLUMNS

    results = tmp_path / "r.parquet"
    write_parquet(pd.DataFrame(columns=list(COLUMNS)), results, "x")
    existing = tmp_path / "report.txt"
    existing.write_text("")
    result = _cli("report", str(results), "--out", str(existing))
    assert result.returncode == 2 and "is a file; expected a folder" in result.stderr
    other = tmp_path / "other.parquet"
    pd.DataFrame({"a": [1]}).to_parquet(other)
    result = _cli("report", str(other))
    assert result.returncode == 2 and "not a campaign's results file" in result.stderr


@pytest.mark.timeout(300)
def test_collision_is_reported_as_one(tmp_path, monkeypatch):
    """A run that collides (forced here by removing the step limit, in process) says
    COLLISION with the time and place, JSON collision: true, and exits 3."""
    import json

    import importlib

    from drake_gov import cli

    module = importlib.import_module("drake_gov.navigation.simulate")
    monkeypatch.setattr(module, "_limit_step", lambda config, *args: config)
    room = tmp_path / "gain80.yaml"
    room.write_text(open("examples/my_room.yaml").read().replace("governor_gain: 4.0", "governor_gain: 80"))
    out = tmp_path / "run.json"
    code = cli.main(["run", str(room), "--json", str(out)])
    summary = json.loads(out.read_text())
    assert code == cli.EXIT_COLLISION == 3
    assert summary["collision"] is True and summary["min_clearance"] < 0.0
    assert len(summary["collision_position"]) == 2 and summary["collision_time"] > 0.0


@pytest.mark.timeout(120)
def test_non_finite_state_ends_the_run_with_a_clear_error():
    import numpy as np

    from drake_gov import SimulationError, scenarios, simulate
    from drake_gov.robots import IntegratorChain

    class Exploding(IntegratorChain):
        """A chain whose start state is NaN: the run must stop, not hang or go on."""

        def add_to_builder(self, builder, start, name=""):
            return super().add_to_builder(builder, np.array([np.nan, start[1]]), name)

    with pytest.raises((SimulationError, ValueError), match="non-finite|finite"):
        simulate(scenarios.cluttered(), robot=Exploding(2, 2), t_final=5.0)


@pytest.mark.timeout(120)
def test_collapsing_step_ends_the_run():
    from drake_gov import SimulationError, scenarios, simulate
    from pydrake.systems.analysis import SimulatorConfig

    config = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-300, max_step_size=0.05,
                             use_error_control=True)
    with pytest.raises(SimulationError, match="step fell below"):
        simulate(scenarios.cluttered(), 2, "vandermonde", simulator_config=config, t_final=5.0)
