"""Robust certificates among moving obstacles (sliced_safety, Robust): gamma_v against the simulated
impulse response, the true robot's speed after the horizon against its bound under disturbances
and state errors at their bounds, and disturbed runs among crossing people that meet none while
moving."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from test_moving import _contact_speeds
from test_robust import ROOT_SETS, _piecewise

from drake_gov.robots import IntegratorChain
from drake_gov.robots.phd import companion_matrix, phd_gains
from drake_gov.robust import RobustBounds
from drake_gov.robust.margins import velocity_disturbance_gain

HORIZON = 2.0


#: Orders 2-6 of the paper's roots and the complex (overshooting) ones (n = 1's gamma_v is 2 by its proof).
VELOCITY_SETS = ROOT_SETS[1:6] + ROOT_SETS[-3:]


@pytest.mark.parametrize("label,roots", VELOCITY_SETS, ids=[s[0] for s in VELOCITY_SETS])
def test_gamma_v_is_the_integral_of_the_velocity_response(label, roots):
    """gamma_v = int |e_2^T e^{K s} b| (n >= 2): from above, within 1e-4 of quadrature over the
    response integrated by DOP853 at 1e-12 (independent of the margins' exponentials)."""
    gains = phd_gains(roots)
    k = companion_matrix(gains)
    run = solve_ivp(lambda t, z: k @ z, (0.0, 200.0), np.eye(gains.size)[-1], method="DOP853", rtol=1e-12,
                    atol=1e-14, dense_output=True)
    truth = quad(lambda s: abs(run.sol(s)[1]), 0.0, 200.0, limit=2000, epsabs=1e-12)[0]
    value = velocity_disturbance_gain(gains)
    assert truth - 1e-9 <= value <= truth * (1.0 + 1e-4), (value, truth)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_the_true_speed_after_the_horizon_is_within_its_bound(order):
    """From Xhat within delta of X and a piecewise-constant disturbance at wbar: the true speed at
    every t >= T is at most speed_bound(Xhat, y) + robust_speed_margin (DOP853 at 1e-11); not vacuous."""
    from drake_gov.futures import ChainFuture

    dim, wbar, delta = 2, 0.02, 0.01
    robot = IntegratorChain(order, dim)
    future = ChainFuture(robot, HORIZON, 4)
    a = np.kron(companion_matrix(robot.gains), np.eye(dim))
    rng = np.random.default_rng(order)
    times = np.linspace(HORIZON, 12.0, 300)
    worst = 0.0
    for _ in range(4):
        y = rng.normal(size=dim)
        rest = np.zeros(order * dim)
        rest[:dim] = y
        state = rest + rng.normal(scale=0.3, size=order * dim)
        error = rng.normal(size=order * dim)
        estimate = state + delta * error / np.linalg.norm(error)
        switches = np.sort(rng.uniform(0.0, 12.0, 25))
        inputs = rng.normal(size=(26, dim))
        inputs *= wbar / np.linalg.norm(inputs, axis=1, keepdims=True)
        states = _piecewise(a, state, rest, switches, inputs, times if order > 1 else np.r_[0.0, times])
        states = states[-times.size:]
        forces = np.zeros_like(states)
        forces[:, -dim:] = inputs[np.searchsorted(switches, times)]
        speeds = np.linalg.norm(((states - rest) @ a.T + forces)[:, :dim], axis=1)
        bound = future.speed_bound(estimate, y) + future.robust_speed_margin(wbar, delta)
        assert speeds.max() <= bound, (speeds.max(), bound)
        worst = max(worst, float(speeds.max() / bound))
    assert worst >= 0.2, worst


def test_disturbed_robots_among_crossing_people_meet_none_while_moving():
    """The crossing hallway, chains of orders 1 and 2 with an input disturbance and a state error at
    their bounds (adversarial: pushed towards the nearest obstacle): no person overlaps the true
    robot while it moves faster than the rest speed (shapely, at every logged sample), the realised
    sizes at the bounds, and both arrive."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    for order, gain, horizon in [(1, 20.0, 2.0), (2, 4.0, 3.0)]:
        bounds = RobustBounds(disturbance=0.01, state_error=0.01, simulate="adversarial")
        config = dataclasses.replace(scenario.config, governor_gain=gain, horizon=horizon, robust=bounds)
        result = simulate(scenario, order, "vandermonde", config=config)
        assert result.robust["disturbance_ratio"] == pytest.approx(1.0) and result.robust["robust_margin_m"] > 0.0
        speeds = _contact_speeds(scenario, result)  # at every sample overlapping a person's true shape
        assert all(v <= REST_SPEED for v in speeds), (order, speeds[:3])
        assert result.reached and result.moving["collisions"] == 0 and result.min_clearance >= 0.0, order


@pytest.mark.parametrize("known", [True, False], ids=["paths known", "speed bound"])
def test_delayed_robots_among_crossing_people_meet_none_while_moving(known):
    """Latency among moving obstacles (sliced_safety, Latency): the crossing hallway with the state
    30 ms late and the reference 20 ms late (with a disturbance and a state error at their bounds),
    orders 1 and 3: no person overlaps the true robot while it moves (every logged sample), both
    arrive; with only a speed bound the people are known as of the late state (25 s of it: the
    people pacing the hallway hold a speed-bounded robot back, delayed or not)."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.scenarios.moving import crossing

    scenario = crossing(known=known)
    for order, gain, horizon in [(1, 20.0, 2.0), (3, 8.0, 4.0)]:
        bounds = RobustBounds(disturbance=0.01, state_error=0.01, latency=[0.03, 0.02], simulate="adversarial")
        config = dataclasses.replace(scenario.config, governor_gain=gain, horizon=horizon, robust=bounds,
                                     t_final=120.0 if known else 25.0)
        result = simulate(scenario, order, "vandermonde", config=config)
        speeds = _contact_speeds(scenario, result)
        assert all(v <= REST_SPEED for v in speeds), (order, speeds[:3])
        assert result.moving["collisions"] == 0 and result.min_clearance >= 0.0, order
        assert result.reached or not known, order


def test_latency_starts_the_slices_later_and_ages_what_is_known():
    """sigma_T with latency [tau_1, tau_2] at t equals, for known paths, sigma_T without latency at
    t + tau_2 (the slices start when the reference takes effect); for a speed bound it is the value
    with the covers grown from the shape seen at t - tau_1, so never above the undelayed one at t + tau_2."""
    from drake_gov.scenarios.moving import crossing
    from drake_gov.sliced_safety import SlicedSafety

    rng = np.random.default_rng(3)
    robot, delayed = IntegratorChain(2, 2), RobustBounds(latency=[0.05, 0.04])
    for known in (True, False):
        scenario = crossing(known=known)
        world, people = scenario.world, scenario.moving
        late = SlicedSafety(robot, world, people, 3.0, 6, rest_speed=None, bounds=delayed)
        now = SlicedSafety(robot, world, people, 3.0, 6, rest_speed=None)
        lower = 0
        for _ in range(100):
            t = float(rng.uniform(0.0, 30.0))
            y = np.array([rng.uniform(1.0, 15.0), rng.uniform(0.5, 3.5)])
            state = np.r_[y + rng.normal(scale=0.3, size=2), rng.normal(scale=0.5, size=2)]
            a, b = late.clearance(state, y, t), now.clearance(state, y, t + 0.04)
            if known:
                assert a == b, (t, a, b)
            else:
                assert a <= b + 1e-12, (t, a, b)
                lower += a < b - 1e-6
    assert lower >= 5, lower  # the aged covers matter where a person is near


def test_sensor_noise_among_moving_obstacles_is_refused():
    from drake_gov.scenarios.moving import crossing
    from drake_gov.sliced_safety import SlicedSafety

    scenario = crossing()
    with pytest.raises(ValueError, match="sensor noise among moving obstacles is not proved"):
        SlicedSafety(IntegratorChain(1, 2), scenario.world, scenario.moving, 2.0, 4,
                     bounds=RobustBounds(range_noise=0.02))


@pytest.mark.parametrize("robot, bounds, message", [
    ("unicycle", RobustBounds(state_error=0.01, latency=(0.02, 0.0)), "no closed-form held motion"),
    ("unicycle", RobustBounds(disturbance=0.01), "no margin is proved for the robot 'unicycle'"),
])
def test_robust_runs_the_proof_does_not_cover_among_moving_obstacles_are_refused(robot, bounds, message):
    from drake_gov import simulate
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    config = dataclasses.replace(scenario.config, robust=bounds)
    with pytest.raises(ValueError, match=message):
        simulate(scenario, IntegratorChain(1, 2) if robot == "chain" else Unicycle(prediction="ball"), config=config)


def test_a_unicycles_future_from_its_estimate_holds_the_true_robot():
    """Forward control, the ball prediction, an estimate off by delta (position and heading): the
    true closed loop (DOP853 at 1e-10) stays in every slice's set grown by delta from the slice's
    start on, and its speed after the horizon is within the robust future's bound; not vacuous."""
    import math

    from drake_gov.futures import UnicycleFuture
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.robots.unicycle_kinematics import command, limit_speeds

    delta, robot = 0.02, Unicycle(prediction="ball", k_v=2.0, k_omega=3.0, max_speed=1.0)
    future, speed_margin = UnicycleFuture(robot, HORIZON, 4).robust(0.0, delta)
    assert speed_margin == 0.0
    rng, slow = np.random.default_rng(7), 0
    for _ in range(12):
        truth = np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi)]
        error = rng.normal(size=3)
        estimate = truth + delta * error / np.linalg.norm(error)
        y = truth[:2] + rng.normal(scale=float(rng.choice([0.005, 0.5, 2.0])), size=2)

        def velocity(_, s, y=y):
            v, omega = limit_speeds(command("forward", s, y, **robot.gains), robot.limits["max_speed"], None)
            return [v * math.cos(s[2]), v * math.sin(s[2]), omega]

        def arrived(_, s, y=y):  # within 1e-7 m of y: the heading to y is rounding noise from there
            return math.hypot(s[0] - y[0], s[1] - y[1]) - 1e-7

        arrived.terminal = True
        run = solve_ivp(velocity, (0.0, 10.0), truth, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True,
                        events=arrived)
        end = run.t[-1]
        for start, (points, radius) in zip(future.starts, future.ranges(estimate, y), strict=True):
            for t in np.linspace(start, max(start, end), 80):
                gap = float(np.min(np.linalg.norm(points - run.sol(t)[:2], axis=1)))  # a ball or a point set
                assert len(points) > 1 or gap <= radius + delta + 1e-9, (start, t, gap, radius)
        later = np.linspace(HORIZON, max(HORIZON, end), 100)
        speeds = np.abs(robot.control_inputs(run.sol(later).T, np.tile(y, (len(later), 1)))[:, 0])
        bound = future.speed_bound(estimate, y)
        assert end <= HORIZON or speeds.max() <= bound + 1e-9, (speeds.max(), bound)
        slow += bound <= 0.05
    assert slow >= 1


def test_a_slipping_unicycles_future_holds_it():
    """Forward control, the ball prediction, wheels off by factors in [1 - 0.2, 1 + 0.2] on both the
    speed and the turn rate (piecewise constant, DOP853 at 1e-10): from each slice's start on the
    robot stays in the slice's ball B(y, D_k), and its true speed after the horizon is within the
    bound; not vacuous (the balls shrink below the start's distance, some bounds are at rest)."""
    import math

    from drake_gov.futures import UnicycleFuture
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.robots.unicycle_kinematics import command, limit_speeds

    slip, robot = 0.2, Unicycle(prediction="ball", k_v=2.0, k_omega=4.0, max_speed=1.0)
    future, _ = UnicycleFuture(robot, HORIZON, 4).robust(0.0, 0.0, slip)
    rng, slow, shrunk = np.random.default_rng(17), 0, 0
    for case in range(10):
        truth = np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi)]
        y = truth[:2] + rng.normal(scale=float(rng.choice([0.05, 0.5, 2.0])), size=2)
        if case == 0:  # the goal 10 cm ahead: at rest by the horizon
            truth, y = np.zeros(3), np.array([0.1, 0.0])
        switches = np.sort(rng.uniform(0.0, 8.0, 16))
        factors = rng.uniform(1.0 - slip, 1.0 + slip, (17, 2))

        def velocity(t, s, y=y, switches=switches, factors=factors):
            k = int(np.searchsorted(switches, t, side="right"))
            v, omega = limit_speeds(command("forward", s, y, **robot.gains), robot.limits["max_speed"], None)
            v, omega = v * factors[k, 0], omega * factors[k, 1]
            return [v * math.cos(s[2]), v * math.sin(s[2]), omega]

        run = solve_ivp(velocity, (0.0, 8.0), truth, method="DOP853", rtol=1e-10, atol=1e-12, dense_output=True,
                        max_step=0.05)
        start_distance = float(np.linalg.norm(truth[:2] - y))
        for start, (points, radius) in zip(future.starts, future.ranges(truth, y), strict=True):
            if len(points) > 1:
                continue  # the motion range's own set (the ball M(X, y): robust.margins, wheel slip)
            shrunk += radius < 0.9 * start_distance
            gaps = np.linalg.norm(run.sol(np.linspace(start, 8.0, 120))[:2].T - y, axis=1)
            assert gaps.max() <= radius + 1e-7, (start, gaps.max(), radius)
        later = np.linspace(HORIZON, 8.0, 100)
        states = run.sol(later).T
        commanded = np.abs(robot.control_inputs(states, np.tile(y, (len(later), 1)))[:, 0])
        true_speeds = commanded * factors[np.searchsorted(switches, later, side="right"), 0]
        bound = future.speed_bound(truth, y)
        assert true_speeds.max() <= bound + 1e-9, (true_speeds.max(), bound)
        slow += bound <= 0.05
    assert slow >= 1 and shrunk >= 5, (slow, shrunk)


def test_slipping_unicycles_among_crossing_people_meet_none_while_moving():
    """The crossing hallway, the forward unicycle (k_v 2, k_omega 4) with the ball prediction and a
    wheel slip of 0.2 (adversarial and random) and a 2 cm state error: no person overlaps it while
    it moves, and it arrives; a slip its gains cannot keep the heading converging under is refused."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    for bounds in (RobustBounds(slip=0.2, state_error=0.02), RobustBounds(slip=0.2, simulate="random")):
        config = dataclasses.replace(scenario.config, governor_gain=8.0, horizon=3.0, robust=bounds)
        result = simulate(scenario, Unicycle(prediction="ball", k_v=2.0, k_omega=4.0, max_speed=1.0), config=config)
        speeds = _contact_speeds(scenario, result)
        assert all(v <= REST_SPEED for v in speeds), speeds[:3]
        assert result.reached and result.moving["collisions"] == 0 and result.robust["slip_ratio"] == 1.0
    config = dataclasses.replace(scenario.config, robust=RobustBounds(slip=0.2))
    with pytest.raises(ValueError, match=r"needs \(1 - slip\) k_omega > \(1 \+ slip\) k_v"):
        simulate(scenario, Unicycle(prediction="ball", k_v=2.0, k_omega=3.0, max_speed=1.0), config=config)


def test_a_unicycle_with_a_localisation_error_among_crossing_people():
    """The Jackal-like forward unicycle with the ball prediction, its position and heading seen off
    by 0.02 (adversarial): no person overlaps it while it moves faster than the rest speed, and it
    arrives."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    config = dataclasses.replace(scenario.config, governor_gain=8.0, horizon=3.0,
                                 robust=RobustBounds(state_error=0.02, simulate="adversarial"))
    result = simulate(scenario, Unicycle(prediction="ball", k_v=2.0, k_omega=3.0, max_speed=1.0), config=config)
    assert result.robust["robust_margin_m"] == pytest.approx(0.02)
    speeds = _contact_speeds(scenario, result)
    assert all(v <= REST_SPEED for v in speeds), speeds[:3]
    assert result.reached and result.moving["collisions"] == 0 and result.min_clearance >= 0.0
