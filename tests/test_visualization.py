"""Meshcat playback (live and HTML) and the matplotlib figures."""

import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pytest
from cli_run import cli
from helpers import meshcat_commands
from pydrake.geometry import Meshcat, MeshcatParams

from drake_gov import scenarios, simulate


@pytest.fixture(scope="module")
def meshcat():
    return Meshcat(MeshcatParams(port=0))  # an ephemeral port: parallel tests never collide


def _cli(*args):
    return cli(*args)  # in this process (tests/cli_run.py: what a shell would see)


def test_visualizer_does_not_change_the_result(meshcat):
    scenario = scenarios.cluttered()
    plain = simulate(scenario, 2, "vandermonde")
    shown = simulate(scenario, 2, "vandermonde", meshcat=meshcat)
    assert shown.travel_time == pytest.approx(plain.travel_time, rel=1e-12)
    np.testing.assert_allclose(shown.states, plain.states, atol=1e-12)


def test_visualizer_draws_into_meshcat(meshcat):
    simulate(scenarios.forest3d(), 3, "lyapunov", meshcat=meshcat, t_final=2.0)
    for path in ("/drake_gov/robot", "/drake_gov/governor", "/drake_gov/path", "/drake_gov/goal",
                 "/drake_gov/range/0", "/drake_gov/robot_trail/0"):
        assert meshcat.HasPath(path), path
    assert meshcat.HasPath("/drake_gov_world")  # the world, drawn once per meshcat


def test_html_playback_has_scene_and_animation(tmp_path):
    out = tmp_path / "run.html"
    result = _cli("run", "cluttered", "--order", "2", "--prediction", "vandermonde", "--html", str(out))
    assert result.returncode == 0, result.stderr
    html = out.read_text()
    commands = meshcat_commands(html)
    assert b"set_object" in commands and b"/drake_gov_world/" in commands and b"/obstacles/0" in commands
    assert b"set_animation" in commands
    animation = commands[commands.index(b"set_animation"):]
    # tracks for the robot and for the motion range's outline dots
    assert b"/drake_gov/robot" in animation and b"/drake_gov/range/0" in animation
    assert b".position" in animation


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


@pytest.mark.xdist_group("browser")  # with the other browser tests (tests/test_playback.py)
def test_html_playback_renders_offline_in_headless_chromium(tmp_path):
    browser = _chromium()
    if browser is None:
        pytest.skip("Chromium is not installed (.ci/run installs Debian's chromium package)")
    out = tmp_path / "corridor.html"
    result = _cli("run", "corridor", "--order", "3", "--prediction", "vandermonde", "--html", str(out))
    assert result.returncode == 0, result.stderr
    shot = tmp_path / "shot.png"
    profile = tempfile.mkdtemp()
    try:
        subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                        "--disable-background-networking", "--disable-component-update", "--disable-sync",
                        "--disable-quic", f"--user-data-dir={profile}", "--window-size=900,700",
                        "--timeout=5000", f"--screenshot={shot}", out.as_uri()],
                       capture_output=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    import matplotlib.image

    image = matplotlib.image.imread(shot)[:, :, :3]
    dark = np.mean(image.max(axis=2) < 0.15)  # the black corridor walls
    white = np.mean(image.min(axis=2) > 0.95)  # the free space
    blue = np.mean((image[:, :, 2] > 0.45) & (image[:, :, 0] < 0.3))  # the robot and its trail
    print(f"\nscreenshot: {dark:.3f} dark, {white:.3f} white, {blue:.4f} blue")
    # the robot disk alone is about 300 pixels of 630,000; a blank or error page has none
    assert 0.01 < dark < 0.5 and white > 0.3 and blue > 0.0002


def _colour_fraction(path, rgb, tolerance=0.12):
    import matplotlib.image

    image = matplotlib.image.imread(path)[:, :, :3]
    return float(np.mean(np.all(np.abs(image - np.array(rgb)) < tolerance, axis=2)))


BLUE = (0x1f / 255, 0x4f / 255, 0xd6 / 255)
RED = (0xd6 / 255, 0x20 / 255, 0x20 / 255)


def test_plot_shows_trajectory_and_path(tmp_path):
    out = tmp_path / "run.png"
    result = _cli("run", "cluttered", "--order", "2", "--prediction", "lyapunov", "--plot", str(out))
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 10_000
    assert _colour_fraction(out, BLUE) > 0.002
    assert _colour_fraction(out, RED) > 0.0005


@pytest.mark.parametrize("name", ["prediction-demo", "cluttered"])
def test_figures(tmp_path, name):
    out = tmp_path / f"{name}.png"
    result = _cli("figure", name, "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert out.stat().st_size > 10_000
    assert _colour_fraction(out, BLUE) > 0.001
    if name == "cluttered":
        assert _colour_fraction(out, RED) > 0.0005
    else:  # Lyapunov yellow and Vandermonde orange
        assert _colour_fraction(out, (0xf2 / 255, 0xc2 / 255, 0.0)) > 0.001


def test_svg_and_pdf_plots(tmp_path):
    from drake_gov.visualization.plots import plot_run

    scenario = scenarios.cluttered()
    result = simulate(scenario, 2, "vandermonde", t_final=5.0)
    for suffix in ("svg", "pdf"):
        out = tmp_path / f"run.{suffix}"
        plot_run(result, scenario, out)
        assert out.stat().st_size > 5_000


def test_bad_output_paths_fail_before_simulating(tmp_path):
    for option, name in (("--html", "x.html"), ("--plot", "x.png")):
        out = _cli("run", "corridor", "--order", "3", "--prediction", "vandermonde", option,
                   str(tmp_path / "missing" / name))
        assert out.returncode == 2 and "does not exist" in out.stderr and out.stdout == ""
    out = _cli("run", "corridor", "--order", "3", "--prediction", "vandermonde", "--plot", str(tmp_path / "x.gif"))
    assert out.returncode == 2 and ".png" in out.stderr
    out = _cli("figure", "corridor", "--out", str(tmp_path / "missing" / "c.png"))
    assert out.returncode == 2 and "does not exist" in out.stderr


def test_unknown_figure_lists_choices():
    from drake_gov.visualization.plots import make_figure

    with pytest.raises(ValueError, match="prediction-demo.*corridor.*cluttered"):
        make_figure("maze", "x.png")
    out = _cli("figure", "maze")
    assert out.returncode == 2 and "prediction-demo" in out.stderr and "Traceback" not in out.stderr


def test_plots_leave_the_matplotlib_backend_alone():
    code = ("import matplotlib; matplotlib.use('svg'); import drake_gov.visualization.plots; "
            "print(matplotlib.get_backend())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"
