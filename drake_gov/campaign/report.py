"""Campaign reports: the statistics table (Markdown) and figures of a results table."""

from __future__ import annotations

import json
import os

import numpy as np

from drake_gov._log import counted


def collided(frame):
    """(rows,) True where a run that ran touched an obstacle (its ``collision``; files written
    before that column: min clearance < 0)."""
    ran = frame["error"] == ""
    if "collision" in frame and frame["collision"].notna().all():
        return ran & frame["collision"].astype(bool)
    return ran & (frame["min_clearance"] < 0.0)


def summary(frame) -> dict:
    """Counts over all runs: runs, reached, collisions, errors."""
    ran = frame[frame["error"] == ""]
    return {"runs": int(len(frame)), "reached": int(ran["reached"].sum()),
            "collisions": int(collided(frame).sum()), "errors": int((frame["error"] != "").sum())}


#: Run settings a campaign may sweep (its axes beyond the robot): a table row per value where
#: they vary, so that runs of different periods, sensors or robust bounds are not pooled.
SWEPT = ("governor_period", "sensor_range", "sensor_fov", "disturbance", "state_error")


def _settings(frame) -> list[str]:
    """The SWEPT columns that take more than one value (NaN counts) in ``frame``."""
    return [c for c in SWEPT if c in frame and frame[c].nunique(dropna=False) > 1]


def _row_keys(keys, values, pd) -> dict:
    """The first columns of a table row: robot, order, prediction and the swept settings."""
    row = dict(zip(keys, values, strict=True))
    row["order"] = "" if pd.isna(row["order"]) else int(row["order"])
    return {k: ("-" if k in SWEPT and pd.isna(v) else v) for k, v in row.items()}


def statistics(frame):
    """Travel-time statistics per robot, order and prediction, and per value of each swept
    setting (SWEPT: periods, sensors, robust bounds) that varies (a DataFrame)."""
    import pandas as pd  # the campaign extra: loaded where used

    frame = frame.copy()
    frame["order"] = frame["order"].astype("Int64")
    frame["_collided"] = collided(frame)
    if "collision_time" not in frame:
        frame["collision_time"] = float("nan")
    keys = ["robot", "order", "prediction", *_settings(frame)]
    groups = frame.groupby(keys, dropna=False)
    rows = []
    for values, group in groups:
        ok = group[(group["error"] == "") & group["reached"]]
        t = ok["travel_time"].to_numpy(dtype=float)
        rows.append({**_row_keys(keys, values, pd),
                     "runs": len(group), "reached": int(group["reached"].sum()),
                     "collisions": int(group["_collided"].sum()),
                     "errors": int((group["error"] != "").sum()),
                     "travel time mean (s)": float(np.mean(t)) if t.size else float("nan"),
                     "median (s)": float(np.median(t)) if t.size else float("nan"),
                     "p90 (s)": float(np.percentile(t, 90)) if t.size else float("nan"),
                     "min clearance (m)": float(group["min_clearance"].min()),
                     "first collision (s)": float(group.loc[group["_collided"], "collision_time"].min())
                     if group["_collided"].any() else float("nan"),
                     # Among moving obstacles (NaN rows: static worlds): runs where a person walked into
                     # the stopped robot, and the evasions the governors took.
                     **({"runs struck at rest": int((group["struck_at_rest"] > 0).sum()),
                         "evasions": int(group["evasions"].sum())}
                        if "struck_at_rest" in group and group["struck_at_rest"].notna().any() else {})})
    return pd.DataFrame(rows)


def barn_statistics(frame):
    """BARN's table per robot, order, prediction and varying swept setting (SWEPT), over the
    BARN rows: worlds, success (reached without touching an obstacle), collision, timeout and
    error rates [%], the mean metric (0 for a failure, at most 0.5) and the mean travel time of
    successes."""
    import pandas as pd  # the campaign extra: loaded where used

    barn = frame[frame["scenario_kind"].isin(("barn", "barn_like"))].copy()
    barn["order"] = barn["order"].astype("Int64")
    rows = []
    keys = ["robot", "order", "prediction", *_settings(barn)]
    for values, group in barn.groupby(keys, dropna=False):
        ran = group["error"] == ""
        hit = collided(group)
        success = ran & group["reached"].astype(bool) & ~hit
        timeout = ran & ~group["reached"].astype(bool) & ~hit
        count = len(group)
        rows.append({**_row_keys(keys, values, pd), "worlds": count, "success %": 100.0 * success.sum() / count,
                     "collision %": 100.0 * hit.sum() / count, "timeout %": 100.0 * timeout.sum() / count,
                     "error %": 100.0 * (~ran).sum() / count,
                     "mean metric": float(group["barn_metric"].fillna(0.0).mean()),
                     "travel time (s)": float(group.loc[success, "travel_time"].mean()) if success.any()
                     else float("nan")})
    return pd.DataFrame(rows)


def figure_lines(frame) -> list[str]:
    """Lines on the robots' own figures over the runs that have them (a quadrotor's tilt,
    thrust and rotor forces against its limit), or none."""
    if "robot_figures" not in frame:
        return []
    figures = [json.loads(text) for text in frame["robot_figures"] if isinstance(text, str) and text != "{}"]
    figures = [f for f in figures if "max_rotor_force" in f]
    if not figures:
        return []
    over = sum(f["max_rotor_force"] > f["rotor_force_limit"] or f["min_rotor_force"] < 0.0 for f in figures)
    return ["", f"Quadrotor runs: {len(figures)}; max tilt {max(f['max_tilt_deg'] for f in figures):.1f} deg; "
            f"thrust {min(f['min_thrust_n'] for f in figures):.2f}-{max(f['max_thrust_n'] for f in figures):.2f} N; "
            f"rotor forces {min(f['min_rotor_force'] for f in figures):.2f}-"
            f"{max(f['max_rotor_force'] for f in figures):.2f} N; runs outside [0, the rotor limit]: {over}"]


def _table(stats) -> list[str]:
    lines = ["| " + " | ".join(stats.columns) + " |", "|" + "---|" * len(stats.columns)]
    for row in stats.itertuples(index=False):
        cells = ["-" if isinstance(v, float) and v != v else
                 f"{v:.3f}" if isinstance(v, float) and ("clearance" in c or "metric" in c) else
                 f"{v:.1f}" if isinstance(v, float) and "%" in c else
                 f"{v:.2f}" if isinstance(v, float) else str(v) for c, v in zip(stats.columns, row, strict=False)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def markdown(frame) -> str:
    """The summary line and the statistics table as Markdown (and BARN's table when
    the campaign ran BARN worlds)."""
    counts = summary(frame)
    stats = statistics(frame)
    lines = [f"{counted(counts['runs'], 'run')}: {counts['reached']} reached, "
             f"{counted(counts['collisions'], 'collision')}, {counted(counts['errors'], 'error')}", ""] + _table(stats)
    if "scenario_kind" in frame and frame["scenario_kind"].isin(("barn", "barn_like")).any():
        lines += ["", "BARN (success: reached without a collision; metric: BARN's, at most 0.5):", ""]
        lines += _table(barn_statistics(frame))
    lines += figure_lines(frame)
    if "method" in frame and (frame["method"].fillna("") != "").any():
        from drake_gov.baselines.compare import summary_table  # only a comparison's report (it loads Drake)

        compared = frame[(frame["method"].fillna("") != "") & (frame["error"] == "")]
        lines += ["", "Comparison (outcomes from the logged trajectories; step: what a method adds to the "
                  "PhD law per control step):", "", summary_table(compared.to_dict("records"))]
    failed = frame[(frame["error"] != "") | ~frame["reached"].astype(bool)]
    if len(failed):
        lines += ["", "Failures:", ""]
        for row in failed.itertuples(index=False):
            what = row.error or f"did not reach the goal in {row.t_final:g} s"
            order = "" if row.order is None or row.order != row.order else f" order {int(row.order)}"
            lines.append(f"- {row.scenario} {row.robot}{order} {row.prediction}: {what}")
    return "\n".join(lines) + "\n"


def speedups(frame):
    """Lyapunov / Vandermonde travel-time ratio per (scenario, robot, order) where both reached."""
    done = frame[frame["reached"].astype(bool) & (frame["error"] == "")].copy()
    # A label, not a number: robots without an order group too (pivot_table drops NA keys).
    done["order"] = done["order"].astype("Int64").astype(str)
    pivot = done.pivot_table(index=["scenario", "robot", "order"], columns="prediction", values="travel_time")
    if not {"lyapunov", "vandermonde"} <= set(pivot.columns):
        return pivot.iloc[:0, :0]
    return (pivot["lyapunov"] / pivot["vandermonde"]).dropna()


def write_report(frame, out_dir: str) -> list[str]:
    """Writes report.md and the figures into ``out_dir``; returns the files written."""
    from matplotlib.figure import Figure  # matplotlib loads only when a report is drawn

    os.makedirs(out_dir, exist_ok=True)
    written = []
    path = os.path.join(out_dir, "report.md")
    with open(path, "w", encoding="utf-8") as f:
        f.write(markdown(frame))
    written.append(path)
    ok = frame[(frame["error"] == "") & frame["reached"].astype(bool)]
    from matplotlib.ticker import MaxNLocator  # (as above)

    fig = Figure(figsize=(10, 4.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    labels, data = [], []
    for (robot, order, prediction), group in ok.groupby(["robot", "order", "prediction"], dropna=False):
        labels.append(f"{robot} n={int(order)} {prediction}" if order == order and order is not None
                      else f"{robot} {prediction}")
        data.append(group["travel_time"].to_numpy(dtype=float))
    if data:
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=45, ha="right")
    ax.set_ylabel("travel time [s]")
    ax.set_title("Travel time per robot and prediction")
    ax.grid(alpha=0.3)
    written.append(os.path.join(out_dir, "travel_times.png"))
    fig.savefig(written[-1], dpi=100)
    fig = Figure(figsize=(10, 4), layout="constrained")
    left, right = fig.subplots(1, 2)
    ratio = speedups(frame)
    if len(ratio):
        left.hist(ratio.to_numpy(dtype=float), bins=30, color="#ff7f0e")
    left.set_xlabel("Lyapunov / Vandermonde travel time (per world and order)")
    left.set_ylabel("count")
    ran = frame[frame["error"] == ""]
    right.hist(ran["min_clearance"].to_numpy(dtype=float), bins=40, color="#1f4fd6")
    right.axvline(0.0, color="red", lw=1)
    right.set_xlabel("min clearance along the run [m] (red: collision)")
    right.set_ylabel("count")
    for ax in (left, right):
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    written.append(os.path.join(out_dir, "speedup_clearance.png"))
    fig.savefig(written[-1], dpi=100)
    if "method" in frame and (frame["method"].fillna("") != "").any():
        from drake_gov.baselines.figure import comparison_figure  # (as above)

        written.append(os.path.join(out_dir, "comparison.png"))
        comparison_figure(frame[(frame["method"].fillna("") != "") & (frame["error"] == "")].to_dict("records"),
                          written[-1])
    return written
