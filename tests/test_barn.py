"""BARN worlds: the .world reader (against the real file), a BARN-like generator, the metric."""

import math
import os

import numpy as np
import pytest

from drake_gov import simulate
from drake_gov.scenarios.barn import (
    CIRCLE_SIDES,
    GOAL,
    START,
    BarnWorldError,
    barn_like,
    barn_like_cylinders,
    barn_metric,
    cylinder_polygon,
    load_barn,
    read_cylinders,
)

WORLD_0 = os.path.join(os.path.dirname(__file__), "data", "barn", "world_0.world")

MODEL = """<model name='unit_cylinder_{k}'><static>1</static><pose frame=''>{x} {y} 0 0 -0 0</pose>
<link name='link'><collision name='collision'><geometry><cylinder><radius>{r}</radius><length>1</length>
</cylinder></geometry></collision></link></model>"""


def _world_file(tmp_path, cylinders):
    models = "\n".join(MODEL.format(k=k, x=x, y=y, r=r) for k, (x, y, r) in enumerate(cylinders))
    # BARN lists every model again in <state>: read once.
    text = (f"<sdf version='1.6'><world name='default'>{models}"
            f"<state world_name='default'>{models}</state></world></sdf>")
    path = tmp_path / "few.world"
    path.write_text(text)
    return path


def _true_clearance(cylinders, positions, rho):
    """min over samples of the distance to the true disks, minus the robot radius."""
    gaps = np.linalg.norm(positions[:, None, :2] - cylinders[None, :, :2], axis=2) - cylinders[None, :, 2]
    return float(gaps.min()) - rho


def test_a_world_file_loads_with_circumscribed_polygons(tmp_path):
    cylinders = [(-3.0, 6.0, 0.075), (-1.0, 7.5, 0.075), (-2.5, 8.0, 0.2)]
    found = read_cylinders(_world_file(tmp_path, cylinders))
    np.testing.assert_allclose(found, cylinders)
    for x, y, r in cylinders:
        polygon = cylinder_polygon((x, y), r)
        edges = np.roll(polygon, -1, axis=0) - polygon
        normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
        # Each edge is tangent to the circle (the disk inside, touching every side)...
        np.testing.assert_allclose(np.abs(np.einsum("kd,kd->k", polygon - [x, y], normals)), r, rtol=1e-12)
        # ...and the corners are the stated bound away.
        np.testing.assert_allclose(np.linalg.norm(polygon - [x, y], axis=1), r / math.cos(math.pi / CIRCLE_SIDES))
    scenario = load_barn(_world_file(tmp_path, cylinders))
    np.testing.assert_allclose(scenario.start, START)
    np.testing.assert_allclose(scenario.goal, GOAL)
    assert scenario.t_final == 100.0 and abs(scenario.robot.heading - math.pi / 2) < 1e-12


def test_bad_world_files(tmp_path):
    (tmp_path / "x.world").write_text("<sdf><world name='w'></world></sdf>")
    with pytest.raises(BarnWorldError, match="no cylinder models"):
        read_cylinders(tmp_path / "x.world")
    (tmp_path / "y.world").write_text("not xml")
    with pytest.raises(BarnWorldError, match="not an SDF world file"):
        read_cylinders(tmp_path / "y.world")


def test_barn_world_0_runs_safely():
    cylinders = read_cylinders(WORLD_0)
    assert len(cylinders) == 209 and np.all(cylinders[:, 2] == 0.075)
    scenario = load_barn(WORLD_0)
    result = simulate(scenario)
    assert result.reached and not result.collision
    assert _true_clearance(cylinders, result.positions, scenario.world.robot_radius) > 0.0
    score = barn_metric(result.reached, result.travel_time, scenario.plan.length)
    assert 0.0 < score <= 0.5


def test_barn_like_worlds_are_reproducible_and_navigable():
    np.testing.assert_array_equal(barn_like_cylinders(3), barn_like_cylinders(3))
    assert not np.array_equal(barn_like_cylinders(3), barn_like_cylinders(4))
    walls = barn_like_cylinders(0, fill=0.0)
    assert np.all(np.isin(np.round(walls[:, 0], 6), [-4.425, -0.075]) | np.isclose(walls[:, 1], 0.075))
    for seed in (0, 1, 2):
        scenario = barn_like(seed)
        cylinders = np.array([[*np.mean(v, axis=0), 0.075] for v in scenario.world.obstacles])
        result = simulate(scenario)
        assert result.reached and not result.collision, seed
        assert _true_clearance(cylinders, result.positions, scenario.world.robot_radius) > 0.0


def test_barn_metric():
    # OT = 5 s for a 10 m path: the best score is OT / (2 OT) = 0.5, the worst OT / (8 OT).
    assert barn_metric(True, 3.0, 10.0) == pytest.approx(0.5)
    assert barn_metric(True, 20.0, 10.0) == pytest.approx(0.25)
    assert barn_metric(True, 99.0, 10.0) == pytest.approx(0.125)
    assert barn_metric(False, 20.0, 10.0) == 0.0 and barn_metric(True, None, 10.0) == 0.0


def test_benchmark_barn_on_10_generated_worlds(tmp_path, capsys):
    """``drake-gov benchmark barn`` on 10 generated worlds (2 Dask workers, the Jackal-like
    default): every world reached with clearance > 0 against its circumscribed polygons (so
    against the true cylinders inside them), each row's metric is BARN's formula from its own
    travel time and path length, and the report and the table agree with the rows."""
    import pandas as pd

    from drake_gov.cli import main

    out, report = tmp_path / "barn.parquet", tmp_path / "barn.md"
    code = main(["benchmark", "barn", "--worlds", "0:10", "--workers", "2", "--out", str(out),
                 "--report", str(report)])
    assert code == 0
    rows = pd.read_parquet(out)
    assert sorted(rows["scenario"]) == sorted(f"barn_like-{s}" for s in range(10))
    assert rows["reached"].all() and (rows["min_clearance"] > 0.0).all() and (rows["error"] == "").all()
    optimal = rows["path_length"] / 2.0
    expected = optimal / np.clip(rows["travel_time"], 2.0 * optimal, 8.0 * optimal)
    np.testing.assert_allclose(rows["barn_metric"], expected, rtol=1e-12)
    # The path is the shortest one: at least the straight line from the start to the goal.
    assert (rows["path_length"] >= math.dist(START, GOAL) - 1e-9).all()
    text = report.read_text()
    mean = f"| 10 | 100.0 | 0.0 | 0.0 | 0.0 | {rows['barn_metric'].mean():.3f} |"
    assert mean in text and mean in capsys.readouterr().out
    assert text.count("| barn_like-") == 10


def test_the_honest_robot_benchmark(tmp_path, capsys):
    """``--honest``: the rows are the honest robot's (a double integrator, the 20 Hz sampled-data
    governor, certified against 0.1 m/s^2 of slip and 2 cm of localisation error, at BARN's gain),
    a world reached with clearance > 0 and no logged speed above 2 m/s (the map known here: the
    sensed campaign is benchmarks/README.md's); with another robot
    or a sensor narrower than 360 degrees, one line each."""
    import pandas as pd

    from drake_gov.cli import main
    from drake_gov.scenarios import barn

    out = tmp_path / "honest.parquet"
    assert main(["benchmark", "barn", "--worlds", "3:4", "--honest", "--workers", "1", "--out", str(out)]) == 0
    rows = pd.read_parquet(out)
    assert (rows["order"] == 2).all() and (rows["governor_period"] == barn.HONEST_PERIOD).all()
    assert (rows["disturbance"] == 0.1).all() and (rows["state_error"] == 0.02).all()
    assert (rows["governor_gain"] == barn.GOVERNOR_GAIN).all() and (rows["robust_margin"] > 0.0).all()
    assert rows["reached"].all() and (rows["min_clearance"] > 0.0).all() and (rows["max_speed"] <= 2.0 + 1e-9).all()
    # The campaign file that measured it runs the same robot and bounds first.
    from drake_gov.campaign import load_campaign

    spec = load_campaign(os.path.join(os.path.dirname(__file__), "..", "examples", "campaigns", "barn_honest.yaml"))
    first = spec.robots[0].robot
    assert {k: getattr(first, k) for k in barn.HONEST_ROBOT} == barn.HONEST_ROBOT
    assert {k: getattr(spec.robust[0], k) for k in barn.HONEST_BOUNDS} == barn.HONEST_BOUNDS
    assert spec.governor_periods == [barn.HONEST_PERIOD] and not spec.governor_gains
    capsys.readouterr()
    for extra in (["--robot", "unicycle"], ["--sensor-range", "4.5", "--fov", "270"]):
        assert main(["benchmark", "barn", "--worlds", "0:1", "--honest", *extra]) == 2
        err = capsys.readouterr().err
        assert "--honest" in err and len(err.strip().splitlines()) == 1


def test_barn_campaign_entries_and_bad_worlds(tmp_path, capsys):
    """!BarnWorlds takes files and folders (every .world in a folder, sorted); !BarnLike
    seeds; a folder without worlds, a bad range and a missing file are one-line errors."""
    import shutil

    from drake_gov.campaign.spec import BarnLike, BarnWorlds, CampaignSpec, RobotEntry, expand
    from drake_gov.cli import main
    from drake_gov.scenarios.barn import jackal

    folder = tmp_path / "worlds"
    folder.mkdir()
    for name in ("world_2.world", "world_10.world"):
        shutil.copy(WORLD_0, folder / name)
    spec = CampaignSpec(scenarios=[BarnWorlds(paths=[str(folder), WORLD_0]), BarnLike(seeds=[4, 7])],
                        robots=[RobotEntry(robot=jackal())], t_final=100.0)
    runs = expand(spec)
    kinds = [(r["scenario"]["kind"], os.path.basename(r["scenario"].get("path", "")) or r["scenario"]["seed"])
             for r in runs]
    assert kinds == [("barn", "world_10.world"), ("barn", "world_2.world"), ("barn", "world_0.world"),
                     ("barn_like", 4), ("barn_like", 7)]
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="holds no .world files"):
        expand(CampaignSpec(scenarios=[BarnWorlds(paths=[str(tmp_path / "empty")])],
                            robots=[RobotEntry(robot=jackal())]))
    for worlds, message in (("5:2", "0 <= A < B"), ("a:b", "expected A:B"),
                            (str(tmp_path / "none.world"), "neither a .world file nor a folder")):
        assert main(["benchmark", "barn", "--worlds", worlds]) == 2
        err = capsys.readouterr().err
        assert message in err and len(err.strip().splitlines()) == 1
