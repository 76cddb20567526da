import numpy as np
import pytest

from drake_gov import PathPursuitPlanner, SolverFailure, World
from drake_gov.planners.path_pursuit import projected_path_goal

# A far-away obstacle in a big room: clearance near the origin is set by the walls.
ROOM = World([np.array([[40, 40], [41, 40], [40, 41]], float)], 0.5, workspace=([-50, -50], [50, 50]))
PATH = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])


def _reference(planner, y):
    context = planner.CreateDefaultContext()
    planner.governor_position_input.FixValue(context, y)
    return planner.reference_output.Eval(context)


def test_ball_containing_the_whole_path_gives_the_goal():
    goal = projected_path_goal(PATH, np.array([5.0, 5.0]), 100.0)
    np.testing.assert_allclose(goal, [10.0, 10.0])
    planner = PathPursuitPlanner(PATH, ROOM, gain=2.0)
    y = np.array([5.0, 5.0])  # clearance 44.5 > distance to every path point
    np.testing.assert_allclose(_reference(planner, y), -2.0 * (y - [10.0, 10.0]))


def test_ball_meeting_only_the_middle_of_a_segment():
    # Ball about (5, 1) of radius sqrt(2): meets only segment 0, at x = 5 +- 1.
    goal = projected_path_goal(PATH, np.array([5.0, 1.0]), np.sqrt(2.0))
    np.testing.assert_allclose(goal, [6.0, 0.0], atol=1e-12)
    # Ball about (9, 5) of radius 1.5: meets only segment 1, y in 5 +- sqrt(1.25).
    goal = projected_path_goal(PATH, np.array([9.0, 5.0]), 1.5)
    np.testing.assert_allclose(goal, [10.0, 5.0 + np.sqrt(1.25)], atol=1e-12)


def test_furthest_point_wins_over_nearer_segments():
    # The ball meets both segments near the corner; the furthest point is on segment 1.
    goal = projected_path_goal(PATH, np.array([9.0, 1.0]), 2.0)
    np.testing.assert_allclose(goal, [10.0, 1.0 + np.sqrt(3.0)], atol=1e-12)


def test_at_the_goal_the_reference_is_zero():
    planner = PathPursuitPlanner(PATH, ROOM)
    np.testing.assert_allclose(_reference(planner, [10.0, 10.0]), [0.0, 0.0], atol=1e-12)


def test_ball_missing_the_path():
    assert projected_path_goal(PATH, np.array([5.0, 5.0]), 1.0) is None


def test_planner_uses_the_free_space_clearance_as_radius():
    wall = np.array([[4.0, 1.0], [6.0, 1.0], [6.0, 3.0], [4.0, 3.0]])
    world = World([wall], 0.2, workspace=([-20, -20], [20, 20]))
    planner = PathPursuitPlanner(np.array([[0.0, 0.0], [10.0, 0.0]]), world)
    y = np.array([5.0, 0.3])
    radius = world.clearance(y)
    assert radius == pytest.approx(0.5)
    expected = np.array([5.0 + np.sqrt(radius ** 2 - 0.09), 0.0])
    np.testing.assert_allclose(planner.path_goal(y), expected, atol=1e-12)


def test_direct_feedthrough_and_ports():
    planner = PathPursuitPlanner(PATH, ROOM)
    assert planner.HasDirectFeedthrough(0, 0)
    assert planner.GetInputPort("governor_position").size() == 2
    assert planner.GetOutputPort("reference").size() == 2


def test_bad_paths():
    wall = np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 1.0], [4.0, 1.0]])
    world = World([wall], 0.2, workspace=([-20, -20], [20, 20]))
    with pytest.raises(ValueError, match=r"segment path\[0\]-path\[1\] .*\(clearance -0.2 m\)"):
        PathPursuitPlanner([[0.0, 0.0], [10.0, 0.0]], world)
    with pytest.raises(ValueError, match=r"path\[1\] .*outside free space"):
        PathPursuitPlanner([[0.0, 0.0], [5.0, 0.0]], world)
    with pytest.raises(ValueError, match=r"path\[0\] .*outside free space"):
        PathPursuitPlanner([[-19.9, 0.0], [-5.0, 0.0]], world)
    with pytest.raises(ValueError, match="at least 2 waypoints"):
        PathPursuitPlanner([[0.0, 5.0]], world)
    with pytest.raises(ValueError, match="dimension"):
        PathPursuitPlanner([[0.0, 5.0, 0.0], [1.0, 5.0, 0.0]], world)
    with pytest.raises(ValueError, match="finite"):
        PathPursuitPlanner([[0.0, 5.0], [np.nan, 5.0]], world)
    with pytest.raises(ValueError, match="gain"):
        PathPursuitPlanner([[0.0, 5.0], [1.0, 5.0]], world, gain=0.0)


def test_failed_clearance_query_stops_the_governor(monkeypatch, caplog):
    import logging

    planner = PathPursuitPlanner(PATH, World([np.array([[40, 40], [41, 40], [40, 41]], float)], 0.5))

    def broken(point):
        raise SolverFailure("geometry query failed")

    monkeypatch.setattr(planner.world, "point_clearance", broken)
    with caplog.at_level(logging.WARNING, logger="drake_gov"):
        for _ in range(3):
            np.testing.assert_array_equal(_reference(planner, [5.0, 1.0]), [0.0, 0.0])
    assert sum("clearance query failed" in r.getMessage() for r in caplog.records) == 1


def test_projected_goal_against_dense_samples():
    """Random 2-D and 3-D paths (some with repeated waypoints) and balls: the goal is in the
    ball, on the path, and no sampled path point after it is inside the ball; the ball misses
    the path exactly when no sample is inside it."""
    rng = np.random.default_rng(7)
    for trial in range(300):
        dim = 2 + trial % 2
        path = rng.uniform(-3, 3, (int(rng.integers(2, 7)), dim))
        if trial % 5 == 0:
            path[1] = path[0]  # a zero-length segment
        center, radius = rng.uniform(-3, 3, dim), float(rng.uniform(0.1, 3.0))
        s = np.linspace(0.0, 1.0, 801)
        lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
        before = np.r_[0.0, np.cumsum(lengths)[:-1]]  # arc length at each segment's start
        samples = np.concatenate([a + s[:, None] * (b - a) for a, b in zip(path[:-1], path[1:], strict=False)])
        arc = np.concatenate([b0 + s * length for b0, length in zip(before, lengths, strict=False)])
        inside = np.linalg.norm(samples - center, axis=1) < radius - 1e-9
        goal = projected_path_goal(path, center, radius)
        if goal is None:
            assert not inside.any(), trial
            continue
        assert np.linalg.norm(goal - center) <= radius * (1 + 1e-12), trial
        # Its arc length: the furthest segment it lies on.
        along = []
        for j, (a, b) in enumerate(zip(path[:-1], path[1:], strict=False)):
            t = float(np.clip(np.dot(goal - a, b - a) / max(lengths[j] ** 2, 1e-300), 0.0, 1.0))
            if np.linalg.norm(a + t * (b - a) - goal) < 1e-9:
                along.append(before[j] + t * lengths[j])
        assert along, trial
        assert not (inside & (arc > max(along) + 1e-6)).any(), trial


def test_compiled_reference_equals_the_path_goal_formula():
    """reference(y)'s one compiled call gives exactly -k_P (y - P*(y)) with P*(y) from path_goal,
    in the planner's domain and outside it (where it falls back and warns)."""
    from drake_gov import scenarios

    scenario = scenarios.get_scenario("cluttered")
    planner = PathPursuitPlanner(scenario.path, scenario.world, 1.7)
    rng = np.random.default_rng(3)
    along = scenario.path[:-1] + rng.uniform(size=(200, 1, 1)) * np.diff(scenario.path, axis=0)
    for y in along.reshape(-1, 2)[::7] + rng.normal(scale=0.2, size=(len(along.reshape(-1, 2)[::7]), 2)):
        assert np.array_equal(planner.reference(y), -1.7 * (y - planner.path_goal(y)))
