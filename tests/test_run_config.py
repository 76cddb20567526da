"""NavigationConfig and the immutable Scenario: one run configuration, each default written once,
each value checked once, overrides applied at the edge."""

import dataclasses
import pathlib
import re

import numpy as np
import pytest

import drake_gov as dg
from drake_gov import NavigationConfig, Scenario, World, scenarios, simulate
from drake_gov.navigation.run_config import DEFAULT_PATH_GAIN, DEFAULT_T_FINAL, with_overrides

PACKAGE = pathlib.Path(dg.__file__).parent


def test_a_config_is_checked_when_made_and_when_replaced():
    config = NavigationConfig()
    assert (config.governor_gain, config.path_gain, config.t_final) == (dg.governor.DEFAULT_GOVERNOR_GAIN,
                                                                      DEFAULT_PATH_GAIN, DEFAULT_T_FINAL)
    for field, value in [("governor_gain", 0.0), ("path_gain", -1.0), ("t_final", float("inf")),
                         ("governor_period", 0.0), ("governor_gain", True), ("sensor", "lidar")]:
        with pytest.raises(ValueError, match=field.split("_")[0]):
            NavigationConfig(**{field: value})
        with pytest.raises(ValueError, match=field.split("_")[0]):
            dataclasses.replace(config, **{field: value})
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.governor_gain = 8.0
    assert config.replace(governor_gain=8.0, t_final=None).t_final == DEFAULT_T_FINAL  # None: not given
    sensed = config.replace(sensor=dg.SensorParams(range=3.0))
    assert with_overrides(sensed, sensor=False).sensor is None and with_overrides(sensed).sensor.range == 3.0


def test_a_scenario_is_immutable_and_replace_checks_again():
    scenario = scenarios.cluttered()
    with pytest.raises(AttributeError, match="immutable"):
        scenario.world = None
    faster = scenario.replace(governor_gain=8.0)
    assert faster.governor_gain == 8.0 and scenario.governor_gain == dg.governor.DEFAULT_GOVERNOR_GAIN
    assert faster.world is scenario.world and faster.config.path_gain == scenario.config.path_gain
    blocked = np.array([[5.0, 0.0], [5.0, 10.0]])
    world = World([np.array([[4.0, -1.0], [6.0, -1.0], [6.0, 11.0], [4.0, 11.0]])], 0.2, ([-2, -2], [12, 12]))
    with pytest.raises(ValueError, match="crosses an inflated obstacle"):  # a blocked path is refused
        Scenario(world, [[1.0, 1.0], [9.0, 1.0]])
    with pytest.raises(ValueError, match="outside free space"):
        Scenario(world, blocked)
    # A sensed scenario's path is a prior through a world the robot does not know: its ends are checked.
    Scenario(world, [[1.0, 1.0], [9.0, 1.0]], sensor=dg.SensorParams(range=3.0))
    with pytest.raises(ValueError, match="takes no keyword 'gain'"):
        Scenario(world, [[1.0, 1.0], [2.0, 1.0]], gain=3.0)


def test_simulate_takes_a_config_and_its_shorthand_alike():
    scenario = scenarios.cluttered()
    config = NavigationConfig(robot=dg.config.IntegratorChainConfig(order=3), governor_gain=6.0, t_final=60.0)
    by_config = simulate(scenario, config)
    by_keyword = simulate(scenario, 3, "vandermonde", governor_gain=6.0, t_final=60.0)
    by_scenario = simulate(scenario.replace(config=config))
    assert by_config.travel_time == by_keyword.travel_time == by_scenario.travel_time is not None
    with pytest.raises(ValueError, match="once"):
        simulate(scenario, config, config=config)


#: A default's value as code writes it, and the names it may be written under: each must appear
#: once in the package (its named constant), never as a literal default elsewhere.
DEFAULTS = [(r"(governor_gain|gain)[^\n=]*=\s*4\.0\b|lambda: \[4\.0\]|or 4\.0\b", "4.0"),
            (r"path_gain[^\n=]*=\s*1\.0\b", "1.0"), (r"t_final[^\n=]*=\s*300(\.0)?\b|or 300(\.0)?\b", "300")]


@pytest.mark.parametrize("pattern, value", DEFAULTS)
def test_each_default_is_written_once(pattern, value):
    found = [f"{path.relative_to(PACKAGE)}:{n}" for path in PACKAGE.rglob("*.py")
             for n, line in enumerate(path.read_text().splitlines(), 1)
             if re.search(pattern, line) and not line.lstrip().startswith("#")]
    assert not found, f"the default {value} written again at {found}"
