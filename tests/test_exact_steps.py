"""The exact sampled-data loop (robots.exact_chain, navigation.exact_samples) against
independent integrations and brute force."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drake_gov import NavigationConfig, scenarios, simulate
from drake_gov.navigation.exact_samples import SAMPLES_PER_PERIOD, held_references
from drake_gov.robots import IntegratorChain
from drake_gov.robots.exact_chain import ExactChainLoop


def _integrated(gains, dim, state, y, period):
    """x^(n) = -sum kappa_i x^(i) + kappa_0 y written out per derivative (not through the
    companion matrix), integrated by scipy's DOP853 at 1e-12."""
    order = len(gains)

    def field(_, x):
        levels = x.reshape(order, dim)
        u = gains[0] * y - sum(gains[i] * levels[i] for i in range(order))
        return np.concatenate([levels[1:].reshape(-1), u])

    return solve_ivp(field, (0.0, period), state, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("order", [1, 2, 3, 4, 5, 6])
def test_one_exact_step_equals_the_integrated_closed_loop(order, dim):
    """Drake's discrete LinearSystem, stepped once at T, lands where the continuous closed loop
    integrated at 1e-12 does (to 1e-9 m), from random moving states towards random y."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    robot = IntegratorChain(order, dim)
    rng = np.random.default_rng(10 * order + dim)
    for period in (0.05, 0.1, 0.37):
        loop = ExactChainLoop(robot.gains, dim, period)
        state, y = rng.normal(size=order * dim), rng.normal(size=dim)
        builder = DiagramBuilder()
        system = builder.AddSystem(loop.discrete_system(np.zeros(dim)))
        held = builder.AddSystem(ConstantVectorSource(y))
        builder.Connect(held.get_output_port(), system.get_input_port())
        simulator = Simulator(builder.Build())
        simulator.get_mutable_context().SetDiscreteState(state)
        simulator.AdvanceTo(period)  # one update, at t = 0
        stepped = simulator.get_context().get_discrete_state_vector().CopyToVector()
        expected = _integrated(robot.gains, dim, state, y, period)
        assert np.max(np.abs(stepped - expected)) < 1e-9, (order, dim, period)
        # and the states inside the period, from the same exponentials
        inner = loop.states_between(state[None], y[None], [0.0, 0.3 * period, period])[0]
        assert np.allclose(inner[0], state, atol=1e-12)
        assert np.max(np.abs(inner[1] - _integrated(robot.gains, dim, state, y, 0.3 * period))) < 1e-9
        assert np.max(np.abs(inner[2] - stepped)) < 1e-9


def test_displacement_bound_holds():
    """beta bounds ||x(t_k + s) - x_k|| / ||X_k - E y|| from random states on a fine grid of s, and
    is within 10% of the matrix norm's maximum on that grid (the worst state's ratio)."""
    for order in (1, 2, 3, 4):
        loop = ExactChainLoop(IntegratorChain(order, 2).gains, 2, 0.1)
        rng = np.random.default_rng(order)
        beta = loop.displacement_bound()
        worst = 0.0
        offsets = np.linspace(0.0, 0.1, 401)
        for _ in range(200):
            state, y = rng.normal(size=2 * order), rng.normal(size=2)
            inner = loop.states_between(state[None], y[None], offsets)[0, :, :2]
            ratio = np.max(np.linalg.norm(inner - state[:2], axis=1)) / np.linalg.norm(state - loop.embedding @ y)
            worst = max(worst, ratio)
        from scipy.linalg import expm

        fine = max(np.linalg.norm(loop.embedding.T @ (expm(loop.closed_loop * s) - np.eye(2 * order)), 2)
                   for s in offsets)
        assert worst <= fine * (1 + 1e-12) and fine <= beta < 1.1 * fine, (order, worst, fine, beta)


@pytest.fixture(scope="module")
def pair():
    """One scenario run at 20 Hz stepped exactly and integrated by RK5 at 1e-10 (1 ms steps at
    most, so that the arrival clock's interpolation is below 1e-7 s)."""
    scenario = scenarios.get_scenario("cluttered")
    exact = simulate(scenario, 2, "vandermonde", config=NavigationConfig(governor_period=0.05))
    integrated = simulate(scenario, 2, "vandermonde", config=NavigationConfig(governor_period=0.05, exact_steps=False),
                          integrator="runge_kutta5", accuracy=1e-10, max_step_size=1e-3)
    return exact, integrated


def test_same_decisions_and_travel_time_as_the_integrated_loop(pair):
    """The same governor positions at every update (so the same accepted / halved / held
    decisions) and travel times within 1e-6 s."""
    exact, integrated = pair
    assert exact.reached and exact.steps == 0  # no integrator step at all
    # the integrated run logs at 0.05 s too: its samples are the updates
    n = min(len(exact.times), len(integrated.times))
    assert np.allclose(exact.times[:n], integrated.times[:n], atol=1e-12)
    assert np.max(np.abs(exact.governor[:n] - integrated.governor[:n])) < 1e-8
    assert np.max(np.abs(exact.states[:n] - integrated.states[:n])) < 1e-8
    assert abs(exact.travel_time - integrated.travel_time) < 1e-6, (exact.travel_time, integrated.travel_time)


def test_reported_clearance_is_the_least_of_fifty_exact_samples_per_period():
    """min_clearance equals brute force over every period's 50 exact positions (the pruned
    search in exact_clearance skips only periods that cannot hold a lower one)."""
    scenario = scenarios.get_scenario("cluttered")
    config = NavigationConfig(governor_period=0.1)
    result = simulate(scenario, 3, "vandermonde", config=config)
    loop = ExactChainLoop(IntegratorChain(3, 2).gains, 2, 0.1)
    # the updates are every other logged sample (the log period is 0.05 s)
    updates = slice(0, None, 2)
    states, governor = result.states[updates], result.governor[updates]
    assert np.allclose(np.diff(result.times[updates]), 0.1)
    offsets = np.arange(SAMPLES_PER_PERIOD) * (0.1 / SAMPLES_PER_PERIOD)
    inner = loop.states_between(states[:-1], held_references(governor), offsets)[:, :, :2].reshape(-1, 2)
    brute = min(min(scenario.world.point_clearance(p) for p in inner),
                scenario.world.point_clearance(states[-1, :2]))
    assert abs(result.min_clearance - brute) < 1e-12
    # the dense log at 0.05 s: its odd samples are mid-period exact states, not held ones
    middle = loop.states_between(states[:-1], held_references(governor), [0.05])[:, 0]
    assert np.allclose(result.states[1:-1:2], middle, atol=1e-12)


@pytest.mark.parametrize("half", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_no_negative_clearance_between_updates_on_builtin_and_random_worlds(half):
    """On the built-in 2-D and 3-D worlds and 50 random worlds (25 per half; the built-ins and the
    second half with --slow), at 20 Hz and 5 Hz, with gains up to 20: the clearance at 50 exact
    positions per period is never negative."""
    from drake_gov.scenarios.random import random_world

    runs = [] if half == 0 else [(scenarios.get_scenario(name), order)
                                 for name in ("corridor", "cluttered", "office", "forest3d") for order in (2, 4)]
    runs += [(random_world(seed, dim=2 if seed % 5 else 3, obstacles=12), 2 + seed % 3)
             for seed in range(25 * half, 25 * half + 25)]
    for k, (scenario, order) in enumerate(runs):
        config = NavigationConfig(governor_period=(0.05, 0.2)[k % 2], governor_gain=(4.0, 20.0)[k % 3 == 0])
        result = simulate(scenario, order, "vandermonde" if k % 4 else "lyapunov", config=config)
        assert not result.collision and result.min_clearance >= 0.0, (scenario.name, order, config)
        assert result.reached, scenario.name
