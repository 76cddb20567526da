"""The frozen-governor futures (drake_gov.futures): each slice's set holds the robot from the
slice's start on and the speed bound holds after the horizon, checked against the closed loop
integrated independently (scipy's RK45 at 1e-10) from random states; the closed-form integral
against quadrature."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.integrate import quad, solve_ivp

from drake_gov.futures import UnicycleFuture, forward_integral
from drake_gov.robots.unicycle import Unicycle
from drake_gov.robots.unicycle_kinematics import command, limit_speeds

#: Unicycles with and without limits, both controllers, every range shape (ball, capsule, triangle).
ROBOTS = {
    "forward icecream": dict(controller="forward"),
    "forward ball, fast and limited": dict(controller="forward", prediction="ball", k_v=4.0, k_omega=6.0,
                                           max_speed=2.0, max_turn_rate=3.14),
    "headway triangular, limited": dict(controller="headway", prediction="headway_triangular", k_r=2.0,
                                        epsilon=0.3, max_speed=1.0, max_turn_rate=2.0),
    "headway circular": dict(controller="headway", k_r=1.0, epsilon=0.5),
}
HORIZON, SLICES, LATEST = 2.0, 4, 12.0
#: [m] where the check's integration stops (the ranges all hold y; the speed there is below k ARRIVED).
ARRIVED = 1e-7


@pytest.mark.parametrize("phi0", [0.0, 0.3, 1.5, 2.0, math.pi])
@pytest.mark.parametrize("rate", [0.5, 2.0])
def test_forward_integral_is_the_integral_from_below(phi0, rate):
    """I(tau) = the integral of cos^2(min(pi/2, phi0 e^{-rate s})) over [0, tau], from below and
    within 1e-8 of scipy's quadrature."""
    taus = np.array([0.0, 0.05, 0.5, 2.0, 8.0])
    values = forward_integral(phi0, rate, taus)
    truth = np.array([quad(lambda s: math.cos(min(0.5 * math.pi, phi0 * math.exp(-rate * s))) ** 2, 0.0, t,
                           limit=200, epsabs=1e-13, epsrel=1e-13)[0] for t in taus])
    assert np.all(values <= truth + 1e-13) and np.all(truth - values <= 1e-8 * np.maximum(truth, 1.0)), values - truth


def _distance(points: np.ndarray, p: np.ndarray) -> float:
    geometry = shapely.Point(points[0]) if len(points) == 1 else (
        shapely.LineString(points) if len(points) == 2 else shapely.Polygon(points))
    return float(shapely.Point(p).distance(geometry))


@pytest.mark.parametrize("label", list(ROBOTS))
def test_unicycle_future_holds_the_closed_loop(label):
    """From random states and goals: the position at every t >= s_k lies in slice k's set, the
    speed |v| at every t >= T is at most speed_bound; not vacuous: some later slices are balls
    smaller than the motion range, and some bounds are below a rest speed of 0.05 m/s."""
    robot = Unicycle(**ROBOTS[label])
    future = UnicycleFuture(robot, HORIZON, SLICES)
    rng = np.random.default_rng(len(label))
    shrunk = slow = 0
    for _ in range(12):
        state = np.r_[rng.uniform(-2.0, 2.0, 2), rng.uniform(-math.pi, math.pi)]
        y = state[:2] + rng.normal(scale=float(rng.choice([0.02, 0.5, 2.0])), size=2)

        def velocity(_, s, y=y):
            v, omega = limit_speeds(command(robot.controller, s, y, **robot.gains), robot.limits["max_speed"],
                                    robot.limits["max_turn_rate"])
            return [v * math.cos(s[2]), v * math.sin(s[2]), omega]

        def arrived(_, s, y=y):  # within ARRIVED of y: the heading to y is rounding noise from there
            return math.hypot(s[0] - y[0], s[1] - y[1]) - ARRIVED

        arrived.terminal = True
        solution = solve_ivp(velocity, (0.0, LATEST), state, method="DOP853", rtol=1e-10, atol=1e-12,
                             dense_output=True, events=arrived)
        end = solution.t[-1]
        ranges = future.ranges(state, y)
        for start, (points, radius) in zip(future.starts, ranges, strict=True):
            for t in np.linspace(start, max(start, end), 120):
                assert _distance(points, solution.sol(t)[:2]) <= radius + 1e-9, (label, start, t)
        later = np.linspace(HORIZON, max(HORIZON, end), 200)
        speeds = np.abs(robot.control_inputs(solution.sol(later).T, np.tile(y, (len(later), 1)))[:, 0])
        bound = future.speed_bound(state, y)
        if end > HORIZON:  # (arrived before it: from then on within ARRIVED of y, nothing to check)
            assert speeds.max() <= bound + 1e-9, (label, speeds.max(), bound)
        shrunk += any(len(p) == 1 and r < ranges[0][1] for p, r in ranges[1:]) or (
            len(ranges[0][0]) > 1 and len(ranges[-1][0]) == 1)
        slow += bound <= 0.05
    assert shrunk >= 2 and slow >= 1, (shrunk, slow)


def test_forward_control_needs_a_heading_gain_above_the_speed_gain():
    with pytest.raises(ValueError, match="needs k_omega > k_v .* got k_omega 1, k_v 1"):
        UnicycleFuture(Unicycle(k_v=1.0, k_omega=1.0), HORIZON, SLICES)


def test_a_robot_without_a_future_is_refused_among_moving_obstacles():
    from drake_gov.geometry import World
    from drake_gov.sliced_safety import SlicedSafety

    class Point:
        prediction = None

        def __repr__(self):
            return "Point()"

    with pytest.raises(ValueError, match=r"an integrator chain, a unicycle, the quadrotor.*Point\(\) gives none"):
        SlicedSafety(Point(), World([], 0.1, dim=2), [], horizon=2.0)
