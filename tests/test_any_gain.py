"""Safe at any accepted setting: governor gains from 1 to 1e4, continuous and sampled-data.

The continuous governor's step is limited by h k_g L <= q (drake_gov.governor);
the sampled-data governor checks every update. Neither may ever let the robot
touch an inflated obstacle, whatever the gain or the period.
"""

import importlib

import numpy as np
import pytest

from drake_gov import SafetyAssessment, SampledDataGovernor, config, scenarios, simulate
from drake_gov.governor import STEP_FRACTION_RK2, governor_step_limit, prediction_lipschitz
from drake_gov.robots import IntegratorChain
from drake_gov.robots.unicycle_predictions import (
    Ball,
    BoundedCone,
    HeadwayCircular,
    HeadwayTriangular,
    IceCream,
    TruncatedIceCream,
)

ROBOTS = {
    "chain n=2 vandermonde": config.IntegratorChainConfig(order=2, prediction="vandermonde"),
    "chain n=3 lyapunov": config.IntegratorChainConfig(order=3, prediction="lyapunov"),
    "unicycle icecream": config.UnicycleConfig(prediction="icecream"),
}
WORLDS = ("cluttered", "corridor", "office")
#: The continuous governor's gains: each decade's step limit binds differently (1e3 behaves as 1e4,
#: with a run shortened the same way, and was dropped to keep the suite short).
GAINS = (1.0, 10.0, 100.0, 1e4)
PERIODS = (0.01, 0.05, 0.2)
#: The sampled-data governor checks every update, so its gains span the range with three
#: (the continuous governor, whose step limit depends on the gain, takes all of GAINS).
SAMPLED_GAINS = (1.0, 100.0, 1e4)
#: Simulated seconds of the continuous governor at the highest gains, whose
#: steps of q / (k_g L) make whole runs minutes long: the governor races to its
#: safety limit within the first second, which is where a too-long step collides.
SHORT_RUN = {1e4: 0.4}

_scenarios = {}


def _scenario(name):
    if name not in _scenarios:
        _scenarios[name] = scenarios.get_scenario(name)
    return _scenarios[name]


#: (world, gain) cases; the two costliest gains (whose step limit makes thousands of steps): the
#: highest on cluttered always, 100 there and both on the other worlds with --slow.
CONTINUOUS_CASES = [pytest.param(world, gain, marks=pytest.mark.slow)
                    if gain >= 100.0 and (world != "cluttered" or gain == 100.0) else (world, gain)
                    for world in WORLDS for gain in GAINS]


@pytest.mark.parametrize("world, gain", CONTINUOUS_CASES)
def test_continuous_governor_never_collides(world, gain):
    for label, robot in ROBOTS.items():
        result = simulate(_scenario(world), robot=robot, governor_gain=gain, t_final=SHORT_RUN.get(gain))
        assert not result.collision and result.min_clearance >= 0.0, (world, label, gain, result.min_clearance)
        if gain not in SHORT_RUN:
            assert result.reached, (world, label, gain)


#: (world, period) cases; the shortest period (the most updates) on cluttered always, on the other
#: worlds with --slow.
SAMPLED_CASES = [pytest.param(world, period, marks=pytest.mark.slow)
                 if period == min(PERIODS) and world != "cluttered" else (world, period)
                 for world in WORLDS for period in PERIODS]


@pytest.mark.parametrize("world, period", SAMPLED_CASES)
def test_sampled_data_governor_never_collides(world, period):
    for label, robot in ROBOTS.items():
        for gain in SAMPLED_GAINS:
            result = simulate(_scenario(world), robot=robot, governor_gain=gain, governor_period=period)
            assert not result.collision and result.min_clearance >= 0.0, (world, label, gain, period)
            assert result.reached, (world, label, gain, period)


def test_gain_80_on_the_users_room_was_a_collision_and_is_not():
    """The issue's report: examples/my_room.yaml at k_g = 80 went 0.374 m into an obstacle
    with fixed steps of 0.05 s; the same steps taken without the limit still collide."""
    room = scenarios.get_scenario("examples/my_room.yaml")
    limited = simulate(room, governor_gain=80.0)
    assert limited.reached and not limited.collision
    assert any("steps limited" in w for w in limited.notes) and not limited.warnings
    module = importlib.import_module("drake_gov.navigation.simulate")
    unlimited = module._limit_step
    try:
        module._limit_step = lambda config, *args: config
        raw = simulate(room, governor_gain=80.0)
    finally:
        module._limit_step = unlimited
    assert raw.collision and raw.min_clearance < -0.1
    assert raw.summary()["collision"] and raw.summary()["collision_time"] is not None


def test_step_limit_does_not_bind_at_the_papers_gain():
    """k_g = 4 with the robot's own 0.05 s step: q <= 0.49 for chains up to order 4,
    so the 12-run table is unchanged (tests/test_navigation.py checks it to 1e-9 s)."""
    for order in (1, 2, 3, 4):
        for prediction in ("lyapunov", "vandermonde"):
            robot = IntegratorChain(order, 2, prediction=prediction)
            assert governor_step_limit(4.0, robot.prediction) >= robot.max_step_size, (order, prediction)
    assert governor_step_limit(80.0, Ball()) == pytest.approx(STEP_FRACTION_RK2 / (80.0 * 2.0))


def _random_office_states(rng, count):
    for _ in range(count):
        x = rng.uniform(1.0, 9.0, 2)
        yield np.array([*x, rng.uniform(-np.pi, np.pi)]), x + rng.normal(size=2) * rng.uniform(0.05, 1.5)


@pytest.mark.parametrize("prediction", [Ball(), BoundedCone(), IceCream(), TruncatedIceCream(),
                                        HeadwayCircular(0.5), HeadwayTriangular(0.5)],
                         ids=lambda p: p.name)
def test_unicycle_lipschitz_constants_bound_the_clearance_change(prediction):
    """|clearance(M(X, y + delta)) - clearance(M(X, y))| <= L |delta| on random poses
    (away from the two sets' shape switches, which are jumps; see unicycle_predictions)."""
    world = _scenario("office").world
    rng = np.random.default_rng(3)
    lipschitz = prediction_lipschitz(prediction)
    worst = 0.0
    for state, y in _random_office_states(rng, 1500):
        delta = rng.normal(size=2)
        delta *= 1e-5 / np.linalg.norm(delta)
        change = abs(prediction.set_clearance(world, state, y + delta) - prediction.set_clearance(world, state, y))
        if change > 10 * lipschitz * 1e-5:  # a shape switch: a jump, not a slope
            continue
        worst = max(worst, change / 1e-5)
    assert 0.5 < worst <= lipschitz * (1 + 1e-6), (prediction.name, worst, lipschitz)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
@pytest.mark.parametrize("name", ["lyapunov", "vandermonde"])
def test_chain_lipschitz_constants_bound_the_clearance_change(order, name):
    world = _scenario("cluttered").world
    robot = IntegratorChain(order, 2, prediction=name)
    prediction, lipschitz = robot.prediction, prediction_lipschitz(robot.prediction)
    rng = np.random.default_rng(order)
    worst = 0.0
    for _ in range(400):
        y = rng.uniform(1.0, 9.0, 2)
        state = np.concatenate([y + rng.normal(size=2) * 0.5, rng.normal(size=2 * (order - 1)) * 0.3])
        delta = rng.normal(size=2)
        delta *= 1e-5 / np.linalg.norm(delta)
        change = abs(prediction.set_clearance(world, state, y + delta) - prediction.set_clearance(world, state, y))
        worst = max(worst, change / 1e-5)
    assert worst <= lipschitz * (1 + 1e-4), (order, name, worst, lipschitz)


def test_sampled_update_is_checked_halved_and_held():
    """One update: taken whole where its motion range is clear, halved where only part
    of the step is, held where none is; the taken position's range is always clear."""
    scenario = _scenario("cluttered")
    robot = IntegratorChain(2, 2)
    safety = SafetyAssessment(scenario.world, robot.prediction, robot.state_size)
    rng = np.random.default_rng(0)
    for gain in (0.5, 1e4):  # small steps are taken whole, huge ones halved or held
        governor = SampledDataGovernor(2, safety, gain=gain, period=0.05)
        for _ in range(200):
            y = rng.uniform(0.5, 9.5, 2)
            if scenario.world.point_clearance(y) <= 0.0:
                continue
            state = robot.rest_state(y)
            reference = rng.normal(size=2)
            sigma = safety.sigma(state, y)
            new, checked = governor.next_position(state, y, reference, sigma)
            assert safety.clearance(state, new) == checked >= 0.0
            moved = new - y
            # Along the reference and never longer than the whole step T k_g min(sigma, |r|).
            assert moved[0] * reference[1] - moved[1] * reference[0] == pytest.approx(0.0, abs=1e-12)
            assert moved @ reference >= 0.0
            assert np.linalg.norm(moved) <= 0.05 * gain * min(sigma, np.linalg.norm(reference)) * (1 + 1e-9)
        if gain < 1.0:
            assert governor.counts["whole"] > 100 and governor.counts["held"] == 0
        else:
            assert governor.counts["halved"] > 100


def test_a_sampled_governor_holds_between_updates():
    result = simulate(_scenario("cluttered"), 2, "vandermonde", governor_period=0.2, t_final=3.0)
    steps = np.diff(result.governor, axis=0)
    moving = np.linalg.norm(steps, axis=1) > 0.0
    # Logged every 0.05 s with updates every 0.2 s: at most every fourth sample moves.
    assert 0 < moving.sum() <= len(moving) // 4 + 1


def test_governor_period_from_a_scenario_file(tmp_path):
    text = scenarios.scenario_text("cluttered") + "governor: {period: 0.1}\n"
    path = tmp_path / "sampled.yaml"
    path.write_text(text)
    scenario = scenarios.get_scenario(str(path))
    assert scenario.governor_period == 0.1
    result = simulate(scenario, t_final=2.0)
    changes = np.flatnonzero(np.linalg.norm(np.diff(result.governor, axis=0), axis=1) > 0)
    # A sample at an update time t_k is logged before the update: the new y shows one
    # log period later, so changes appear only at t_k + 0.05 s.
    times = result.times[changes + 1] - 0.05
    assert len(times) >= 15
    np.testing.assert_allclose(times / 0.1, np.round(times / 0.1), atol=1e-9)
