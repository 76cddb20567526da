"""The moving-obstacle benchmarks: DynaBARN's reader and CrowdNav's ORCA humans against
independent answers, and closed-loop runs on both checked from the logs against the true
obstacle positions (shapely distances, interpolation written here)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import re

import numpy as np
import pytest
import shapely

from drake_gov.geometry.moving import KnownPath, MovingObstacle, hull_distance
from drake_gov.navigation.moving_figures import REST_SPEED
from drake_gov.scenarios import crowdnav, dynabarn

WORLD_FILE = os.path.join(os.path.dirname(__file__), "data", "dynabarn_world_0.world")


def _true_position(frames: np.ndarray, t: float) -> np.ndarray:
    """The keyframes' piecewise-linear position at t, looping with the last keyframe's time
    (written here by a search over segments, not with numpy's interp)."""
    period = frames[-1, 0]
    local = t - period * np.floor(t / period)
    for k in range(len(frames) - 1):
        (t0, *p0), (t1, *p1) = frames[k], frames[k + 1]
        if t0 <= local <= t1:
            return np.asarray(p0) + (local - t0) / (t1 - t0) * (np.asarray(p1) - np.asarray(p0))
    raise AssertionError("no segment")


def test_reader_reproduces_the_keyframes_at_random_times():
    raw = json.load(open(dynabarn.data_file()))["worlds"]
    worlds = dynabarn.read_keyframes(dynabarn.data_file())
    assert sorted(worlds) == list(range(0, 60, 5))
    rng = np.random.default_rng(0)
    for index, world in worlds.items():
        scenario = dynabarn.dynabarn_scenario(world, model="known")
        for obstacle, entry in zip(scenario.moving, raw[str(index)]["obstacles"], strict=True):
            frames = np.asarray(entry["keyframes"])
            for t in rng.uniform(0.0, 250.0, 20):
                centre = obstacle.shape_at(t).mean(axis=0)  # the regular polygon's centroid
                assert np.allclose(centre, _true_position(frames, t), atol=1e-9)
    # The data's stated facts: speeds by difficulty, keyframes inside the arena.
    for index, world in worlds.items():
        limit = (0.95, 1.45, 1.95)[index // 20]
        assert 0.5 * limit < dynabarn.max_speed(world) <= limit
        assert all(np.abs(o["points"]).max() <= 10.0 + 1e-9 for o in world["obstacles"])


def test_walls_and_obstacles_of_the_world_file():
    walls = dynabarn.read_walls(WORLD_FILE)
    assert walls == json.load(open(dynabarn.data_file()))["worlds"]["0"]["walls"]
    assert [w["name"] for w in walls] == ["back_wall", "top_wall", "bottom_wall"]
    text = open(WORLD_FILE).read()
    plugins = sorted(set(re.findall(r"filename='(easylibobs_\d+\.so)'", text)))
    world = dynabarn.read_keyframes(dynabarn.data_file())[0]
    assert sorted(o["name"] for o in world["obstacles"]) == plugins
    scenario = dynabarn.dynabarn_scenario(world, walls=walls)
    # The back wall's face at x = -9.75: the robot's disk (0.25 m) touches it at x = -9.5.
    assert scenario.world.point_clearance(np.array([-9.0, 0.0])) == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("text, expected", [
    ("{", "not a JSON keyframe file"),
    ('{"worlds": {}}', "expected {'worlds'"),
    ('{"worlds": {"0": {"obstacles": [{"keyframes": [[0, 1, 1], [0, 2, 2]]}]}}}', "start at 0 and increase"),
    ('{"worlds": {"0": {"obstacles": [{"keyframes": [[0, 1, 1]]}]}}}', "at least 2 finite"),
    ('{"worlds": {"0": {"obstacles": [{"keyframes": [[0, 1, 1], [2, 2, 2]], "period": 3}]}}}', "period must be"),
    ('{"obstacle_radius": 0.3, "worlds": {"0": {}}}', "obstacle_radius must be"),
])
def test_bad_keyframe_files_are_one_line_errors(tmp_path, text, expected):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(dynabarn.DynaBarnError, match=re.escape(expected)) as caught:
        dynabarn.read_keyframes(path)
    assert "\n" not in str(caught.value) and str(path) in str(caught.value)


def test_bad_world_files_are_one_line_errors(tmp_path):
    path = tmp_path / "empty.world"
    path.write_text("<sdf><world/></sdf>")
    with pytest.raises(dynabarn.DynaBarnError, match="no <model name='..._wall'>"):
        dynabarn.read_walls(path)
    with pytest.raises(dynabarn.DynaBarnError, match="cannot read"):
        dynabarn.read_walls(tmp_path / "missing.world")
    with pytest.raises(ValueError, match="model must be one of known, speed"):
        dynabarn.dynabarn_scenario(dynabarn.read_keyframes(dynabarn.data_file())[0], model="sensed")


def test_metric_is_the_intended_one():
    assert dynabarn.metric(True, 12.0) == pytest.approx(10.0 / 20.0)  # clipped at 2 OT
    assert dynabarn.metric(True, 50.0) == pytest.approx(10.0 / 50.0)
    assert dynabarn.metric(True, 95.0) == pytest.approx(10.0 / 80.0)  # clipped at 8 OT
    assert dynabarn.metric(False, 12.0) == 0.0


def test_announced_jumps_cover_the_true_obstacle():
    """With announced jumps, the union of a slice's covers holds the obstacle at every time in
    it (shapely's distances at fine times), across the jump; unannounced ones are refused."""
    square = np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]])
    path = KnownPath(square, [0.0, 2.0, 5.0], [[0.0, 0.0], [2.0, 0.0], [2.0, 3.0]], loop=True)
    with pytest.raises(ValueError, match="announce its jumps"):
        MovingObstacle(path, known=False)
    obstacle = MovingObstacle(path, known=False, jumps_announced=True)
    rng = np.random.default_rng(3)
    for _ in range(200):
        now = rng.uniform(-1.0, 12.0)
        t_a = now + rng.uniform(0.0, 2.0)
        t_b = t_a + rng.uniform(0.0, 3.0)
        covers = obstacle.covers(t_a, t_b, now)
        for t in np.linspace(t_a, t_b, 25):
            for vertex in path.shape_at(t):
                outside = min(max(0.0, shapely.MultiPoint(c.points).convex_hull.distance(shapely.Point(vertex))
                                  - c.radius) for c in covers)
                assert outside <= 1e-9, (now, t_a, t_b, t)


def _contacts_while_moving(scenario, result) -> list:
    """(time, speed, name) of every logged sample where the robot's disk meets a moving
    obstacle's true polygon (shapely) while the robot is faster than REST_SPEED."""
    rho, points = scenario.world.robot_radius, shapely.points(result.positions)
    found = []
    for obstacle in scenario.moving:  # each sample's true polygon (shapely's vectorised calls)
        polygons = shapely.polygons(np.stack([obstacle.shape_at(t) for t in result.times]))
        hit = (shapely.distance(points, polygons) < rho - 1e-9) & (result.speeds > REST_SPEED)
        found += [(t, v, obstacle.name) for t, v in zip(result.times[hit], result.speeds[hit], strict=True)]
    return found


#: Two worlds per difficulty, both models; their first 8 s (the check holds on every prefix).
SAMPLE_WORLDS = (0, 10, 20, 30, 40, 50)


@pytest.mark.parametrize("model", dynabarn.MODELS)
def test_dynabarn_runs_touch_nothing_while_moving(model):
    from drake_gov.navigation.simulate import simulate

    worlds = dynabarn.read_keyframes(dynabarn.data_file())
    moved = 0.0
    for index in SAMPLE_WORLDS:
        scenario = dynabarn.dynabarn_scenario(worlds[index], f"dynabarn-{index}", model)
        scenario = scenario.replace(config=dataclasses.replace(scenario.config, t_final=8.0))
        result = simulate(scenario)
        assert _contacts_while_moving(scenario, result) == []
        assert result.moving["collisions"] == 0 and result.min_clearance >= 0.0
        assert result.max_speed <= dynabarn.JACKAL_MAX_SPEED + 1e-9
        moved += float(np.linalg.norm(result.positions[-1] - result.positions[0]))
    assert moved > 6 * 4.0  # the robots went somewhere


def test_crowdnav_humans_are_pyrvos_own():
    """The humans' paths equal an ORCA simulation written here with pyrvo directly, and the
    drawn starts keep CrowdNav's distances."""
    pyrvo = pytest.importorskip("pyrvo")
    starts, goals = crowdnav.draw_humans(7, 5, "circle")
    everyone = np.vstack([starts, [crowdnav.START]])
    gaps = np.linalg.norm(everyone[:, None] - everyone[None], axis=2) + 10.0 * np.eye(len(everyone))
    assert gaps.min() >= 0.8 and np.allclose(goals, -starts)
    scenario = crowdnav.crowdnav_scenario(7, model="known")
    sim = pyrvo.RVOSimulator(0.25, 10.0, 10, 5.0, 5.0, 0.31, 1.0)
    ids = [sim.add_agent((float(a), float(b))) for a, b in starts]
    for step in range(1, 40):
        for i, goal in zip(ids, goals, strict=True):
            p = sim.get_agent_position(i)
            d = goal - np.array([p.x, p.y])
            v = d / np.linalg.norm(d) if np.linalg.norm(d) > 1.0 else d
            sim.set_agent_pref_velocity(i, (float(v[0]), float(v[1])))
        sim.do_step()
        for i, human in zip(ids, scenario.moving, strict=True):
            p = sim.get_agent_position(i)
            assert np.allclose(human.path.position(0.25 * step), [p.x, p.y], atol=1e-12)
    speed = crowdnav.crowdnav_scenario(7, model="speed").moving
    assert all(h.path.max_speed() <= h.max_speed <= crowdnav.HUMAN_SPEED + 1e-5 for h in speed)


@pytest.mark.parametrize("model", crowdnav.MODELS)
def test_crowdnav_cases_touch_nothing_while_moving(model):
    pytest.importorskip("pyrvo")
    from drake_gov.navigation.simulate import simulate

    cases = range(10)  # 10 per model: the 20 cases, their first 10 s (the crossing)
    progress = 0.0
    for seed in cases:
        scenario = crowdnav.crowdnav_scenario(seed, model=model)
        scenario = scenario.replace(config=dataclasses.replace(scenario.config, t_final=10.0))
        result = simulate(scenario)
        assert _contacts_while_moving(scenario, result) == []
        assert result.moving["collisions"] == 0
        assert result.max_speed <= crowdnav.ROBOT_SPEED + 1e-9
        progress += result.positions[-1][1] - result.positions[0][1]
    assert progress > 10 * 2.0  # on average a quarter of the way or more (8 m) while people cross


def test_the_unicycle_on_both_benchmarks_touches_nothing_while_moving():
    """``robot: unicycle`` (the Jackal-like unicycle, futures.UnicycleFuture) through the benchmark's own
    runs: a DynaBARN world and three CrowdNav cases, paths known, their first 8 s: no contact while
    it moves, within its speed limit, and it gets somewhere; a bad robot name is one line."""
    pytest.importorskip("pyrvo")
    from drake_gov.campaign import moving_bench
    from drake_gov.navigation.simulate import simulate

    runs = moving_bench.dynabarn_runs(dynabarn.data_file(), "known", [40], robot="unicycle") + \
        moving_bench.crowdnav_runs(3, 5, "circle", "known", robot="unicycle")
    moved = 0.0
    for run in runs:
        scenario = moving_bench.build(run)
        scenario = scenario.replace(config=dataclasses.replace(scenario.config, t_final=8.0))
        result = simulate(scenario)
        assert result.robot == "unicycle" and _contacts_while_moving(scenario, result) == []
        assert result.moving["collisions"] == 0 and result.min_clearance >= 0.0
        assert result.max_speed <= scenario.config.robot.max_speed + 1e-9
        moved += float(np.linalg.norm(result.positions[-1] - result.positions[0]))
    assert moved > 4 * 3.0
    with pytest.raises(ValueError, match="robot must be one of chain, unicycle, got 'tank'"):
        moving_bench.crowdnav_runs(4, 5, "circle", "known", robot="tank")


def test_goal_tolerance_is_checked():
    from drake_gov.navigation.run_config import NavigationConfig

    with pytest.raises(ValueError, match="goal_tolerance must be a finite number > 0"):
        NavigationConfig(goal_tolerance=0.0)


def test_hull_distance_of_disjoint_squares():  # the distance the covers are measured with
    a = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert hull_distance(a, a + [3.0, 0.0]) == pytest.approx(2.0, abs=1e-9)


def test_benchmark_commands(tmp_path, capsys):
    """`drake-gov benchmark dynabarn` end to end on one world (rows, table, report), and its
    bad inputs as one-line errors before any run."""
    pytest.importorskip("distributed")
    import pandas as pd

    from drake_gov import cli

    out, report = tmp_path / "d.parquet", tmp_path / "d.md"
    assert cli.main(["benchmark", "dynabarn", "--world", "0", "--model", "known", "--workers", "1",
                     "--out", str(out), "--report", str(report)]) == 0
    rows = pd.read_parquet(out)
    assert list(rows["case"]) == [0] and bool(rows["success"][0]) and rows["official_score"][0] == 0.125
    assert rows["metric"][0] == pytest.approx(dynabarn.metric(True, rows["travel_time"][0]))
    assert "| known | 1 | 1 | 0 | 0 | 0 | 0 |" in report.read_text()
    capsys.readouterr()
    assert cli.main(["benchmark", "dynabarn", "--world", "3", "--workers", "1"]) == cli.EXIT_USER_ERROR
    assert "no world 3 (it holds 0, 5, 10" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text("[]")
    assert cli.main(["benchmark", "dynabarn", "--worlds", str(bad), "--workers", "1"]) == cli.EXIT_USER_ERROR
    assert capsys.readouterr().err.count("\n") == 1
    assert cli.main(["benchmark", "crowdnav", "--humans", "99", "--workers", "1"]) == cli.EXIT_USER_ERROR
    assert "humans must be an integer in [1, 50]" in capsys.readouterr().err
    if importlib.util.find_spec("pyrvo") is not None:  # ORCA alone on two cases it passes (no governor: fast)
        crowd = tmp_path / "c.md"
        assert cli.main(["benchmark", "crowdnav", "--cases", "2", "--methods", "orca", "--workers", "1",
                         "--report", str(crowd)]) == 0
        assert "| sees positions and velocities | orca | 2 | 1 | 0 |" in crowd.read_text()


def test_orca_baseline_least_distance_and_free_run():
    """ORCA alone: the closed-form least distance over a step equals dense sampling, and with
    every human out of ORCA's neighbour range the robot walks straight at 1 m/s and slows within
    1 m as CrowdNav's policy does: 28 steps to 1 m from the goal, then d *= 0.75 a step until
    d < 0.3 m (5 steps): 8.25 s exactly."""
    pytest.importorskip("pyrvo")
    from drake_gov.baselines import orca
    from drake_gov.scenarios.moving import person

    rng = np.random.default_rng(5)
    start, change = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    dense = np.linspace(0.0, 1.0, 20001)
    brute = np.min(np.linalg.norm(start[:, None, :] + dense[None, :, None] * change[:, None, :], axis=2), axis=1)
    assert np.allclose(orca._least_distances(start, change), brute, atol=1e-7)
    assert np.all(orca._least_distances(start, change) <= brute + 1e-12)
    far = MovingObstacle(KnownPath(person(0.3), [0.0], [[60.0, 60.0]]), known=False, max_speed=1.0)
    scenario = crowdnav.crowdnav_scenario(0).replace(moving=[far])
    found = orca.orca_run(scenario)
    assert found["reached"] and not found["collision"]
    assert found["travel_time"] == pytest.approx(8.25, abs=1e-9)


def test_orca_governor_is_certified():
    """ORCA proposing the governor's reference: every update still certified, so no contact
    while moving (checked from the logs), on three cases."""
    pytest.importorskip("pyrvo")
    from drake_gov.baselines.orca import OrcaPlanner
    from drake_gov.navigation.simulate import simulate

    progress = 0.0
    for seed in range(3):
        scenario = crowdnav.crowdnav_scenario(seed, model="known")
        scenario = scenario.replace(config=dataclasses.replace(scenario.config, t_final=10.0))
        result = simulate(scenario, planner=OrcaPlanner(scenario, scenario.config.governor_gain))
        assert _contacts_while_moving(scenario, result) == []
        progress += result.positions[-1][1] - result.positions[0][1]
    assert progress > 3 * 2.0  # ORCA's proposals moved it on
