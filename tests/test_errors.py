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
     "path: [[1, 1], [5, 5, 1]]\n", ["path (line 3)", "path[1] is 3-D but path[0] is 2-D"]),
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
     2, ["--governor-gain 1e+09", "sampled-data governor"]),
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
    import pandas as pd

    from drake_gov.campaign.run import COLUMNS, write_parquet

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
    import importlib
    import json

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
    from pydrake.systems.analysis import SimulatorConfig

    from drake_gov import SimulationError, scenarios, simulate

    config = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-300, max_step_size=0.05,
                             use_error_control=True)
    with pytest.raises(SimulationError, match="step fell below"):
        simulate(scenarios.cluttered(), 2, "vandermonde", simulator_config=config, t_final=5.0)


def test_a_bug_shows_its_traceback_and_a_user_error_one_line(monkeypatch, capsys):
    """The CLI prints InputError (bad input) as one line and lets any other exception,
    an internal bug, propagate with its traceback."""
    from drake_gov import cli
    from drake_gov._validation import EntryError
    from drake_gov.cli import commands

    def broken(args):
        raise ValueError("a bug deep inside")

    monkeypatch.setattr(commands, "cmd_list", broken)
    with pytest.raises(ValueError, match="a bug deep inside"):
        cli.main(["list"])

    def refused(args):
        raise EntryError("governor_gain", "must be a finite number > 0, got -1")

    monkeypatch.setattr(commands, "cmd_list", refused)
    assert cli.main(["list"]) == cli.EXIT_USER_ERROR
    assert capsys.readouterr().err.strip() == "drake-gov: error: governor_gain must be a finite number > 0, got -1"


@pytest.mark.timeout(300)
def test_html_alone_prints_no_server_address(tmp_path):
    out = tmp_path / "run.html"
    result = _cli("run", "cluttered", "--order", "1", "--t-final", "2", "--html", str(out))
    assert result.returncode == 1, result.stderr  # not reached in 2 s
    assert "http" not in result.stdout + result.stderr and out.stat().st_size > 10_000


@pytest.mark.timeout(300)
def test_gcs_finds_the_slot_visibility_passes():
    """A 0.7 m slot for a robot of diameter 0.6 m with margin 0.03: sampled Iris seeds miss it;
    seeded along the visibility path, gcs finds a path through it too."""
    import numpy as np

    from drake_gov import World, plan_path
    from drake_gov.planners import gcs

    walls = [np.array([[4.8, 0], [5.2, 0], [5.2, 4.65], [4.8, 4.65]]),
             np.array([[4.8, 5.35], [5.2, 5.35], [5.2, 10], [4.8, 10]])]
    world = World(walls, 0.3, (np.zeros(2), np.full(2, 10.0)))
    visibility = plan_path(world, [1, 2], [9, 8], margin=0.03, details=True)
    found = plan_path(world, [1, 2], [9, 8], margin=0.03, method="gcs", details=True)
    assert found.clearance >= 0.03 - 1e-9 and found.length <= 1.05 * visibility.length
    points = found.waypoints
    crossings = [a[1] + (5.0 - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
                 for a, b in zip(points[:-1], points[1:], strict=True)
                 if (a[0] - 5.0) * (b[0] - 5.0) <= 0 and a[0] != b[0]]
    # Through the slot, with the robot radius plus margin to spare on both sides.
    assert crossings and all(4.65 + 0.33 - 1e-9 <= y <= 5.35 - 0.33 + 1e-9 for y in crossings)
    original = gcs.PATH_SEED_FRACTIONS
    try:
        gcs.PATH_SEED_FRACTIONS = ()  # without path seeds: the message says gcs found none
        with pytest.raises(ValueError, match="gcs found no path.*visibility"):
            plan_path(world, [1, 2], [9, 8], margin=0.03, method="gcs")
    finally:
        gcs.PATH_SEED_FRACTIONS = original


@pytest.mark.timeout(600)
def test_a_large_path_gain_settles_at_the_goal():
    """k_P = 1000 doubled the travel time (the governor chattered about the goal with 0.05 s
    steps); the step limit h k_g / tau <= 1/2 with tau = 1/k_P lets it settle. k_P = 250 chatters
    as well without the limit (h k_g k_P = 50 >> 1/2) and takes a quarter of the steps."""
    from drake_gov import scenarios, simulate

    room = scenarios.get_scenario("examples/my_room.yaml")
    base = simulate(room, path_gain=1.0, governor_period=0.05)
    for period in (None, 0.05):
        fast = simulate(room, path_gain=250.0, governor_period=period)
        assert fast.reached and not fast.collision
        assert fast.travel_time <= 1.05 * base.travel_time, (period, fast.travel_time, base.travel_time)


@pytest.mark.timeout(300)
def test_resume_refuses_another_campaigns_file(tmp_path):
    pytest.importorskip("pandas")
    from drake_gov.campaign import CampaignSpec
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import RobotEntry

    out = tmp_path / "rows.parquet"
    first = CampaignSpec(name="a", scenarios=["cluttered"], robots=[RobotEntry(orders=[1])], t_final=60.0)
    run_campaign(first, serial=True, out=str(out))
    again = run_campaign(first, serial=True, out=str(out), resume=True)  # the same campaign: nothing to do
    assert len(again) == 1
    other = CampaignSpec(name="b", scenarios=["cluttered"], robots=[RobotEntry(orders=[2])], t_final=60.0)
    with pytest.raises(ValueError, match="holds the results of another campaign"):
        run_campaign(other, serial=True, out=str(out), resume=True)


@pytest.mark.timeout(300)
def test_ctrl_c_says_what_is_saved_and_how_to_resume(tmp_path):
    """Ctrl-C during a campaign on Dask: one line with the saved count and the exact resume
    command, exit 130, and none of Dask's warnings about closing workers."""
    import signal
    import time

    pytest.importorskip("distributed")
    spec = tmp_path / "long.yaml"
    spec.write_text("name: long\nscenarios: [!RandomWorlds {count: 40, obstacles: [5, 8]}]\n"
                    "robots: [{orders: [1, 2]}]\nt_final: 60\n")
    out = tmp_path / "rows.parquet"
    process = subprocess.Popen([sys.executable, "-m", "drake_gov.cli", "campaign", str(spec), "--workers", "1",
                                "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    journal = tmp_path / "rows.parquet.journal.jsonl"
    deadline = time.time() + 200
    while time.time() < deadline and not (journal.exists() and journal.read_text().count("\n") >= 2):
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "runs are saved in" in lines[0] and f"drake-gov campaign {spec} --out {out} --resume" in lines[0]
