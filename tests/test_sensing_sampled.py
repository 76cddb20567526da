"""The sampled-data governor in unknown worlds: every update checked against the known free space
K_t (sensing.safety.SensedSafetyAssessment.clearance_with), robust margins included."""

import dataclasses

import numpy as np
import pytest

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.robots.kinds import UnicycleConfig
from drake_gov.robust import RobustBounds
from drake_gov.scenarios import get_scenario
from drake_gov.scenarios.random import random_world
from drake_gov.sensing.params import SensorParams


def _sensed(scenario, robot, sensor, period=0.05, robust=None, t_final=150.0):
    config = dataclasses.replace(scenario.config, robot=robot, governor_period=period, sensor=sensor,
                                 robust=robust, t_final=t_final)
    return simulate(scenario, config=config)


@pytest.mark.parametrize("half", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_sampled_data_sensed_runs_reach_without_contact(half):
    """12 random worlds (6 per half; the second half with --slow) seen by a 2-5 m sensor, chains
    of order 1-3 (360 degrees) and a unicycle seeing 180 (its look-around wired to the governor):
    each reaches its goal without touching an obstacle, the true clearance positive at every
    logged sample, within 1.5x of the continuous governor's sensed time."""
    for seed in range(6 * half, 6 * half + 6):
        rng = np.random.default_rng(2000 + seed)
        scenario = random_world(seed, obstacles=int(rng.integers(8, 16)), robot_radius=float(rng.uniform(0.15, 0.3)))
        robot = UnicycleConfig() if seed % 4 == 3 else IntegratorChainConfig(order=1 + seed % 4)
        sensor = SensorParams(range=2.0 + seed % 4, fov=180.0 if seed % 4 == 3 else 360.0)
        sampled = _sensed(scenario, robot, sensor)
        assert sampled.reached and not sampled.collision and sampled.min_clearance > 0.0, (seed, sampled.sensing)
        continuous = _sensed(scenario, robot, sensor, period=None)
        assert sampled.travel_time <= 1.5 * continuous.travel_time, seed


@pytest.mark.parametrize("mode", ["adversarial", "random"])
def test_robust_sensed_runs_reach_without_contact(mode):
    """A disturbance, an estimate error and 20 ms of latency each way at their bounds in unknown
    worlds: no contact of the true robot, the bounds not exceeded, and the runs arrive (the
    replanned paths keep room for the margin: sensing.replanning's extra radius)."""
    bounds = RobustBounds(disturbance=0.1, state_error=0.02, simulate=mode, latency=[0.02, 0.02])
    runs = [(get_scenario("cluttered"), 2)] + [(random_world(seed, obstacles=10), 2 + seed % 2) for seed in (3, 4)]
    for scenario, order in runs:
        result = _sensed(scenario, IntegratorChainConfig(order=order), SensorParams(range=4.0), robust=bounds)
        assert result.reached and not result.collision and result.min_clearance > 0.0, (scenario.name, order)
        assert result.robust["disturbance_ratio"] <= 1.0 + 1e-9
        assert result.robust["state_error_ratio"] <= 1.0 + 1e-9


def test_a_held_certificate_outlives_a_shrinking_known_space():
    """With memory off K_t is only the last scan, so it can shrink behind the robot: the held
    certificate was checked inside an earlier K, which lies in the (static) free space, so the
    run stays clear anyway (sensing.safety.SensedSafetyAssessment.clearance_with)."""
    scenario = get_scenario("cluttered")
    result = _sensed(scenario, IntegratorChainConfig(order=2), SensorParams(range=3.0, memory=False), t_final=60.0)
    assert not result.collision and result.min_clearance > 0.0
