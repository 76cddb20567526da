"""A noisy sensor (robust range_noise and pose_error): each scan eroded before it joins the known
space lies inside what the sensor truly saw (sensing.known's proof), and runs stay clear."""

import dataclasses

import numpy as np
import pytest
import shapely

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.robust import RobustBounds
from drake_gov.scenarios import get_scenario
from drake_gov.scenarios.random import random_world
from drake_gov.sensing.known import footprint, update
from drake_gov.sensing.params import SensorParams
from drake_gov.sensing.sensor import RangeSensorModel, placed_scan

#: (range noise, pose error) [m].
NOISE = (0.05, 0.03)


def _truth(scan, radius):
    """What the sensor truly saw, and the robot's true disk (shapely, with 1e-9 m of rounding)."""
    return shapely.union(shapely.Polygon(scan.visible), footprint(scan.position, radius)).buffer(1e-9)


def test_an_eroded_noisy_scan_lies_in_what_was_truly_seen():
    """The extremes of the noise model (ranges scaled by 1 +- delta_r / R, the scan shifted by
    delta_p in 8 directions) at 30 places in 3 worlds: the eroded scan and the shrunk footprint
    lie inside the true visible region and disk; unereoded, an outward one does not."""
    delta_r, delta_p = NOISE
    escaped, checked = 0, 0
    for scenario in (get_scenario("cluttered"), random_world(5, obstacles=15), random_world(6, obstacles=20)):
        model = RangeSensorModel(scenario.world, SensorParams(range=4.0))
        radius = scenario.world.robot_radius
        rng = np.random.default_rng(len(scenario.name))
        placed = 0
        while placed < 10:
            position = rng.uniform(0.5, 9.5, 2)
            if scenario.world.point_clearance(position) <= 0.1:
                continue
            placed += 1
            scan = model.scan(position)
            truth = _truth(scan, radius)
            for scale in (1.0 - delta_r / 4.0, 1.0 + delta_r / 4.0):
                for angle in np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False):
                    noisy = placed_scan(scan, delta_p * np.array([np.cos(angle), np.sin(angle)]), scale)
                    known = update(None, noisy, radius, erosion=delta_r + delta_p, placement=delta_p)
                    assert truth.covers(known.region), (scenario.name, position, scale, angle)
                    checked += 1
                    raw = update(None, noisy, radius)
                    escaped += not truth.covers(raw.region)
    assert checked == 480 and escaped > 100  # without the erosion the noisy scans reach beyond the truth


@pytest.mark.parametrize("mode", ["adversarial", "random"])
def test_noisy_sensed_runs_touch_nothing(mode):
    """Range noise 5 cm and pose error 3 cm at their bounds (adversarial: every range too long and
    the scan shifted towards the nearest obstacle), with an estimate error: no contact, arrival."""
    bounds = RobustBounds(state_error=0.02, range_noise=NOISE[0], pose_error=NOISE[1], simulate=mode)
    for scenario, order in ((get_scenario("cluttered"), 2), (random_world(7, obstacles=12), 3)):
        config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=order), governor_period=0.05,
                                     sensor=SensorParams(range=4.0), robust=bounds, t_final=150.0)
        result = simulate(scenario, config=config)
        assert result.reached and not result.collision and result.min_clearance > 0.0, (scenario.name, mode)
        assert not result.warnings


def test_noise_above_its_bound_is_reported():
    scenario = get_scenario("cluttered")
    bounds = RobustBounds(range_noise=0.02, pose_error=0.01, scale=3.0)
    config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=2), governor_period=0.05,
                                 sensor=SensorParams(range=4.0), robust=bounds, t_final=2.0)
    result = simulate(scenario, config=config)
    assert any("range noise 0.06 and pose error 0.03 exceed the bounds 0.02, 0.01" in w and "(3.00x)" in w
               for w in result.warnings)


@pytest.mark.parametrize("bounds,sensor,message", [
    (RobustBounds(range_noise=0.02), None, "robust range_noise and pose_error are a sensor's: they need a sensor"),
    (RobustBounds(pose_error=0.5), SensorParams(range=4.0), "robust pose_error 0.5 m must be less than the robot"),
])
def test_sensor_noise_the_proof_does_not_cover_is_refused(bounds, sensor, message):
    scenario = get_scenario("cluttered")
    config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=2), governor_period=0.05,
                                 sensor=sensor, robust=bounds)
    with pytest.raises(ValueError, match=message):
        simulate(scenario, config=config)


def test_the_cli_takes_sensor_noise(capsys):
    from drake_gov.cli import main

    code = main(["run", "cluttered", "--order", "2", "--governor-period", "0.05", "--sensor-range", "4",
                 "--range-noise", "0.02", "--pose-error", "0.01", "--t-final", "3"])
    printed = capsys.readouterr().out
    assert code == 1 and "robust: margin 0.000 m" in printed and "sensed:" in printed
