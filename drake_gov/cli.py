"""The ``drake-gov`` command: run scenarios, print tables, draw figures.

    drake-gov list
    drake-gov run SCENARIO [--order 3] [--prediction vandermonde] [--json F] [--save F.npz]
                  [--plot F.png] [--html F.html] [--meshcat [--wait]]
    drake-gov scenario show NAME
    drake-gov plan FILE.yaml [--method visibility|gcs] [--margin M] [--out F.yaml] [--plot F.png]
    drake-gov table [--scenarios corridor cluttered] [--orders 2 3 4] [--json F]
    drake-gov figure NAME [--out F.png]

SCENARIO is a built-in name (``drake-gov list``) or a scenario file (.yaml).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

# Kept here (not imported from the library) so that --help and argument errors
# answer before Drake is imported.
SCENARIO_NAMES = ("corridor", "cluttered", "forest3d", "office")
CHAIN_PREDICTIONS = ("lyapunov", "vandermonde")
UNICYCLE_PREDICTIONS = ("ball", "bounded_cone", "icecream", "truncated_icecream", "headway_circular",
                        "headway_triangular")
PREDICTION_NAMES = CHAIN_PREDICTIONS + UNICYCLE_PREDICTIONS
ROBOT_NAMES = ("integrator_chain", "unicycle")
FIGURE_NAMES = ("prediction-demo", "corridor", "cluttered", "office")
SCENARIO_DESCRIPTIONS = {
    "corridor": "2-D circular corridor (radii 4 to 6, three quarters of a turn), the paper's first scenario",
    "cluttered": "2-D room [0,10]^2 with seven convex polygons, the paper's second scenario",
    "forest3d": "3-D room 10 x 10 x 5 with pillars and floating boxes, corner to corner",
    "office": "2-D office [0,10]^2 with eleven walls for a differential-drive robot (radius 0.35)",
}


class CliError(Exception):
    """A user-facing error: printed without a traceback."""


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number > 0, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _non_negative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def _order(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def check_writable(path: str | None, option: str, suffixes: tuple[str, ...] | None = None) -> None:
    """Fails before any simulation when an output file cannot be written."""
    if path is None:
        return
    if suffixes is not None and not path.lower().endswith(suffixes):
        raise CliError(f"{option} {path}: expected a file name ending in {' or '.join(suffixes)}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise CliError(f"{option} {path}: folder {folder} does not exist")
    if os.path.isdir(path):
        raise CliError(f"{option} {path}: is a folder, expected a file")
    if (os.path.exists(path) and not os.access(path, os.W_OK)) or not os.access(folder, os.W_OK):
        raise CliError(f"{option} {path}: not writable")


#: Exit codes of ``drake-gov run`` and ``table``: reached, not reached, user
#: error (argparse's too), collision (a safety failure, never hidden behind "not reached").
EXIT_NOT_REACHED, EXIT_USER_ERROR, EXIT_COLLISION, EXIT_SIMULATION_FAILED = 1, 2, 3, 4


def _exit_code(results) -> int:
    if any(r.collision for r in results):
        return EXIT_COLLISION
    return 0 if all(r.reached for r in results) else EXIT_NOT_REACHED


def _format_summary(result, label: str) -> str:
    s = result.summary()
    travel = f"travel time {s['travel_time']:.2f} s" if s["reached"] else \
        f"did NOT reach the goal within {s['sim_time']:.1f} s"
    if result.collision:
        where = ", ".join(f"{v:.3f}" for v in s["collision_position"]) if s["collision_position"] else "?"
        when = f"{s['collision_time']:.2f}" if s["collision_time"] is not None else "?"
        travel = f"COLLISION at t = {when} s at [{where}]; " + travel
    return (f"{label}: {travel}, min clearance {s['min_clearance']:.3f} m, "
            f"max speed {s['max_speed']:.3f} m/s, wall time {s['wall_time_s']:.2f} s, "
            f"real-time factor {s['realtime_factor']:.0f}x")


def _cmd_list(args) -> int:
    for name in SCENARIO_NAMES:
        print(f"{name:10s} {SCENARIO_DESCRIPTIONS[name]}")
    print("\nAny scenario file runs too: drake-gov run FILE.yaml "
          "(start from drake-gov scenario show NAME > FILE.yaml)")
    return 0


def _cmd_scenario_show(args) -> int:
    from drake_gov.scenarios import scenario_text

    sys.stdout.write(scenario_text(args.name))
    return 0


def _robot_config(scenario, kind, order, prediction):
    """A robot configuration when --robot asks for a kind other than the scenario's, else None."""
    from drake_gov import config
    from drake_gov.robots.unicycle_predictions import controller_of

    if kind is None:
        return None
    wanted = config.Unicycle if kind == "unicycle" else config.IntegratorChain
    base = scenario.robot if isinstance(scenario.robot, wanted) else wanted()
    if kind == "unicycle":
        if order is not None:
            raise CliError("--order applies to --robot integrator_chain, not to the unicycle")
        if prediction is not None:
            if prediction not in UNICYCLE_PREDICTIONS:
                raise CliError(f"--prediction {prediction} is not a unicycle prediction; "
                               f"choose one of {', '.join(UNICYCLE_PREDICTIONS)}")
            controller = controller_of(prediction)
            base = dataclasses.replace(base, prediction=prediction, controller=controller)
        return base
    if prediction is not None and prediction not in CHAIN_PREDICTIONS:
        raise CliError(f"--prediction {prediction} is a unicycle prediction; for the integrator chain "
                       f"choose one of {', '.join(CHAIN_PREDICTIONS)}")
    changes = {k: v for k, v in (("order", order), ("prediction", prediction)) if v is not None}
    if "order" in changes:
        changes["roots"] = None
    return dataclasses.replace(base, **changes)


def _plan_line(plan) -> str:
    bound = f", lower bound {plan.lower_bound:.3f} m" if plan.lower_bound is not None else ""
    return (f"planned a path first ({plan.method}): {len(plan.waypoints)} waypoints, length "
            f"{plan.length:.3f} m{bound}, clearance {plan.clearance:.3f} m, in {plan.planning_time_s:.2f} s")


def _cmd_plan(args) -> int:
    check_writable(args.out, "--out", (".yaml", ".yml"))
    check_writable(args.plot, "--plot", (".png", ".pdf", ".svg"))
    import dataclasses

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


def _scenario_argument(text: str) -> str:
    """A built-in name or a path to a scenario file (checked when loaded)."""
    if text in SCENARIO_NAMES or text.lower().endswith((".yaml", ".yml")) or os.path.exists(text):
        return text
    raise argparse.ArgumentTypeError(
        f"expected a built-in scenario ({', '.join(SCENARIO_NAMES)}) or a .yaml scenario file, got {text!r}")


def _label(result) -> str:
    robot = f"n={result.order}" if result.order is not None else result.robot
    return f"{result.scenario or 'scenario'} {robot} {result.prediction}"


def _cmd_run(args) -> int:
    check_writable(args.json, "--json")
    check_writable(args.save, "--save", (".npz",))
    check_writable(args.html, "--html", (".html", ".htm"))
    check_writable(args.plot, "--plot", (".png", ".pdf", ".svg"))
    from drake_gov import scenarios, simulate

    scenario = scenarios.get_scenario(args.scenario)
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
            meshcat = Meshcat(MeshcatParams(host=host))
            print(f"meshcat: {meshcat.web_url()}", flush=True)
        else:  # --html alone: a file was asked for, not a server; Drake logs its URL at INFO
            import logging

            drake_log = logging.getLogger("drake")
            level = drake_log.level
            drake_log.setLevel(logging.WARNING)
            try:
                meshcat = Meshcat(MeshcatParams(host=host, port=0))
            finally:
                drake_log.setLevel(level)
    robot = _robot_config(scenario, args.robot, args.order, args.prediction)
    options = dict(t_final=args.t_final, meshcat=meshcat, governor_gain=args.governor_gain,
                   governor_period=args.governor_period)
    if robot is None:
        result = simulate(scenario, args.order, args.prediction, **options)
    else:
        result = simulate(scenario, robot=robot, **options)
    print(_format_summary(result, _label(result)))
    if args.json:
        summary = result.summary()
        summary.update(scenario=result.scenario, robot=result.robot, order=result.order,
                       prediction=result.prediction)
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
    if args.save:
        result.save(args.save)
    if args.html:
        from drake_gov.visualization.playback import playback_html

        with open(args.html, "w") as f:
            f.write(playback_html(meshcat, result, has_heading=result.headings is not None))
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
    return _exit_code([result])


class Progress:
    """A one-line progress bar on a terminal (stderr); silent otherwise."""

    def __init__(self, total: int, stream=None):
        self.total, self.done, self.failed, self.start = total, 0, 0, time.perf_counter()
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = hasattr(self.stream, "isatty") and self.stream.isatty()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        remaining = elapsed / self.done * (self.total - self.done) if self.done else float("nan")
        failed = f", {self.failed} failed" if self.failed else ""
        width = 30
        filled = int(width * self.done / self.total) if self.total else width
        eta = f"{remaining:.0f}s" if remaining == remaining else "?"
        return (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} runs{failed}, "
                f"{elapsed:.0f}s elapsed, ~{eta} remaining")

    def step(self) -> None:
        self.done += 1
        if self.enabled:
            end = "\n" if self.done == self.total else ""
            self.stream.write("\r" + self.line() + end)
            self.stream.flush()


def _cmd_table(args) -> int:
    check_writable(args.json, "--json")
    from drake_gov import config, scenarios, simulate

    if args.robot == "unicycle":
        names = args.scenarios or ["office", "cluttered"]
        cases = [(s, None, p) for s in names for p in UNICYCLE_PREDICTIONS]
    else:
        names = args.scenarios or ["corridor", "cluttered"]
        cases = [(s, n, p) for s in names for n in args.orders for p in CHAIN_PREDICTIONS]
    progress = Progress(len(cases))
    rows, start = [], time.perf_counter()
    worlds = {}
    for name, order, prediction in cases:
        if name not in worlds:
            worlds[name] = scenarios.get_scenario(name)
        if order is None:
            robot = _robot_config(worlds[name], "unicycle", None, prediction)
        else:
            robot = config.IntegratorChain(order=order, prediction=prediction)
        result = simulate(worlds[name], robot=robot, t_final=args.t_final)
        summary = result.summary()
        summary.update(scenario=name, robot=result.robot, order=order, prediction=prediction)
        rows.append(summary)
        progress.step()
    total = time.perf_counter() - start
    first = "order" if args.robot != "unicycle" else "robot"
    print(f"| scenario | {first} | prediction | travel time (s) | max speed (m/s) | "
          "min clearance (m) | wall time (s) | real-time factor |")
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        travel = f"{r['travel_time']:.2f}" if r["reached"] else "not reached"
        print(f"| {r['scenario']} | {r['order'] if r['order'] is not None else r['robot']} | {r['prediction']} | "
              f"{travel} | {r['max_speed']:.3f} | {r['min_clearance']:.3f} | {r['wall_time_s']:.2f} | "
              f"{r['realtime_factor']:.0f}x |")
    print(f"\n{len(rows)} runs in {total:.1f} s wall time ({os.cpu_count()} cores)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"runs": rows, "total_wall_time_s": total}, f, indent=2)
    if any(r["collision"] for r in rows):
        return EXIT_COLLISION
    return 0 if all(r["reached"] for r in rows) else EXIT_NOT_REACHED


def _campaign_command(name: str, args) -> int:
    from drake_gov import cli_campaign

    return getattr(cli_campaign, name)(args)


def _cmd_figure(args) -> int:
    out = args.out or f"{args.name}.png"
    check_writable(out, "--out", (".png", ".pdf", ".svg"))
    from drake_gov.visualization import plots

    plots.make_figure(args.name, out)
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-gov", description="Safe navigation of high-order robots with a reference governor.")
    sub = parser.add_subparsers(dest="command", required=True)

    sub.add_parser("list", help="list the built-in scenarios").set_defaults(func=_cmd_list)

    run = sub.add_parser("run", help="run one scenario (a built-in name or a .yaml file)")
    run.add_argument("scenario", type=_scenario_argument,
                     help=f"a built-in scenario ({', '.join(SCENARIO_NAMES)}) or a scenario file")
    run.add_argument("--robot", choices=ROBOT_NAMES, help="the robot kind (default: the scenario's robot)")
    run.add_argument("--order", type=_order,
                     help="integrator-chain order n >= 1 (default: the scenario's robot)")
    run.add_argument("--prediction", choices=PREDICTION_NAMES,
                     help="motion range prediction (default: the scenario's robot)")
    run.add_argument("--t-final", type=_positive_float, help="simulated seconds at most "
                     "(default: the scenario's, 300 s unless it says otherwise)")
    run.add_argument("--governor-gain", type=_positive_float,
                     help="governor gain k_g [1/s] (default: the scenario's, 4 unless it says otherwise)")
    run.add_argument("--governor-period", type=_positive_float,
                     help="run a sampled-data governor with this period [s] (e.g. 0.05 for 20 Hz; "
                     "default: the scenario's governor, else the continuous-time one)")
    run.add_argument("--json", help="write the summary as JSON to this file")
    run.add_argument("--save", help="write the whole run to this .npz file")
    run.add_argument("--plot", help="write a paper-style figure (.png, .pdf or .svg)")
    run.add_argument("--html", help="record the run in meshcat and write a self-contained playback file")
    run.add_argument("--meshcat", action="store_true", help="serve the run live in meshcat")
    run.add_argument("--wait", action="store_true", help="with --meshcat: keep serving until Ctrl-C")
    run.add_argument("--host", help="with --meshcat: listen on this address (default localhost only; "
                     "0.0.0.0 opens it to the network, with a warning)")
    run.set_defaults(func=_cmd_run)

    scenario = sub.add_parser("scenario", help="show a built-in scenario as a YAML file")
    scenario_sub = scenario.add_subparsers(dest="scenario_command", required=True)
    show = scenario_sub.add_parser("show", help="print a built-in scenario's YAML file")
    show.add_argument("name", choices=SCENARIO_NAMES)
    show.set_defaults(func=_cmd_scenario_show)

    plan = sub.add_parser("plan", help="plan the path of a scenario file that gives a start and a goal")
    plan.add_argument("file", help="a scenario file (.yaml) with start and goal")
    plan.add_argument("--method", choices=("visibility", "gcs"), help="default: the file's planner, else visibility")
    plan.add_argument("--margin", type=_non_negative_float, help="clearance beyond the robot radius [m] "
                      "(default: the file's, else 0.05)")
    plan.add_argument("--out", help="write the scenario with the planned path to this .yaml file")
    plan.add_argument("--plot", help="draw the world and the planned path (.png, .pdf or .svg)")
    plan.set_defaults(func=_cmd_plan)

    table = sub.add_parser("table", help="run scenarios x orders x predictions, print a Markdown table")
    table.add_argument("--scenarios", nargs="+", choices=SCENARIO_NAMES,
                       help="default: corridor cluttered (office cluttered with --robot unicycle)")
    table.add_argument("--robot", choices=ROBOT_NAMES, default="integrator_chain",
                       help="integrator_chain: orders x lyapunov, vandermonde; unicycle: every unicycle prediction")
    table.add_argument("--orders", nargs="+", type=_order, default=[2, 3, 4])
    table.add_argument("--t-final", type=_positive_float, default=300.0)
    table.add_argument("--json", help="write every run's summary as JSON to this file")
    table.set_defaults(func=_cmd_table)

    campaign = sub.add_parser("campaign", help="run a campaign file on Dask (needs the campaign extra)")
    campaign.add_argument("file", help="a campaign file (.yaml)")
    campaign.add_argument("--workers", type=_order, help="local worker processes (default: one per core)")
    campaign.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    campaign.add_argument("--out", help="write the rows to this .parquet file as they arrive")
    campaign.add_argument("--resume", action="store_true", help="skip the runs already in --out")
    campaign.set_defaults(func=lambda args: _campaign_command("cmd_campaign", args))

    report = sub.add_parser("report", help="statistics and figures of a campaign's results")
    report.add_argument("results", help="a campaign's .parquet file")
    report.add_argument("--out", help="folder for report.md and the figures")
    report.set_defaults(func=lambda args: _campaign_command("cmd_report", args))

    figure = sub.add_parser("figure", help="re-make one of the paper's figures")
    figure.add_argument("name", choices=FIGURE_NAMES)
    figure.add_argument("--out", help="output image (.png, .pdf or .svg); default NAME.png")
    figure.set_defaults(func=_cmd_figure)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "wait", False) and not getattr(args, "meshcat", False):
        parser.error("--wait needs --meshcat")
    if getattr(args, "host", None) and not getattr(args, "meshcat", False):
        parser.error("--host needs --meshcat")
    if getattr(args, "resume", False) and not getattr(args, "out", None):
        parser.error("--resume needs --out")
    # Imported once the arguments are parsed: --help and argument errors answer before Drake loads.
    from drake_gov.navigation.simulate import SimulationError

    try:
        return args.func(args)
    except (CliError, ValueError) as error:
        print(f"drake-gov: error: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    except SimulationError as error:
        print(f"drake-gov: the run failed: {error}", file=sys.stderr)
        return EXIT_SIMULATION_FAILED
    except KeyboardInterrupt:
        print("drake-gov: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
