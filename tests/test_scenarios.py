import numpy as np
import pytest

from drake_gov import Scenario, scenarios


def test_corridor_geometry():
    scenario = scenarios.corridor()
    world = scenario.world
    assert world.dim == 2 and world.workspace is None and world.robot_radius == 0.2
    obstacles = world.obstacles
    assert len(obstacles) == 96 + 96 + 2
    radii = [np.linalg.norm(o, axis=1) for o in obstacles[:192]]
    inner, outer = radii[:96], radii[96:]
    assert all(r.min() == pytest.approx(3.9, abs=1e-3) and r.max() == pytest.approx(4.0) for r in inner)
    assert all(r.min() == pytest.approx(6.0) and r.max() == pytest.approx(6.1, abs=1e-3) for r in outer)
    assert len(scenario.path) == 25
    np.testing.assert_allclose(np.linalg.norm(scenario.path, axis=1), 5.0)
    np.testing.assert_allclose(np.arctan2(scenario.path[0, 1], scenario.path[0, 0]), 0.15)
    # the caps close the corridor: a point just past each end is blocked
    assert world.clearance([5.0, -0.05]) < 0 and world.clearance([0.05, -5.0]) < 0
    assert world.clearance([0.0, 5.0]) == pytest.approx(0.8, abs=2e-3)


def test_cluttered_geometry():
    scenario = scenarios.cluttered()
    assert len(scenario.world.obstacles) == 7
    np.testing.assert_array_equal(scenario.world.workspace[0], [0, 0])
    np.testing.assert_array_equal(scenario.world.workspace[1], [10, 10])
    np.testing.assert_array_equal(scenario.path[0], [0.7, 0.7])
    np.testing.assert_array_equal(scenario.goal, [9.2, 9.2])


def test_forest3d_geometry():
    """Ten obstacles in 3-D; a path through one of them is refused (Scenario checks every
    segment: a waypoint moved into a pillar's centre fails with the entry named)."""
    scenario = scenarios.forest3d()
    assert scenario.dim == 3 and len(scenario.world.obstacles) == 10
    pillar = scenario.world.obstacles[0].mean(axis=0)
    blocked = np.vstack([scenario.path[:1], pillar[None], scenario.path[-1:]])
    with pytest.raises(ValueError, match=r"path\[1\].*outside free space"):
        Scenario(scenario.world, blocked)


def test_unknown_scenario_lists_choices():
    with pytest.raises(ValueError, match="cluttered.*corridor.*forest3d"):
        scenarios.get_scenario("maze")
