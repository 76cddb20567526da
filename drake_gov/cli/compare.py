"""The ``drake-gov compare`` command: the governor beside a CBF-QP filter and constant-speed tracking.

A scenario runs here, one method after another (no extra needed); a campaign file,
or a scenario with ``--workers``, runs on Dask through the campaign engine (the
campaign extra), its ``methods:`` axis set from ``--methods``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import sys

from drake_gov import scenarios
from drake_gov._log import counted
from drake_gov.cli.common import CliError, Progress, check_writable
from drake_gov.names import TEAMS
from drake_gov.robots import registry

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


def is_campaign_file(path: str) -> bool:
    """True for a YAML file with a top-level ``scenarios:`` entry (a campaign, not a scenario)."""
    if not (os.path.isfile(path) and path.lower().endswith((".yaml", ".yml"))):
        return False
    with open(path, encoding="utf-8") as f:
        return any(line.startswith("scenarios:") for line in f)


def _overrides(args) -> dict:
    """The BaselineParams fields the command line gives."""
    given = {"cbf_speed": args.cbf_speed, "cbf_period": args.cbf_period, "cutoff": args.cutoff,
             "max_input": args.max_input, "nominal": args.nominal, "constant_speed": args.constant_speed}
    return {k: v for k, v in given.items() if v is not None}


def cmd_compare(args) -> int:
    if args.target in TEAMS:  # many robots: the coordinated governors beside ORCA
        from drake_gov.cli.team import compare_team

        return compare_team(args)
    check_writable(args.json, "--json", (".json",))
    check_writable(args.out, "--out", (".parquet",), also=(f"{args.out}.journal.jsonl",) if args.out else ())
    check_writable(args.figure, "--figure", (".png", ".pdf", ".svg"))
    from drake_gov.baselines.params import BaselineParams, check_methods

    methods = check_methods(args.methods)
    overrides = _overrides(args)
    if is_campaign_file(args.target) or args.workers or args.out:
        rows = _on_campaign(args, methods, overrides)
    else:
        rows = _here(args, methods, BaselineParams(**overrides).check())
    from drake_gov.baselines.compare import format_table, summary_table

    if is_campaign_file(args.target):
        print(summary_table(rows))
    else:
        print(format_table(rows))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump([{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()}
                       for row in rows], f, indent=1)
        print(f"wrote {args.json}")
    if args.figure:
        from drake_gov.baselines.figure import comparison_figure  # matplotlib: only for a figure

        comparison_figure(rows, args.figure)
        print(f"wrote {args.figure}")
    return 0


def _compared_robots(args) -> list:
    """--robot's configurations: one per --orders for a kind that takes an order, else its
    default; a kind that declares no baseline (RobotKind.baselines) is refused in one line."""

    kind = registry.robot_kind(args.robot)
    if not kind.baselines:
        raise CliError(f"--robot {kind.name}: it declares no baseline to compare with (RobotKind.baselines); "
                       f"robots that do: {', '.join(k.name for k in registry.robot_kinds() if k.baselines)}")
    if "order" in kind.takes:
        return [kind.configure(kind.schema(), {"order": n}) for n in args.orders]
    return [kind.schema()]


def _here(args, methods, params) -> list[dict]:
    from drake_gov.baselines.compare import comparison_row
    from drake_gov.baselines.run import run_methods

    scenario = scenarios.get_scenario(args.target)
    robots = _compared_robots(args)
    progress = Progress(len(robots) * len(methods))
    rows = []
    for robot in robots:
        for run in run_methods(scenario, robot, methods, params, t_final=args.t_final,
                               governor_gain=args.governor_gain):
            rows.append(comparison_row(run, scenario))
            progress.step()
    return rows


def _on_campaign(args, methods, overrides) -> list[dict]:
    from drake_gov.cli.campaign import _check_extra

    _check_extra("comparisons on Dask (--workers, --out, campaign files)")
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import RobotEntry, expand, load_campaign, spec_from_dict

    if is_campaign_file(args.target):
        spec = load_campaign(args.target)
        spec = dataclasses.replace(spec, methods=list(methods),
                                   baselines=dataclasses.replace(spec.baselines, **overrides))
    else:
        from drake_gov.baselines.params import BaselineParams

        robots = [RobotEntry(robot=robot) for robot in _compared_robots(args)]
        from drake_gov.governor import DEFAULT_GOVERNOR_GAIN
        from drake_gov.navigation.run_config import DEFAULT_T_FINAL

        spec = spec_from_dict({"name": "compare", "scenarios": [args.target], "robots": robots,
                               "governor_gains": [args.governor_gain or DEFAULT_GOVERNOR_GAIN],
                               "methods": list(methods), "baselines": BaselineParams(**overrides),
                               "t_final": args.t_final or DEFAULT_T_FINAL})
    progress = Progress(len(expand(spec)))
    frame = run_campaign(spec, workers=args.workers, out=args.out, on_result=lambda row: progress.step())
    rows = frame.to_dict("records")
    failed = [r for r in rows if r["error"]]
    if failed:  # said, and left out of the table (the --out file keeps them)
        print(f"drake-gov: {counted(len(failed), 'run')} failed, e.g. {failed[0]['scenario']} {failed[0]['method']}: "
              f"{failed[0]['error']}", file=sys.stderr)
    return [{**r, "speed": r["carrot_speed"]} for r in rows if not r["error"]]
