"""The sensed replanner: no exception escapes it, and "no path" means no path."""

import numpy as np
import pytest

from drake_gov import Scenario, World, simulate
from drake_gov.planners.paths import PlanningFailure, plan_path
from drake_gov.sensing import SensorParams
from drake_gov.sensing import known as known_space
from drake_gov.sensing.replanning import NO_PATH_MARGIN, ReplanningPlanner
from drake_gov.sensing.sensor import RangeSensorModel


def _pen(centre, half: float, gap: float, thickness: float = 0.05) -> list:
    """Four walls around ``centre`` (a square of side 2 half), the top one with a gap [m]."""
    (x, y), h, t = centre, half, thickness
    box = lambda a, b, c, d: np.array([[a, b], [c, b], [c, d], [a, d]], float)  # noqa: E731
    return [box(x - h, y - h, x + h, y - h + t), box(x - h, y - h, x - h + t, y + h),
            box(x + h - t, y - h, x + h, y + h), box(x - h, y + h - t, x - 0.5 * gap, y + h),
            box(x + 0.5 * gap, y + h - t, x + h, y + h)]


def _world(rng) -> World:
    """Random polygons, some touching, in a box of random size, and half the time a pen of walls
    whose opening is narrower or a little wider than the robot: gaps of every width."""
    size = rng.uniform(6.0, 14.0)
    radius = float(rng.uniform(0.1, 0.35))
    obstacles = []
    if rng.uniform() < 0.5:
        obstacles += _pen(rng.uniform(1.5, size - 1.5, 2), 1.0, 2.0 * radius + rng.uniform(-0.05, 0.1))
    for _ in range(int(rng.integers(4, 14))):
        centre = rng.uniform(0.5, size - 0.5, 2)
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, int(rng.integers(3, 8))))
        radius = rng.uniform(0.1, 1.2)
        obstacles.append(centre + radius * np.column_stack([np.cos(angles), np.sin(angles)]))
        if rng.uniform() < 0.3:  # a neighbour sharing an edge
            edge = obstacles[-1][:2]
            obstacles.append(np.vstack([edge, edge[::-1] + 0.3 * rng.normal(size=2)]))
    return World(obstacles, radius, ([0.0, 0.0], [size, size])), obstacles


def _free(world, rng, margin: float):
    for _ in range(500):
        point = rng.uniform(*world.workspace)
        if world.point_clearance(point) >= margin:
            return point
    return None


def test_the_replanner_never_raises_and_no_path_means_none_in_the_true_world():
    """300 random worlds and sensor ranges: the robot scans at random free places, the replanner
    plans from each. Nothing escapes it (a PlanningFailure included: plans keep their margin),
    and where it finds no path among the seen hulls, none exists among the true obstacles
    either (the hulls lie inside them)."""
    planned = no_path = 0
    for seed in range(300):
        rng = np.random.default_rng(seed)
        world, obstacles = _world(rng)
        start = _free(world, rng, 0.2)
        # Half the goals in the pen, where there is one.
        goal = np.mean(obstacles[0], axis=0) + [0.0, 0.8] if len(obstacles) > 5 and rng.uniform() < 0.5 else None
        goal = goal if goal is not None and world.point_clearance(goal) >= 0.2 else _free(world, rng, 0.2)
        if start is None or goal is None:
            continue
        planner = ReplanningPlanner(world, start, goal, gain=1.0, period=0.1)
        model = RangeSensorModel(world, SensorParams(range=float(rng.uniform(0.5, 6.0)),
                                                     fov=float(rng.choice([90.0, 180.0, 270.0, 360.0]))))
        known = None
        for _ in range(3):
            here = _free(world, rng, 0.0)
            known = known_space.update(known, model.scan(here, float(rng.uniform(0, 2 * np.pi))),
                                       world.robot_radius)
            try:
                pursuit = planner._pursuit(known.seen, here)
            except PlanningFailure as error:  # pragma: no cover (the failure this test is for)
                pytest.fail(f"seed {seed}: {error}")
            if pursuit is None:
                no_path += 1
                with pytest.raises(ValueError, match="no path"):
                    plan_path(world, here, goal, margin=NO_PATH_MARGIN)
                assert planner._blocking(known.seen, here), seed
            elif pursuit is not False:
                planned += 1
                np.testing.assert_allclose(pursuit.path[-1], goal)
    assert planned > 300 and no_path > 5, (planned, no_path)


def test_garden_replans_without_failing():
    """A new user's world (issue 31): a replanned path 1.3e-8 m short of its margin ended the run."""
    world = World([np.array(v, float) for v in (
        [[1, 2], [3, 1.5], [3.5, 3], [1.5, 3.5]], [[5, -1], [5.6, -1], [5.6, 5], [5, 5]],
        [[8, 3], [8.6, 3], [8.6, 9], [8, 9]], [[10.5, 1], [12.5, 1], [11.5, 2.8]],
        [[-1, 5], [1, 5], [1.5, 6], [0, 7.5], [-1.5, 6]])], 0.3, ([-2, -1], [14, 9]))
    path = [[-1, 0], [4, 0.3], [4.2, 6], [7, 6.5], [7, 1.5], [9.5, 0.5], [13, 0.3], [13.2, 4], [12, 8]]
    result = simulate(Scenario(world, path, "garden", t_final=150.0), 2, "vandermonde", governor_gain=3.0,
                      sensor=SensorParams(range=3.0))
    assert result.reached and not result.collision and result.sensing["stop_reason"] is None


@pytest.mark.parametrize("fov", [360.0, 270.0, pytest.param(180.0, marks=pytest.mark.slow)])
def test_sensed_barn_like_runs_never_end_with_no_path(fov):
    """BARN-like worlds (gaps a few cm wider than the Jackal): where the map-known planner finds a
    path, a sensed run does not end with "no path" (it did at 360 degrees on BARN world 33: the
    replanner asked for 5 cm to spare where the gaps have 2)."""
    from drake_gov.scenarios.barn import barn_like

    for seed in range(4):
        scenario = barn_like(seed + int(fov))
        result = simulate(scenario, sensor=SensorParams(range=4.5, fov=fov))
        assert not result.sensing["no_path"], (seed, result.sensing["stop_reason"])
        assert result.reached and not result.collision, (seed, result.sensing)


def test_no_path_names_what_closes_the_way():
    """The goal walled in by four seen walls: the run ends saying which obstacles close it."""
    walls = [np.array([[a, b], [c, b], [c, d], [a, d]], float) for a, b, c, d in
             ((5.5, 5.5, 8.5, 5.7), (5.5, 8.3, 8.5, 8.5), (5.5, 5.7, 5.7, 8.3), (8.3, 5.7, 8.5, 8.3))]
    world = World(walls, 0.2, ([0.0, 0.0], [10.0, 10.0]))
    scenario = Scenario(world, [[1.0, 1.0], [7.0, 7.0]], "enclosed", t_final=120.0, sensor=SensorParams(range=4.0))
    result = simulate(scenario)
    reason = result.sensing["stop_reason"]
    assert result.sensing["no_path"] and reason.startswith("no path to the goal: the seen parts of obstacles")
    named = {int(i) for i in reason.split("obstacles ")[1].split(" (")[0].replace(" and", ",").split(", ")}
    assert named == {0, 1, 2, 3}, reason


def test_a_planner_failure_mid_run_is_a_stated_outcome(monkeypatch, tmp_path):
    """A replan whose planner fails (a PlanningFailure) ends the run: the governor's reference
    stops, the result says why (planner_failed, stop_reason), and drake-gov run exits 4 with
    that line, no traceback."""
    import json

    from drake_gov import cli, scenarios
    from drake_gov.sensing import replanning

    calls, plan = [], replanning.plan_path

    def failing(*args, **options):  # the first plan (in the empty workspace, before the run) works
        calls.append(1)
        if len(calls) == 1:
            return plan(*args, **options)
        raise PlanningFailure("planned path has clearance 0.01 m < margin 0.05 m")

    monkeypatch.setattr(replanning, "plan_path", failing)
    result = simulate(scenarios.cluttered(), sensor=SensorParams(range=4.0), t_final=30.0)
    assert calls and result.sensing["planner_failed"] and not result.reached and result.sim_time < 30.0
    assert result.sensing["stop_reason"].startswith("the planner failed at t = ")
    out = tmp_path / "run.json"
    calls.clear()
    code = cli.main(["run", "cluttered", "--sensor-range", "4", "--t-final", "30", "--json", str(out)])
    assert code == cli.EXIT_SIMULATION_FAILED == 4
    assert json.loads(out.read_text())["planner_failed"] is True
