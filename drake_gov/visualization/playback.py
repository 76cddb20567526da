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

from drake_gov.visualization.known_space import BEAM, KNOWN, UNSEEN
from drake_gov.visualization.meshcat import GOVERNOR, MOVING, PATH, ROBOT, SAFE_LEVEL, _safety_colour
from drake_gov.visualization.scene import FRAME_MARGIN, INFLATED, OBSTACLE, scene_box

#: Pixels the readout leaves free at the top right for meshcat's controls (dat.gui: 245 px wide,
#: 15 px from the edge) and its own left offset, padding and border: in a narrow window its line
#: wraps instead of running under the controls.
CONTROLS_RESERVE = 290
_STYLE = ("position:absolute;left:8px;background:rgba(255,255,255,0.88);font:11px/1.3 sans-serif;"
          "padding:6px 9px;border:1px solid #999;border-radius:4px;z-index:10;pointer-events:none")


def _hex(rgba) -> str:
    return "#" + "".join(f"{int(round(255 * c)):02x}" for c in rgba[:3])


def legend_html(has_heading: bool = False, dim: int = 2, sensed: bool = False, moving: bool = False) -> str:
    """The legend overlay: what each colour in the scene is (only what a scene of ``dim`` draws;
    ``sensed``: the known free space of a run in an unknown world; ``moving``: moving obstacles)."""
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
    if moving:
        rows.append((_hex((MOVING.r(), MOVING.g(), MOVING.b())), "moving obstacles (faint: their known paths)"))
    if sensed:
        rows.append((_hex((KNOWN.r(), KNOWN.g(), KNOWN.b())), "known free space (what it has seen)"))
        rows.append((_hex((UNSEEN.r(), UNSEEN.g(), UNSEEN.b())), "obstacle not seen yet"))
        rows.append((_hex((BEAM.r(), BEAM.g(), BEAM.b())), "the current scan's beams"))
    items = "".join(f'<div><span style="display:inline-block;width:22px;height:10px;margin-right:6px;'
                    f'border:1px solid #666;background:{colour}"></span>{text}</div>' for colour, text in rows)
    return (f'<details id="drake-gov-legend" open style="{_STYLE};bottom:8px;pointer-events:auto">'
            f'<summary style="cursor:pointer;font-weight:bold">legend</summary>{items}</details>')


def readout_html(times, safety_level, speeds, labels: tuple[str, str] = ("safety level", "speed"),
                 units: tuple[str, str] = ("m", "m/s"), digits: tuple[int, int] = (3, 2)) -> str:
    """The readout overlay and the script that keeps it on the animation's time: the two series
    (T,) at times (T,) [s], shown with ``labels`` and ``units`` (a team's: its least gap between
    robots and how many have arrived)."""
    def values(array, digits):
        return [None if not np.isfinite(v) else round(float(v), digits) for v in np.asarray(array, float)]

    data = json.dumps({"t": values(times, 3), "sigma": values(safety_level, 4), "speed": values(speeds, 3),
                       "labels": list(labels), "units": list(units), "digits": list(digits)})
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
  // Three groups, each kept on one line (a narrow window wraps between them, not inside one).
  var groups = [0, 1, 2].map(function () {
    var span = document.createElement("span");
    span.style.whiteSpace = "nowrap";
    span.style.display = "inline-block";  // a break between two groups: adjacent inline spans have none
    span.style.marginRight = "2em";
    el.appendChild(span);
    return span;
  });
  function show() {
    var t = clock();
    var k = at(t), s = data.sigma[k];
    groups[0].textContent = "t = " + data.t[k].toFixed(2) + " s";
    groups[1].textContent = data.labels[0] + " = " + (s === null ? "inf" : s.toFixed(data.digits[0])) + " " +
      data.units[0];
    groups[2].textContent = data.labels[1] + " = " + data.speed[k].toFixed(data.digits[1]) + " " + data.units[1];
  }
  // "#t=12.5" in the address opens the playback paused at that time; a new one moves it there.
  var wanted = /[#&]t=([0-9.]+)/.exec(window.location.hash);
  window.addEventListener("hashchange", function () {
    wanted = /[#&]t=([0-9.]+)/.exec(window.location.hash);
    if (wanted) seek(50);
  });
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
    return (f'<div id="drake-gov-readout" style="{_STYLE};top:8px;font-family:monospace;'
            f'max-width:calc(100vw - {CONTROLS_RESERVE}px)"></div>'
            f"<script>{script}</script>")


#: Milliseconds between the framing script's checks of the window and the camera
#: (meshcat replaces the camera while it replays the scene; a resize also refits).
FIT_INTERVAL_MS = 250
#: Pixels kept between the scene and an overlay.
OVERLAY_PAD = 6
#: A following camera frames a sphere of this radius [m] about the robot (a drone is 0.5 m across).
FOLLOW_RADIUS = 1.5
#: The legend folds (to its title) when, open, it would leave the scene less than this fraction
#: of the scale it has with the legend folded; a click on its title opens it again.
FOLD_BELOW = 0.8

_FRAMING = """<script>
(function () {
  var half = [%(hx).6g, %(hy).6g], radius = %(radius).6g, dim = %(dim)d, pad = %(pad)d, foldBelow = %(fold)g;
  var follow = %(follow)s, seen = "", hooked = false, userToggled = false, last = null;
  if (follow) radius = follow.radius;
  function overlays() {  // the page's own overlays and meshcat's controls, as client rectangles
    var found = [];
    var selector = "#drake-gov-legend, #drake-gov-readout, #stats-plot, .dg.main > *";
    document.querySelectorAll(selector).forEach(function (el) {
      var r = el.getBoundingClientRect();
      if (r.width > 0 && r.height > 0) found.push(r);
    });
    return found;
  }
  function best(w, h, rects) {  // the free rectangle where the scene box is largest [px]
    var xs = [0, w], ys = [0, h];
    rects.forEach(function (r) {
      xs.push(Math.max(0, r.left - pad), Math.min(w, r.right + pad));
      ys.push(Math.max(0, r.top - pad), Math.min(h, r.bottom + pad));
    });
    var top = null;
    xs.forEach(function (x0) { xs.forEach(function (x1) { if (x1 <= x0) return;
      ys.forEach(function (y0) { ys.forEach(function (y1) { if (y1 <= y0) return;
        var clear = rects.every(function (r) {
          return r.right + pad <= x0 || r.left - pad >= x1 || r.bottom + pad <= y0 || r.top - pad >= y1;
        });
        var scale = dim === 2 ? Math.min((x1 - x0) / (2 * half[0]), (y1 - y0) / (2 * half[1]))
                              : Math.min(x1 - x0, y1 - y0) / (2 * radius);
        if (clear && (top === null || scale > top.scale)) top = {x0: x0, x1: x1, y0: y0, y1: y1, scale: scale};
      }); }); }); });
    return top;
  }
  function legendFold(w, h) {  // folds the legend when it costs the scene too much
    var legend = document.getElementById("drake-gov-legend");
    if (!legend || userToggled || !legend.open) return;
    var open = best(w, h, overlays());
    legend.open = false;
    var folded = best(w, h, overlays());
    legend.open = !(open && folded && open.scale < foldBelow * folded.scale);
  }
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
    if (!(w > 0 && h > 0)) return;
    var rects = overlays();
    // The orbit target moves when the visualizer's camera pose arrives (or the user pans);
    // a following camera moves it itself.
    var t = viewer.controls && !follow ? viewer.controls.target.toArray().join() : "";
    var boxes = rects.map(function (r) { return [r.left, r.top, r.right, r.bottom].join(); });
    var key = [w, h, c.uuid, t, boxes.join(";")].join("|");
    if (!force && key === seen) return;
    seen = key;
    var area = best(w, h, rects) || {x0: 0, x1: w, y0: 0, y1: h};
    window.drakeGovFreeArea = area;  // where the scene was fitted [px] (tests read it)
    // Where the scene's centre goes, from the window's centre [px] (y down).
    var dx = (area.x0 + area.x1) / 2 - w / 2, dy = (area.y0 + area.y1) / 2 - h / 2;
    if (c.isOrthographicCamera && dim === 2) {
      // Symmetric about the view line (aimed at the scene's centre) but shifted by (dx, dy):
      // the scene box fills the free area, whatever pose the camera has; a pan stays the user's.
      var s = 1 / area.scale;  // metres per pixel
      c.left = (-w / 2 - dx) * s; c.right = (w / 2 - dx) * s; c.top = (h / 2 + dy) * s; c.bottom = (-h / 2 + dy) * s;
    } else if (c.isPerspectiveCamera && viewer.controls) {
      var tanHalf = Math.tan(c.fov * Math.PI / 360);
      var vertical = 2 * Math.atan(tanHalf * (area.y1 - area.y0) / h);
      var horizontal = 2 * Math.atan(tanHalf * (area.x1 - area.x0) / h);
      var distance = radius / Math.sin(Math.min(vertical, horizontal) / 2);
      var target = viewer.controls.target, offset = c.position.clone().sub(target);
      if (offset.length() > 0) c.position.copy(target).add(offset.setLength(distance));
      c.aspect = w / h;
      c.setViewOffset(w, h, -dx, -dy, w, h);  // the view line through the free area's centre
    } else {
      return;
    }
    c.updateProjectionMatrix();
    viewer.set_dirty();
  }
  var legend = document.getElementById("drake-gov-legend");
  if (legend) {  // a click on its title is the user's: the legend is left as they set it
    legend.querySelector("summary").addEventListener("click", function () { userToggled = true; });
  }
  function refit() {
    var el = (typeof viewer !== "undefined" && viewer.dom_element) || document.body;
    legendFold(el.offsetWidth || window.innerWidth, el.offsetHeight || window.innerHeight);
    fit(true);
  }
  function clock() {  // the animation's time [s]: the latest of its actions
    if (typeof viewer === "undefined" || !viewer.animator) return 0;
    return viewer.animator.actions.reduce(function (m, a) { return Math.max(m, a.time); }, 0);
  }
  function track() {  // a following camera: the orbit target is the robot, the user's view kept
    requestAnimationFrame(track);
    if (typeof viewer === "undefined" || !viewer.controls || !viewer.camera) return;
    var now = clock(), lo = 0, hi = follow.t.length - 1;
    while (lo < hi) { var mid = (lo + hi + 1) >> 1; if (follow.t[mid] <= now + 1e-9) lo = mid; else hi = mid - 1; }
    var q = follow.p[lo], c = viewer.camera, target = viewer.controls.target;
    // The recording (or meshcat) set the target or the camera: frame the robot afresh.
    var reset = last === null || target.distanceTo(last.target) > 1e-9 || c !== last.camera;
    var offset = c.position.clone().sub(target);
    target.set(q[0], q[2], -q[1]);  // Drake's z-up frame in three.js's y-up one
    c.position.copy(target).add(offset);
    if (reset) fit(true);
    last = {target: target.clone(), camera: c};
    viewer.set_dirty();
  }
  window.addEventListener("resize", refit);
  setInterval(fit, %(interval)d);
  refit();
  if (follow) track();
})();
</script>"""


def framing_html(dim: int, low, high, follow=None) -> str:
    """A script that keeps the scene box [low, high] whole and centred in the part of any window
    that the overlays (the legend, the readout, meshcat's controls and frame-rate panel) leave free.

    Meshcat keeps an orthographic camera's left, top and bottom on a resize and stretches only
    its right edge, so a 2-D scene is left-anchored and cut in a narrow window. The script finds
    the largest rectangle of the window clear of every overlay (OVERLAY_PAD around each), in
    which the scene box is largest, and sets the frustum so that the box fills it: in 2-D the
    orthographic frustum, shifted so that the view line's point (the scene's centre) lands at
    the rectangle's centre; in 3-D the perspective camera moves along its view line until the
    box's bounding sphere fits the rectangle's fields of view, and a view offset puts the view
    line through the rectangle's centre. Where the open legend would cost the scene more than
    1 - FOLD_BELOW of its scale, the legend is folded to its title (a click opens it). It refits
    when the window's size, the camera, the orbit target or an overlay changes, so zooming stays
    the user's, and a 2-D pan too.

    ``follow``: (times (N,), positions (N, 3)) of the robot, for a 3-D camera that follows it
    (the orbit target and the camera move with the robot's logged position at the animation's
    time; FOLLOW_RADIUS about it is framed), or None.
    """
    low, high = np.asarray(low, float), np.asarray(high, float)
    half = 0.5 * (high - low) * (1.0 + FRAME_MARGIN)
    track = "null"
    if follow is not None:
        times, positions = (np.asarray(a, float) for a in follow)
        track = json.dumps({"t": np.round(times, 3).tolist(), "p": np.round(positions, 3).tolist(),
                            "radius": FOLLOW_RADIUS})
    return _FRAMING % {"hx": half[0], "hy": half[1], "radius": float(np.linalg.norm(half)), "dim": dim,
                       "pad": OVERLAY_PAD, "fold": FOLD_BELOW, "interval": FIT_INTERVAL_MS, "follow": track}


def playback_html(meshcat, result=None, *, has_heading: bool = False, scenario=None, follow: bool = False) -> str:
    """``meshcat.StaticHtml()`` with the legend, the readout when ``result`` is given,
    and a script framing the scene in any window.

    Args:
        meshcat: the Meshcat the run was recorded in.
        result: the NavigationResult (for the readout), or None.
        has_heading: the legend lists the heading dot.
        scenario: the Scenario, whose scene box is framed; None frames the run's
            robot and governor positions.
        follow: a 3-D camera that follows the robot (``result``'s positions) instead of
            framing the whole scene.
    """
    html = meshcat.StaticHtml()
    dim = scenario.dim if scenario is not None else (result.dim if result is not None else 2)
    extra = legend_html(has_heading, dim, sensed=getattr(result, "sensing", None) is not None,
                        moving=getattr(result, "moving", None) is not None)
    if result is not None:
        extra += readout_html(result.times, result.safety_level, result.speeds)
    track = (result.times, result.positions) if follow and result is not None and dim == 3 else None
    if scenario is not None:
        extra += framing_html(scenario.dim, *scene_box(scenario), follow=track)
    elif result is not None:
        points = np.vstack([result.positions, result.governor])
        extra += framing_html(result.dim, points.min(axis=0), points.max(axis=0))
    marker = "</body>"
    index = html.rfind(marker)
    if index < 0:  # not the page meshcat writes: append
        return html + extra
    return html[:index] + extra + html[index:]
