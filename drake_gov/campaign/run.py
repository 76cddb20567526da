"""Running a campaign on Dask (or in this process), rows written as they arrive.

Tasks carry plain configuration only (``spec.expand``), one task per scenario
with all of its runs: each world is built once, on one worker, and cached
there (a ``Scenario`` holds a SceneGraph and a solver and does not pickle). Rows are appended to a journal next to the
output file as they arrive and the Parquet file is rewritten every
``FLUSH_EVERY`` rows and at the end, so a crash or Ctrl-C loses no finished
run, and ``resume=True`` skips the runs already written.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time

from drake_gov import simulate
from drake_gov._validation import InputError
from drake_gov.campaign.cluster import (  # noqa: F401 (connect, local_client: re-exported)
    CONNECT_TIMEOUT,
    QUIET_WORKERS,
    WORKER_LIFETIME,
    _mute_dask_logs,
    _mute_dask_on_interrupt,
    check_interrupt,
    connect,
    local_client,
)
from drake_gov.campaign.spec import (
    BARN_KINDS,
    campaign_id,
    check_runs,
    expand,
    load_campaign,
    robot_config,
    robot_labels,
    run_id,
    scenario_label,
)
from drake_gov.planners.free_space import path_length
from drake_gov.robust.bounds import RobustBounds
from drake_gov.scenarios.sources import build_scenario
from drake_gov.sensing.params import SensorParams

#: Columns of a campaign's table, inputs first.
INPUTS = ("run_id", "scenario", "scenario_kind", "seed", "dim", "obstacles", "robot_radius", "robot",
          "order", "prediction", "governor_gain", "governor_period", "t_final", "sensor_range", "sensor_fov",
          "method", "disturbance", "state_error", "slip")
OUTPUTS = ("travel_time", "reached", "collision", "collision_time", "min_clearance", "max_speed", "sim_time",
           "wall_time_s", "steps", "warnings", "error", "path_length", "barn_metric", "replans", "robot_figures",
           "struck_at_rest", "evasions", "min_clearance_moving", "robust_margin")
#: A comparison's figures (baselines.compare.CAMPAIGN_COLUMNS), in the rows of runs with a method.
COMPARISON = ("outcome", "carrot_speed", "max_input", "input_energy", "qp_infeasible", "switches",
              "step_median_us", "step_p95_us")
COLUMNS = INPUTS + OUTPUTS + COMPARISON
#: Columns added since the first results files (maps, BARN, sensing): a report fills them in.
ADDED = ("sensor_range", "sensor_fov", "path_length", "barn_metric", "replans", "robot_figures", "method",
         "collision", "collision_time", "governor_period", "struck_at_rest", "evasions",
         "min_clearance_moving", "disturbance", "state_error", "robust_margin") + COMPARISON
#: Rows between rewrites of the Parquet file (the journal has every row at once).
FLUSH_EVERY = 100
#: Scenarios a worker keeps built (a random world's SceneGraph costs milliseconds to seconds).
CACHE_SIZE = 64
_SCENARIOS: dict = {}


def _scenario(entry: dict):
    key = json.dumps(entry, sort_keys=True)
    found = _SCENARIOS.get(key)
    if found is None:
        found = build_scenario(entry)  # the entry's world source (scenarios.sources)
        if len(_SCENARIOS) >= CACHE_SIZE:
            _SCENARIOS.clear()
        _SCENARIOS[key] = found
    return found


def _inputs(run: dict) -> dict:
    s, r = run["scenario"], run["robot"]
    labels = robot_labels(r)
    return {"run_id": run["run_id"], "scenario": scenario_label(s), "scenario_kind": s["kind"], "seed": s.get("seed"),
            "dim": s.get("dim"), "obstacles": s.get("obstacles"), "robot_radius": s.get("robot_radius"),
            "robot": r["kind"], "order": labels.get("order"), "prediction": labels["prediction"],
            "governor_gain": math.nan if run["governor_gain"] is None else run["governor_gain"],
            "governor_period": run.get("governor_period", math.nan),
            "t_final": run["t_final"],
            "sensor_range": run["sensor"]["range"] if "sensor" in run else math.nan,
            "sensor_fov": run["sensor"]["fov"] if "sensor" in run else math.nan, "method": run.get("method", ""),
            **{k: run["robust"][k] if "robust" in run else math.nan for k in ("disturbance", "state_error", "slip")}}


def run_one(run: dict) -> dict:
    """One governed run from its plain configuration; an exception becomes the row's ``error``."""

    row = _inputs(run)
    began = time.perf_counter()
    try:
        scenario = _scenario(run["scenario"])
        length = path_length(scenario.path)
        row.update(dim=scenario.dim, robot_radius=scenario.world.robot_radius, path_length=length)
        if run["governor_gain"] is None:  # the campaign gave no gains: the scenario's own
            row["governor_gain"] = float(scenario.config.governor_gain)
        sensor = SensorParams(**run["sensor"]) if "sensor" in run else None
        if "method" in run:  # a comparison's run (baselines)
            from drake_gov.baselines import compare  # only a comparison loads the baselines (OSQP)

            method = compare.campaign_run(scenario, robot_config(run["robot"]), run)
            result = method.result
            row.update(compare.campaign_figures(method, scenario))
        else:
            bounds = RobustBounds(**run["robust"]) if "robust" in run else None
            result = simulate(scenario, robot_config(run["robot"]), config=scenario.config.replace(robust=bounds),
                              t_final=run["t_final"], governor_gain=run["governor_gain"],
                              governor_period=run.get("governor_period"), sensor=sensor)
        row.update(travel_time=math.nan if result.travel_time is None else float(result.travel_time),
                   reached=bool(result.reached), collision=bool(result.collision),
                   collision_time=math.nan if result.collision_time is None else float(result.collision_time),
                   min_clearance=float(result.min_clearance),
                   max_speed=float(result.max_speed), sim_time=float(result.sim_time),
                   wall_time_s=float(result.wall_time_s), steps=int(result.steps),
                   warnings="; ".join(result.warnings), error="", barn_metric=math.nan,
                   replans=math.nan if result.sensing is None else result.sensing["replans"],
                   # The robot's own figures (a quadrotor's tilt, thrust, rotor forces) as JSON text.
                   robot_figures=json.dumps(result.robot_figures or {}, sort_keys=True),
                   # Among moving obstacles (navigation.moving_figures): NaN for a static world.
                   **{k: math.nan if result.moving is None else float(result.moving[k])
                      for k in ("struck_at_rest", "evasions", "min_clearance_moving")},
                   robust_margin=math.nan if result.robust is None else result.robust["robust_margin_m"])
        if run["scenario"]["kind"] in BARN_KINDS:
            from drake_gov.scenarios.barn import barn_metric  # (as above)

            # BARN counts a run that touched an obstacle as a failure.
            row["barn_metric"] = barn_metric(result.reached and not result.collision, result.travel_time, length)
    except Exception as error:  # noqa: BLE001 (a failed run is a row, the campaign goes on)
        row.update(travel_time=math.nan, reached=False, collision=False, collision_time=math.nan,
                   min_clearance=math.nan, max_speed=math.nan,
                   sim_time=math.nan, wall_time_s=time.perf_counter() - began, steps=0, warnings="",
                   error=f"{type(error).__name__}: {error}", barn_metric=math.nan, replans=math.nan,
                   robot_figures="{}", struck_at_rest=math.nan, evasions=math.nan, min_clearance_moving=math.nan,
                   robust_margin=math.nan)
        row.setdefault("path_length", math.nan)
    return row


def run_batch(runs: list) -> list:
    """Runs that share a scenario, in one task: the world is built once, on one worker."""
    return [run_one(run) for run in runs]


def _batches(todo: list) -> list:
    """The runs grouped by scenario, in campaign order."""
    groups: dict = {}
    for run in todo:
        groups.setdefault(json.dumps(run["scenario"], sort_keys=True), []).append(run)
    return list(groups.values())


def read_rows(out) -> dict:
    """{run_id: row} already in ``out`` (the Parquet file and its journal)."""
    rows = {}
    if out and os.path.exists(out):
        import pandas as pd  # the campaign extra: loaded where used

        for row in pd.read_parquet(out).to_dict("records"):
            rows[row["run_id"]] = row
    journal = f"{out}.journal.jsonl" if out else None
    if journal and os.path.exists(journal):
        with open(journal, encoding="utf-8") as f:
            for line in f:
                if line.strip():
                    try:
                        row = json.loads(line)
                    except json.JSONDecodeError:  # a line cut by a crash
                        continue
                    rows[row["run_id"]] = row
    return rows


class _Writer:
    """Appends rows to ``out``'s journal at once and rewrites the Parquet file now and then."""

    def __init__(self, out, rows: dict, identity: str = ""):
        self.out, self.rows, self.pending, self.identity = out, rows, 0, identity
        self.journal = open(f"{out}.journal.jsonl", "a", encoding="utf-8") if out else None

    def add(self, row: dict) -> None:
        self.rows[row["run_id"]] = row
        if self.journal is None:
            return
        self.journal.write(json.dumps(row) + "\n")
        self.journal.flush()
        os.fsync(self.journal.fileno())
        self.pending += 1
        if self.pending >= FLUSH_EVERY:
            self.flush()

    def flush(self) -> None:
        if self.out is None:
            return
        write_parquet(table(list(self.rows.values())), f"{self.out}.tmp", self.identity)
        os.replace(f"{self.out}.tmp", self.out)
        self.pending = 0

    def close(self, complete: bool) -> None:
        if self.journal is None:
            return
        self.flush()
        self.journal.close()
        if complete:
            os.remove(f"{self.out}.journal.jsonl")


#: Parquet metadata key that holds the campaign's identity (spec.campaign_id).
IDENTITY_KEY = b"drake_gov.campaign_id"


def write_parquet(frame, path, identity: str) -> None:
    """Writes a results table with the campaign's identity in the file's metadata."""
    import pyarrow as pa  # the campaign extra: loaded where used
    import pyarrow.parquet as pq  # the campaign extra: loaded where used

    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = dict(arrow.schema.metadata or {})
    metadata[IDENTITY_KEY] = identity.encode()
    pq.write_table(arrow.replace_schema_metadata(metadata), path)


def stored_identity(path) -> str | None:
    """The campaign identity stored in a results file, or None (not a campaign's file)."""
    import pyarrow.parquet as pq  # the campaign extra: loaded where used

    try:
        metadata = pq.read_schema(path).metadata or {}
    except (OSError, ValueError):
        return None
    value = metadata.get(IDENTITY_KEY)
    return None if value is None else value.decode()


def check_resume(out, runs: list, identity: str) -> None:
    """Refuses to resume into ``out`` when it holds another campaign's results."""
    if out and os.path.exists(out):
        stored = stored_identity(out)
        if stored != identity:
            raise InputError(f"--resume: {out} holds the results of another campaign (or is not a "
                             "campaign's results file); give a new --out, or run without --resume "
                             "to start over")
    ids = {r["run_id"] for r in runs}
    foreign = [k for k in read_rows(out) if k not in ids]
    if foreign:
        raise InputError(f"--resume: {out} has {len(foreign)} runs that are not in this campaign; "
                         "give a new --out, or run without --resume to start over")


def table(rows: list):
    """A pandas DataFrame of rows with the campaign's columns, in order."""
    import pandas as pd  # the campaign extra: loaded where used

    return pd.DataFrame(rows, columns=list(COLUMNS))


def run_campaign(spec, client=None, *, workers: int | None = None, out=None, resume: bool = False,
                 serial: bool = False, on_result=None):
    """Runs every run of a campaign and returns one row per run (a pandas DataFrame).

    Args:
        spec: a CampaignSpec, or the path of a campaign file.
        client: a ``dask.distributed.Client`` (e.g. ``Client("tcp://scheduler:8786")``)
            to run on; None starts a LocalCluster of ``workers`` processes (default:
            one per core) for this campaign.
        workers: LocalCluster size when ``client`` is None.
        out: a .parquet file the rows are written to as they arrive (with a
            journal beside it until the campaign completes), or None.
        resume: skip the runs already in ``out``.
        serial: run in this process, one after another (no Dask).
        on_result: called with each row as it arrives.

    Returns:
        DataFrame with the inputs, travel_time, reached, min_clearance,
        max_speed, sim_time, wall_time_s, steps, warnings and error, in the
        campaign's order.
    """

    if isinstance(spec, (str, os.PathLike)):
        spec = load_campaign(spec)
    runs = expand(spec)
    check_runs(runs)
    identity = campaign_id(runs)
    if resume:
        check_resume(out, runs, identity)
    order = list(dict.fromkeys(r["run_id"] for r in runs))
    todo = list({r["run_id"]: r for r in runs}.values())
    rows = read_rows(out) if resume else {}
    if out and not resume:
        for stale in (out, f"{out}.journal.jsonl"):
            if os.path.exists(stale):
                os.remove(stale)
    todo = [r for r in todo if r["run_id"] not in rows]
    writer = _Writer(out, rows, identity)
    complete = False
    try:
        if serial:
            for batch in _batches(todo):
                for row in run_batch(batch):
                    writer.add(row)
                    if on_result is not None:
                        on_result(row)
        else:
            _run_on_dask(todo, client, workers, writer, on_result)
        complete = True
    finally:
        writer.close(complete)
    return table([rows[k] for k in order if k in rows])


def _run_on_dask(todo, client, workers, writer, on_result) -> None:
    from distributed import as_completed  # the campaign extra: loaded where used

    own = client is None
    cluster = None
    previous = _mute_dask_on_interrupt()  # before the cluster starts: a Ctrl-C while it does is caught too
    try:
        if own:
            client, cluster = local_client(workers)
        check_interrupt()  # pressed while the workers started, its exception swallowed there
        # One task per scenario (its world is built once), named by its runs so
        # that a resubmitted campaign maps to the same tasks.
        batches = _batches(todo)
        keys = [f"runs-{run_id({'ids': [r['run_id'] for r in batch]})}" for batch in batches]
        futures = client.map(run_batch, batches, key=keys)
        for future in as_completed(futures):
            check_interrupt()
            for row in future.result():
                writer.add(row)
                if on_result is not None:
                    on_result(row)
    except KeyboardInterrupt:
        _mute_dask_logs()
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        if own and client is not None:  # None: interrupted while the cluster started
            client.close()
            cluster.close()
