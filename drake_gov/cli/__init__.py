"""The ``drake-gov`` command: run scenarios, print tables, draw figures, run campaigns.

    drake-gov list
    drake-gov run SCENARIO [--order 3] [--prediction vandermonde] [--governor-gain K]
                  [--governor-period T] [--sensor-range R [--fov DEG] [--no-memory]
                  [--compare-known]] [--json F] [--save F.npz] [--plot F.png]
                  [--html F.html] [--meshcat [--wait]]
    drake-gov scenario show NAME
    drake-gov plan FILE.yaml [--method visibility|gcs] [--margin M] [--out F.yaml] [--plot F.png]
    drake-gov table [--scenarios corridor cluttered] [--orders 2 3 4] [--json F]
    drake-gov campaign FILE.yaml [--workers N] [--out F.parquet [--resume]]
    drake-gov report F.parquet [--out FOLDER]
    drake-gov benchmark barn --worlds DIR_OR_A:B [--robot unicycle | --honest] [--workers N] [--out F.parquet]
    drake-gov benchmark dynabarn [--worlds FILE] [--model known speed] [--robot unicycle] [--workers N]
                  [--out F.parquet]
    drake-gov benchmark crowdnav [--cases 500] [--humans 5] [--layout circle] [--model speed known]
                  [--robot unicycle] [--report F.md]
    drake-gov benchmark swaps [--counts 2 4 8 16] [--cases 20] [--robots chain2 unicycle]
                  [--methods governor orca] [--workers N] [--out F.parquet] [--report F.md]
    drake-gov compare SCENARIO_OR_CAMPAIGN [--methods governor,cbf_qp,constant_speed] [--orders 2 3 4]
                  [--cbf-speed V] [--json F] [--figure F.png] [--workers N] [--out F.parquet]
    drake-gov figure NAME [--out F.png]

SCENARIO is a built-in name (``drake-gov list``) or a scenario file (.yaml).
Modules: ``common`` (shared, no Drake), ``commands``, ``campaign`` (the
campaign extra), loaded only when their command runs.
"""

from __future__ import annotations

import argparse
import sys
from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

from drake_gov._validation import InputError
from drake_gov.cli.common import (
    EXIT_COLLISION,
    EXIT_NOT_REACHED,
    EXIT_SIMULATION_FAILED,
    EXIT_USER_ERROR,
    FIGURE_NAMES,
    SCENARIO_NAMES,
    CliError,
    Progress,
    non_negative_float,
    order_argument,
    positive_float,
    prediction_names,
    robot_names,
    scenario_argument,
)
from drake_gov.names import COMPARISON_METHODS, MOVING_ROBOTS, NOMINALS, PLANNER_METHODS, STEP_RULES, TEAM_METHODS
from drake_gov.robust.bounds import SIMULATE as ROBUST_SIMULATE

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

__all__ = ["main", "build_parser", "CliError", "Progress", "EXIT_NOT_REACHED", "EXIT_USER_ERROR",
           "EXIT_COLLISION", "EXIT_SIMULATION_FAILED"]


def _command(module: str, name: str):
    """A subcommand's function, imported when it runs (Drake, Dask: seconds to load)."""
    def run(args):
        return getattr(import_module(f"drake_gov.cli.{module}"), name)(args)
    return run


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: "drake-gov run: error: ... (see drake-gov run --help)"
    instead of its usage block (every subcommand's parser is one of these too)."""

    def error(self, message: str):
        self.exit(EXIT_USER_ERROR, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Commands:
    """``add_parser`` of argparse's subparsers with the help text as the command's description too
    (``drake-gov table --help`` then says what it does)."""

    def __init__(self, sub):
        self._sub, self.parsers = sub, {}

    def add_parser(self, name: str, help: str, **options):  # noqa: A002 (argparse's own name)
        self.parsers[name] = self._sub.add_parser(name, help=help, description=options.pop("description", help),
                                                  **options)
        return self.parsers[name]


def _version() -> str:
    try:
        return version("drake-gov")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="drake-gov", description="Safe navigation of high-order robots with a reference governor.")
    parser.add_argument("--version", action="version", version=f"drake-gov {_version()}")
    sub = _Commands(parser.add_subparsers(dest="command", metavar="COMMAND"))
    parser.commands = sub.parsers

    sub.add_parser("list", help="list the built-in scenarios").set_defaults(func=_command("commands", "cmd_list"))

    run = sub.add_parser("run", help="run one scenario (a built-in name or a .yaml file)")
    run.add_argument("scenario", type=scenario_argument,
                     help=f"a built-in scenario ({', '.join(SCENARIO_NAMES)}) or a scenario file")
    run.add_argument("--robot", choices=robot_names(), help="the robot kind (default: the scenario's robot; "
                     "a --prediction or --order picks the kind that takes it)")
    run.add_argument("--order", type=order_argument,
                     help="integrator-chain order n >= 1 (default: the scenario's robot)")
    run.add_argument("--prediction", choices=prediction_names(),
                     help="motion range prediction (default: the scenario's robot)")
    run.add_argument("--t-final", type=positive_float, help="simulated seconds at most "
                     "(default: the scenario's, 300 s unless it says otherwise)")
    run.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"),
                     help="with a ROS map file (YAML + image): where the robot starts [m]")
    run.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="with a map file: the goal [m]")
    run.add_argument("--robot-radius", type=positive_float,
                     help="with a map file: the robot's radius [m] (default 0.25; a scenario gives its own)")
    run.add_argument("--governor-gain", type=positive_float,
                     help="governor gain k_g [1/s] (default: the scenario's, 4 unless it says otherwise)")
    run.add_argument("--governor-period", type=positive_float,
                     help="run a sampled-data governor with this period [s] (e.g. 0.05 for 20 Hz; "
                     "default: the scenario's governor, else the continuous-time one)")
    run.add_argument("--disturbance", type=non_negative_float, metavar="WBAR",
                     help="with a sampled-data governor: certify against an input disturbance of at most WBAR "
                     "[m/s^n] and simulate one (default: the scenario's robust bounds, else 0)")
    run.add_argument("--state-error", type=non_negative_float, metavar="DELTA",
                     help="with a sampled-data governor: certify against a state estimate off by at most DELTA "
                     "and simulate one (default: the scenario's, else 0)")
    run.add_argument("--latency", type=non_negative_float, nargs=2, metavar=("TAU1", "TAU2"),
                     help="with a sampled-data governor: the state reaches it TAU1 s late and its reference the "
                     "controller TAU2 s late (TAU1 + TAU2 at most the period); predicted across and simulated")
    run.add_argument("--slip", type=non_negative_float, metavar="ETA",
                     help="with a sampled-data governor, a unicycle under forward control and the ball prediction: "
                     "its wheels realise speed and turn rate within a factor 1 +- ETA (ETA < 1; no margin needed; "
                     "simulated)")
    run.add_argument("--range-noise", type=non_negative_float, metavar="DELTA_R",
                     help="with a sensor: its ranges off by at most DELTA_R [m] (each scan eroded by it; simulated)")
    run.add_argument("--pose-error", type=non_negative_float, metavar="DELTA_P",
                     help="with a sensor: each scan placed in the map at most DELTA_P [m] off (eroded; simulated)")
    run.add_argument("--robust-simulate", choices=ROBUST_SIMULATE,
                     help="how the disturbance and estimate are simulated (default adversarial: the worst case)")
    run.add_argument("--sensor-range", type=positive_float, help="navigate the world unknown, seeing it "
                     "through a range sensor of this range [m] (default: the scenario's sensor, else none)")
    run.add_argument("--fov", type=positive_float, help="with a sensor: its field of view [deg] (default 360)")
    run.add_argument("--no-memory", action="store_true", help="with a sensor: trust only the last scan")
    run.add_argument("--compare-known", action="store_true",
                     help="with a sensor: also run with the whole world known, report its travel time")
    run.add_argument("--json", help="write the summary as JSON to this file")
    run.add_argument("--save", help="write the whole run to this .npz file")
    run.add_argument("--plot", help="write a paper-style figure (.png, .pdf or .svg)")
    run.add_argument("--html", help="record the run in meshcat and write a self-contained playback file")
    run.add_argument("--follow", action=argparse.BooleanOptionalAction,
                     help="with --html, 3-D: the playback's camera follows the robot (default: on for drones)")
    run.add_argument("--meshcat", action="store_true", help="serve the run live in meshcat")
    run.add_argument("--wait", action="store_true", help="with --meshcat: keep serving until Ctrl-C")
    run.add_argument("--host", help="with --meshcat: listen on this address (default localhost only; "
                     "0.0.0.0 opens it to the network, with a warning)")
    run.set_defaults(func=_command("commands", "cmd_run"))

    scenario = sub.add_parser("scenario", help="show a built-in scenario as a YAML file, or write a world as a map")
    scenario_sub = _Commands(scenario.add_subparsers(dest="scenario_command", required=True, metavar="SUBCOMMAND"))
    show = scenario_sub.add_parser("show", help="print a built-in scenario's YAML file")
    show.add_argument("name", choices=SCENARIO_NAMES)
    show.set_defaults(func=_command("commands", "cmd_scenario_show"))
    raster = scenario_sub.add_parser("rasterize", help="write a scenario's world as a ROS map_server map")
    raster.add_argument("file", type=scenario_argument, help="a built-in scenario or a scenario file (2-D)")
    raster.add_argument("--resolution", type=positive_float, required=True, help="cell size [m]")
    raster.add_argument("--out", required=True, help="the map's .yaml file (the .pgm image is written beside it)")
    raster.set_defaults(func=_command("commands", "cmd_scenario_rasterize"))

    plan = sub.add_parser("plan", help="plan the path of a scenario file that gives a start and a goal")
    plan.add_argument("file", help="a scenario file (.yaml) with start and goal")
    plan.add_argument("--method", choices=PLANNER_METHODS, help="default: the file's planner, else visibility")
    plan.add_argument("--margin", type=non_negative_float, help="clearance beyond the robot radius [m] "
                      "(default: the file's, else 0.05)")
    plan.add_argument("--out", help="write the scenario with the planned path to this .yaml file")
    plan.add_argument("--plot", help="draw the world and the planned path (.png, .pdf or .svg)")
    plan.set_defaults(func=_command("commands", "cmd_plan"))

    table = sub.add_parser("table", help="run scenarios x orders x predictions, print a Markdown table")
    table.add_argument("--scenarios", nargs="+", choices=SCENARIO_NAMES,
                       help="default: corridor cluttered (office cluttered with --robot unicycle)")
    table.add_argument("--robot", choices=robot_names(), default=robot_names()[0],
                       help="the robot kind: every one of its predictions (x --orders where it takes an order)")
    table.add_argument("--orders", nargs="+", type=order_argument, default=[2, 3, 4])
    table.add_argument("--t-final", type=positive_float, default=300.0)
    table.add_argument("--json", help="write every run's summary as JSON to this file")
    table.set_defaults(func=_command("commands", "cmd_table"))

    campaign = sub.add_parser("campaign", help="run a campaign file on Dask (needs the campaign extra)")
    campaign.add_argument("file", help="a campaign file (.yaml)")
    campaign.add_argument("--workers", type=order_argument, help="local worker processes (default: one per core)")
    campaign.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://host:8786)")
    campaign.add_argument("--out", help="write the rows to this .parquet file as they arrive")
    campaign.add_argument("--resume", action="store_true", help="skip the runs already in --out")
    campaign.set_defaults(func=_command("campaign", "cmd_campaign"))

    report = sub.add_parser("report", help="statistics and figures of a campaign's results")
    report.add_argument("results", help="a campaign's .parquet file")
    report.add_argument("--out", help="folder for report.md and the figures")
    report.set_defaults(func=_command("campaign", "cmd_report"))

    benchmark = sub.add_parser("benchmark", help="run a navigation benchmark (needs the campaign extra)")
    benchmark_sub = _Commands(benchmark.add_subparsers(dest="benchmark", required=True, metavar="BENCHMARK"))
    barn = benchmark_sub.add_parser("barn", help="BARN worlds: success, collision and timeout rates, BARN's metric")
    barn.add_argument("--worlds", nargs="+", required=True, metavar="DIR_OR_A:B",
                      help="BARN .world files or folders of them, or A:B for the generated BARN-like "
                      "worlds of seeds A to B-1")
    barn.add_argument("--fill", type=non_negative_float, default=0.25,
                      help="generated worlds: the cellular automaton's initial fill (default 0.25)")
    barn.add_argument("--smoothing", type=int, default=1, help="generated worlds: smoothing passes (default 1)")
    barn.add_argument("--robot", choices=robot_names(),
                      help="the robot kind (default: a Jackal-like unicycle, at most 2 m/s and 3.14 rad/s)")
    barn.add_argument("--order", type=order_argument, help="integrator-chain order (with --robot integrator_chain)")
    barn.add_argument("--prediction", choices=prediction_names(), help="motion range prediction")
    barn.add_argument("--robot-radius", type=positive_float, default=0.25, help="[m] (default 0.25, the Jackal's)")
    barn.add_argument("--governor-gain", type=positive_float,
                      help="k_g [1/s] (default: the gain chosen for the metric, scenarios.barn.GOVERNOR_GAIN)")
    barn.add_argument("--sensor-range", type=positive_float, help="run the worlds unknown, seen by a range "
                      "sensor of this range [m] (BARN's Jackal carries a 270-degree lidar)")
    barn.add_argument("--fov", type=positive_float, default=360.0, help="with --sensor-range: [deg] (default 360)")
    barn.add_argument("--honest", action="store_true",
                      help="the honest robot instead of the ideal Jackal-like one: a double integrator held to 2 m/s "
                           "and 2 m/s^2, certified against a 0.1 m/s^2 adversarial input disturbance and 2 cm of "
                           "localisation error, the sampled-data governor at 20 Hz (scenarios.barn.HONEST_ROBOT)")
    barn.add_argument("--workers", type=order_argument, help="local worker processes (default: one per core)")
    barn.add_argument("--out", help="write the per-world rows to this .parquet file")
    barn.add_argument("--report", help="write the Markdown report to this .md file")
    barn.set_defaults(func=_command("campaign", "cmd_benchmark_barn"))
    dyna = benchmark_sub.add_parser("dynabarn", help="DynaBARN's moving-obstacle worlds: success, collisions, "
                                    "contacts at rest, the corrected metric and BARN's official score")
    dyna.add_argument("--worlds", metavar="FILE", help="a DynaBARN keyframe file (default: the 12 worlds shipped)")
    dyna.add_argument("--world", type=int, nargs="+", metavar="N", help="only these world indices")
    dyna.add_argument("--model", nargs="+", choices=("known", "speed"), default=["known", "speed"],
                      help="what the robot knows of the obstacles: their paths, or their positions and a speed "
                      "bound (default: both)")
    crowd = benchmark_sub.add_parser("crowdnav", help="CrowdNav's circle (or square) crossing among ORCA humans "
                                     "(needs the crowd extra)")
    crowd.add_argument("--cases", type=order_argument, default=500, help="test cases (default 500)")
    crowd.add_argument("--first-case", type=int, default=0, help="the first case's seed (default 0)")
    crowd.add_argument("--humans", type=order_argument, default=5, help="humans (default 5)")
    crowd.add_argument("--layout", choices=("circle", "square"), default="circle", help="crossing layout")
    crowd.add_argument("--model", nargs="+", choices=("speed", "known"), default=["speed"],
                       help="what the robot knows of the humans: their positions and a speed bound, or their "
                       "ORCA paths in advance (default: speed)")
    crowd.add_argument("--methods", nargs="+", choices=("governor", "orca", "orca_governor"), default=["governor"],
                       help="the governor on the path; ORCA alone (the robot an ORCA agent; its model does not "
                       "matter); ORCA proposing the governor's reference (default: governor)")
    swaps = benchmark_sub.add_parser("swaps", help="antipodal swaps of N robots certified together (the "
                                     "coordinated governors, or ORCA driving the references: the crowd extra)")
    swaps.add_argument("--counts", nargs="+", type=order_argument, default=[2, 4, 8, 16],
                       help="team sizes N (default 2 4 8 16)")
    swaps.add_argument("--cases", type=order_argument, default=20, help="perturbed cases per N (default 20)")
    swaps.add_argument("--first-case", type=int, default=0, help="the first case's seed (default 0)")
    swaps.add_argument("--robots", nargs="+", default=["chain2"], metavar="ROBOT",
                       help="chainN (an integrator chain of order N) or unicycle[:PREDICTION] (default the "
                       "ball; icecream, headway_triangular, ...); default chain2")
    swaps.add_argument("--step-rules", nargs="+", choices=STEP_RULES, default=["greedy"],
                       help="the coordinator's step rule (default greedy)")
    swaps.add_argument("--patience", nargs="+", default=["20"], metavar="ROUNDS",
                       help="held rounds before a robot backs off, or never (default 20)")
    swaps.add_argument("--methods", nargs="+", choices=TEAM_METHODS, default=["governor"],
                       help="the coordinated governors, or ORCA driving the references (default governor)")
    swaps.add_argument("--no-alone", action="store_true",
                       help="skip running each case's robots one at a time (the makespan's reference)")
    for moving in (dyna, crowd):
        moving.add_argument("--robot", choices=MOVING_ROBOTS, default="chain",
                            help="the first-order chain (default) or the Jackal-like unicycle (forward control, "
                            "its speed and turn-rate limits)")
    for moving, name in ((dyna, "dynabarn"), (crowd, "crowdnav"), (swaps, "swaps")):
        moving.add_argument("--workers", type=order_argument, help="local worker processes (default: one per "
                            "core; 1 runs in this process)")
        moving.add_argument("--out", help="write the per-case rows to this .parquet file")
        moving.add_argument("--report", help="write the Markdown report to this .md file")
        moving.set_defaults(func=_command("moving_bench", f"cmd_benchmark_{name}"))

    compare = sub.add_parser("compare", help="the governor beside a CBF-QP safety filter and constant-speed "
                             "tracking, on the same robots, worlds and paths")
    compare.add_argument("target", metavar="SCENARIO_OR_CAMPAIGN",
                         help="a built-in scenario, a scenario file, or a campaign file (runs on Dask)")
    compare.add_argument("--methods", default=",".join(COMPARISON_METHODS),
                         help=f"comma-separated, of {', '.join(COMPARISON_METHODS)} (default: all)")
    compare.add_argument("--robot", choices=robot_names(), default=robot_names()[0],
                         help="the robot (a scenario; a campaign file gives its robots): integrator chains of "
                         "--orders, or a unicycle (its filter steers its point 0.1 m ahead of the axle)")
    compare.add_argument("--orders", nargs="+", type=order_argument, default=[2, 3, 4],
                         help="integrator-chain orders (a scenario; a campaign file gives its robots)")
    compare.add_argument("--governor-gain", type=positive_float, help="k_g [1/s] (default: the scenario's)")
    compare.add_argument("--t-final", type=positive_float, help="simulated seconds at most (default: the scenario's)")
    compare.add_argument("--cbf-speed", type=positive_float, help="the CBF filter's carrot speed [m/s] (default 1)")
    compare.add_argument("--cbf-period", type=positive_float, help="the filter's control period [s] (default 0.01)")
    compare.add_argument("--cutoff", type=positive_float, help="the filter's obstacle cut-off [m] (default 2)")
    compare.add_argument("--max-input", type=positive_float, help="the filter's bound on each |u_k| (default none)")
    compare.add_argument("--nominal", choices=NOMINALS,
                         help="the filter's nominal: towards a carrot on the path (default) or the goal")
    compare.add_argument("--constant-speed", type=positive_float, help="constant-speed tracking's speed [m/s] "
                         "(default: the fastest collision-free one, found by bisection after the fact)")
    compare.add_argument("--json", help="write the rows as JSON to this file")
    compare.add_argument("--figure", help="travel time against minimum clearance per method (.png, .pdf, .svg)")
    compare.add_argument("--workers", type=order_argument, help="run on this many local Dask workers")
    compare.add_argument("--out", help="with Dask: write the rows to this .parquet file as they arrive")
    compare.set_defaults(func=_command("compare", "cmd_compare"))

    figure = sub.add_parser("figure", help="re-make one of the paper's figures")
    figure.add_argument("name", choices=FIGURE_NAMES)
    figure.add_argument("--out", help="output image (.png, .pdf or .svg); default NAME.png")
    figure.set_defaults(func=_command("commands", "cmd_figure"))
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:  # bare drake-gov: what it can do
        parser.print_help()
        return 0
    command = parser.commands[args.command]
    if getattr(args, "wait", False) and not getattr(args, "meshcat", False):
        command.error("--wait needs --meshcat")
    if getattr(args, "host", None) and not getattr(args, "meshcat", False):
        command.error("--host needs --meshcat")
    if getattr(args, "resume", False) and not getattr(args, "out", None):
        command.error("--resume needs --out")
    # Imported once the arguments are parsed: --help and argument errors answer before Drake loads.
    from drake_gov import compile_clock
    from drake_gov.navigation.simulate import SimulationError  # Drake, once the arguments are parsed

    compile_clock.announce(lambda: print("compiling kernels (first run only: they are cached afterwards)",
                                         file=sys.stderr, flush=True))
    try:
        return args.func(args)
    except (CliError, InputError) as error:  # a user's mistake: one line; anything else is a bug
        print(f"drake-gov: error: {error}", file=sys.stderr)
        return EXIT_USER_ERROR
    except SimulationError as error:
        print(f"drake-gov: the run failed: {error}", file=sys.stderr)
        return EXIT_SIMULATION_FAILED
    except OSError as error:  # an output checked before the run that still cannot be written
        if error.filename is None:
            raise
        print(f"drake-gov: error: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return EXIT_USER_ERROR
    except KeyboardInterrupt:
        print("drake-gov: interrupted", file=sys.stderr)
        return 130

