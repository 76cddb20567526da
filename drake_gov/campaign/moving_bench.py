"""The moving-obstacle benchmarks, DynaBARN and CrowdNav, run on Dask: one row per case.

Each run is plain configuration (a dict; the worker builds its scenario) and runs the
scenario's own NavigationConfig (scenarios.dynabarn / scenarios.crowdnav: robot, governor
period, horizon, goal tolerance, time limit). A row's outcome is the benchmark's: **success**
= reached the goal within the time limit without any contact; ``collision`` = a contact while
the robot moved faster than the rest speed epsilon (or with a static obstacle), which the
certificate excludes; ``struck_at_rest`` = an obstacle drove into a robot slower than epsilon
(the passive-safety case: counted as a failure, as the benchmarks count any contact);
``timeout`` = neither reached nor touched.
"""

from __future__ import annotations

import math
import time

from drake_gov._validation import InputError
from drake_gov.baselines.orca import METHODS, orca_run
from drake_gov.navigation.simulate import simulate
from drake_gov.scenarios import crowdnav, dynabarn

#: A row's columns, in order.
COLUMNS = ("benchmark", "case", "layout", "humans", "model", "method", "robot", "reached", "success", "collision",
           "struck_at_rest", "timeout", "travel_time", "metric", "official_score", "discomfort",
           "min_clearance_moving", "evasions", "holds", "max_speed", "sim_time", "wall_time_s", "error")


def dynabarn_runs(path: str, model: str, worlds: list[int] | None = None, robot: str = "chain") -> list[dict]:
    """The runs of a DynaBARN keyframe file (every world, or ``worlds``), read and checked here, by
    ``robot`` (dynabarn.robot_config)."""

    if model not in dynabarn.MODELS:
        raise InputError(f"--model must be one of {', '.join(dynabarn.MODELS)}, got {model!r}")
    dynabarn.robot_config(model, robot)  # a bad robot: one line
    found = dynabarn.read_keyframes(path)
    chosen = sorted(found) if worlds is None else list(worlds)
    missing = [w for w in chosen if w not in found]
    if missing:
        raise InputError(f"{path}: no world {missing[0]} (it holds {', '.join(map(str, sorted(found)))})")
    return [{"benchmark": "dynabarn", "file": str(path), "case": int(w), "model": model,
             **({} if robot == "chain" else {"robot": robot})} for w in chosen]


def crowdnav_runs(cases: int, humans: int, layout: str, model: str, first: int = 0,
                  method: str = "governor", robot: str = "chain") -> list[dict]:
    """``cases`` CrowdNav cases from seed ``first``, by ``method`` (baselines.orca.METHODS:
    the governor, ORCA alone, or ORCA proposing the governor's reference) and ``robot``
    (crowdnav.robot_config)."""

    if method not in METHODS:
        raise InputError(f"--methods must be among {', '.join(METHODS)}, got {method!r}")

    if model not in crowdnav.MODELS:
        raise InputError(f"--model must be one of {', '.join(crowdnav.MODELS)}, got {model!r}")
    if layout not in crowdnav.KINDS:
        raise InputError(f"--layout must be one of {', '.join(crowdnav.KINDS)}, got {layout!r}")
    crowdnav.draw_humans(first, humans, layout)  # a bad count is refused before any run
    crowdnav.robot_config(model, robot)  # and a bad robot
    return [{"benchmark": "crowdnav", "case": int(first + k), "layout": layout, "humans": int(humans),
             "model": model, **({} if method == "governor" else {"method": method}),
             **({} if robot == "chain" else {"robot": robot})} for k in range(cases)]


def build(run: dict):
    """The Scenario of a run."""
    robot = run.get("robot", "chain")
    if run["benchmark"] == "dynabarn":
        world = dynabarn.read_keyframes(run["file"])[run["case"]]
        return dynabarn.dynabarn_scenario(
            world, f"dynabarn-{run['case']}", run["model"], robot=dynabarn.robot_config(run["model"], robot),
            horizon=dynabarn.UNICYCLE_HORIZONS[run["model"]] if robot == "unicycle" else None)

    return crowdnav.crowdnav_scenario(
        run["case"], run["humans"], run["layout"], run["model"], robot=crowdnav.robot_config(run["model"], robot),
        horizon=crowdnav.UNICYCLE_HORIZONS[run["model"]] if robot == "unicycle" else None)


def run_case(run: dict) -> dict:
    """One benchmark case; an exception becomes the row's ``error`` (the benchmark goes on)."""

    row = {k: math.nan for k in COLUMNS}
    method = run.get("method", "governor")
    row.update(benchmark=run["benchmark"], case=run["case"], layout=run.get("layout", ""),
               humans=run.get("humans", math.nan), model=run["model"], method=method, error="", robot="")
    began = time.perf_counter()
    try:
        scenario = build(run)
        if method == "orca":
            return _orca_row(row, scenario, began)
        planner = None
        if method == "orca_governor":
            from drake_gov.baselines.orca import OrcaPlanner  # the crowd extra's baseline

            planner = OrcaPlanner(scenario, scenario.config.governor_gain)
        result = simulate(scenario, planner=planner)
        moving = result.moving
        collided = bool(result.collision)  # a static contact, or a moving obstacle met while moving
        reached = result.travel_time is not None
        success = reached and not collided and moving["struck_at_rest"] == 0
        row.update(robot=result.robot, reached=reached, success=success, collision=collided,
                   struck_at_rest=int(moving["struck_at_rest"]), timeout=not reached and not collided,
                   travel_time=math.nan if not reached else float(result.travel_time),
                   min_clearance_moving=float(moving["min_clearance_moving"]), evasions=int(moving["evasions"]),
                   holds=int(moving["holds"]), max_speed=float(result.max_speed), sim_time=float(result.sim_time),
                   wall_time_s=float(result.wall_time_s))
        if run["benchmark"] == "dynabarn":
            row.update(metric=dynabarn.metric(success, result.travel_time),
                       official_score=dynabarn.OFFICIAL_SCORE if success else 0.0)
        else:
            row["discomfort"] = crowdnav.discomfort(result, scenario)
    except Exception as error:  # noqa: BLE001 (a failed case is a row)
        row.update(reached=False, success=False, collision=False, timeout=False,
                   wall_time_s=time.perf_counter() - began, error=f"{type(error).__name__}: {error}")
    return row


def _orca_row(row: dict, scenario, began: float) -> dict:
    """A row of ORCA alone (baselines.orca.orca_run: no governor, no certificate)."""

    found = orca_run(scenario)
    row.update(robot="ORCA (holonomic)", model="sees positions and velocities", reached=found["reached"],
               success=found["reached"],
               collision=found["collision"], struck_at_rest=0, timeout=not found["reached"] and not found["collision"],
               travel_time=found["travel_time"], discomfort=found["discomfort"], min_clearance_moving=found["min_gap"],
               max_speed=crowdnav.ROBOT_SPEED, sim_time=crowdnav.TIME_LIMIT if math.isnan(found["travel_time"])
               else found["travel_time"], wall_time_s=time.perf_counter() - began)
    return row


def run_benchmark(runs: list[dict], workers: int | None = None, serial: bool = False, on_result=None, *,
                  case=None, columns=COLUMNS):
    """Every run's row (a pandas DataFrame in the runs' order, ``columns``), on a local Dask cluster
    of ``workers`` processes (one per core by default) or in this process (``serial``); ``case``
    makes a run's row (default: run_case; campaign.team_bench.run_case for the swaps)."""
    import pandas as pd  # the campaign extra: loaded where used

    case = run_case if case is None else case
    rows = {}
    if serial:
        for k, run in enumerate(runs):
            rows[k] = case(run)
            if on_result is not None:
                on_result(rows[k])
    else:
        from distributed import as_completed  # the campaign extra: loaded where used

        from drake_gov.campaign.cluster import local_client  # Dask: the campaign extra

        client, cluster = local_client(workers)
        try:
            futures = client.map(case, runs, pure=False)
            index = {f.key: k for k, f in enumerate(futures)}
            for future in as_completed(futures):
                rows[index[future.key]] = future.result()
                if on_result is not None:
                    on_result(rows[index[future.key]])
        finally:
            client.close()
            cluster.close()
    return pd.DataFrame([rows[k] for k in range(len(runs))], columns=list(columns))


def summary(frame) -> list[dict]:
    """Per model (and CrowdNav method): cases, success, collisions (moving robot), struck at rest, timeouts, errors,
    mean travel time of the successes [s], and the benchmark's own scores."""
    out = []
    for (model, method), group in frame.groupby(["model", "method"], sort=False):
        wins = group[group["success"].astype(bool)]
        entry = {"model": model, **({"method": method} if (frame["benchmark"] == "crowdnav").all() else {}),
                 "cases": len(group), "success": float(group["success"].astype(bool).mean()),
                 "collisions": int(group["collision"].astype(bool).sum()),
                 "struck_at_rest": int((group["struck_at_rest"].fillna(0) > 0).sum()),
                 "timeouts": int(group["timeout"].astype(bool).sum()), "errors": int((group["error"] != "").sum()),
                 "travel_time": float(wins["travel_time"].mean()) if len(wins) else math.nan}
        if (group["benchmark"] == "dynabarn").all():
            entry.update(metric=float(group["metric"].mean()), official_score=float(group["official_score"].mean()))
        else:
            entry["discomfort"] = float(group["discomfort"].mean())
        entry["real_time_factor"] = float(group["sim_time"].sum() / group["wall_time_s"].sum())
        out.append(entry)
    return out


def markdown(frame, summarize=None) -> str:
    """The summary (``summarize(frame)``, default: summary) as a Markdown table."""
    entries = (summary if summarize is None else summarize)(frame)
    if not entries:
        return "(no cases)\n"
    keys = list(entries[0])
    lines = ["| " + " | ".join(k.replace("_", " ") for k in keys) + " |", "|" + "---|" * len(keys)]
    for entry in entries:
        lines.append("| " + " | ".join(_cell(entry[k]) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def _cell(value) -> str:
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.3g}"
    return str(value)


#: The per-case table's columns (case_rows).
CASE_COLUMNS = ("case", "model", "method", "success", "reached", "collision", "struck_at_rest", "travel_time",
                "min_clearance_moving", "evasions", "wall_time_s", "error")


def case_rows(frame, columns=CASE_COLUMNS) -> str:
    """One Markdown row per case, of ``columns``."""
    lines = ["| " + " | ".join(k.replace("_", " ") for k in columns) + " |", "|" + "---|" * len(columns)]
    for row in frame.to_dict("records"):
        lines.append("| " + " | ".join(_cell(row[k]) for k in columns) + " |")
    return "\n".join(lines) + "\n"
