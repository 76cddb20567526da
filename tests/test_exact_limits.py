"""Derivative limits checked exactly along the held motion (robots.limits.ExactDerivativeLimits):
the bounds against brute force, the limits between a sampled-data governor's updates, and the
price of the limits on a BARN world."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.robots.limits import DerivativeLimits, ExactDerivativeLimits
from drake_gov.robots.phd import companion_matrix, default_roots, phd_gains
from drake_gov.scenarios import get_scenario

BARN = Path(__file__).resolve().parent / "data" / "barn" / "world_0.world"


def _brute_suprema(gains, dim, state, y, orders) -> np.ndarray:
    """sup over t of ||x^(k)(t)|| by DOP853 at 1e-12 on [0, 60] s sampled every 2 ms (independent
    of the exponentials the bound uses); x^(n) = u = -kappa . (X - E y)."""
    n = gains.size
    a = np.kron(companion_matrix(gains), np.eye(dim))
    error = np.asarray(state, float).copy()
    error[:dim] -= y
    times = np.linspace(0.0, 60.0, 30_001)
    run = solve_ivp(lambda t, z: a @ z, (0.0, 60.0), error, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    levels = run.y.T.reshape(-1, n, dim)
    out = []
    for k in orders:
        values = levels[:, k] if k < n else -np.einsum("i,tid->td", gains, levels)
        out.append(np.linalg.norm(values, axis=1).max())
    return np.array(out)


@pytest.mark.parametrize("order,dim", [(1, 2), (2, 2), (3, 2), (4, 3), (2, 3)])
def test_exact_bounds_cover_the_motion_and_are_tight(order, dim):
    gains = phd_gains(default_roots(order))
    limits = {k: 1.0 for k in range(1, min(order, 3) + 1)}
    exact, lyapunov = ExactDerivativeLimits(gains, dim, limits), DerivativeLimits(gains, dim, limits)
    rng = np.random.default_rng(order * 10 + dim)
    for _ in range(5):
        state, y = rng.normal(size=order * dim), rng.normal(size=dim)
        brute = _brute_suprema(gains, dim, state, y, sorted(limits))
        bound = exact.bounds(state, y)
        assert np.all(bound >= brute * (1.0 - 1e-9))
        assert np.all(bound <= brute * 1.002 + 1e-9)
        assert np.all(bound <= lyapunov.bounds(state, y) * (1.0 + 1e-12))


def _intra_period(result, gains, dim, period, samples=20):
    """(K, samples, n*d) exact states inside every period of a sampled-data run's logs (the
    governor logged at t_(k+1) is the y held over [t_k, t_(k+1)])."""
    from drake_gov.robots.exact_chain import exact_chain_loop

    loop = exact_chain_loop(tuple(gains.tolist()), dim, period)
    updates = np.flatnonzero(np.isclose(np.mod(result.times + 1e-9, period), 0.0, atol=1e-6))
    states, held = result.states[updates], result.governor[updates]
    inside = loop.states_between(states[:-1], held[1:], np.linspace(0.0, period, samples + 1))
    np.testing.assert_allclose(inside[:, -1], states[1:], atol=1e-9)  # the reconstruction is the run's
    return inside, held[1:]


@pytest.mark.parametrize("order", [2, 3])
def test_sampled_data_limits_hold_between_updates(order):
    """cluttered at 20 Hz with max_speed 1 and max_acceleration 1: the exact states at 20
    offsets inside every period never exceed the limits (u, for order 2, just after each update
    too), the run arrives without contact, and the unlimited run would exceed them."""
    scenario = get_scenario("cluttered")
    period, dim = 0.05, 2

    def run(**limits):
        config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=order, **limits),
                                     governor_period=period, t_final=120.0)
        return simulate(scenario, config=config)

    free, kept = run(), run(max_speed=1.0, max_acceleration=1.0)
    gains = phd_gains(default_roots(order))
    assert kept.reached and not kept.collision
    for result, exceeded in ((free, True), (kept, False)):
        inside, held = _intra_period(result, gains, dim, period)
        levels = inside.reshape(*inside.shape[:2], order, dim).copy()
        levels[:, :, 0] -= held[:, None, :]
        speed = np.linalg.norm(levels[:, :, 1], axis=2).max()
        accel = levels[:, :, 2] if order > 2 else -np.einsum("i,ksid->ksd", gains, levels)
        accel = np.linalg.norm(accel, axis=2).max()
        if exceeded:
            assert max(speed, accel) > 1.05
        else:
            assert speed <= 1.0 + 1e-9 and accel <= 1.0 + 1e-9


def test_exact_limits_cost_little_on_a_barn_world():
    """BARN world 0, n = 2 at 2 m/s and 2 m/s^2 with the sampled-data governor: within 1.3x of
    the unlimited chain's travel time (the continuous governor's Lyapunov margin takes 3x)."""
    scenario = get_scenario(f"barn:{BARN}")
    times = {}
    for label, limits in (("free", {}), ("kept", {"max_speed": 2.0, "max_acceleration": 2.0})):
        config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=2, **limits),
                                     governor_period=0.05, t_final=100.0)
        result = simulate(scenario, config=config)
        assert result.reached and not result.collision
        times[label] = result.travel_time
    assert times["kept"] <= 1.3 * times["free"]
