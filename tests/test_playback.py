"""The recorded HTML playback in headless Chromium: framing, safety colour, readout, console; localhost."""

import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
import pytest
from live_browser import LivePage

from drake_gov import Scenario, World, scenarios, simulate
from drake_gov.visualization.meshcat import SAFE_LEVEL
from drake_gov.visualization.playback import playback_html

CHROMIUM = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (.ci/run installs it)")
#: Every browser test on one xdist worker (--dist loadgroup): each runs two Chromiums at once, and
#: four on two busy cores made one hang for minutes.
pytestmark = pytest.mark.xdist_group("browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--enable-logging=stderr"]


def _browser(url: str, *, screenshot=None, dom=False, size=(900, 700)):
    """(stdout, stderr) of Chromium on ``url``: a screenshot and/or the DOM, after 4 s of virtual time."""
    profile = tempfile.mkdtemp()
    args = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
            "--virtual-time-budget=4000"]
    args += [f"--screenshot={screenshot}"] if screenshot else []
    args += ["--dump-dom"] if dom else []
    try:
        out = subprocess.run([*args, url], capture_output=True, text=True, timeout=180)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    return out.stdout, out.stderr


def _record(scenario, tmp_path, name, t_final=None, **options):
    from pydrake.geometry import Meshcat, MeshcatParams

    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    result = simulate(scenario, meshcat=meshcat, t_final=t_final, **options)
    path = tmp_path / f"{name}.html"
    path.write_text(playback_html(meshcat, result, scenario=scenario))
    return path, result


def _image(path):
    import matplotlib.image

    return matplotlib.image.imread(path)[:, :, :3]


ROOM = Scenario(World([np.array([[4.0, 3.0], [6.0, 3.0], [6.0, 5.0], [4.0, 5.0]]),
                       np.array([[9.0, 1.0], [11.0, 1.0], [10.0, 3.0]])], 0.2, workspace=([0, 0], [12, 8])),
                [[1.0, 1.0], [3.0, 6.5], [11.0, 6.5], [11.0, 4.5]], name="room12x8")


#: Landscape, wide (16:9), square and portrait windows (1280 x 720 is 16:9 too: dropped).
WINDOWS = [(1000, 800), (1920, 1080), (900, 900), (700, 1000)]


def _scene_pixels(image, dim=2):
    """Where the 2-D scene's black (obstacles, walls) and the 3-D obstacles' dark faces and
    the box's edges are (darker than 3-D's grey floor grid and background), with the HTML
    overlays masked: the readout (top left), the legend (bottom left), meshcat's controls."""
    height, width = image.shape[:2]
    dark = image.max(axis=2) < (0.45 if dim == 2 else 0.25)
    dark[:50, :400] = False  # and the live page's frame-rate panel
    dark[height - 125:, :270] = False
    dark[:25, width - 250:] = False
    return dark


@needs_chromium
# A wide box (corridor), one with overlays (the sensed office's 10-entry legend), a 12 x 8 room
# and 3-D (forest3d); cluttered and the known office are boxes framed as these are.
# (corridor and the sensed office with --slow: room12x8 and forest3d always run)
@pytest.mark.parametrize("name", ["room12x8", pytest.param("corridor", marks=pytest.mark.slow),
                                  pytest.param("office_sensed", marks=pytest.mark.slow), "forest3d"])
def test_playback_is_framed_and_centred_in_any_window(name, tmp_path):
    """Opened in a portrait window, then resized to four more shapes, landscape to square:
    nothing of the scene is cut at the border or lies under an overlay (the legend, 10 entries
    in a sensed run, the readout, meshcat's controls), a 2-D scene's box is centred within 3% of
    the free area and spans at least 60% of its limiting dimension; no errors on the console."""
    from drake_gov.sensing import SensorParams

    scenario = ROOM if name == "room12x8" else scenarios.get_scenario(name.removesuffix("_sensed"))
    robot = {} if name.startswith("office") else {"order": 2, "prediction": "vandermonde"}
    if name.endswith("_sensed"):
        robot["sensor"] = SensorParams(range=3.0)
    path, result = _record(scenario, tmp_path, name, t_final=6.0, **robot)
    sizes = sorted(WINDOWS, key=lambda size: size[0] / size[1])  # portrait first
    with LivePage(CHROMIUM, f"{path.as_uri()}#t=3", sizes[0], "typeof viewer !== 'undefined'") as browser:
        for size in sizes:
            browser.resize(size)
            _check_framed(browser, tmp_path / f"shot-{size[0]}x{size[1]}.png", scenario.dim, f"{name} {size}")
        for narrow in NARROW_WINDOWS:  # a phone's width: the readout wraps beside meshcat's controls
            browser.resize(narrow)
            # The box and each of its groups (its text: a group overflowing the box would still run under them).
            readout = browser.evaluate(f"Array.from(document.querySelectorAll('#drake-gov-readout, "
                                       f"#drake-gov-readout > span')).map({_RECT})")
            controls = browser.evaluate(f"Array.from(document.querySelectorAll('.dg.main > *')).map({_RECT})")
            assert len(readout) == 4, readout
            assert all(r[2] <= narrow[0] and all(_apart(r, c) for c in controls) for r in readout), \
                (narrow, readout, controls)
        assert not browser.errors, browser.errors


#: Windows narrower than the readout's line and meshcat's controls side by side [px].
NARROW_WINDOWS = [(480, 800), (360, 640)]
_RECT = "e => { var r = e.getBoundingClientRect(); return [r.left, r.top, r.right, r.bottom]; }"


def _apart(a, b) -> bool:
    """Whether two rectangles [left, top, right, bottom] do not overlap (touching is apart)."""
    return a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]


#: The overlays' rectangles [left, top, right, bottom] (px): the legend, the readout, meshcat's controls.
OVERLAYS = ("Array.from(document.querySelectorAll('#drake-gov-legend, #drake-gov-readout, #stats-plot, .dg.main > *'))"
            ".map(e => e.getBoundingClientRect()).filter(r => r.width > 0 && r.height > 0)"
            ".map(r => [r.left, r.top, r.right, r.bottom])")
HIDE_OVERLAYS = ("document.querySelectorAll('#drake-gov-legend, #drake-gov-readout, #stats-plot, .dg.main')"
                 ".forEach(e => e.style.visibility = 'hidden')")


def _check_framed(browser, shot, dim: int, label: str) -> None:
    """Screenshots the settled page with its overlays hidden (still laid out, so the framing
    fits around them as when they show) and checks the framing against them (_assert_framed)."""
    browser.evaluate(HIDE_OVERLAYS)  # hidden: whatever is under them shows
    browser.screenshot(shot)  # settled: the framing has refitted
    _assert_framed(shot, dim, label, browser.evaluate(OVERLAYS), browser.evaluate("window.drakeGovFreeArea"))


def _assert_framed(shot, dim, label, covered, area):
    """Nothing of the scene is cut at the border or lies under an overlay (``covered``: their
    rectangles); it spans at least 60% of the free area's limiting dimension (``area``, where
    the page fitted it); in 2-D its box is centred in that area within 3% of its size."""
    image = _image(shot)
    height, width = image.shape[:2]
    drawn = image.max(axis=2) < (0.45 if dim == 2 else 0.25)
    for left, top, right, bottom in covered:
        under = drawn[max(0, int(top)):int(np.ceil(bottom)), max(0, int(left)):int(np.ceil(right))]
        assert not under.any(), (label, "under an overlay", [left, top, right, bottom], int(under.sum()))
    rows, cols = np.flatnonzero(drawn.any(axis=1)), np.flatnonzero(drawn.any(axis=0))
    free_w, free_h = area["x1"] - area["x0"], area["y1"] - area["y0"]
    span_x, span_y = (cols[-1] - cols[0]) / free_w, (rows[-1] - rows[0]) / free_h
    centre_x = ((cols[0] + cols[-1]) / 2 - area["x0"]) / free_w
    centre_y = ((rows[0] + rows[-1]) / 2 - area["y0"]) / free_h
    print(f"\n{label}: free {free_w:.0f} x {free_h:.0f} px, span {span_x:.2f} x {span_y:.2f}, "
          f"centre {centre_x:.3f} {centre_y:.3f}")
    assert cols[0] > 2 and cols[-1] < width - 3 and rows[0] > 2 and rows[-1] < height - 3, label  # not cut
    assert max(span_x, span_y) >= 0.6, (label, span_x, span_y)
    if dim == 2:
        assert abs(centre_x - 0.5) <= 0.03 and abs(centre_y - 0.5) <= 0.03, (label, centre_x, centre_y)


@needs_chromium
def test_the_live_page_is_framed_in_any_window(tmp_path):
    """The live meshcat page through FramedMeshcatPage: Drake's page with the framing script,
    meshcat's script and websocket relayed (the scene only arrives over the websocket), framed
    in a portrait window and after a resize to a wide one; Drake's own page, left-anchored,
    cuts the portrait one."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from drake_gov.visualization.live_page import FramedMeshcatPage

    scenario = scenarios.get_scenario("cluttered")
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    simulate(scenario, meshcat=meshcat, t_final=3.0, order=2, prediction="vandermonde")
    # The scene has arrived: meshcat's camera is the visualizer's orthographic one.
    ready = "typeof viewer !== 'undefined' && viewer.camera.isOrthographicCamera"
    with FramedMeshcatPage(meshcat, scenario) as page:
        assert page.url().startswith("http://localhost:") and page.port() != meshcat.port()
        with LivePage(CHROMIUM, page.url(), (700, 1000), ready) as browser:
            for size in [(700, 1000), (1920, 1080)]:  # opened portrait, then resized to wide
                browser.resize(size)
                _check_framed(browser, tmp_path / f"live-{size[0]}x{size[1]}.png", 2, f"live {size}")
            assert not browser.errors, browser.errors
        drake_shot = tmp_path / "drake.png"
        with LivePage(CHROMIUM, meshcat.web_url(), (700, 1000), ready) as browser:
            # Its scene arrives over the websocket after the camera: on a busy machine the first
            # shot can precede the drawing, so shoot again (five seconds at most).
            for _ in range(10):
                browser.screenshot(drake_shot)
                if _scene_pixels(_image(drake_shot)).any():
                    break
                time.sleep(0.5)
        assert _scene_pixels(_image(drake_shot))[:, -3:].any()  # cut at the right: what the page is for


def test_the_framed_page_adds_its_script_and_relays_the_rest():
    """Without a browser: the framed page is Drake's page plus the framing script; every other
    request (meshcat's script) comes back byte for byte as Drake serves it; after close() the
    port no longer answers."""
    import urllib.request

    from pydrake.geometry import Meshcat, MeshcatParams

    from drake_gov.visualization.live_page import FramedMeshcatPage
    from drake_gov.visualization.playback import framing_html
    from drake_gov.visualization.scene import scene_box

    scenario = scenarios.get_scenario("cluttered")
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))

    def get(url):
        with urllib.request.urlopen(url, timeout=30) as response:
            return response.read()

    with FramedMeshcatPage(meshcat, scenario) as page:
        drake, framed = get(meshcat.web_url()).decode(), get(page.url()).decode()
        script = framing_html(2, *scene_box(scenario))
        assert script not in drake and framed == drake.replace("</body>", script + "</body>")
        script_path = re.search(r'src="([^"]+)"', drake).group(1)  # meshcat's script, content-addressed
        assert len(get(f"{page.url()}/{script_path}")) > 100_000
        assert get(f"{page.url()}/{script_path}") == get(f"{meshcat.web_url()}/{script_path}")
        url = page.url()
    with pytest.raises(OSError):
        get(url)


def test_two_navigations_draw_the_world_once(monkeypatch):
    """Two navigations on one meshcat (one world): its obstacles are drawn once, each
    navigation adds its own robot and governor under its name."""
    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_gov import IntegratorChain, add_navigation
    from drake_gov.visualization import meshcat as visual

    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    calls = []
    original = visual.draw_world
    monkeypatch.setattr(visual, "draw_world", lambda *args: calls.append(args) or original(*args))
    builder = DiagramBuilder()
    world = scenarios.cluttered()
    a = add_navigation(builder, world, IntegratorChain(2, 2), name="a", meshcat=meshcat)
    b = add_navigation(builder, world, IntegratorChain(3, 2), name="b", meshcat=meshcat)
    assert not calls  # drawn on the initialization event, not in the constructor
    Simulator(builder.Build()).Initialize()
    assert len(calls) == 1
    assert a.visualizer.world_path == b.visualizer.world_path
    assert meshcat.HasPath(a.visualizer.world_path + "/obstacles/0")
    assert meshcat.HasPath("/drake_gov/a/robot") and meshcat.HasPath("/drake_gov/b/robot")


@needs_chromium
def test_safety_colour_and_readout_follow_the_animation(tmp_path):
    path, result = _record(scenarios.cluttered(), tmp_path, "cluttered", t_final=30.0, order=2,
                           prediction="vandermonde")
    t = result.times
    moving = t > 1.0
    low = t[moving][np.argmin(result.safety_level[moving])]
    assert result.safety_level[t == low][0] < 0.25 * SAFE_LEVEL
    # A frame time (the visualizer publishes every 0.1 s) well before the recording ends.
    safe = np.flatnonzero((result.safety_level >= SAFE_LEVEL) & (t < t[-1] - 1.0) & (np.round(t * 10) == t * 10))
    high = t[safe[-1]]
    found, shots = {}, {}
    with LivePage(CHROMIUM, f"{path.as_uri()}#t={low:.2f}", (900, 700), "typeof viewer !== 'undefined'") as page:
        for when in (low, high):  # the second time by a new #t= in the same page
            page.evaluate(f"window.location.hash = 't={when:.2f}'")
            shots[when] = tmp_path / f"at{when:.2f}.png"
            page.screenshot(shots[when])
            readout = page.evaluate("document.getElementById('drake-gov-readout').textContent")
            assert f"t = {when:.2f} s" in readout, (when, readout)
        assert not page.errors and not any("PropertyBinding" in w for w in page.warnings), (page.errors, page.warnings)
    for when, shot in shots.items():
        image = _image(shot)
        image[-160:, :330] = 1.0  # the legend (its colour bar has every safety colour)
        # The safety colour at sigma = 0 is pure red (1, 0, 0.1), drawn flat (ambient light):
        # brighter than the path's red line (0.85, 0.1, 0.1) and the goal ring's lit red.
        r, g, b = image[:, :, 0], image[:, :, 1], image[:, :, 2]
        found[when] = int(np.sum((r >= 0.95) & (g < 0.1) & (b < 0.2)))
    print(f"\nsafety-red pixels: {found}")
    assert found[low] >= 30 and found[high] <= 0.2 * found[low], found


@needs_chromium
def test_the_known_free_space_grows_in_the_playback(tmp_path):
    """A sensed run's playback shows K (light blue) as it was: at t = 2 s a fraction of what it
    is at the end, and the legend names it; obstacles are grey until first seen, then black; the
    current scan's beams are drawn."""
    from drake_gov.sensing import SensorParams
    from drake_gov.visualization.known_space import KNOWN, UNSEEN

    path, result = _record(scenarios.cluttered(), tmp_path, "sensed", t_final=12.0, sensor=SensorParams(range=4.0))
    counts, shades, beams = {}, {}, {}
    shots = {}
    with LivePage(CHROMIUM, f"{path.as_uri()}#t=2.00", (1000, 800), "typeof viewer !== 'undefined'") as page:
        for when in (2.0, result.times[-1] - 0.5):  # the second time by a new #t= in the same page
            page.evaluate(f"window.location.hash = 't={when:.2f}'")
            shots[when] = tmp_path / f"known{when:.1f}.png"
            page.screenshot(shots[when])
        assert not page.errors, page.errors
    for when, shot in shots.items():
        image = _image(shot)
        image[-160:, :330] = 1.0  # the legend's own swatch
        # Light blue as drawn (its channels as KNOWN's, shifted by the flat lighting): bright,
        # bluer than red by a tenth; not the white floor, the grey bands or the dark blue robot.
        r, b = image[:, :, 0], image[:, :, 2]
        assert KNOWN.b() - KNOWN.r() > 0.2
        counts[when] = int(np.sum((image.min(axis=2) > 0.6) & (b - r > 0.1)))
        # Seen obstacles black (the robot's dark blue and the readout excluded by being grey:
        # all channels alike), unseen ones mid-grey (UNSEEN, shifted by the flat lighting).
        grey = image.max(axis=2) - image.min(axis=2) < 0.04
        shades[when] = (int(np.sum(grey & (image.max(axis=2) < 0.15))),
                        int(np.sum(grey & (np.abs(image.mean(axis=2) - UNSEEN.r()) < 0.08))))
        # The current scan's beams (BEAM, pink): around the robot at both times.
        g = image[:, :, 1]
        beams[when] = int(np.sum((r > 0.8) & (g > 0.3) & (g < 0.6) & (b > 0.6)))
    early, late = counts.values()
    print(f"\nknown-space pixels: {counts}; (black, unseen grey) pixels: {shades}; beam pixels: {beams}")
    assert min(beams.values()) >= 300, beams
    assert late > 20000 and early < 0.6 * late, counts
    (black_early, grey_early), (black_late, grey_late) = shades.values()
    assert black_late > 1.5 * black_early and grey_early > 1.5 * grey_late, shades
    text = path.read_text()
    assert all(label in text for label in ("known free space", "obstacle not seen yet", "the current scan's beams"))


@pytest.mark.skipif(shutil.which("ss") is None, reason="needs ss (iproute2) to list listening sockets")
def test_meshcat_listens_on_localhost_only(tmp_path):
    code = ("import sys, time, subprocess\n"
            "p = subprocess.Popen([sys.executable, '-m', 'drake_gov.cli', 'run', 'cluttered', '--order', '1',\n"
            "                      '--t-final', '2', '--meshcat', '--wait'], stdout=subprocess.PIPE, text=True)\n"
            "for line in p.stdout:\n"
            "    if line.startswith('serving'):\n"
            "        print(subprocess.run(['ss', '-ltnp'], capture_output=True, text=True).stdout)\n"
            "        break\n"
            "p.terminate(); p.wait()\n"
            "print('PID', p.pid)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout
    pid = out.strip().splitlines()[-1].split()[-1]
    ours = [line for line in out.splitlines() if f"pid={pid}," in line]
    assert ours, out
    for line in ours:
        local = line.split()[3]
        assert local.startswith(("127.0.0.1:", "[::1]:", "localhost:")), line


def test_host_option_is_said_and_checked():
    out = subprocess.run([sys.executable, "-m", "drake_gov.cli", "run", "cluttered", "--order", "1", "--host",
                          "0.0.0.0"], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "--host needs --meshcat" in out.stderr


def test_a_100_second_run_records_under_5_mb(tmp_path):
    path, result = _record(scenarios.corridor(), tmp_path, "long", order=4, prediction="lyapunov")
    assert result.sim_time >= 100.0
    size = path.stat().st_size
    print(f"\n{result.sim_time:.0f} s corridor run: {size / 1e6:.2f} MB")
    assert size < 5e6


@pytest.mark.parametrize("name", ["cluttered", "forest3d"])
def test_figures_have_a_legend_and_3d_runs_a_height_view(name, tmp_path):
    from matplotlib.colors import to_rgb

    from drake_gov.visualization.plots import BLUE, GREEN, RED, plot_run

    scenario = scenarios.get_scenario(name)
    result = simulate(scenario, 2, "vandermonde", t_final=15.0)
    out = tmp_path / "run.png"
    fig = plot_run(result, scenario, out)
    scene = fig.axes[0]
    legend = fig.legends[0]  # below the world, not on it
    labels = [t.get_text() for t in legend.get_texts()]
    for label in ("obstacles, walls", "inflated by robot radius", "reference path", "robot", "governor"):
        assert label in labels
    assert ("reference field r(y)" in labels) == (scenario.dim == 2)  # only what is drawn
    assert scene.get_legend() is None
    assert scene.get_xlabel() == "x [m]" and scene.get_ylabel() == "y [m]"
    image = _image(out)
    for colour in (BLUE, GREEN, RED, "0.72", "black"):  # every legend colour is drawn
        assert np.sum(np.all(np.abs(image - np.array(to_rgb(colour))) < 0.06, axis=2)) > 20, colour
    heights = [ax for ax in fig.axes if ax.get_ylabel() == "z [m]"]
    assert len(heights) == (1 if scenario.dim == 3 else 0)


def test_visualizer_params_and_add_to_builder():
    """Drake's idiom: one params dataclass, AddToBuilder wiring a navigation's ports."""
    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    from drake_gov import IntegratorChain, add_navigation
    from drake_gov.visualization.meshcat import MeshcatNavigationVisualizer, MeshcatNavigationVisualizerParams

    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    builder = DiagramBuilder()
    handles = add_navigation(builder, scenarios.cluttered(), IntegratorChain(2, 2), name="mine")
    params = MeshcatNavigationVisualizerParams(publish_period=0.2, outline_points=12, trail_points=10)
    visualizer = MeshcatNavigationVisualizer.AddToBuilder(builder, handles, meshcat, params)
    assert visualizer.get_name() == "mine/meshcat_visualizer" and visualizer.outline_count == 12
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(1.0)
    assert meshcat.HasPath("/drake_gov/mine/range/0/11") and not meshcat.HasPath("/drake_gov/mine/range/0/12")
    assert meshcat.HasPath("/drake_gov/mine/robot_trail/9")


class _RecordingMeshcat:
    """A Meshcat that remembers every timed SetTransform and SetProperty (and forwards all)."""

    def __init__(self, meshcat):
        self._meshcat, self.transforms, self.visible = meshcat, {}, {}

    def __getattr__(self, name):
        return getattr(self._meshcat, name)

    def SetTransform(self, path, X, time=None):
        if time is not None:
            self.transforms.setdefault(path, []).append((time, np.asarray(X.translation())))
        return self._meshcat.SetTransform(path, X, time) if time is not None else self._meshcat.SetTransform(path, X)

    def SetProperty(self, path, name, value, time=None):
        if time is not None and name == "visible":
            self.visible.setdefault(path, []).append((time, value))
        if time is None:
            return self._meshcat.SetProperty(path, name, value)
        return self._meshcat.SetProperty(path, name, value, time)


@pytest.mark.parametrize("order,prediction,dots,spacing,duration", [
    (2, "lyapunov", 12, 0.5, 40.0),  # a ring of 12 dots every 0.5 s, reused six times
    (4, "lyapunov", None, None, 300.0),  # the default ring (240 dots every 0.5 s), a 300 s run
])
def test_trail_dots_stay_where_they_were_dropped(order, prediction, dots, spacing, duration):
    """A run long enough that the trail's ring of dots is reused: at every time a dot is
    visible, the place the player shows (linear between its keyframes) is a place the robot
    was (within the keyframe tolerance)."""
    from pydrake.geometry import Meshcat, MeshcatParams
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from scipy.spatial import cKDTree

    from drake_gov import IntegratorChain, add_loggers, add_navigation
    from drake_gov.visualization.meshcat import (
        KEYFRAME_TOLERANCE,
        MeshcatNavigationVisualizer,
        MeshcatNavigationVisualizerParams,
    )

    meshcat = _RecordingMeshcat(Meshcat(MeshcatParams(host="localhost", port=0)))
    builder = DiagramBuilder()
    handles = add_navigation(builder, scenarios.corridor(), IntegratorChain(order, 2, prediction=prediction))
    logs = add_loggers(builder, handles, period=0.05)
    params = MeshcatNavigationVisualizerParams()
    if dots is not None:
        params = MeshcatNavigationVisualizerParams(trail_points=dots, trail_spacing=spacing)
    MeshcatNavigationVisualizer.AddToBuilder(builder, handles, meshcat, params)
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(duration)
    log = logs["robot_position"].FindLog(simulator.get_context())
    # Where the robot was: its logged positions, joined linearly 5 mm apart in time steps of
    # 0.5 ms (smooth motion: the chord error over 0.05 s is far below the tolerance).
    fine = np.arange(0.0, log.sample_times()[-1], 5e-4)
    places = np.column_stack([np.interp(fine, log.sample_times(), log.data()[i]) for i in range(2)])
    visited = cKDTree(np.unique(places, axis=0))  # (a k-d tree of many equal points, at rest, is slow)
    reused = checked = 0
    for dot in (f"/drake_gov/robot_trail/{k}" for k in range(params.trail_points)):
        keys = sorted(meshcat.transforms.get(dot, []), key=lambda item: item[0])
        shown = [t for t, v in meshcat.visible.get(dot, []) if v]
        if not shown:
            continue
        times = np.array([t for t, _ in keys])
        places = np.array([p[:2] for _, p in keys])
        reused += np.ptp(places, axis=0).max() > 0.5  # dropped again elsewhere
        taus = np.arange(min(shown) + 0.0123, duration, 0.05)
        shown_places = np.column_stack([np.interp(taus, times, places[:, i]) for i in range(2)])
        gaps, _ = visited.query(shown_places)
        assert gaps.max() <= KEYFRAME_TOLERANCE + 0.01, (dot, taus[gaps.argmax()])
        checked += len(taus)
    assert reused >= 0.5 * params.trail_points and checked > 5000


@needs_chromium
def test_the_motion_range_is_visible_and_the_file_small(tmp_path):
    """At t = 5 s on cluttered (order 2, Vandermonde) in a 1000 x 800 window, the motion
    range's outline covers hundreds of pixels in the safety colour near the robot; a 100 s
    corridor run records in at most 5 MB."""
    path, _ = _record(scenarios.cluttered(), tmp_path, "cluttered", t_final=6.0, order=2, prediction="vandermonde")
    shot = tmp_path / "shot.png"
    _browser(f"{path.as_uri()}#t=5", screenshot=shot, size=(1000, 800))
    image = _image(shot)
    robot = (image[:, :, 2] > 0.7) & (image[:, :, 0] < 0.3) & (image[:, :, 1] < 0.5)
    ys, xs = np.nonzero(robot)
    rows, cols = np.mgrid[:image.shape[0], :image.shape[1]]
    near = np.hypot(rows - ys.mean(), cols - xs.mean()) < 200
    # The red-yellow-green ramp at sigma ~ 0.25 m: yellow (the red path has green 0.1).
    safety = (image[:, :, :2].max(axis=2) >= 0.85) & (image[:, :, 2] <= 0.55) & (image[:, :, :2].min(axis=2) >= 0.3)
    assert robot.sum() > 300 and (safety & near).sum() >= 300, (robot.sum(), (safety & near).sum())
    long_path, result = _record(scenarios.corridor(), tmp_path, "corridor", order=4, prediction="lyapunov")
    assert result.travel_time > 100.0 and long_path.stat().st_size <= 5_000_000


@needs_chromium
def test_a_drone_playback_follows_the_drone(tmp_path):
    """drone_warehouse at 1000 x 800: with the following camera the orbit target is the drone's
    logged position at the animation's time (two times), and the drone's blue covers several
    times the pixels it covers with the whole warehouse framed."""
    from pydrake.geometry import Meshcat, MeshcatParams

    scenario = scenarios.get_scenario("drone_warehouse")
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    result = simulate(scenario, meshcat=meshcat, t_final=8.0)
    blue = {}
    for follow in (False, True):
        path = tmp_path / f"drone-{follow}.html"
        path.write_text(playback_html(meshcat, result, scenario=scenario, follow=follow))
        times = (2.0, 7.0) if follow else (7.0,)
        with LivePage(CHROMIUM, f"{path.as_uri()}#t={times[0]}", (1000, 800), "typeof viewer !== 'undefined'") as page:
            for when in times:  # later times by a new #t= (the page's hashchange), in the same page
                page.evaluate(f"window.location.hash = 't={when}'")
                shot = tmp_path / f"drone-{follow}-{when}.png"
                page.screenshot(shot)
                target = np.array(page.evaluate("viewer.controls.target.toArray()"))
                assert not page.errors, page.errors
                image = _image(shot)
                r, g, b = image[:, :, 0], image[:, :, 1], image[:, :, 2]
                blue[follow, when] = int(np.sum((b > 0.6) & (r < 0.25) & (g < 0.45)))
                if follow:
                    k = np.searchsorted(result.times, when + 1e-9) - 1
                    x, y, z = result.positions[k]
                    np.testing.assert_allclose(target, [x, z, -y], atol=2e-3)  # three.js is y-up
    print(f"\ndrone's blue pixels (follow, t): {blue}")
    assert min(blue[True, 2.0], blue[True, 7.0]) >= 4 * max(blue[False, 7.0], 1), blue
