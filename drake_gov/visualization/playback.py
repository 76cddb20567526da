"""A recorded run as one self-contained HTML page: meshcat's StaticHtml plus a legend and a readout.

Meshcat has no text object, so the legend and the readout of simulated time,
safety level and speed are HTML overlays added to the page; the readout reads
the animation clock (the recording's simulated time) and shows the logged
sample at or before it, so it follows play, pause and scrubbing. Opening the
file with ``#t=12.5`` after its address shows the run paused at t = 12.5 s.
"""

from __future__ import annotations

import json

import numpy as np

from drake_gov.visualization.meshcat import GOVERNOR, PATH, ROBOT, SAFE_LEVEL, _safety_colour
from drake_gov.visualization.scene import FRAME_MARGIN, INFLATED, OBSTACLE, scene_box

_STYLE = ("position:absolute;left:8px;background:rgba(255,255,255,0.88);font:11px/1.3 sans-serif;"
          "padding:6px 9px;border:1px solid #999;border-radius:4px;z-index:10;pointer-events:none")


def _hex(rgba) -> str:
    return "#" + "".join(f"{int(round(255 * c)):02x}" for c in rgba[:3])


def legend_html(has_heading: bool = False, dim: int = 2, sensed: bool = False) -> str:
    """The legend overlay: what each colour in the scene is (only what a scene of ``dim`` draws;
    ``sensed``: the known free space of a run in an unknown world)."""
    safe, middle, unsafe = (_hex(_safety_colour(s)) for s in (SAFE_LEVEL, 0.5 * SAFE_LEVEL, 0.0))
    rows = [(_hex((ROBOT.r(), ROBOT.g(), ROBOT.b())), "robot, its trail"),
            (_hex((GOVERNOR.r(), GOVERNOR.g(), GOVERNOR.b())), "governor trail"),
            (f"linear-gradient(90deg,{unsafe},{middle},{safe})",
             f"governor, motion range: safety 0 to {SAFE_LEVEL:g} m"),
            (_hex((PATH.r(), PATH.g(), PATH.b())), "reference path, goal ring"),
            (_hex((OBSTACLE.r(), OBSTACLE.g(), OBSTACLE.b())), "obstacles, walls"),
            (_hex((INFLATED.r(), INFLATED.g(), INFLATED.b())), "inflated by robot radius")]
    if dim == 3:  # translucent grey obstacles, a box's edges, no inflated bands
        rows[-2:] = [("#666666", "obstacles (translucent), workspace edges")]
    if has_heading:
        rows.insert(1, ("#ffffff", "heading (white dot)"))
    if sensed:
        from drake_gov.visualization.known_space import BEAM, KNOWN, UNSEEN

        rows.append((_hex((KNOWN.r(), KNOWN.g(), KNOWN.b())), "known free space (what it has seen)"))
        rows.append((_hex((UNSEEN.r(), UNSEEN.g(), UNSEEN.b())), "obstacle not seen yet"))
        rows.append((_hex((BEAM.r(), BEAM.g(), BEAM.b())), "the current scan's beams"))
    items = "".join(f'<div><span style="display:inline-block;width:22px;height:10px;margin-right:6px;'
                    f'border:1px solid #666;background:{colour}"></span>{text}</div>' for colour, text in rows)
    return f'<div id="drake-gov-legend" style="{_STYLE};bottom:8px">{items}</div>'


def readout_html(times, safety_level, speeds) -> str:
    """The readout overlay and the script that keeps it on the animation's time."""
    def values(array, digits):
        return [None if not np.isfinite(v) else round(float(v), digits) for v in np.asarray(array, float)]

    data = json.dumps({"t": values(times, 3), "sigma": values(safety_level, 4), "speed": values(speeds, 3)})
    script = """
(function () {
  var data = %s, el = document.getElementById("drake-gov-readout");
  function at(t) {
    var lo = 0, hi = data.t.length - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (data.t[mid] <= t + 1e-9) lo = mid; else hi = mid - 1; }
    return lo;
  }
  function clock() {  // the animation's time [s]: the latest of its actions
    if (typeof viewer === "undefined" || !viewer.animator) return 0;
    return viewer.animator.actions.reduce(function (m, a) { return Math.max(m, a.time); }, 0);
  }
  function show() {
    var t = clock();
    var k = at(t), s = data.sigma[k];
    el.textContent = "t = " + data.t[k].toFixed(2) + " s    safety level = " +
      (s === null ? "inf" : s.toFixed(3)) + " m    speed = " + data.speed[k].toFixed(2) + " m/s";
  }
  // "#t=12.5" in the address opens the playback paused at that time.
  var wanted = /[#&]t=([0-9.]+)/.exec(window.location.hash);
  function seek(tries) {
    if (typeof viewer === "undefined" || !viewer.animator || viewer.animator.actions.length === 0) {
      if (tries > 0) setTimeout(function () { seek(tries - 1); }, 100);
      return;
    }
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(wanted[1]));
    show();
  }
  if (wanted) seek(50);
  show();
  setInterval(show, 50);
})();
""" % data  # noqa: UP031 (the script's braces would all need doubling for format())
    return (f'<div id="drake-gov-readout" style="{_STYLE};top:8px;font-family:monospace"></div>'
            f"<script>{script}</script>")


#: Milliseconds between the framing script's checks of the window and the camera
#: (meshcat replaces the camera while it replays the scene; a resize also refits).
FIT_INTERVAL_MS = 250


def framing_html(dim: int, low, high) -> str:
    """A script that keeps the scene box [low, high] whole and centred in any window.

    Meshcat keeps an orthographic camera's left, top and bottom on a resize and
    stretches only its right edge, so a 2-D scene is left-anchored and cut in a
    narrow window. The script sets the frustum to the window's aspect instead:
    half height max(h/2, (w/2)/aspect), symmetric about the view line (the
    visualizer points the camera straight down at the scene's centre). In 3-D it
    moves the perspective camera along its view line until the box's bounding
    sphere fits both the vertical and the horizontal field of view. It refits
    when the window's size, the camera object or the orbit target changes (the
    camera's pose may arrive after the page has loaded), so zooming stays the
    user's and a 2-D pan too.
    """
    low, high = np.asarray(low, float), np.asarray(high, float)
    half = 0.5 * (high - low) * (1.0 + FRAME_MARGIN)
    radius = float(np.linalg.norm(half))
    return """<script>
(function () {
  var half = [%.6g, %.6g], radius = %.6g, dim = %d;
  var seen = {w: 0, h: 0, camera: null, target: ""}, hooked = false;
  function fit(force) {
    if (typeof viewer === "undefined" || !viewer.camera) return;
    if (!hooked && viewer.set_3d_pane_size) {
      // Refit right after meshcat's own resize, which stretches only the right edge.
      var resize = viewer.set_3d_pane_size.bind(viewer);
      viewer.set_3d_pane_size = function (w, h) { resize(w, h); fit(true); };
      hooked = true;
    }
    var c = viewer.camera, el = viewer.dom_element || document.body;
    var w = el.offsetWidth || window.innerWidth, h = el.offsetHeight || window.innerHeight;
    // The orbit target moves when the visualizer's camera pose arrives (or the user pans).
    var t = viewer.controls ? viewer.controls.target.toArray().join() : "";
    if (!(w > 0 && h > 0) || (!force && w === seen.w && h === seen.h && c === seen.camera && t === seen.target)) {
      return;
    }
    seen = {w: w, h: h, camera: c, target: t};
    var aspect = w / h;
    if (c.isOrthographicCamera && dim === 2) {
      // Symmetric about the view line, which the visualizer aims at the scene's centre:
      // right whenever the camera's pose arrives (before or after this fit), and a pan
      // stays the user's.
      var top = Math.max(half[1], half[0] / aspect);
      c.left = -top * aspect; c.right = top * aspect; c.top = top; c.bottom = -top;
    } else if (c.isPerspectiveCamera && viewer.controls) {
      var vertical = c.fov * Math.PI / 180, horizontal = 2 * Math.atan(Math.tan(vertical / 2) * aspect);
      var distance = radius / Math.sin(Math.min(vertical, horizontal) / 2);
      var target = viewer.controls.target, offset = c.position.clone().sub(target);
      if (offset.length() > 0) c.position.copy(target).add(offset.setLength(distance));
      c.aspect = aspect;
      seen.w = w;  // only on a resize: zooming stays the user's
    } else {
      return;
    }
    c.updateProjectionMatrix();
    viewer.set_dirty();
  }
  window.addEventListener("resize", function () { fit(true); });
  setInterval(fit, %d);
  fit(true);
})();
</script>""" % (half[0], half[1], radius, dim,  # noqa: UP031 (JS braces)
                FIT_INTERVAL_MS)


def playback_html(meshcat, result=None, *, has_heading: bool = False, scenario=None) -> str:
    """``meshcat.StaticHtml()`` with the legend, the readout when ``result`` is given,
    and a script framing the scene in any window.

    Args:
        meshcat: the Meshcat the run was recorded in.
        result: the NavigationResult (for the readout), or None.
        has_heading: the legend lists the heading dot.
        scenario: the Scenario, whose scene box is framed; None frames the run's
            robot and governor positions.
    """
    html = meshcat.StaticHtml()
    dim = scenario.dim if scenario is not None else (result.dim if result is not None else 2)
    extra = legend_html(has_heading, dim, sensed=getattr(result, "sensing", None) is not None)
    if result is not None:
        extra += readout_html(result.times, result.safety_level, result.speeds)
    if scenario is not None:
        extra += framing_html(scenario.dim, *scene_box(scenario))
    elif result is not None:
        points = np.vstack([result.positions, result.governor])
        extra += framing_html(result.dim, points.min(axis=0), points.max(axis=0))
    marker = "</body>"
    index = html.rfind(marker)
    if index < 0:  # not the page meshcat writes: append
        return html + extra
    return html[:index] + extra + html[index:]
