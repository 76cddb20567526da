"""The many-robot benchmark, perturbed antipodal swaps, run on Dask: one row per case.

A run is plain configuration (a dict); the worker builds the swap (coordination.swaps.swap_team:
N robots on a circle, starts perturbed from the case's seed, through the roundabout; ORCA goes
straight) and runs it, with the coordinated governors (``governor``, at a step rule and a
back-off patience) or with ORCA driving the references (``orca``, baselines.orca_team). The axes:
team sizes x robots x step rules x patience x methods x cases. A row holds the outcome (every
robot arrived, a contact between robots or with a wall, a deadlock), the makespan and, with
``alone``, the makespan of the same robots run one at a time along the same paths (the
governor's cost of sharing the floor), the coordination's cost per round and the wall time.
"""

from __future__ import annotations

import math
import time

import numpy as np

from drake_gov._validation import InputError, check_positive_int
from drake_gov.coordination.pairwise import UNICYCLE_PREDICTIONS
from drake_gov.names import STEP_RULES
from drake_gov.names import TEAM_METHODS as METHODS  # the coordinated governors, or ORCA driving the references
from drake_gov.robots import registry

#: The robot kinds a team takes (coordination.pairwise: chains with either prediction, the unicycle
#: with any of its predictions).
ROBOTS = ("integrator_chain", "unicycle")
#: Each start is moved by up to this much [m] in each coordinate (the benchmark's perturbation).
PERTURBATION = 0.2
#: A row's columns, in order.
COLUMNS = ("benchmark", "n", "case", "robot", "order", "prediction", "method", "step_rule", "patience",
           "all_arrived", "arrived", "collision", "touching_pairs", "min_gap", "deadlock", "stop_reason", "makespan",
           "alone_makespan", "vs_alone", "sum_of_travel_times", "holds", "backed_off", "round_ms", "sim_time",
           "wall_time_s", "error")


def swap_runs(counts, cases: int, robots=(("integrator_chain", 2),), step_rules=("greedy",), patience=(20,),
              methods=("governor",), first: int = 0, alone: bool = True) -> list[dict]:
    """Every run of the product (checked here, before any run).

    Args:
        counts: team sizes N >= 1.
        cases: perturbed cases per combination (seeds first .. first + cases - 1).
        robots: (kind, option) pairs: ("integrator_chain", order), or ("unicycle", prediction)
            (one of coordination.pairwise.UNICYCLE_PREDICTIONS; None for the ball).
        step_rules: the coordinator's step rules (coordination.governors.STEP_RULES).
        patience: held rounds before a robot backs off; None for never.
        methods: of METHODS (ORCA's rows ignore the step rule and patience: one per robot and N).
        alone: also run each case's robots one at a time (the makespan's reference; not in the
            row's wall time).
    """
    counts = [check_positive_int(n, "team size") for n in counts]
    cases = check_positive_int(cases, "cases")
    for kind, option in robots:
        if kind not in ROBOTS:
            raise InputError(f"robot must be one of {', '.join(ROBOTS)}, got {kind!r}")
        if kind == "integrator_chain":
            check_positive_int(option, "order")
        elif option is not None and option not in UNICYCLE_PREDICTIONS:
            raise InputError(f"a team's unicycle prediction must be one of {', '.join(UNICYCLE_PREDICTIONS)}, "
                             f"got {option!r}")
    for rule in step_rules:
        if rule not in STEP_RULES:
            raise InputError(f"step rule must be one of {', '.join(STEP_RULES)}, got {rule!r}")
    for value in patience:
        if value is not None:
            check_positive_int(value, "patience")
    for method in methods:
        if method not in METHODS:
            raise InputError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if "orca" in methods and any(kind != "integrator_chain" for kind, _ in robots):
        raise InputError("ORCA's rows drive robots stepped exactly between its steps (integrator chains); "
                         "drop the unicycle or the orca method")
    runs = []
    for method in methods:
        settings = [(r, p) for r in step_rules for p in patience] if method == "governor" else [(None, None)]
        for n in counts:
            for kind, option in robots:
                chain = kind == "integrator_chain"
                for rule, wait in settings:
                    runs += [{"benchmark": "swaps", "n": n, "case": first + k, "robot": kind,
                              "order": option if chain else None,
                              "prediction": "vandermonde" if chain else option or "ball", "method": method,
                              "step_rule": rule, "patience": wait, "alone": bool(alone) and method != "orca"}
                             for k in range(cases)]
    return runs


def alone_makespan(team) -> float:
    """The makespan [s] if each robot of ``team`` ran alone along its path (the same governor, path
    pursuit proposing its references whatever the team's planner is)."""
    from drake_gov.coordination.team import simulate_team  # Drake: in the worker

    return float(max(simulate_team(team.replace(agents=[agent], name="alone", planner="path")).travel_times[0]
                     for agent in team.agents))


def build(run: dict):
    """The swap of a run (a coordination.Team)."""
    from drake_gov.coordination.swaps import swap_team  # Drake: in the worker

    kind = registry.robot_kind(run["robot"])
    overrides = {"order": run["order"]} if run["robot"] == "integrator_chain" else {"prediction": run["prediction"]}
    robot = kind.configure(kind.schema(), overrides)
    team = swap_team(run["n"], robot=robot, perturbation=PERTURBATION, seed=run["case"],
                     roundabout=run["method"] == "governor")  # ORCA's sidesteps need no roundabout
    if run["method"] == "governor":
        team = team.replace(step_rule=run["step_rule"], patience=run["patience"])
    if run["method"] == "orca_governor":
        team = team.replace(planner="orca")
    return team


def run_case(run: dict) -> dict:
    """One case; an exception becomes the row's ``error`` (the benchmark goes on)."""
    row = {k: math.nan for k in COLUMNS}
    row.update({k: run[k] for k in ("benchmark", "n", "case", "robot", "order", "prediction", "method", "step_rule",
                                    "patience")},
               error="", stop_reason="")
    began = time.perf_counter()
    try:
        team = build(run)
        if run["method"] == "orca":
            from drake_gov.baselines.orca_team import orca_team_run  # pyrvo: the crowd extra

            found = orca_team_run(team)
            row.update(all_arrived=found["reached"], collision=found["collision"],
                       touching_pairs=found["touching_pairs"], min_gap=found["min_gap"], deadlock=False,
                       makespan=found["makespan"], sim_time=found["sim_time"])
        else:
            from drake_gov.coordination.team import simulate_team  # Drake: in the worker

            result = simulate_team(team)
            row.update(all_arrived=bool(result.reached.all()), arrived=int(result.reached.sum()),
                       collision=result.collision, touching_pairs=result.touching_pairs,
                       min_gap=float(np.min(result.min_gap)), deadlock=result.deadlock,
                       stop_reason=result.stop_reason, makespan=result.makespan,
                       sum_of_travel_times=float(np.nansum(result.travel_times)), holds=int(np.sum(result.holds)),
                       backed_off=int(sum(c["backed_off"] for c in result.counts)),
                       round_ms=result.coordination_us / 1e3, sim_time=result.sim_time,
                       wall_time_s=time.perf_counter() - began)
            if run["alone"]:
                alone = alone_makespan(team)
                row.update(alone_makespan=alone, vs_alone=result.makespan / alone)
        if math.isnan(row["wall_time_s"]):  # ORCA's: the whole case
            row["wall_time_s"] = time.perf_counter() - began
    except Exception as error:  # noqa: BLE001 (a failed case is a row)
        row.update(all_arrived=False, collision=False, deadlock=False, wall_time_s=time.perf_counter() - began,
                   error=f"{type(error).__name__}: {error}")
    return row


def summary(frame) -> list[dict]:
    """Per method, N, robot, step rule and patience: cases, collisions, all arrived, deadlocks,
    the makespan's and vs-alone's medians, the round's mean cost and the speed against real time."""
    out = []
    keys = ["method", "n", "robot", "order", "prediction", "step_rule", "patience"]
    for values, group in frame.groupby(keys, sort=False, dropna=False):
        entry = dict(zip(keys, values, strict=True))
        entry["robot"] = f"chain n={entry['order']:g}" if entry["robot"] == "integrator_chain" else \
            f"unicycle ({entry['prediction']})"
        del entry["order"], entry["prediction"]
        arrived = group[group["all_arrived"].astype(bool)]
        entry.update(cases=len(group), collisions=int(group["collision"].astype(bool).sum()),
                     all_arrived=float(group["all_arrived"].astype(bool).mean()),
                     deadlocks=int(group["deadlock"].astype(bool).sum()), errors=int((group["error"] != "").sum()),
                     makespan=float(arrived["makespan"].median()) if len(arrived) else math.nan,
                     vs_alone=float(arrived["vs_alone"].median()) if len(arrived) else math.nan,
                     round_ms=float(group["round_ms"].mean()),
                     real_time_factor=float(group["sim_time"].sum() / group["wall_time_s"].sum()))
        out.append(entry)
    return out


#: The per-case table's columns.
CASE_COLUMNS = ("n", "case", "robot", "prediction", "method", "all_arrived", "collision", "touching_pairs", "min_gap",
                "deadlock", "makespan", "vs_alone", "holds", "backed_off", "round_ms", "wall_time_s", "error")

__all__ = ["METHODS", "ROBOTS", "COLUMNS", "CASE_COLUMNS", "swap_runs", "alone_makespan", "build", "run_case",
           "summary"]
