"""The ``drake-gov benchmark dynabarn``, ``crowdnav`` and ``swaps`` commands (the campaign extra;
CrowdNav's humans and the swaps' ORCA rows also need the crowd extra)."""

from __future__ import annotations

import os
import sys

from drake_gov._validation import InputError
from drake_gov.cli.campaign import _check_extra
from drake_gov.cli.common import (
    EXIT_COLLISION,
    EXIT_NOT_REACHED,
    EXIT_STRUCK_AT_REST,
    CliError,
    Progress,
    check_writable,
)

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


def cmd_benchmark_dynabarn(args) -> int:
    """DynaBARN's worlds: rows, the table, a Markdown report."""
    check_writable(args.out, "--out", (".parquet",))
    check_writable(args.report, "--report", (".md",))
    _check_extra("benchmarks")
    from drake_gov.campaign import moving_bench
    from drake_gov.scenarios import dynabarn

    path = args.worlds or dynabarn.data_file()
    try:
        runs = [run for model in args.model for run in moving_bench.dynabarn_runs(path, model, args.world, args.robot)]
    except InputError as error:
        raise CliError(str(error)) from None
    worlds = len(runs) // len(args.model)
    robot = "first-order robot" if args.robot == "chain" else "Jackal-like unicycle"
    print(f"DynaBARN: {worlds} worlds x {', '.join(args.model)} on {_where(args)} ({robot} at most "
          f"{dynabarn.JACKAL_MAX_SPEED:g} m/s, goal within {dynabarn.GOAL_TOLERANCE:g} m, time limit "
          f"{dynabarn.TIME_LIMIT:g} s)", flush=True)
    return _run(args, runs, "DynaBARN benchmark")


def cmd_benchmark_crowdnav(args) -> int:
    """CrowdNav's crossing cases among ORCA humans: rows, the table, a Markdown report."""
    check_writable(args.out, "--out", (".parquet",))
    check_writable(args.report, "--report", (".md",))
    _check_extra("benchmarks")
    try:
        import pyrvo  # noqa: F401
    except ImportError:
        raise CliError("CrowdNav's humans walk under ORCA: pip install \"drake-gov[crowd]\" (pyrvo)") from None
    from drake_gov.campaign import moving_bench

    try:
        runs = [run for method in args.methods for model in (args.model if method != "orca" else args.model[:1])
                for run in moving_bench.crowdnav_runs(args.cases, args.humans, args.layout, model, args.first_case,
                                                      method, args.robot)]
    except InputError as error:
        raise CliError(str(error)) from None
    print(f"CrowdNav {args.layout} crossing: {args.cases} cases x {', '.join(args.model)} x {', '.join(args.methods)}, "
          f"the {'first-order chain' if args.robot == 'chain' else 'Jackal-like unicycle'}, "
          f"{args.humans} ORCA humans (invisible robot), on {_where(args)}", flush=True)
    return _run(args, runs, f"CrowdNav {args.layout} crossing")


def cmd_benchmark_swaps(args) -> int:
    """Perturbed antipodal swaps of N robots: rows, the table, a Markdown report."""
    check_writable(args.out, "--out", (".parquet",))
    check_writable(args.report, "--report", (".md",))
    _check_extra("benchmarks")
    if "orca" in args.methods:
        try:
            import pyrvo  # noqa: F401
        except ImportError:
            raise CliError("ORCA's rows need RVO2: pip install \"drake-gov[crowd]\" (pyrvo)") from None
    from drake_gov.campaign import team_bench

    robots = [_swap_robot(text) for text in args.robots]
    patience = [_patience(text) for text in args.patience]
    try:
        runs = team_bench.swap_runs(args.counts, args.cases, robots, args.step_rules, patience, args.methods,
                                    args.first_case, alone=not args.no_alone)
    except InputError as error:
        raise CliError(str(error)) from None
    print(f"Swaps: N = {', '.join(map(str, args.counts))} x {args.cases} cases x {', '.join(args.robots)} x "
          f"{', '.join(args.methods)} ({len(runs)} runs) on {_where(args)}", flush=True)
    return _run(args, runs, "Antipodal swaps", team_bench)


def _swap_robot(text: str) -> tuple:
    """("integrator_chain", n) from "chainN", ("unicycle", prediction) from "unicycle[:PREDICTION]"."""
    if text == "unicycle" or text.startswith("unicycle:"):
        return ("unicycle", text.partition(":")[2] or None)
    if text.startswith("chain") and text[5:].isdigit() and int(text[5:]) >= 1:
        return ("integrator_chain", int(text[5:]))
    raise CliError(f"--robots takes chainN (an integrator chain of order N >= 1) or unicycle[:PREDICTION], "
                   f"got {text!r}")


def _patience(text: str):
    if text == "never":
        return None
    if text.isdigit() and int(text) >= 1:
        return int(text)
    raise CliError(f"--patience takes a whole number of rounds >= 1 or never, got {text!r}")


def _where(args) -> str:
    return "this process" if args.workers == 1 else f"{args.workers or os.cpu_count()} local workers"


def _run(args, runs: list, title: str, bench=None) -> int:
    """Runs and reports; ``bench``: the swaps' module (campaign.team_bench: its rows, summary and
    columns), else the moving-obstacle benchmarks'."""
    from drake_gov.campaign import moving_bench

    progress = Progress(len(runs))
    swaps = bench is not None

    def on_result(row):
        progress.failed += not (row["all_arrived"] if swaps else row["success"])
        progress.step()

    frame = moving_bench.run_benchmark(runs, workers=args.workers, serial=args.workers == 1, on_result=on_result,
                                       **({"case": bench.run_case, "columns": bench.COLUMNS} if swaps else {}))
    table = moving_bench.markdown(frame, bench.summary if swaps else None)
    print(table, end="")
    if args.out:
        frame.to_parquet(args.out, index=False)
        print(f"wrote {args.out}")
    if args.report:
        with open(args.report, "w", encoding="utf-8") as f:
            f.write(f"# {title}\n\n{table}\n## Per case\n\n"
                    + moving_bench.case_rows(frame, *((bench.CASE_COLUMNS,) if swaps else ())))
        print(f"wrote {args.report}")
    errors = int((frame["error"] != "").sum())
    # The swaps' ORCA rows are the baseline's outcomes (its contacts are what it is measured by).
    ours = frame[frame["method"] == "governor"] if swaps else frame
    if ours["collision"].astype(bool).any():
        print(f"drake-gov: {int(ours['collision'].astype(bool).sum())} cases collided"
              f"{'' if swaps else ' while moving'}", file=sys.stderr)
        return EXIT_COLLISION
    if errors:
        print(f"drake-gov: {errors} cases failed (see the error column)", file=sys.stderr)
        return EXIT_NOT_REACHED
    if swaps:
        return 0 if ours["all_arrived"].astype(bool).all() else EXIT_NOT_REACHED
    if (frame["struck_at_rest"].fillna(0) > 0).any():
        return EXIT_STRUCK_AT_REST
    return 0
