"""Paper-style matplotlib figures of governed runs and motion range predictions.

Colours follow the paper: workspace obstacles black, configuration-space
(inflated) obstacles grey, the reference path red with the reference vector
field as red arrows, the robot blue with its speed drawn as bars along the
trajectory, the governor green, Lyapunov ranges yellow, Vandermonde orange.
"""

from __future__ import annotations

import numpy as np

# Figure objects, not pyplot: files are written without touching the user's
# backend or pyplot's global state.
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon
from scipy.linalg import expm
from scipy.spatial import ConvexHull

from drake_gov import LyapunovEllipsoid, VandermondeSimplex, default_roots, scenarios, simulate
from drake_gov._validation import InputError
from drake_gov.names import FIGURES
from drake_gov.planners.path_pursuit import PathPursuitPlanner, closest_path_point
from drake_gov.robots.phd import companion_matrix, phd_gains
from drake_gov.visualization.known_map import plot_known_map

BLUE, GREEN, RED = "#1f4fd6", "#1a9e3a", "#d62020"
#: Moving obstacles, as the playback draws them (visualization.meshcat.MOVING).
PURPLE = "#8c33a6"
YELLOW, ORANGE = "#f2c200", "#ff7f0e"


def _inflated(vertices: np.ndarray, radius: float) -> np.ndarray:
    angles = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    points = (vertices[:, None, :] + radius * np.stack([np.cos(angles), np.sin(angles)], 1)[None]).reshape(-1, 2)
    return points[ConvexHull(points).vertices]


def _footprint(vertices: np.ndarray) -> np.ndarray:
    """The obstacle's outline in the x-y plane (its projection, for 3-D worlds)."""
    flat = vertices[:, :2]
    return flat[ConvexHull(flat).vertices]


def plot_scene(ax, scenario, *, field: bool = True) -> None:
    """Obstacles (black), inflated obstacles (grey), walls, path (red) and its vector field."""
    world = scenario.world
    rho = world.robot_radius
    for vertices in world.obstacles:
        outline = _footprint(vertices)
        ax.add_patch(Polygon(_inflated(outline, rho), closed=True, color="0.72", lw=0, zorder=1))
        ax.add_patch(Polygon(outline, closed=True, color="black", lw=0, zorder=2))
    if world.workspace is not None:
        lower, upper = world.workspace[0][:2], world.workspace[1][:2]
        ax.add_patch(Polygon([lower, [upper[0], lower[1]], upper, [lower[0], upper[1]]], closed=True,
                             fill=False, lw=3, edgecolor="black", zorder=2))
        inner = [lower + rho, [upper[0] - rho, lower[1] + rho], upper - rho, [lower[0] + rho, upper[1] - rho]]
        ax.add_patch(Polygon(inner, closed=True, fill=False, lw=1, edgecolor="0.6", ls="--", zorder=2))
    path = scenario.path
    if field and scenario.dim == 2:
        _plot_reference_field(ax, scenario)
    ax.plot(path[:, 0], path[:, 1], color=RED, lw=1.8, zorder=4)
    ax.plot(*path[-1, :2], marker="*", color=RED, ms=12, zorder=5)
    ax.set_aspect("equal")
    points = np.vstack([v[:, :2] for v in world.obstacles] + [path[:, :2]])  # (a world may have no obstacles)
    for obstacle in getattr(scenario, "moving", ()):  # moving obstacles: their paths dotted, their shapes at 0
        keys = obstacle.path.points[:, :2]
        ax.plot(keys[:, 0], keys[:, 1], color=PURPLE, lw=1.0, ls=":", zorder=3)
        shape = obstacle.shape_at(0.0)[:, :2]
        ax.add_patch(Polygon(shape[ConvexHull(shape).vertices], closed=True, color=PURPLE, alpha=0.5, lw=0, zorder=3))
        points = np.vstack([points, keys])
    if world.workspace is not None:
        points = np.vstack([points, world.workspace[0][:2], world.workspace[1][:2]])
    low, high = points.min(axis=0) - 0.3, points.max(axis=0) + 0.3
    ax.set_xlim(low[0], high[0])
    ax.set_ylim(low[1], high[1])


def _plot_reference_field(ax, scenario, count: int = 22) -> None:
    planner = PathPursuitPlanner(scenario.path, scenario.world)
    world = scenario.world
    points = np.vstack(list(world.obstacles) + [scenario.path])
    low, high = points.min(axis=0), points.max(axis=0)
    xs, ys = np.meshgrid(np.linspace(low[0], high[0], count), np.linspace(low[1], high[1], count))
    arrows = []
    for p in np.column_stack([xs.ravel(), ys.ravel()]):
        clearance = world.clearance(p)
        if clearance <= 0:
            continue
        # The planner's domain: no farther from the path than from the boundary of free space.
        if np.linalg.norm(p - closest_path_point(scenario.path, p)) > clearance:
            continue
        r = planner.reference(p)
        norm = np.linalg.norm(r)
        if norm > 1e-9:
            arrows.append(np.r_[p, r / norm])
    if arrows:
        a = np.array(arrows)
        step = (high - low).max() / count
        ax.quiver(a[:, 0], a[:, 1], a[:, 2], a[:, 3], color=RED, alpha=0.55, angles="xy",
                  scale_units="xy", scale=1.6 / step, width=0.003, zorder=3)


def plot_trajectory(ax, result, *, bar_scale: float = 0.35, bar_spacing: float = 1.0) -> None:
    """Robot path (blue) with speed bars every ``bar_spacing`` s, and governor path (green)."""
    x = result.positions[:, :2]
    ax.plot(result.governor[:, 0], result.governor[:, 1], color=GREEN, lw=1.6, zorder=6)
    ax.plot(x[:, 0], x[:, 1], color=BLUE, lw=1.6, zorder=7)
    # Bars point across the direction of motion (robots differ in what their
    # state holds, so the direction comes from the positions).
    velocity = np.gradient(x, result.times, axis=0) if len(x) > 1 else np.zeros_like(x)
    speed = result.speeds
    every = max(1, int(round(bar_spacing / max(np.median(np.diff(result.times)), 1e-9))))
    for k in range(0, len(x), every):
        v = velocity[k]
        if np.linalg.norm(v) < 1e-9:
            continue
        normal = np.array([-v[1], v[0]]) / np.linalg.norm(v)
        ends = np.array([x[k], x[k] + bar_scale * speed[k] * normal])
        ax.plot(ends[:, 0], ends[:, 1], color=BLUE, lw=1.0, alpha=0.8, zorder=7)
    if getattr(result, "headings", None) is not None:  # the robot's heading, as arrows
        every = max(1, every // 2)
        h = result.headings[::every]
        ax.quiver(x[::every, 0], x[::every, 1], np.cos(h), np.sin(h), color="#0b2a80", angles="xy",
                  scale_units="xy", scale=2.5, width=0.004, zorder=8)


def plot_time_series(axes, result) -> None:
    """Speed, safety level and robot-governor distance against time (three axes)."""
    t = result.times
    speed = result.speeds
    gap = np.linalg.norm(result.positions - result.governor, axis=1)
    for ax, values, label, colour in ((axes[0], speed, "speed [m/s]", BLUE),
                                      (axes[1], result.safety_level, "safety level [m]", ORANGE),
                                      (axes[2], gap, "|x - y| [m]", GREEN)):
        ax.plot(t, values, color=colour, lw=1.4)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if result.travel_time is not None:
        for ax in axes:
            ax.axvline(result.travel_time, color="0.5", ls=":", lw=1)
    axes[-1].set_xlabel("time [s]")


def _title(result) -> str:
    travel = f"{result.travel_time:.1f} s" if result.travel_time is not None else "not reached"
    robot = f"n={result.order}" if result.order is not None else result.robot
    return f"{result.scenario} {robot} {result.prediction}: {travel}"


def scene_legend(fig, axes, *, trajectory: bool = True, field: bool = True, headings: bool = False,
                 waypoints: bool = False, extra=()) -> None:
    """A legend of what the scene axes draw, below them, outside the world
    (``fig`` has constrained layout), and x, y axis labels on ``axes``.

    Args:
        trajectory: the robot, its speed bars and the governor are drawn.
        field: the planner's reference arrows are drawn.
        headings: heading arrows are drawn.
        waypoints: the path's waypoints and its start are drawn as markers.
        extra: more legend handles (a sensed run's known map).
    """

    handles = [Patch(color="black", label="obstacles, walls"), Patch(color="0.72", label="inflated by robot radius"),
               Line2D([], [], color=RED, lw=1.8, label="reference path",
                      marker="o" if waypoints else None, ms=3)]
    if waypoints:
        handles.append(Line2D([], [], color=GREEN, lw=0, marker="s", ms=7, label="start"))
    handles.append(Line2D([], [], color=RED, lw=0, marker="*", ms=10, label="goal"))
    if field:
        handles.append(Line2D([], [], color=RED, alpha=0.55, lw=1.0, marker=">", ms=4,
                              label="reference field r(y)"))
    if trajectory:
        handles += [Line2D([], [], color=BLUE, lw=1.6, label="robot"),
                    Line2D([], [], color=BLUE, lw=1.0, alpha=0.8, label="speed bars (0.35 m per m/s)"),
                    Line2D([], [], color=GREEN, lw=1.6, label="governor")]
    if headings:
        handles.append(Line2D([], [], color="#0b2a80", lw=0, marker=">", ms=7, label="heading"))
    handles += list(extra)
    fig.legend(handles=handles, loc="outside lower center", ncols=min(len(handles), 5), fontsize=8,
               frameon=False)
    for ax in np.atleast_1d(axes):
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")


def plot_height(ax, result) -> None:
    """3-D runs: the robot's and the governor's height z against time."""
    ax.plot(result.times, result.positions[:, 2], color=BLUE, lw=1.4, label="robot z")
    ax.plot(result.times, result.governor[:, 2], color=GREEN, lw=1.2, ls="--", label="governor z")
    if result.travel_time is not None:
        ax.axvline(result.travel_time, color="0.5", ls=":", lw=1, label="arrival")
    ax.set_ylabel("z [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")


def plot_series(ax, result, quantity) -> None:
    """A robot's own quantity (navigation.result.Series) against time, its limits dashed."""
    values = np.asarray(quantity.values)
    for k in range(values.shape[1]):
        ax.plot(result.times, values[:, k], lw=1.1, label=quantity.names[k] if quantity.names else None)
    for limit in quantity.limits:
        ax.axhline(limit, color=RED, ls="--", lw=1)
    ax.set_ylabel(quantity.label)
    ax.grid(alpha=0.3)
    if quantity.names:
        ax.legend(fontsize=7, loc="best", ncols=len(quantity.names))
    ax.set_xlabel("time [s]" + ("  (red dashed: the limits kept)" if quantity.limits else ""))


def plot_run(result, scenario, out):
    """One run: the scene and trajectories with a legend, plus the time plots (and the
    height for 3-D runs), written to ``out``. Returns the Figure."""
    own = list(getattr(result, "series", None) or [])  # the robot's own quantities (a quadrotor's rotors)
    rows = (4 if scenario.dim == 3 else 3) + len(own)
    fig = Figure(figsize=(12, 6.6 + 1.5 * (rows - 3)), layout="constrained")
    grid = fig.add_gridspec(rows, 2, width_ratios=[1.25, 1.0])
    ax = fig.add_subplot(grid[:, 0])
    known = getattr(result, "known_map", None)
    plot_scene(ax, scenario, field=scenario.dim == 2 and known is None)
    extra = []
    if known is not None:  # a sensed run: what it knew at the end

        extra = plot_known_map(ax, known, result.planned_path)
    plot_trajectory(ax, result)
    scene_legend(fig, ax, field=scenario.dim == 2 and known is None,
                 headings=getattr(result, "headings", None) is not None, extra=extra)
    ax.set_title(_title(result) + ("  (x-y view; height at the right)" if scenario.dim == 3 else ""))
    series = [fig.add_subplot(grid[i, 1]) for i in range(rows)]
    if scenario.dim == 3:
        plot_height(series[0], result)
        series = series[1:]
    plot_time_series(series[:3], result)
    for ax, quantity in zip(series[3:], own, strict=True):
        plot_series(ax, result, quantity)
    if own:
        series[2].set_xlabel("")
    series[0].legend(handles=[series[0].lines[0]] + ([series[0].lines[-1]] if result.travel_time is not None else []),
                     labels=["robot speed"] + (["arrival"] if result.travel_time is not None else []),
                     fontsize=7, loc="best")
    fig.savefig(out, dpi=110)
    return fig


def plot_planned_path(scenario, out) -> None:
    """The world, the inflated obstacles and a scenario's (planned) path, written to ``out``."""
    fig = Figure(figsize=(7, 7.4), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    plot_scene(ax, scenario, field=False)
    path = scenario.path
    ax.plot(path[:, 0], path[:, 1], "o", color=RED, ms=3, zorder=5)
    ax.plot(*path[0, :2], "s", color=GREEN, ms=8, zorder=6)
    scene_legend(fig, ax, trajectory=False, field=False, waypoints=True)
    plan = getattr(scenario, "plan", None)
    title = f"{scenario.name or 'scenario'}: path of {len(path)} waypoints"
    if plan is not None:
        title += f", {plan.length:.2f} m ({plan.method})"
    ax.set_title(title + ("  (x-y view)" if scenario.dim == 3 else ""))
    fig.savefig(out, dpi=110)


def _prediction_demo(out) -> None:
    fig = Figure(figsize=(11, 5.5), layout="constrained")
    axes = fig.subplots(1, 2)
    y = np.zeros(2)
    for ax, order in zip(axes, (2, 3), strict=False):
        roots = default_roots(order)
        lyapunov = LyapunovEllipsoid.from_roots(roots, 2)
        vandermonde = VandermondeSimplex(roots, 2)
        K = companion_matrix(phd_gains(roots))
        times = np.linspace(0, 15, 600)
        flows = [expm(K * t) for t in times]
        rng = np.random.default_rng(order)
        for angle in np.linspace(0.3, 2 * np.pi + 0.3, 6, endpoint=False):
            x0 = 1.0 * np.array([np.cos(angle), np.sin(angle)])
            direction = np.array([np.cos(angle + 2.2), np.sin(angle + 2.2)])
            state = np.vstack([x0] + [0.8 * direction * (0.7 ** i) + 0.2 * rng.normal(size=2)
                                      for i in range(order - 1)])
            radius = lyapunov.radius(state.ravel(), y)
            ax.add_patch(Circle(y, radius, fill=False, edgecolor=YELLOW, lw=1.5, zorder=1))
            vertices = vandermonde.vertices(state.ravel(), y)
            hull = vertices[ConvexHull(vertices).vertices]
            ax.add_patch(Polygon(hull, closed=True, facecolor=ORANGE, alpha=0.25, edgecolor=ORANGE, lw=1.3, zorder=2))
            trajectory = np.array([flow[0] @ state for flow in flows])
            ax.plot(trajectory[:, 0], trajectory[:, 1], color=BLUE, lw=1.2, zorder=3)
            ax.plot(*x0, "o", color=BLUE, ms=4, zorder=4)
        ax.plot(0, 0, "o", color=GREEN, ms=7, zorder=5)
        ax.set_aspect("equal")
        ax.set_title(f"order {order}: Lyapunov (yellow) vs Vandermonde (orange)")

        ax.legend(handles=[Patch(facecolor="none", edgecolor=YELLOW, label="Lyapunov ball"),
                           Patch(facecolor=ORANGE, alpha=0.4, label="Vandermonde simplex"),
                           Line2D([], [], color=BLUE, label="trajectory from x(0)"),
                           Line2D([], [], color=GREEN, marker="o", lw=0, label="goal y")],
                  loc="upper left", fontsize=7)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        lim = 1.1 * max(max(p.radius for p in ax.patches if isinstance(p, Circle)), 1.2)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
    fig.savefig(out, dpi=110)


def _runs_figure(scenario_name, cases, out, columns) -> None:
    scenario = scenarios.get_scenario(scenario_name)
    rows = int(np.ceil(len(cases) / columns))
    fig = Figure(figsize=(5.2 * columns, 5.2 * rows + 0.6), layout="constrained")
    axes = fig.subplots(rows, columns, squeeze=False)
    for ax, (label, order, prediction) in zip(axes.ravel(), cases, strict=False):
        result = simulate(scenario, order, prediction)  # order None: the scenario's own robot
        robot = result.robot if result.order is None else f"n={result.order}"
        plot_scene(ax, scenario)
        plot_trajectory(ax, result)
        ax.set_title(f"({label}) {prediction.replace('_', ' ').capitalize()} {robot}: "
                     f"{result.travel_time:.1f} s" if result.reached else f"({label}) not reached")
    scene_legend(fig, axes.ravel()[:len(cases)], field=scenario.dim == 2,
                 headings=result.headings is not None)
    for ax in axes.ravel()[len(cases):]:
        ax.axis("off")
    fig.savefig(out, dpi=100)


def make_figure(name: str, out) -> None:
    """Re-makes a figure: the paper's ``prediction-demo``, ``corridor``, ``cluttered``, or the
    unicycle's ``office`` (ball vs truncated ice-cream)."""
    if name == "prediction-demo":
        _prediction_demo(out)
    elif name == "corridor":
        _runs_figure("corridor", [("a", 2, "lyapunov"), ("b", 3, "lyapunov"), ("c", 2, "vandermonde"),
                                  ("d", 3, "vandermonde"), ("e", 4, "vandermonde")], out, columns=3)
    elif name == "office":
        _runs_figure("office", [("a", None, "ball"), ("b", None, "truncated_icecream")], out, columns=2)
    elif name == "cluttered":
        _runs_figure("cluttered", [("a", 2, "lyapunov"), ("b", 2, "vandermonde"), ("c", 3, "vandermonde")],
                     out, columns=3)
    else:
        raise InputError(f"figure must be one of {FIGURES}, got {name!r}")
