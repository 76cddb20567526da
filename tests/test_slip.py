"""Wheel slip on a unicycle (robust.margins, Unicycles: wheel slip): under forward control the
distance to the held goal never grows for any forward-speed factor above 0 and any turn-rate
error, so the ball prediction keeps its certificate with no margin."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drake_gov import scenarios, simulate
from drake_gov.robots.unicycle import Unicycle
from drake_gov.robots.unicycle_kinematics import command, limit_speeds
from drake_gov.robust import RobustBounds


def _slipping_run(robot, truth, y, factors, turn_errors, switches, until=6.0):
    """The forward-controlled unicycle with its speed times factors[k] and its turn rate plus
    turn_errors[k] after switches[k] (piecewise constant), DOP853 at 1e-10: (times, positions)."""
    def velocity(t, s):
        k = int(np.searchsorted(switches, t, side="right"))
        v, omega = limit_speeds(command("forward", s, y, **robot.gains), robot.limits["max_speed"],
                                robot.limits["max_turn_rate"])
        v *= factors[k]
        return [v * math.cos(s[2]), v * math.sin(s[2]), omega + turn_errors[k]]

    inside = switches[switches < until]
    times = np.sort(np.r_[np.linspace(0.0, until, 200), inside, np.nextafter(inside, np.inf)])
    run = solve_ivp(velocity, (0.0, until), truth, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=times,
                    max_step=0.1)
    return run.t, run.y[:2].T


def test_a_slipping_unicycle_stays_in_its_ball():
    """Random poses and goals, speed factors anywhere in (0, 3) and turn-rate errors up to 5 rad/s,
    switching at random times: ||x(t) - y|| never exceeds ||x(0) - y|| (to the integration's 1e-7 m).
    Not vacuous: wheels that reverse (a factor below 0) carry the robot out of its ball."""
    robot = Unicycle(prediction="ball", k_v=2.0, k_omega=3.0, max_speed=1.0, max_turn_rate=3.0)
    rng = np.random.default_rng(11)
    grew = 0
    for case in range(8):
        truth = np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi)]
        y = truth[:2] + rng.normal(scale=float(rng.choice([0.1, 1.0, 3.0])), size=2)
        switches = np.sort(rng.uniform(0.0, 6.0, 20))
        factors = rng.uniform(0.05, 3.0, 21)
        turns = rng.uniform(-5.0, 5.0, 21)
        _, positions = _slipping_run(robot, truth, y, factors, turns, switches)
        radius = float(np.linalg.norm(truth[:2] - y))
        assert np.linalg.norm(positions - y, axis=1).max() <= radius + 1e-7, case
        _, reversed_ = _slipping_run(robot, truth, y, -factors, turns, switches, until=1.5)
        grew += np.linalg.norm(reversed_ - y, axis=1).max() > radius + 1e-3
    assert grew >= 4, grew


@pytest.mark.parametrize("simulate_as", ["adversarial", "random"])
def test_slipping_unicycles_reach_without_contact(simulate_as):
    """The built-in worlds (the adversarial slip in all three, the random one in cluttered), the
    ball prediction, slip 0.3 (and a 2 cm state error with the adversarial slip): every run arrives
    with clearance >= 0, the slip realised at its bound."""
    for name in ("cluttered", "office", "corridor") if simulate_as == "adversarial" else ("cluttered",):
        scenario = scenarios.get_scenario(name)
        bounds = RobustBounds(slip=0.3, state_error=0.02 if simulate_as == "adversarial" else 0.0,
                              simulate=simulate_as)
        config = dataclasses.replace(scenario.config, robust=bounds, governor_period=0.05)
        result = simulate(scenario, Unicycle(prediction="ball"), config=config)
        assert result.reached and not result.collision and result.min_clearance >= 0.0, name
        assert result.robust["slip_ratio"] == pytest.approx(1.0, abs=1e-12), name
        assert result.robust["robust_margin_m"] == bounds.state_error, name


def test_a_slip_above_its_bound_says_so():
    scenario = scenarios.get_scenario("corridor")
    config = dataclasses.replace(scenario.config, robust=RobustBounds(slip=0.3, scale=1.5), governor_period=0.05)
    result = simulate(scenario, Unicycle(prediction="ball"), config=config, t_final=2.0)
    assert result.robust["slip_ratio"] == pytest.approx(1.5)
    assert any("slip 0.45 exceeds the configured bound 0.3 (1.50x)" in w and "still below 1" in w
               for w in result.warnings), result.warnings


@pytest.mark.parametrize("robot, bounds, message", [
    ("chain", RobustBounds(slip=0.2), "no margin is proved for the robot 'integrator_chain'"),
    ("icecream", RobustBounds(slip=0.2), "no margin is proved for the robot 'unicycle'"),
    ("headway", RobustBounds(slip=0.2), "no margin is proved for the robot 'unicycle'"),
    ("ball", RobustBounds(slip=1.0), r"robust slip must be a number in \[0, 1\)"),
])
def test_slip_the_proof_does_not_cover_is_refused(robot, bounds, message):
    from drake_gov.robots import IntegratorChain

    robots = {"chain": lambda: IntegratorChain(2, 2), "icecream": lambda: Unicycle(prediction="icecream"),
              "headway": lambda: Unicycle(controller="headway", prediction="headway_circular"),
              "ball": lambda: Unicycle(prediction="ball")}
    scenario = scenarios.get_scenario("corridor")
    with pytest.raises(ValueError, match=message):
        simulate(scenario, robots[robot](), config=dataclasses.replace(scenario.config, robust=bounds.check(),
                                                                       governor_period=0.05))
