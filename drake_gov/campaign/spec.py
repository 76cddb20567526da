"""Campaign files: what to run, as dataclasses loaded with ``yaml_load_typed``, expanded to runs.

    name: small
    scenarios:
      - cluttered                                   # a built-in name or a scenario file path
      - !RandomWorlds {seeds: [0, 1, 2], dim: 2, obstacles: [10, 25], robot_radius: [0.1, 0.4]}
      - !BarnWorlds {paths: [barn/worlds]}          # BARN .world files, or folders of them
      - !BarnLike {count: 50, fill: 0.25, smoothing: 1}   # generated BARN-like worlds
      - !MovingWorlds {count: 50, movers: [2, 4], speed: [0.5, 1.5]}   # people crossing the path
    robots:                                         # a robot (as in scenario files) and its sweep
      - {orders: [1, 2, 3], predictions: [lyapunov, vandermonde]}   # the integrator chain
      - {robot: !Unicycle {heading: 0.0}, predictions: [icecream, truncated_icecream]}
    governor_gains: [4.0]                           # optional (default: each scenario's own)
    governor_periods: [0.05]                        # optional: sampled-data governors, per period
    robust: [{state_error: 0.02}, {disturbance: 0.1}]   # optional: robust bounds (needs governor_periods)
    sensors: [{range: 4.0}, {range: 2.0, fov: 270}]  # optional: every world unknown, per sensor
    methods: [governor, cbf_qp, constant_speed]     # optional: a comparison (baselines), per method
    baselines: {cbf_speed: 1.0}                     # optional: the baselines' parameters
    t_final: 300

Each ``robots`` item is a robot configuration of any registered kind
(``robot: !Tag {...}``, the first kind needs no tag) swept over ``orders`` and
``predictions`` where the kind takes them (drake_gov.robots.registry).
A ``RandomWorlds`` entry gives ``seeds`` (or ``count`` seeds from ``first_seed``);
``obstacles`` and ``robot_radius`` are [min, max] ranges, each world drawing
its own from its seed. ``BarnWorlds`` and ``BarnLike`` are BARN benchmark worlds
(drake_gov.scenarios.barn; a robot radius each, the Jackal's 0.25 m by default):
their rows carry BARN's metric. The campaign is the product of scenarios x robots x
gains; each run is a plain dict (picklable, no Drake objects) with a stable
``run_id``.
"""


import dataclasses
import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from typing import Union

from drake_gov._validation import InputError
from drake_gov.baselines.params import BaselineParams, check_methods
from drake_gov.campaign.entries import (  # noqa: F401 (BarnLike, BarnWorlds, barn_files: re-exported)
    BarnLike,
    BarnWorlds,
    MovingWorlds,
    RandomWorlds,
    barn_files,
    barn_scenarios,
    moving_scenarios,
    random_scenarios,
)
from drake_gov.config import load_typed, read_text
from drake_gov.navigation.run_config import DEFAULT_T_FINAL
from drake_gov.robots import registry
from drake_gov.robust.bounds import RobustBounds
from drake_gov.scenarios import SCENARIOS
from drake_gov.scenarios.sources import parse_source, world_source
from drake_gov.sensing.params import SensorParams

#: Scenario kinds of BARN worlds (their rows carry BARN's metric).
BARN_KINDS = ("barn", "barn_like")


@dataclass
class RobotEntry:
    """One ``robots:`` item: a robot configuration (any registered kind's schema,
    the first needs no tag) swept over ``orders`` and ``predictions`` (each
    empty for the configuration's own)."""

    robot: registry.schema_union() = field(default_factory=registry.robot_kinds()[0].schema)
    orders: list[int] = field(default_factory=list)
    predictions: list[str] = field(default_factory=list)


@dataclass
class CampaignSpec:
    """The schema of a campaign file (see the module docstring)."""

    name: str = ""  # "" for the file's name
    scenarios: list[Union[str, RandomWorlds, BarnWorlds, BarnLike, MovingWorlds]] = field(default_factory=list)
    robots: list[RobotEntry] = field(default_factory=list)
    #: Governor gains k_g [1/s] (an axis; empty: each scenario's own, its file's or the built-in's
    #: governor.DEFAULT_GOVERNOR_GAIN, and BARN worlds' barn.GOVERNOR_GAIN, chosen for BARN's metric).
    governor_gains: list[float] = field(default_factory=list)
    #: Sampled-data governor periods T [s] (an axis; empty: the continuous governor).
    governor_periods: list[float] = field(default_factory=list)
    #: Robust bounds (robust.RobustBounds; an axis; empty: the exact model).
    robust: list[RobustBounds] = field(default_factory=list)
    #: Range sensors to run every world unknown with (an axis; empty: the world known).
    sensors: list[SensorParams] = field(default_factory=list)
    #: Methods to compare (baselines.params.METHODS; an axis; empty: the governor alone).
    methods: list[str] = field(default_factory=list)
    baselines: BaselineParams = field(default_factory=BaselineParams)
    t_final: float = DEFAULT_T_FINAL


class CampaignError(InputError):
    """A campaign file that cannot be run: names the file, the entry and the reason."""


def load_campaign(path) -> CampaignSpec:
    """Reads and checks a campaign file (errors name the entry)."""

    source = str(path)
    spec = load_typed(campaign_schema(), read_text(path, "campaign", CampaignError), source, CampaignError)
    try:
        runs = expand(spec, base=os.path.dirname(os.path.abspath(source)))
        check_runs(runs)
    except ValueError as error:
        raise CampaignError(f"{source}: {error}") from None
    if not spec.name:
        spec.name = os.path.splitext(os.path.basename(source))[0]
    return spec


def campaign_schema():
    """CampaignSpec with every registered robot kind in ``robots[].robot``
    (CampaignSpec itself while only the built-in kinds are registered)."""
    entry = registry.with_registered_robots(RobotEntry)
    if entry is RobotEntry:
        return CampaignSpec
    if entry not in _SPECS:  # the same schema, its robot entries the widened ones
        _SPECS[entry] = dataclasses.make_dataclass(
            "CampaignSpec", [("robots", list[entry], field(default_factory=list))], bases=(CampaignSpec,))
    return _SPECS[entry]


#: CampaignSpec schemas by their (widened) robot entry class.
_SPECS: dict = {}


def robot_config(robot: dict):
    """The robot configuration of a run's plain robot dict {"kind", "config"}."""
    return registry.robot_kind(robot["kind"]).schema(**robot["config"])


def scenario_label(entry: dict) -> str:
    """A run's scenario as a short label (a built-in's name, a file's path, random2d-SEED,
    a BARN file's name, barn_like-SEED)."""
    return world_source(entry["kind"]).label(entry)


def check_runs(runs: list) -> None:
    """Checks every run's configuration before the first one starts: each scenario
    file loads (its path is clear of obstacles) and each robot builds in each
    scenario's dimension (a unicycle needs 2-D). Random worlds are generated by
    the workers; only their dimension is checked here.

    Raises:
        ValueError: naming the scenario and the robot.
    """

    dims = {}
    for run in runs:
        entry = run["scenario"]
        key = json.dumps(entry, sort_keys=True)
        if key not in dims:
            dims[key] = world_source(entry["kind"]).dim(entry)
        robot = run["robot"]
        kind = registry.robot_kind(robot["kind"])
        if run.get("method", "governor") != "governor" and run["method"] not in kind.baselines:
            raise InputError(f"methods: the {kind.name} robot declares no {run['method']} baseline "
                             f"(it supports {', '.join(kind.baselines) or 'none'})")
        if "method" in run and dims[key] != 2:
            raise InputError(f"methods: the comparison runs in 2-D worlds; {scenario_label(entry)} is "
                             f"{dims[key]}-D")
        try:
            registry.make_robot(robot_config(robot), dims[key])
        except ValueError as error:
            raise InputError(f"{robot_label(robot)} on {scenario_label(entry)}: {error}") from None


def campaign_id(runs: list) -> str:
    """The identity of a campaign: a hash of its runs' ids (stored in its results file)."""
    return run_id({"ids": sorted({r["run_id"] for r in runs})})


def robot_labels(robot: dict) -> dict:
    """{"order", "prediction"} of a run's plain robot dict, for its row."""
    kind = registry.robot_kind(robot["kind"])
    return kind.labels(robot_config(robot))


def robot_label(robot: dict) -> str:
    """A run's robot as a short label ("integrator_chain order 2 lyapunov")."""
    labels = robot_labels(robot)
    order = f" order {labels['order']}" if labels.get("order") is not None else ""
    return f"{robot['kind']}{order} {labels['prediction']}"


def _robots(entry, index: int) -> list[dict]:
    """The plain robot dicts {"kind", "config"} of a robots: item (its sweep expanded)."""
    where = f"robots[{index}]"
    kind = registry.kind_of(entry.robot)
    sweeps = []
    for axis, values in (("order", entry.orders), ("prediction", entry.predictions)):
        if values and axis not in kind.takes:
            raise InputError(f"{where}: the {kind.name} robot takes no {axis}s")
        sweeps.append([(axis, v) for v in values] or [(axis, None)])
    robots = []
    for (_, order), (_, prediction) in itertools.product(*sweeps):
        try:
            config = kind.configure(entry.robot, {"order": order, "prediction": prediction})
        except ValueError as error:
            raise InputError(f"{where}: {error}") from None
        if "order" in kind.takes and (not isinstance(config.order, int) or config.order < 1):
            raise InputError(f"{where}: orders must be >= 1, got {config.order}")
        robots.append({"kind": kind.name, "config": dataclasses.asdict(config)})
    return robots


def run_id(run: dict) -> str:
    """A stable key of a run's inputs (for resuming and for Dask task names)."""
    text = json.dumps({k: v for k, v in run.items() if k != "run_id"}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def expand(spec: CampaignSpec, base: str = ".") -> list[dict]:
    """Every run of the campaign (scenarios x robots x gains x periods), as plain dicts.

    Raises:
        ValueError: an empty expansion, an unknown scenario, a parameter out of range.
    """

    scenarios = []
    for index, entry in enumerate(spec.scenarios):
        if isinstance(entry, str):
            sourced = parse_source(entry)  # NAME:ARG of a registered world source
            if entry in SCENARIOS:
                scenarios.append({"kind": "builtin", "name": entry})
            elif sourced is not None:
                scenarios.append(sourced)
            else:
                path = entry if os.path.isabs(entry) else os.path.join(base, entry)
                if not os.path.exists(path):
                    raise InputError(f"scenarios[{index}]: {entry!r} is neither a built-in scenario "
                                     f"({', '.join(sorted(SCENARIOS))}) nor an existing scenario file")
                scenarios.append({"kind": "file", "path": os.path.abspath(path)})
        elif isinstance(entry, RandomWorlds):
            scenarios.extend(random_scenarios(entry, index))
        elif isinstance(entry, MovingWorlds):
            scenarios.extend(moving_scenarios(entry, index))
        else:
            scenarios.extend(barn_scenarios(entry, index, base))
    robots = [r for index, entry in enumerate(spec.robots) for r in _robots(entry, index)]
    for gain in spec.governor_gains:
        if not (math.isfinite(gain) and gain > 0):
            raise InputError(f"governor_gains must be numbers > 0, got {gain}")
    if not (math.isfinite(spec.t_final) and spec.t_final > 0):
        raise InputError(f"t_final must be a number > 0, got {spec.t_final}")
    sensors = _checked("sensors", spec.sensors)
    gains = [float(g) for g in spec.governor_gains] or [None]  # None: the scenario's own (run_one)
    runs = [{"scenario": s, "robot": r, "governor_gain": g, "t_final": float(spec.t_final)}
            for s in scenarios for r in robots for g in gains]
    for period in spec.governor_periods:
        if not (math.isfinite(period) and period > 0):
            raise InputError(f"governor_periods must be numbers > 0 [s], got {period}")
    if spec.governor_periods:  # (as sensors below: a run with the continuous governor keeps its id)
        if spec.methods:
            raise InputError("governor_periods: a comparison runs the continuous-time governor; "
                             "remove methods or governor_periods")
        runs = [{**run, "governor_period": float(t)} for run in runs for t in spec.governor_periods]
    if spec.robust:  # (as sensors: a run without bounds has no key and keeps its id)
        if not spec.governor_periods:
            raise InputError("robust: robust bounds need the sampled-data governor; add governor_periods")
        runs = [{**run, "robust": b} for run in runs for b in _checked("robust", spec.robust)]
    if sensors:  # (a run without a sensor has no key: its id is the one it always had)
        runs = [{**run, "sensor": sensor} for run in runs for sensor in sensors]
    if spec.methods:  # (as sensors: a campaign without methods keeps its runs' ids)
        methods = check_methods(spec.methods)
        if sensors:
            raise InputError("methods: a comparison runs known worlds; remove sensors")
        params = dataclasses.asdict(spec.baselines.check())
        runs = [{**run, "method": m, **({"baseline": params} if m != "governor" else {})}
                for run in runs for m in methods]
    if not runs:
        raise InputError("the campaign expands to no runs: it needs at least one scenario, one robot "
                         "and one governor gain")
    for run in runs:
        run["run_id"] = run_id(run)
    return runs


def _checked(entry: str, items: list) -> list[dict]:
    """Each item's ``check()`` as a plain dict (a run's picklable settings); a bad one is a
    one-line error naming ``entry[index]``."""
    out = []
    for index, item in enumerate(items):
        try:
            out.append(dataclasses.asdict(item.check()))
        except ValueError as error:
            raise InputError(f"{entry}[{index}]: {error}") from None
    return out


def spec_from_dict(data: dict) -> CampaignSpec:
    """A CampaignSpec from plain Python data (the same fields as the file)."""
    return dataclasses.replace(CampaignSpec(), **data)
