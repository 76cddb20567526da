"""A team's run as one self-contained playback page (meshcat's StaticHtml), framed in any window.

Every robot is a disk (a ball in 3-D) of its radius in its own colour with its path as a thin
line, its governor position as a small dot of the same colour and, in 2-D, its motion range as
a ring of faint dots (coordination.result.TeamResult.ranges: the range from its last logged
state towards the y it holds); a robot whose governor did not move over a frame while it had
not arrived (held: its proposals refused, or waiting) shows a black dot at its centre. The
readout gives the least gap between robots and the arrivals.
"""

from __future__ import annotations

import logging
from types import SimpleNamespace

import numpy as np

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

#: Seconds between the playback's frames.
FRAME_PERIOD = 0.1
#: The governor dot's, the held mark's and the motion range's dots' radii [robot radii].
GOVERNOR_DOT, HELD_DOT, RANGE_DOT = 0.3, 0.35, 0.12
#: A governor that moved less than this over a frame [m] is held.
HELD_BELOW = 1e-6


def team_playback_html(team, result, frame_period: float = FRAME_PERIOD) -> str:
    """The playback page of ``result`` (a coordination.TeamResult of ``team``)."""
    from matplotlib import colormaps
    from pydrake.geometry import Meshcat, MeshcatParams, Rgba, Sphere
    from pydrake.math import RigidTransform

    from drake_gov.visualization.playback import framing_html, readout_html
    from drake_gov.visualization.scene import draw_world, scene_box, set_camera

    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)  # a file was asked for, not a server: no URL to announce
    try:
        meshcat = Meshcat(MeshcatParams(host="localhost", port=0))
    finally:
        drake_log.setLevel(level)
    view = SimpleNamespace(world=team.world, dim=team.dim, path=np.vstack([a.path for a in team.agents]))
    draw_world(meshcat, team.world, "/drake_gov/world", team.dim)
    set_camera(meshcat, view)
    palette = colormaps["tab20"]
    ranges = result.ranges()  # (T, N, m, 2) in 2-D, else None
    paths = []
    for i, name in enumerate(result.names):
        r, g, b, _ = palette(i % 20)
        root, rho = f"/drake_gov/team/{name}", team.agents[i].robot_radius
        meshcat.SetObject(f"{root}/robot", Sphere(rho), Rgba(r, g, b, 0.9))
        meshcat.SetObject(f"{root}/governor", Sphere(GOVERNOR_DOT * rho), Rgba(r, g, b, 1.0))
        meshcat.SetObject(f"{root}/held", Sphere(HELD_DOT * rho), Rgba(0.0, 0.0, 0.0, 1.0))
        for m in range(0 if ranges is None else ranges.shape[2]):
            meshcat.SetObject(f"{root}/range/{m}", Sphere(RANGE_DOT * rho), Rgba(r, g, b, 0.5))
        path = team.agents[i].path
        line = np.column_stack([path, np.full(len(path), -0.01)]) if team.dim == 2 else path
        meshcat.SetLine(f"{root}/path", line.T.copy(), 1.0, Rgba(r, g, b, 0.6))
        paths.append(root)
    meshcat.StartRecording(frames_per_second=1.0 / frame_period, set_visualizations_while_recording=False)
    frames = np.arange(0.0, result.times[-1] + 1e-9, frame_period)
    samples = np.minimum(np.searchsorted(result.times, frames), len(result.times) - 1)
    goals = np.array([a.path[-1] for a in team.agents])
    previous = result.governor[samples[0]]
    for t, k in zip(frames, samples, strict=True):
        positions, governor = result.positions[k], result.governor[k]
        held = (np.linalg.norm(governor - previous, axis=1) < HELD_BELOW) & \
            (np.linalg.norm(positions - goals, axis=1) > team.config.goal_tolerance)
        previous = governor
        for i, root in enumerate(paths):
            at = np.r_[positions[i], 0.0] if team.dim == 2 else positions[i]
            meshcat.SetTransform(f"{root}/robot", RigidTransform(at), float(t))
            meshcat.SetTransform(f"{root}/held", RigidTransform(at + ([0, 0, 0.01] if team.dim == 2 else 0.0)),
                                 float(t))
            goal = np.r_[governor[i], 0.02] if team.dim == 2 else governor[i]
            meshcat.SetTransform(f"{root}/governor", RigidTransform(goal), float(t))
            meshcat.SetProperty(f"{root}/held", "visible", bool(held[i]), float(t))
            for m in range(0 if ranges is None else ranges.shape[2]):
                meshcat.SetTransform(f"{root}/range/{m}", RigidTransform(np.r_[ranges[k, i, m], 0.01]), float(t))
    meshcat.StopRecording()
    meshcat.PublishRecording()
    html = meshcat.StaticHtml()
    # The readout at the frames: the least gap between two robots (minus their radii) and arrivals.
    gaps = np.full(len(frames), np.inf)
    for i in range(len(paths)):
        for j in range(i):
            apart = np.linalg.norm(result.positions[samples, i] - result.positions[samples, j], axis=1)
            gaps = np.minimum(gaps, apart - team.agents[i].robot_radius - team.agents[j].robot_radius)
    arrived = np.sum(np.linalg.norm(result.positions[samples] - goals[None], axis=2) <= team.config.goal_tolerance,
                     axis=1)
    extra = readout_html(frames, gaps, arrived, ("least gap", "arrived"), ("m", f"of {len(paths)}"), (3, 0))
    extra += framing_html(team.dim, *scene_box(view))
    index = html.rfind("</body>")
    return html + extra if index < 0 else html[:index] + extra + html[index:]
