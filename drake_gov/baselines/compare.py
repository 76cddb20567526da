"""The comparison's figures of one run, the same for every method, and its table.

Every figure comes from the logged trajectory (navigation's LOG_PERIOD), not from
a method's own bookkeeping: collision from the clearance of the logged positions
(the same rule as ``simulate``), deadlock from the logged speeds
(baselines.run.deadlock_time), the input from the plant's logged input.
"""

from __future__ import annotations

import math

import numpy as np

from drake_gov.baselines.params import BaselineParams
from drake_gov.baselines.run import MethodRun, comparison_robot, deadlock_time, run_method

#: A row's columns, in table order.
COLUMNS = ("scenario", "order", "method", "speed", "outcome", "travel_time", "min_clearance", "max_input",
           "input_energy", "qp_infeasible", "switches", "step_median_us", "step_p95_us", "wall_time_s")


def outcome(run: MethodRun, goal) -> str:
    """"collision" (any logged clearance < 0), else "reached", else "deadlock"
    (stalled DEADLOCK_TIME away from the goal), else "timeout"."""
    result = run.result
    if result.collision:
        return "collision"
    if result.reached:
        return "reached"
    if deadlock_time(result.times, result.speeds, result.positions, goal) is not None:
        return "deadlock"
    return "timeout"


def comparison_row(run: MethodRun, scenario) -> dict:
    """The figures of one run (see COLUMNS; times in s, clearances in m, step times in us).

    max_input: max_t ||u|| [m/s^n]; input_energy: the trapezoid integral of ||u||^2 dt;
    step_*: what the method adds to the PhD law per control step (MethodRun.step_times),
    NaN where it adds nothing.
    """
    result = run.result
    norms = np.linalg.norm(run.inputs, axis=1)
    squares = norms ** 2
    energy = float(np.sum(0.5 * (squares[1:] + squares[:-1]) * np.diff(result.times)))  # the trapezoid rule
    steps = run.step_times
    log = run.filter_log
    return {
        "scenario": scenario.name, "order": result.order, "method": run.method,
        "speed": math.nan if run.speed is None else float(run.speed),
        "outcome": outcome(run, scenario.goal),
        "travel_time": math.nan if result.travel_time is None else float(result.travel_time),
        "min_clearance": float(result.min_clearance), "max_input": float(norms.max()), "input_energy": energy,
        "qp_infeasible": math.nan if log is None else int(log.infeasible),
        "switches": math.nan if log is None else int(log.switches),
        "step_median_us": math.nan if steps is None or not steps.size else float(np.median(steps) * 1e6),
        "step_p95_us": math.nan if steps is None or not steps.size else float(np.percentile(steps, 95) * 1e6),
        "wall_time_s": float(result.wall_time_s),
    }


def format_table(rows: list[dict]) -> str:
    """A plain-text table of comparison rows."""
    head = ("scenario", "n", "method", "v m/s", "outcome", "time s", "clear m", "max|u|", "int|u|^2",
            "infeas", "switch", "step us", "p95 us")
    keys = ("scenario", "order", "method", "speed", "outcome", "travel_time", "min_clearance", "max_input",
            "input_energy", "qp_infeasible", "switches", "step_median_us", "step_p95_us")
    table = [list(head)]
    for row in rows:
        cells = []
        for key in keys:
            value = row.get(key)
            if value is None:
                cells.append("-")
            elif isinstance(value, float):
                cells.append("-" if math.isnan(value) else f"{value:.3g}" if key != "min_clearance" else f"{value:.3f}")
            else:
                cells.append(str(value))
        table.append(cells)
    widths = [max(len(line[k]) for line in table) for k in range(len(head))]
    # Text left-aligned (scenario, method, outcome), numbers right-aligned, each column as wide as its widest.
    left = {0, 2, 4}
    return "\n".join("  ".join(c.ljust(w) if k in left else c.rjust(w) for k, (c, w) in
                               enumerate(zip(line, widths, strict=True))).rstrip() for line in table)


def campaign_run(scenario, robot, run: dict) -> MethodRun:
    """A campaign run's method (``run["method"]``, with ``run["baseline"]``'s parameters)."""
    params = BaselineParams(**run["baseline"]).check() if "baseline" in run else BaselineParams()
    return run_method(scenario, comparison_robot(scenario, robot), run["method"], params, t_final=run["t_final"],
                      governor_gain=run["governor_gain"])


#: The comparison's columns a campaign row adds (COLUMNS less those a row has anyway).
CAMPAIGN_COLUMNS = ("outcome", "carrot_speed", "max_input", "input_energy", "qp_infeasible", "switches",
                    "step_median_us", "step_p95_us")


def campaign_figures(run: MethodRun, scenario) -> dict:
    """The CAMPAIGN_COLUMNS of a campaign row."""
    row = comparison_row(run, scenario)
    row["carrot_speed"] = row.pop("speed")
    return {k: row[k] for k in CAMPAIGN_COLUMNS}


def summarize(rows: list[dict]) -> list[dict]:
    """Per method (and order, where rows have one): runs, outcome rates [%], mean travel time of
    the runs that arrived [s], the median over worlds of its travel time over the governor's
    where both arrived (``time_vs_governor``), median and lowest minimum clearance [m], median
    step time [us]."""
    groups: dict = {}
    governed = {}  # (scenario, order) -> the governor's travel time, where it arrived
    for row in rows:
        groups.setdefault((row["method"], row.get("order")), []).append(row)
        if row["method"] == "governor" and row["outcome"] == "reached":
            governed[(row["scenario"], row.get("order"))] = row["travel_time"]
    out = []
    for (method, order), group in sorted(groups.items(), key=lambda item: (str(item[0][1]), item[0][0])):
        outcomes = [r["outcome"] for r in group]
        arrived = [r["travel_time"] for r in group if r["outcome"] == "reached"]
        clearances = np.array([r["min_clearance"] for r in group], dtype=float)
        steps = np.array([r["step_median_us"] for r in group], dtype=float)
        infeasible = np.array([r["qp_infeasible"] for r in group], dtype=float)
        ratios = [r["travel_time"] / governed[(r["scenario"], r.get("order"))] for r in group
                  if r["outcome"] == "reached" and (r["scenario"], r.get("order")) in governed]
        out.append({"method": method, "order": order, "runs": len(group),
                    "time_vs_governor": float(np.median(ratios)) if ratios else math.nan,
                    **{f"{o}_pct": 100.0 * outcomes.count(o) / len(group)
                       for o in ("reached", "collision", "deadlock", "timeout")},
                    "mean_travel_time": float(np.mean(arrived)) if arrived else math.nan,
                    "median_min_clearance": float(np.median(clearances)), "lowest_clearance": float(clearances.min()),
                    "median_step_us": float(np.nanmedian(steps)) if np.isfinite(steps).any() else math.nan,
                    "qp_infeasible": float(np.nansum(infeasible)) if np.isfinite(infeasible).any() else math.nan})
    return out


def summary_table(rows: list[dict]) -> str:
    """A Markdown table of :func:`summarize`."""
    lines = ["| method | n | runs | reached | collision | deadlock | timeout | mean time s | time / governor's | "
             "median clearance m | lowest clearance m | step us | QP infeasible |", "|" + "---|" * 13]
    for s in summarize(rows):
        def cell(v, digits=3):
            return "-" if isinstance(v, float) and math.isnan(v) else f"{v:.{digits}g}"
        order = "-" if s["order"] is None or s["order"] != s["order"] else s["order"]
        lines.append(f"| {s['method']} | {order} | {s['runs']} | {s['reached_pct']:.1f}% | "
                     f"{s['collision_pct']:.1f}% | {s['deadlock_pct']:.1f}% | {s['timeout_pct']:.1f}% | "
                     f"{cell(s['mean_travel_time'])} | {cell(s['time_vs_governor'])} | "
                     f"{cell(s['median_min_clearance'])} | {cell(s['lowest_clearance'])} | "
                     f"{cell(s['median_step_us'])} | {cell(s['qp_infeasible'])} |")
    return "\n".join(lines)
