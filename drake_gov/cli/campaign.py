"""The ``drake-gov campaign`` and ``drake-gov report`` commands (the campaign extra).

The campaign modules import pandas, pyarrow and Dask: they load inside the commands,
after the check that the extra is installed, so that the message says what to install.
"""

from __future__ import annotations

import os
import sys

from drake_gov._log import counted
from drake_gov._validation import InputError
from drake_gov.cli.common import (
    EXIT_COLLISION,
    EXIT_NOT_REACHED,
    CliError,
    Progress,
    check_writable,
    check_writable_folder,
    print_warnings,
)
from drake_gov.robots import registry

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


def _check_extra(what: str) -> None:
    try:
        import distributed  # noqa: F401
        import pandas  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as error:
        raise CliError(f"{what} need the campaign extra: pip install \"drake-gov[campaign]\" ({error})") from None


def _journal(out: str | None) -> tuple:
    return () if out is None else (f"{out}.journal.jsonl",)  # campaign.run's journal beside it


def cmd_campaign(args) -> int:
    check_writable(args.out, "--out", (".parquet",), also=_journal(args.out))
    _check_extra("campaigns")
    from drake_gov.campaign import expand, load_campaign
    from drake_gov.campaign.report import markdown
    from drake_gov.campaign.run import connect, read_rows, run_campaign

    spec = load_campaign(args.file)
    total = len({r["run_id"] for r in expand(spec)})
    done_before = len(read_rows(args.out)) if args.resume and args.out else 0
    client = connect(args.scheduler) if args.scheduler else None
    progress = Progress(total - done_before)
    failed = [0]

    def on_result(row):
        failed[0] += bool(row["error"]) or not row["reached"]
        progress.failed = failed[0]
        progress.step()

    print(f"campaign {spec.name}: {counted(total, 'run')}" + (f" ({done_before} already done)" if done_before else "")
          + (f" on {args.scheduler}" if args.scheduler else f" on {args.workers or os.cpu_count()} local workers"),
          flush=True)
    try:
        frame = run_campaign(spec, client, workers=args.workers, out=args.out, resume=args.resume,
                             on_result=on_result)
    except KeyboardInterrupt:
        saved = len(read_rows(args.out)) if args.out else 0
        where = (f"{saved} of {total} runs are saved in {args.out}; resume with: drake-gov campaign "
                 f"{args.file} --out {args.out} --resume" if args.out else
                 "no runs were saved (give --out FILE.parquet to keep them)")
        print(f"\ndrake-gov: interrupted: {where}", file=sys.stderr)
        return 130
    finally:
        if client is not None:
            client.close()
    print_warnings(frame)
    print(markdown(frame))
    if args.out:
        print(f"wrote {args.out}")
    return _exit_status(frame)


def cmd_report(args) -> int:
    try:
        import pandas as pd  # the campaign extra: loaded where used
    except ImportError as error:
        raise CliError(f"reports need the campaign extra: pip install \"drake-gov[campaign]\" ({error})") from None
    from drake_gov.campaign.report import markdown, write_report
    from drake_gov.campaign.run import ADDED, COLUMNS

    if not os.path.exists(args.results):
        raise CliError(f"{args.results}: no such results file")
    check_writable_folder(args.out, "--out")
    try:
        frame = pd.read_parquet(args.results)
    except Exception as error:  # noqa: BLE001 (pyarrow raises several kinds for a file that is not Parquet)
        raise CliError(f"{args.results}: not a Parquet file ({type(error).__name__})") from None
    for column in ADDED:  # a file written before these columns existed
        if column not in frame.columns:
            frame[column] = {"robot_figures": "{}", "method": "", "outcome": ""}.get(column, float("nan"))
    missing = [c for c in COLUMNS if c not in frame.columns]
    if missing:
        raise CliError(f"{args.results}: not a campaign's results file (no column {missing[0]!r}; "
                       "drake-gov campaign --out writes one)")
    print(markdown(frame))
    if args.out:
        for path in write_report(frame, args.out):
            print(f"wrote {path}")
    return 0


def _barn_worlds(args):
    """The campaign's scenario entry of ``--worlds``: BARN files and folders, or A:B seeds."""
    from drake_gov.campaign.spec import BarnLike, BarnWorlds, barn_files

    if len(args.worlds) == 1 and ":" in args.worlds[0] and not os.path.exists(args.worlds[0]):
        first, _, stop = args.worlds[0].partition(":")
        try:
            first, stop = int(first), int(stop)
        except ValueError:
            raise CliError(f"--worlds {args.worlds[0]}: expected A:B (seeds A to B-1, integers) or "
                           "BARN .world files or folders") from None
        if not 0 <= first < stop:
            raise CliError(f"--worlds {args.worlds[0]}: expected 0 <= A < B")
        return BarnLike(first_seed=first, count=stop - first, fill=args.fill, smoothing=args.smoothing,
                        robot_radius=args.robot_radius)
    try:
        barn_files(list(args.worlds), where="--worlds")  # every file read before any run
    except InputError as error:
        raise CliError(str(error)) from None
    return BarnWorlds(paths=list(args.worlds), robot_radius=args.robot_radius)


def cmd_benchmark_barn(args) -> int:
    """BARN worlds through the campaign engine: rows, BARN's table, a Markdown report."""
    check_writable(args.out, "--out", (".parquet",), also=_journal(args.out))
    check_writable(args.report, "--report", (".md",))
    _check_extra("benchmarks")
    from drake_gov.campaign.report import markdown
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import CampaignSpec, RobotEntry, expand
    from drake_gov.scenarios import barn
    from drake_gov.sensing.params import SensorParams

    honest = args.honest
    if honest and (args.robot or args.order or args.prediction):
        raise CliError("--honest is its own robot (scenarios.barn.HONEST_ROBOT): drop --robot, --order, --prediction")
    if honest and args.sensor_range is not None and args.fov < 360.0:
        raise CliError(f"--honest --fov {args.fov:g}: the honest robot (a double integrator) has no heading to point "
                       f"a sensor with less than 360 degrees")
    if honest:
        from drake_gov.robots.kinds import IntegratorChainConfig

        kind, robot = registry.robot_kind("integrator_chain"), IntegratorChainConfig(**barn.HONEST_ROBOT)
    else:
        jackal = barn.jackal()  # BARN's robot: the default, and --robot of its kind; another kind's defaults
        kind = registry.kind_of(jackal) if args.robot is None else registry.robot_kind(args.robot)
        robot = jackal if kind.schema is type(jackal) else kind.schema()
    entry = RobotEntry(robot=robot, orders=[args.order] if args.order else [],
                       predictions=[args.prediction] if args.prediction else [])
    gain = args.governor_gain or barn.GOVERNOR_GAIN
    sensors = [] if args.sensor_range is None else [SensorParams(range=args.sensor_range, fov=args.fov)]
    spec = CampaignSpec(name="barn", scenarios=[_barn_worlds(args)], robots=[entry], governor_gains=[gain],
                        sensors=sensors, t_final=barn.TIME_LIMIT)
    if honest:
        from drake_gov.robust.bounds import RobustBounds

        spec.governor_periods, spec.robust = [barn.HONEST_PERIOD], [RobustBounds(**barn.HONEST_BOUNDS)]
    total = len(expand(spec))
    progress = Progress(total)

    def on_result(row):
        progress.failed += bool(row["error"]) or not row["reached"]
        progress.step()

    seen = "the whole map known" if not sensors else f"seen by a {args.sensor_range:g} m, {args.fov:g} deg sensor"
    who = kind.name if not honest else (f"the honest robot: {kind.name} {barn.HONEST_ROBOT}, robust "
                                        f"{barn.HONEST_BOUNDS}, every {barn.HONEST_PERIOD:g} s")
    print(f"BARN: {total} worlds on {args.workers or os.cpu_count()} local workers "
          f"({who}, governor gain {gain:g} /s, time limit {barn.TIME_LIMIT:g} s, {seen})", flush=True)
    frame = run_campaign(spec, workers=args.workers, out=args.out, on_result=on_result)
    print_warnings(frame)
    print(markdown(frame))
    if args.out:
        print(f"wrote {args.out}")
    if args.report:
        with open(args.report, "w", encoding="utf-8") as f:
            f.write(f"# BARN benchmark: {total} worlds\n\n" + markdown(frame) + "\n## Per world\n\n"
                    + _world_rows(frame))
        print(f"wrote {args.report}")
    return _exit_status(frame)


def _exit_status(frame) -> int:
    """A campaign's exit code, said in one line on stderr: EXIT_COLLISION when a run collided,
    EXIT_NOT_REACHED when a run failed (its error column), else 0."""
    from drake_gov.campaign.report import collided

    errors = int((frame["error"] != "").sum())
    collisions = int(collided(frame).sum())
    if collisions:
        print(f"drake-gov: {counted(collisions, 'run')} collided", file=sys.stderr)
        return EXIT_COLLISION
    if errors:
        print(f"drake-gov: {errors} of {counted(len(frame), 'run')} failed (see the error column)",
              file=sys.stderr)
        return EXIT_NOT_REACHED
    return 0



def _world_rows(frame) -> str:
    lines = ["| world | reached | travel time (s) | path length (m) | metric | min clearance (m) | error |",
             "|---|---|---|---|---|---|---|"]
    for row in frame.itertuples(index=False):
        lines.append(f"| {row.scenario} | {bool(row.reached)} | {row.travel_time:.2f} | {row.path_length:.2f} | "
                     f"{row.barn_metric:.3f} | {row.min_clearance:.3f} | {row.error} |")
    return "\n".join(lines) + "\n"
