"""What a new user met (issue 31), each through the command line in a subprocess with a time
limit: no traceback, the documented exit code, one line naming the file, entry or path."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from cli_run import cli


def _cli(*args, timeout=240, cwd=None):
    return cli(*args, cwd=cwd)  # in this process (tests/cli_run.py: what a shell would see)


def _one_line(result, code: int, *parts: str) -> str:
    assert "Traceback" not in result.stderr, result.stderr
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == code and len(lines) == 1, (result.returncode, result.stderr)
    for part in parts:
        assert part in lines[0], (part, lines[0])
    return lines[0]


@pytest.mark.timeout(300)
def test_barn_worlds_that_are_not_barn_worlds_are_refused_before_any_run(tmp_path):
    scenario = tmp_path / "good.yaml"
    scenario.write_text("robot_radius: 0.2\npath: [[0, 0], [1, 1]]\n")
    empty = tmp_path / "empty.world"
    empty.write_text('<sdf><world name="x"></world></sdf>\n')
    _one_line(_cli("benchmark", "barn", "--worlds", str(scenario)), 2, "--worlds", str(scenario), "not an SDF")
    _one_line(_cli("benchmark", "barn", "--worlds", str(empty)), 2, str(empty), "no cylinder models")


@pytest.mark.timeout(300)
@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_outputs_that_cannot_be_written_fail_before_the_run(tmp_path):
    """os.access says yes to root for /proc and /sys: each output is opened before any run."""
    started = time.perf_counter()
    _one_line(_cli("run", "cluttered", "--json", "/proc/run.json"), 2, "--json /proc/run.json", "not writable")
    _one_line(_cli("run", "cluttered", "--order", "2", "--html", "/proc/run.html"), 2, "--html /proc/run.html")
    _one_line(_cli("benchmark", "barn", "--worlds", "0:2", "--out", "/proc/b.parquet"), 2, "--out /proc/b.parquet")
    results = tmp_path / "r.parquet"
    pd = pytest.importorskip("pandas")
    from drake_gov.campaign.run import COLUMNS, write_parquet

    write_parquet(pd.DataFrame(columns=list(COLUMNS)), results, "x")
    _one_line(_cli("report", str(results), "--out", "/proc/rep"), 2, "--out /proc/rep", "not writable")
    assert time.perf_counter() - started < 60  # refused at once: nothing was simulated


@pytest.mark.timeout(120)
def test_robot_radius_on_a_scenario_is_refused():
    _one_line(_cli("run", "cluttered", "--robot-radius", "0.5"), 2, "--robot-radius goes with a map file")


@pytest.mark.timeout(200)
def test_ctrl_c_while_the_workers_start_is_one_line(tmp_path):
    """Ctrl-C reaches the whole process group (a terminal's): pressed while the Dask workers are
    still starting, it prints the one resume line, not the workers' tracebacks."""
    pytest.importorskip("distributed")
    spec = tmp_path / "c.yaml"
    spec.write_text("scenarios: [!RandomWorlds {count: 20, obstacles: [5, 8]}]\nrobots: [{orders: [1, 2]}]\n")
    out = tmp_path / "x.parquet"
    process = subprocess.Popen([sys.executable, "-m", "drake_gov.cli", "campaign", str(spec), "--workers", "2",
                                "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    first = process.stdout.readline()  # "campaign c: 40 runs on 2 local workers": the cluster starts next
    assert first.startswith("campaign c: 40 runs"), first
    time.sleep(1.0)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "interrupted" in lines[0] and "Traceback" not in stderr, stderr


@pytest.mark.timeout(300)
def test_a_garden_sensed_run_reaches_its_goal_from_the_command_line(tmp_path):
    garden = tmp_path / "garden.yaml"
    garden.write_text(
        "name: garden\nrobot_radius: 0.3\nworkspace: {lower: [-2, -1], upper: [14, 9]}\nobstacles:\n"
        "  - !Polygon {vertices: [[1, 2], [3, 1.5], [3.5, 3], [1.5, 3.5]]}\n"
        "  - !Box {lower: [5, -1], upper: [5.6, 5]}\n  - !Box {lower: [8, 3], upper: [8.6, 9]}\n"
        "  - !Polygon {vertices: [[10.5, 1], [12.5, 1], [11.5, 2.8]]}\n"
        "  - !Polygon {vertices: [[-1, 5], [1, 5], [1.5, 6], [0, 7.5], [-1.5, 6]]}\n"
        "path: [[-1, 0], [4, 0.3], [4.2, 6], [7, 6.5], [7, 1.5], [9.5, 0.5], [13, 0.3], [13.2, 4], [12, 8]]\n"
        "robot: {order: 2, prediction: vandermonde}\ngovernor_gain: 3.0\nt_final: 150\n")
    summary = tmp_path / "run.json"
    result = _cli("run", str(garden), "--sensor-range", "3", "--json", str(summary))
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr
    assert json.loads(summary.read_text())["reached"] is True


@pytest.mark.timeout(300)
def test_campaign_rows_and_tables_say_collision(tmp_path, monkeypatch):
    """A row has collision and collision_time as run --json has them; the report counts it."""
    pytest.importorskip("pandas")
    import importlib

    from drake_gov.campaign import expand, load_campaign
    from drake_gov.campaign.report import markdown, statistics
    from drake_gov.campaign.run import run_one, table

    room = tmp_path / "gain80.yaml"
    room.write_text(open("examples/my_room.yaml").read().replace("governor_gain: 4.0", "governor_gain: 80"))
    spec = tmp_path / "c.yaml"
    spec.write_text(f"scenarios: [{room}]\nrobots: [{{orders: [3]}}]\ngovernor_gains: [80]\n")
    (run,) = expand(load_campaign(spec))
    safe = run_one(run)
    assert safe["collision"] is False and safe["collision_time"] != safe["collision_time"]  # NaN
    module = importlib.import_module("drake_gov.navigation.simulate")
    monkeypatch.setattr(module, "_limit_step", lambda config, *args: config)  # unsafe steps: it collides
    hit = run_one(run)
    assert hit["collision"] is True and 0.0 < hit["collision_time"] and hit["min_clearance"] < 0.0
    frame = table([safe, hit])
    stats = statistics(frame)
    assert int(stats["collisions"].sum()) == 1 and stats["first collision (s)"].iloc[0] == hit["collision_time"]
    assert markdown(frame).startswith("2 runs: ") and ", 1 collision, 0 errors" in markdown(frame)


def test_kernel_compiles_are_timed_and_announced_once():
    """A first run on a machine compiles numba's kernels: the clock sums those compiles (a cache
    miss), announces the first one once, and simulate leaves them out of its wall time."""
    from numba import njit

    from drake_gov import compile_clock

    calls = []
    compile_clock.announce(lambda: calls.append(1))
    before = compile_clock.compile_seconds()

    @njit(cache=False)
    def fresh(x):  # defined here, so never in a cache
        return np.sin(x) * 2.0 + np.cos(x)

    @njit(cache=False)
    def other(x):
        return fresh(x) + 1.0

    assert other(0.5) == pytest.approx(np.sin(0.5) * 2.0 + np.cos(0.5) + 1.0)
    spent = compile_clock.compile_seconds() - before
    assert spent > 0.01 and calls == [1]
    other(1.5)  # compiled already: no time, no second announcement
    assert compile_clock.compile_seconds() - before == spent and calls == [1]


@pytest.mark.timeout(120)
def test_cli_conventions(tmp_path):
    """--version; bare drake-gov prints the help; an argument error is one line naming the
    command and its --help; subcommands describe themselves."""
    version = _cli("--version")
    assert version.returncode == 0 and version.stdout.startswith("drake-gov "), version
    bare = _cli()
    assert bare.returncode == 0 and "COMMAND" in bare.stdout and "run" in bare.stdout and not bare.stderr
    _one_line(_cli("run", "cluttered", "--wait"), 2, "drake-gov run: error: --wait needs --meshcat",
              "see drake-gov run --help")
    _one_line(_cli("run"), 2, "drake-gov run: error:", "scenario")
    _one_line(_cli("run", "cluttered", "--order", "x"), 2, "drake-gov run: error: argument --order")
    for command in ("table", "scenario", "benchmark"):
        text = _cli(command, "--help").stdout
        description = text.split("\n\n")[1]
        assert not description.startswith(("positional", "options")), (command, text)


@pytest.mark.timeout(200)
def test_run_says_what_it_wrote_and_names_units(tmp_path):
    out, npz = tmp_path / "r.json", tmp_path / "r.npz"
    result = _cli("run", "cluttered", "--order", "2", "--json", str(out), "--save", str(npz))
    assert result.returncode == 0, result.stderr
    assert f"wrote {out}" in result.stdout and f"wrote {npz}" in result.stdout
    summary = json.loads(out.read_text())
    assert summary["travel_time_s"] == summary["travel_time"] > 0.0  # the 0.3 keys kept one release
    assert summary["min_clearance_m"] == summary["min_clearance"] and "wall_time_s" in summary


@pytest.mark.timeout(200)
def test_the_known_space_drawing_keeps_up_with_the_scans(monkeypatch):
    """The playback's K is drawn at every scan that grows it (not once a second): the pieces
    drawn up to any time make up K as it was then, and their union at the end is the final K."""
    from pydrake.geometry import Meshcat, MeshcatParams
    from shapely.ops import unary_union

    from drake_gov import scenarios, simulate
    from drake_gov.sensing import SensorParams
    from drake_gov.visualization import known_space

    made = []
    original = known_space.MeshcatKnownSpaceVisualizer.__init__

    def capture(self, *args, **kwargs):
        original(self, *args, **kwargs)
        made.append(self)

    monkeypatch.setattr(known_space.MeshcatKnownSpaceVisualizer, "__init__", capture)
    sensor = SensorParams(range=4.0)
    result = simulate(scenarios.cluttered(), 2, "vandermonde", t_final=8.0, sensor=sensor,
                      meshcat=Meshcat(MeshcatParams(port=0)))
    (view,) = made
    times = np.array([t for t, _ in view.pieces])
    assert len(times) > 2 * result.sim_time  # more than the old one snapshot a second
    assert np.allclose(times / sensor.period, np.round(times / sensor.period))  # at the scans' times
    drawn = unary_union([piece for _, piece in view.pieces])
    assert drawn.symmetric_difference(result.known_map.region).area < known_space.MIN_GROWTH * len(times)
