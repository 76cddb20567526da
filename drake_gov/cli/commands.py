"""The run, table, plan, figure, list and scenario commands.

Each command imports the library where it runs: ``list`` and ``scenario show`` answer
without loading Drake, and a bad output path is refused before anything heavy loads.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import sys
import time

import yaml

from drake_gov import scenarios
from drake_gov._log import counted
from drake_gov._validation import InputError
from drake_gov.cli.common import (
    EXIT_COLLISION,
    EXIT_NOT_REACHED,
    SCENARIO_DESCRIPTIONS,
    SCENARIO_NAMES,
    CliError,
    Progress,
    check_writable,
    exit_code,
    format_summary,
)
from drake_gov.names import TEAMS
from drake_gov.robots.registry import configure, robot_kind
from drake_gov.robust import RobustBounds
from drake_gov.scenarios import scenario_text

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

#: A bare map file's robot radius [m] when --robot-radius is not given.
MAP_ROBOT_RADIUS = 0.25


def cmd_list(args) -> int:
    width = max(len(name) for name in SCENARIO_NAMES)
    for name in SCENARIO_NAMES:
        print(f"{name:{width}s}  {SCENARIO_DESCRIPTIONS[name]}")

    print("\nTeams of many robots (drake-gov run NAME):")
    for name, text in TEAMS.items():
        print(f"{name:{width}s}  {text}")
    print("\nAny scenario file runs too: drake-gov run FILE.yaml "
          "(start from drake-gov scenario show NAME > FILE.yaml)")
    from drake_gov.scenarios.sources import world_sources  # no Drake: the registry of world sources

    sources = [s for s in world_sources() if s.parse is not None and s.name not in ("builtin", "file")]
    if sources:
        print("\nWorld sources (drake-gov run NAME:ARG, and in campaign files):")
        width = max(len(s.name) for s in sources)
        for source in sources:
            print(f"{source.name:{width}s}  {source.describe}")
    return 0


def cmd_scenario_show(args) -> int:
    sys.stdout.write(scenario_text(args.name))
    return 0


def cmd_scenario_rasterize(args) -> int:
    check_writable(args.out, "--out", (".yaml", ".yml"))
    from drake_gov.geometry.maps import rasterize

    grid = rasterize(scenarios.get_scenario(args.file).world, args.resolution, args.out)
    rows, cols = grid.shape
    print(f"wrote {args.out} and its image: {cols} x {rows} cells of {args.resolution:g} m, "
          f"{grid.occupied.mean():.1%} occupied")
    return 0


def _robot_config(scenario, kind, order, prediction):
    """The robot configuration a run uses: the scenario's with the overrides, of
    ``kind`` when --robot gives one (the registry's one rule otherwise)."""

    try:
        return configure(scenario.robot, kind=kind, order=order, prediction=prediction)
    except ValueError as error:
        option = "--robot" if kind is not None else "--prediction/--order"
        raise CliError(f"{option}: {error}") from None


def _is_map_file(path: str) -> bool:
    """A ROS map_server YAML (its image entry), rather than a scenario file."""
    if not os.path.isfile(path):
        return False
    try:
        with open(path, encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except (OSError, yaml.YAMLError):
        return False
    return isinstance(data, dict) and "image" in data and "resolution" in data


def _map_scenario(args):
    """The Scenario of a bare map file: its cells, a path planned from --start to --goal."""
    from drake_gov import Scenario, plan_path
    from drake_gov.geometry.maps import load_map, map_world

    if args.start is None or args.goal is None:
        raise CliError(f"{args.scenario}: a map file needs --start X Y and --goal X Y")
    world = map_world(load_map(args.scenario), MAP_ROBOT_RADIUS if args.robot_radius is None else args.robot_radius)
    plan = plan_path(world, args.start, args.goal, details=True)
    return Scenario(world, plan.waypoints, os.path.splitext(os.path.basename(args.scenario))[0], plan=plan)


def _robust(scenario, args):
    """The scenario's robust bounds with the options given (None: the scenario's, unchanged)."""
    given = {k: v for k, v in (("disturbance", args.disturbance), ("state_error", args.state_error),
                               ("simulate", args.robust_simulate), ("latency", args.latency),
                               ("range_noise", args.range_noise), ("pose_error", args.pose_error),
                               ("slip", args.slip)) if v is not None}
    if not given:
        return None

    return dataclasses.replace(scenario.config.robust or RobustBounds(), **given)


def _plan_line(plan) -> str:
    bound = f", lower bound {plan.lower_bound:.3f} m" if plan.lower_bound is not None else ""
    return (f"planned a path first ({plan.method}): {len(plan.waypoints)} waypoints, length "
            f"{plan.length:.3f} m{bound}, clearance {plan.clearance:.3f} m, in {plan.planning_time_s:.2f} s")


def cmd_plan(args) -> int:
    check_writable(args.out, "--out", (".yaml", ".yml"))
    check_writable(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from drake_gov import config

    text = config.read_text(args.file, "scenario")
    cfg = config.load_config(text, args.file)
    if cfg.start is None or cfg.goal is None:
        raise CliError(f"{args.file}: start and goal are needed to plan a path "
                       "(the file gives a path: nothing to plan)")
    planner = cfg.planner if cfg.planner is not None else config.PathPlanner()
    if args.method is not None:
        planner = dataclasses.replace(planner, method=args.method)
    if args.margin is not None:
        planner = dataclasses.replace(planner, margin=args.margin)
    scenario = config.scenario_from_config(dataclasses.replace(cfg, planner=planner), args.file, text)
    print(_plan_line(scenario.plan))
    if args.out:
        planned = dataclasses.replace(cfg, path=[[float(v) for v in p] for p in scenario.path],
                                      start=None, goal=None, planner=None)
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(f"# Planned by drake-gov plan from {args.file} ({planner.method}, margin {planner.margin} m)\n")
            f.write(config.dump_config(planned))
        print(f"wrote {args.out}")
    if args.plot:
        from drake_gov.visualization.plots import plot_planned_path

        plot_planned_path(scenario, args.plot)
        print(f"wrote {args.plot}")
    return 0


def _label(result) -> str:
    robot = result.robot if result.order is None else \
        f"n={result.order}" if result.robot == "integrator_chain" else f"{result.robot} n={result.order}"
    return f"{result.scenario or 'scenario'} {robot} {result.prediction}"


def cmd_run(args) -> int:
    check_writable(args.json, "--json")
    check_writable(args.save, "--save", (".npz",))

    if args.scenario in TEAMS:  # many robots
        from drake_gov.cli.team import run_team

        return run_team(args)
    check_writable(args.html, "--html", (".html", ".htm"))
    check_writable(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from drake_gov import scenarios, simulate

    if _is_map_file(args.scenario):
        scenario = _map_scenario(args)
    elif args.start is not None or args.goal is not None:
        raise CliError("--start and --goal go with a map file (drake-gov run floor.yaml --start X Y --goal X Y); "
                       "a scenario gives its own")
    elif args.robot_radius is not None:
        raise CliError("--robot-radius goes with a map file (drake-gov run floor.yaml --robot-radius R ...); "
                       "a scenario gives its own robot_radius (drake-gov scenario show NAME > mine.yaml, then edit it)")
    else:
        scenario = scenarios.get_scenario(args.scenario)
    from drake_gov.coordination.team import Team

    if isinstance(scenario, Team):  # a file with agents
        from drake_gov.cli.team import run_team

        return run_team(args, scenario)
    if scenario.plan is not None:
        print(_plan_line(scenario.plan), flush=True)
    meshcat = None
    if args.html or args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        # Localhost only unless --host says otherwise; --html alone needs no reachable server.
        host = args.host if args.host else "localhost"
        if args.host and args.host not in ("localhost", "127.0.0.1", "::1"):
            print(f"warning: meshcat listens on {args.host}: other machines on that network can connect",
                  file=sys.stderr, flush=True)
        if args.meshcat:
            from drake_gov.visualization.live_page import FramedMeshcatPage

            meshcat = Meshcat(MeshcatParams(host=host))
            # Drake's page keeps the frustum of the window it opened in; the framed one refits it.
            framed = FramedMeshcatPage(meshcat, scenario, host=host)  # noqa: F841 (serves while drake-gov runs)
            print(f"meshcat: {framed.url()} (framed for any window; Drake's own page: {meshcat.web_url()})",
                  flush=True)
        else:  # --html alone: a file was asked for, not a server; Drake logs its URL at INFO
            drake_log = logging.getLogger("drake")
            level = drake_log.level
            drake_log.setLevel(logging.WARNING)
            try:
                meshcat = Meshcat(MeshcatParams(host=host, port=0))
            finally:
                drake_log.setLevel(level)
    robot = _robot_config(scenario, args.robot, args.order, args.prediction)
    sensor = _sensor(scenario, args)
    try:
        config = scenario.config.replace(robust=_robust(scenario, args))
        result = simulate(scenario, robot, config=config, t_final=args.t_final, meshcat=meshcat,
                          governor_gain=args.governor_gain, governor_period=args.governor_period, sensor=sensor)
    except InputError as error:
        raise _blame_gain(args, error) from None
    print(format_summary(result, _label(result)))
    if result.moving is not None:
        m = result.moving
        print(f"moving obstacles: {m['collisions']} collisions, {m['struck_at_rest']} struck at rest (the robot "
              f"stopped), {m['holds']} holds, min clearance to them {m['min_clearance_moving']:.3f} m")
    if result.robust is not None:
        r = result.robust
        slip = f", the slip {r['slip_ratio']:.2f}x" if r.get("slip_ratio") else ""
        print(f"robust: margin {r['robust_margin_m']:.3f} m; the simulated disturbance reached "
              f"{r['disturbance_ratio']:.2f}x its bound, the state error {r['state_error_ratio']:.2f}x{slip}; "
              f"{r['holds']} holds")
    known_time = None
    if sensor is not None:
        looks = result.sensing["looks"]
        print(f"sensed: {result.sensing['replans']} replans, {result.sensing['explored_area']:.1f} m^2 explored"
              + (f", looked around {looks} times on the way" if looks else "")
              + (f"; {result.sensing['stop_reason']}" if result.sensing.get("stop_reason") else ""))
        if args.compare_known:
            known = simulate(scenario, robot, t_final=args.t_final, governor_gain=args.governor_gain, sensor=False)
            known_time = known.travel_time
            print(f"known map: travel time {'-' if known_time is None else f'{known_time:.2f} s'}")
    if args.json:
        summary = result.summary()
        summary.update(scenario=result.scenario, robot=result.robot, order=result.order,
                       prediction=result.prediction)
        if args.compare_known and sensor is not None:
            summary["known_map_travel_time"] = known_time
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
        print(f"wrote {args.json}")
    if args.save:
        result.save(args.save)
        print(f"wrote {args.save}")
    if args.html:
        from drake_gov.visualization.playback import playback_html

        with open(args.html, "w") as f:
            # A drone is small in its world: its playback's camera follows it unless --no-follow.
            follow = args.follow if args.follow is not None else result.robot == "quadrotor"
            f.write(playback_html(meshcat, result, has_heading=result.headings is not None, scenario=scenario,
                                  follow=follow))
        print(f"wrote {args.html} (open it in a browser to play the run back)")
    if args.plot:
        from drake_gov.visualization.plots import plot_run

        plot_run(result, scenario, args.plot)
        print(f"wrote {args.plot}")
    if args.meshcat and not args.wait:
        print("meshcat stops serving when drake-gov exits; add --wait to keep it open")
    if args.meshcat and args.wait:
        print("serving meshcat until Ctrl-C", flush=True)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return exit_code([result])


def _blame_gain(args, error: Exception) -> Exception:
    """A run's gain error naming where the gain came from: --governor-gain, or the file's line."""
    text = str(error)
    if not text.startswith("governor_gain "):
        return error
    reason = text.split(": ", 1)[1]
    if args.governor_gain is not None:
        return CliError(f"--governor-gain {args.governor_gain:g}: {reason}")
    if args.scenario.lower().endswith((".yaml", ".yml")) and os.path.exists(args.scenario):
        from drake_gov import yaml_files

        with open(args.scenario, encoding="utf-8") as f:
            line = yaml_files.entry_lines(f.read()).get("governor_gain", "")
        return CliError(f"{args.scenario}: governor_gain{line}: {text.split(' ', 1)[1]}")
    return error


def _sensor(scenario, args):
    """The run's SensorParams: the scenario's, changed or given by --sensor-range, --fov, --no-memory."""
    from drake_gov.sensing.params import SensorParams

    base = scenario.sensor
    if base is None and args.sensor_range is None:
        if args.fov is not None or args.no_memory or args.compare_known:
            raise CliError("--fov, --no-memory and --compare-known need a sensor: give --sensor-range R "
                           "(or a scenario with sensor:)")
        return None
    params = SensorParams(**vars(base)) if base is not None else SensorParams()
    if args.sensor_range is not None:
        params.range = args.sensor_range
    if args.fov is not None:
        params.fov = args.fov
    if args.no_memory:
        params.memory = False
    return params.check()


def cmd_table(args) -> int:
    check_writable(args.json, "--json")
    from drake_gov import scenarios, simulate

    kind = robot_kind(args.robot)
    names = args.scenarios or list(kind.table_scenarios)
    orders = args.orders if "order" in kind.takes else [None]
    cases = [(s, n, p) for s in names for n in orders for p in kind.predictions]
    progress = Progress(len(cases))
    rows, start = [], time.perf_counter()
    worlds = {}
    for name, order, prediction in cases:
        if name not in worlds:
            worlds[name] = scenarios.get_scenario(name)
        base = worlds[name].robot if isinstance(worlds[name].robot, kind.schema) else kind.schema()
        robot = kind.configure(base, {"order": order, "prediction": prediction})
        result = simulate(worlds[name], robot, t_final=args.t_final)
        summary = result.summary()
        summary.update(scenario=name, robot=result.robot, order=order, prediction=prediction)
        rows.append(summary)
        progress.step()
    total = time.perf_counter() - start
    first = "order" if "order" in kind.takes else "robot"
    print(f"| scenario | {first} | prediction | travel time (s) | max speed (m/s) | "
          "min clearance (m) | wall time (s) | real-time factor |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        travel = f"{r['travel_time']:.2f}" if r["reached"] else "not reached"
        print(f"| {r['scenario']} | {r['order'] if r['order'] is not None else r['robot']} | {r['prediction']} | "
              f"{travel} | {r['max_speed']:.3f} | {r['min_clearance']:.3f} | {r['wall_time_s']:.2f} | "
              f"{r['realtime_factor']:.0f}x |")
    print(f"\n{counted(len(rows), 'run')} in {total:.1f} s wall time ({os.cpu_count()} cores)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"runs": rows, "total_wall_time_s": total}, f, indent=2)
        print(f"wrote {args.json}")
    if any(r["collision"] for r in rows):
        return EXIT_COLLISION
    return 0 if all(r["reached"] for r in rows) else EXIT_NOT_REACHED


def cmd_figure(args) -> int:
    out = args.out or f"{args.name}.png"
    check_writable(out, "--out", (".png", ".pdf", ".svg"))
    from drake_gov.visualization import plots

    plots.make_figure(args.name, out)
    print(f"wrote {out}")
    return 0


