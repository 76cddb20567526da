import json
import os

import cli_run
import pytest

from drake_gov import cli


def run(*args, timeout=300):
    return cli_run.cli(*args)  # in this process (tests/cli_run.py: what a shell would see)


def test_list():
    out = run("list")
    assert out.returncode == 0
    for name in ("corridor", "cluttered", "forest3d"):
        assert name in out.stdout
    from drake_gov.scenarios.sources import world_sources  # every NAME:ARG source is listed

    for source in world_sources():
        if source.name not in ("builtin", "file"):
            assert f"{source.name} " in out.stdout and source.describe in out.stdout, source.name


def test_run_writes_json_and_npz(tmp_path):
    summary_file, save_file = tmp_path / "s.json", tmp_path / "r.npz"
    out = run("run", "cluttered", "--order", "2", "--prediction", "vandermonde",
              "--json", str(summary_file), "--save", str(save_file))
    assert out.returncode == 0, out.stderr
    line = out.stdout.strip().splitlines()[0]
    for word in ("travel time", "min clearance", "max speed", "wall time", "real-time factor"):
        assert word in line
    summary = json.loads(summary_file.read_text())
    assert summary["scenario"] == "cluttered" and summary["order"] == 2
    assert summary["prediction"] == "vandermonde" and summary["reached"] is True
    from drake_gov import NavigationResult

    assert NavigationResult.load(save_file).travel_time == pytest.approx(summary["travel_time"])


def test_run_that_does_not_arrive_says_so():
    out = run("run", "cluttered", "--order", "2", "--prediction", "lyapunov", "--t-final", "2")
    assert out.returncode == 1
    assert "did NOT reach the goal" in out.stdout
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("args, message", [
    (("run", "maze", "--order", "2", "--prediction", "lyapunov"),
     "expected a built-in scenario (corridor, cluttered, forest3d, office, drone_warehouse, crossing, "
     "warehouse_traffic)"),
    (("run", "corridor", "--order", "0", "--prediction", "lyapunov"), "integer >= 1"),
    (("run", "corridor", "--order", "2", "--prediction", "ellipse"), "invalid choice"),
    (("run", "corridor", "--order", "2", "--prediction", "lyapunov", "--t-final", "-1"), "number > 0"),
    (("figure", "maze"), "prediction-demo"),
])
def test_bad_arguments_give_messages_not_tracebacks(args, message):
    out = run(*args)
    assert out.returncode == 2
    assert message in out.stderr
    assert "Traceback" not in out.stderr


def test_unwritable_output_fails_before_simulating(tmp_path):
    missing = tmp_path / "no" / "such" / "dir" / "s.json"
    out = run("run", "corridor", "--order", "3", "--prediction", "vandermonde", "--json", str(missing))
    assert out.returncode == 2 and "does not exist" in out.stderr
    assert out.stdout == ""  # nothing was simulated
    readonly = tmp_path / "ro"
    readonly.mkdir()
    os.chmod(readonly, 0o500)
    try:
        if os.access(readonly, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        out = run("run", "corridor", "--order", "3", "--prediction", "vandermonde", "--save",
                  str(readonly / "r.npz"))
        assert out.returncode == 2 and "not writable" in out.stderr
    finally:
        os.chmod(readonly, 0o700)


def test_table_prints_markdown(tmp_path):
    out_json = tmp_path / "t.json"
    out = run("table", "--scenarios", "cluttered", "--orders", "2", "--json", str(out_json))
    assert out.returncode == 0, out.stderr
    lines = [line for line in out.stdout.splitlines() if line.startswith("|")]
    assert len(lines) == 2 + 2  # header, rule, two predictions
    assert "travel time" in lines[0] and "wall time" in lines[0]
    assert len(json.loads(out_json.read_text())["runs"]) == 2
    assert "\r" not in out.stderr  # no progress bar when not on a terminal


def test_progress_bar_on_a_terminal():
    class FakeTerminal:
        def __init__(self):
            self.text = ""

        def isatty(self):
            return True

        def write(self, text):
            self.text += text

        def flush(self):
            pass

    stream = FakeTerminal()
    progress = cli.Progress(4, stream)
    progress.step()
    progress.step()
    assert "2/4 runs" in stream.text and "remaining" in stream.text and "elapsed" in stream.text
    quiet = cli.Progress(4, open(os.devnull, "w"))
    assert not quiet.enabled
