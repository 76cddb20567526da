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

from drake_gov.visualization.meshcat import SAFE_LEVEL, _safety_colour

_STYLE = ("position:absolute;left:8px;background:rgba(255,255,255,0.88);font:11px/1.3 sans-serif;"
          "padding:6px 9px;border:1px solid #999;border-radius:4px;z-index:10;pointer-events:none")


def _hex(rgba) -> str:
    return "#" + "".join(f"{int(round(255 * c)):02x}" for c in rgba[:3])


def legend_html(has_heading: bool = False) -> str:
    """The legend overlay: what each colour in the scene is."""
    from drake_gov.visualization.meshcat import GOVERNOR, INFLATED, OBSTACLE, PATH, ROBOT

    safe, middle, unsafe = (_hex(_safety_colour(s)) for s in (SAFE_LEVEL, 0.5 * SAFE_LEVEL, 0.0))
    rows = [(_hex((ROBOT.r(), ROBOT.g(), ROBOT.b())), "robot, its trail"),
            (_hex((GOVERNOR.r(), GOVERNOR.g(), GOVERNOR.b())), "governor trail"),
            (f"linear-gradient(90deg,{unsafe},{middle},{safe})",
             f"governor, motion range: safety 0 to {SAFE_LEVEL:g} m"),
            (_hex((PATH.r(), PATH.g(), PATH.b())), "reference path"),
            (_hex((OBSTACLE.r(), OBSTACLE.g(), OBSTACLE.b())), "obstacles, walls"),
            (_hex((INFLATED.r(), INFLATED.g(), INFLATED.b())), "inflated by robot radius")]
    if has_heading:
        rows.insert(1, ("#ffffff", "heading (white dot)"))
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


def playback_html(meshcat, result=None, *, has_heading: bool = False) -> str:
    """``meshcat.StaticHtml()`` with the legend, and the readout when ``result`` is given."""
    html = meshcat.StaticHtml()
    extra = legend_html(has_heading)
    if result is not None:
        extra += readout_html(result.times, result.safety_level, result.speeds)
    marker = "</body>"
    index = html.rfind(marker)
    if index < 0:  # not the page meshcat writes: append
        return html + extra
    return html[:index] + extra + html[index:]
