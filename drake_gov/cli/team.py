"""``drake-gov run TEAM``: a built-in team of many robots (drake_gov.coordination)."""

from __future__ import annotations

import json
import math

import numpy as np

from drake_gov.cli import build_parser
from drake_gov.cli.common import EXIT_COLLISION, EXIT_NOT_REACHED, CliError, check_writable
from drake_gov.names import COMPARISON_METHODS, TEAM_METHODS

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

#: run options a team takes (the rest are single-robot options: refused in one line).
TEAM_OPTIONS = ("order", "prediction", "governor_gain", "governor_period", "t_final", "json", "save", "html")
#: compare options a team takes (the rest are the single-robot comparison's).
TEAM_COMPARE_OPTIONS = ("methods", "governor_gain", "t_final", "json")


def _refuse_others(args, taken: tuple, target: str) -> None:
    """One line for an option given that a team does not take: any option whose value is not the
    command's own default (parsed again from the bare command, so that no default is copied here)."""

    defaults = vars(build_parser().parse_args([args.command, target]))
    for key, value in vars(args).items():
        if key not in taken and key != "func" and value != defaults.get(key):  # (func: the handler)
            raise CliError(f"--{key.replace('_', '-')} does not apply to a team of robots ({target}); "
                           f"a team takes --{', --'.join(o.replace('_', '-') for o in taken)}")


def run_team(args, team=None) -> int:
    """Runs ``team`` (None: the built-in team ``args.scenario``) and prints a row per robot and the
    run's figures."""
    from drake_gov import config as schemas
    from drake_gov.coordination import simulate_team
    from drake_gov.coordination.builtin import builtin_team

    _refuse_others(args, TEAM_OPTIONS, args.scenario)
    built = team is None
    team = builtin_team(args.scenario) if built else team
    changes = {k: getattr(args, k) for k in ("governor_gain", "governor_period", "t_final")
               if getattr(args, k) is not None}
    if args.order is not None or args.prediction is not None:
        if not built:
            raise CliError("--order and --prediction go with a built-in team; a file's agents name their robots")
        changes["robot"] = schemas.IntegratorChainConfig(**{k: getattr(args, k) for k in ("order", "prediction")
                                                      if getattr(args, k) is not None})
    if changes:
        team = team.replace(config=team.config.replace(**changes))
    result = simulate_team(team)
    print(f"{'agent':6s} {'reached':7s} {'travel [s]':>10s} {'min gap to robots [m]':>21s} "
          f"{'min clearance [m]':>17s} {'holds':>5s}")
    for row in result.rows():
        travel = "-" if row["travel_time"] is None else f"{row['travel_time']:.2f}"
        print(f"{row['agent']:6s} {str(row['reached']):7s} {travel:>10s} {row['min_gap_to_robots']:21.3f} "
              f"{row['min_clearance']:17.3f} {row['holds']:5d}")
    makespan = "-" if math.isnan(result.makespan) else f"{result.makespan:.2f} s"
    print(f"{team.name}: {int(result.reached.sum())}/{len(result.names)} arrived, makespan {makespan}, "
          f"{'COLLISION' if result.collision else 'no contact'} (least gap {float(result.min_gap.min()):.3f} m), "
          f"{result.stop_reason}{'; stuck: ' + ', '.join(result.stuck) if result.stuck else ''}; "
          f"{result.sim_time:.1f} s simulated in {result.wall_time_s:.2f} s, "
          f"{result.coordination_us / 1000:.2f} ms per round")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result.summary(), f, indent=2)
    if args.save:
        result.save(args.save)
    if args.html:
        from drake_gov.visualization.team_playback import team_playback_html

        with open(args.html, "w") as f:
            f.write(team_playback_html(team, result))
        print(f"playback: {args.html}")
    if result.collision:
        return EXIT_COLLISION
    return 0 if result.reached.all() else EXIT_NOT_REACHED


def compare_team(args) -> int:
    """``drake-gov compare TEAM``: the coordinated governors beside ORCA driving the same robots'
    references and ORCA proposing them with the governors certifying (baselines.orca_team), a row each."""
    from drake_gov.coordination import simulate_team
    from drake_gov.coordination.builtin import builtin_team

    check_writable(args.json, "--json", (".json",))
    _refuse_others(args, TEAM_COMPARE_OPTIONS, args.target)
    given = [m.strip() for m in args.methods.split(",") if m.strip()]
    methods = list(TEAM_METHODS) if given == list(COMPARISON_METHODS) else given  # the default: a team's
    unknown = [m for m in methods if m not in TEAM_METHODS]
    if unknown:
        raise CliError(f"--methods: {unknown[0]!r} does not run a team; a team compares {', '.join(TEAM_METHODS)}")
    team = builtin_team(args.target)
    changes = {k: v for k, v in (("t_final", args.t_final), ("governor_gain", args.governor_gain)) if v is not None}
    if changes:
        team = team.replace(config=team.config.replace(**changes))
    rows = []
    for method in methods:
        if method in ("governor", "orca_governor"):  # certified: path pursuit's proposals, or ORCA's
            result = simulate_team(team if method == "governor" else team.replace(planner="orca"))
            rows.append({"method": method, "reached": bool(result.reached.all()),
                         "touching_pairs": result.touching_pairs, "min_gap": float(np.min(result.min_gap)),
                         "makespan": result.makespan})
        else:
            from drake_gov.baselines.orca_team import orca_team_run  # the crowd extra

            run = orca_team_run(team)
            rows.append({"method": method, "reached": run["reached"], "touching_pairs": run["touching_pairs"],
                         "min_gap": run["min_gap"], "makespan": run["makespan"]})
    print(f"{'method':13s} {'all arrived':11s} {'pairs that touched':>18s} {'least gap [m]':>13s} "
          f"{'makespan [s]':>12s}")
    for row in rows:
        span = "-" if math.isnan(row["makespan"]) else f"{row['makespan']:.2f}"
        print(f"{row['method']:13s} {str(row['reached']):11s} {row['touching_pairs']:18d} {row['min_gap']:13.3f} "
              f"{span:>12s}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump([{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
                       for r in rows], f, indent=1)
    return EXIT_COLLISION if any(r["touching_pairs"] and r["method"] != "orca" for r in rows) else 0
