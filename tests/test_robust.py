"""Robust margins (drake_gov.robust): gamma and beta against fine simulations, the margin
lemma on disturbed trajectories, and robust closed-loop runs that never touch an obstacle."""

import dataclasses
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from drake_gov import simulate
from drake_gov.config import IntegratorChainConfig
from drake_gov.robots.phd import companion_matrix, default_roots, phd_gains
from drake_gov.robust import RobustBounds
from drake_gov.robust.margins import chain_margin, disturbance_gain, estimation_gain
from drake_gov.scenarios import get_scenario
from drake_gov.scenarios.random import random_world

RNG = np.random.default_rng(36)
#: (label, roots): the paper's roots of orders 1-6, random real (non-overshooting) and complex
#: (overshooting) ones.
ROOT_SETS = [(f"paper-{n}", default_roots(n)) for n in range(1, 7)]
ROOT_SETS += [(f"real-{n}", -RNG.uniform(0.5, 3.0, n)) for n in (2, 3, 4)]
for n in (2, 3, 4):
    pairs = [complex(-RNG.uniform(0.3, 1.5), RNG.uniform(0.5, 3.0)) for _ in range(n // 2)]
    ROOT_SETS.append((f"complex-{n}", np.array([z for p in pairs for z in (p, p.conjugate())]
                                               + [-RNG.uniform(0.5, 2.0)] * (n % 2))))


def _simulated_impulse(gains, span: float, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """h(t) = c^T e^{K t} b by DOP853 at 1e-12 (independent of margins' exponentials)."""
    k = companion_matrix(gains)
    start = np.eye(gains.size)[-1]
    times = np.linspace(0.0, span, samples)
    run = solve_ivp(lambda t, z: k @ z, (0.0, span), start, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=times)
    return times, run.y[0]


@pytest.mark.parametrize("label,roots", ROOT_SETS, ids=[s[0] for s in ROOT_SETS])
def test_gamma_is_the_integral_of_the_impulse_response(label, roots):
    gains = phd_gains(roots)
    slowest = float(np.min(np.abs(np.real(roots))))
    times, h = _simulated_impulse(gains, 40.0 / slowest + 40.0, 400_001)
    simulated = float(np.trapezoid(np.abs(h), times))
    gamma = disturbance_gain(gains)
    assert gamma >= simulated * (1.0 - 1e-6)  # an upper bound (the trapezoid's error is below 1e-6 here)
    assert gamma <= simulated * (1.0 + 1e-3)  # and a tight one
    negative = float(np.trapezoid(np.maximum(-h, 0.0), times))
    if negative < 1e-9:  # h >= 0 (real roots among others): gamma is the DC gain 1/kappa_0
        assert gamma == pytest.approx(1.0 / gains[0], rel=1e-3)
    else:  # h changes sign (overshoot): the integral of |h| is the DC gain plus twice the negative part
        assert gamma == pytest.approx(1.0 / gains[0] + 2.0 * negative, rel=1e-3)


@pytest.mark.parametrize("label,roots", ROOT_SETS, ids=[s[0] for s in ROOT_SETS])
def test_beta_is_the_largest_gain_from_the_state_error(label, roots):
    gains = phd_gains(roots)
    k = companion_matrix(gains)
    slowest = float(np.min(np.abs(np.real(roots))))
    span = 30.0 / slowest + 30.0
    times = np.linspace(0.0, span, 200_001)
    run = solve_ivp(lambda t, v: k.T @ v, (0.0, span), np.eye(gains.size)[0], method="DOP853", rtol=1e-12,
                    atol=1e-14, t_eval=times)
    simulated = float(np.max(np.linalg.norm(run.y, axis=0)))
    beta = estimation_gain(gains)
    assert simulated * (1.0 - 1e-9) <= beta <= simulated * (1.0 + 1e-3)
    assert beta >= 1.0


def _piecewise(a: np.ndarray, start: np.ndarray, rest: np.ndarray, switches, inputs, times) -> np.ndarray:
    """States at ``times`` of dX/dt = a (X - rest) + G w with w = inputs[i] (the highest-derivative
    slots) between switches[i - 1] and switches[i]: DOP853 at 1e-11 on each constant piece."""
    dim = inputs.shape[1]
    edges = np.concatenate([[0.0], switches, [times[-1]]])
    out, state = [], start
    for i in range(edges.size - 1):
        lo, hi = edges[i], edges[i + 1]
        if hi <= lo:
            continue
        force = np.zeros(start.size)
        force[-dim:] = inputs[i]
        inside = times[(times >= lo) & (times < hi)]
        run = solve_ivp(lambda t, z, f=force: a @ (z - rest) + f, (lo, hi), state, method="DOP853", rtol=1e-11,
                        atol=1e-13, t_eval=np.concatenate([inside, [hi]]))
        out.append(run.y[:, :-1].T)
        state = run.y[:, -1]
    return np.concatenate(out + [state[None]])[:times.size]


def test_gamma_is_attained_by_the_worst_disturbance():
    """w(t) = wbar sign(h(T - t)) drives the position to gamma wbar at T (so no smaller gamma
    would do): simulated with DOP853 between the sign switches, found on a fine sampling of h."""
    roots = np.array([complex(-0.5, 2.0), complex(-0.5, -2.0), -1.0])
    gains = phd_gains(roots)
    horizon, wbar = 30.0, 0.3
    times, h = _simulated_impulse(gains, horizon, 300_001)
    flips = np.flatnonzero(np.diff(np.sign(h)) != 0)
    switches = np.sort(horizon - times[flips])  # w(t) follows sign(h(T - t))
    signs = [np.sign(h[np.searchsorted(times, horizon - 0.5 * (lo + hi))])
             for lo, hi in zip(np.concatenate([[0.0], switches]), np.concatenate([switches, [horizon]]), strict=True)]
    k = companion_matrix(gains)
    end = _piecewise(k, np.zeros(gains.size), np.zeros(gains.size), switches,
                     wbar * np.array(signs)[:, None], np.array([0.0, horizon]))
    gamma = disturbance_gain(gains)
    assert 0.999 * gamma * wbar <= abs(end[-1, 0]) <= gamma * wbar * (1 + 1e-6)


@pytest.mark.parametrize("order", [1, 2, pytest.param(3, marks=pytest.mark.slow), 4])
def test_margin_covers_disturbed_motion_from_an_erroneous_estimate(order):
    """The lemma itself: with y held, ||x(t) - x_nom(t; Xhat)|| <= wbar gamma + beta delta, for
    random piecewise-constant disturbances and estimate errors at the bound (2-D; DOP853 for the
    true motion, the estimate's nominal motion in closed form)."""
    dim, wbar, delta = 2, 0.4, 0.1
    gains = phd_gains(default_roots(order))
    a = np.kron(companion_matrix(gains), np.eye(dim))
    size = order * dim
    margin = chain_margin(gains, wbar, delta)
    rng = np.random.default_rng(order)
    times = np.linspace(0.0, 20.0, 401)
    worst = 0.0
    for _ in range(3):
        y = rng.normal(size=dim)
        rest = np.zeros(size)
        rest[:dim] = y
        state = rest + rng.normal(size=size)
        error = rng.normal(size=size)
        estimate = state + delta * error / np.linalg.norm(error)
        switches = np.sort(rng.uniform(0.0, 20.0, 30))
        inputs = rng.normal(size=(31, dim))
        inputs *= wbar / np.linalg.norm(inputs, axis=1, keepdims=True)
        true = _piecewise(a, state, rest, switches, inputs, times)[:, :dim]
        nominal = np.array([(rest + expm(a * t) @ (estimate - rest))[:dim] for t in times])
        worst = max(worst, float(np.max(np.linalg.norm(true - nominal, axis=1))))
    assert worst <= margin
    assert worst >= 0.2 * margin  # the margin is not vacuous


def _robust(scenario, order: int, bounds, t_final: float = 40.0):
    config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=order), governor_period=0.05,
                                 robust=bounds, t_final=t_final)
    return simulate(scenario, config=config)


def test_zero_bounds_are_the_exact_model():
    scenario = get_scenario("cluttered")
    for order in (1, 3):
        exact = _robust(scenario, order, None, 60.0)
        zero = _robust(scenario, order, RobustBounds(), 60.0)
        assert zero.travel_time == exact.travel_time and zero.reached
        np.testing.assert_array_equal(zero.positions, exact.positions)
        assert zero.robust is None


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_robust_runs_never_touch_an_obstacle(order):
    """Random worlds, disturbances and estimate errors at their bounds (adversarial: pushing
    towards the nearest obstacle; and random): no logged true position inside an inflated
    obstacle, the realised sizes at (not above) the bounds, and most runs arrive."""
    arrived, runs = 0, 0
    for seed in range(5):
        scenario = random_world(100 + seed, obstacles=10, margin=0.3)
        for mode in ("adversarial", "random"):
            bounds = RobustBounds(disturbance=0.1, state_error=0.03, simulate=mode, seed=seed)
            result = _robust(scenario, order, bounds, 40.0)
            runs += 1
            arrived += result.reached
            assert result.min_clearance >= 0.0 and not result.collision, (seed, mode, result.min_clearance)
            assert result.robust["disturbance_ratio"] <= 1.0 + 1e-9
            assert result.robust["state_error_ratio"] <= 1.0 + 1e-9
            assert result.robust["robust_margin_m"] == pytest.approx(chain_margin(
                phd_gains(default_roots(order)), 0.1, 0.03))
            assert not result.warnings
    assert arrived >= runs - 1


def test_a_disturbance_above_its_bound_is_reported():
    """At 3x its bounds the adversary does drive the robot into an obstacle (what the margin
    prevents at the bounds), and the run says that the bounds were broken, with the ratio."""
    scenario = get_scenario("cluttered")
    result = _robust(scenario, 2, RobustBounds(disturbance=0.2, state_error=0.05, scale=3.0), 15.0)
    assert result.collision
    assert result.robust["disturbance_ratio"] == pytest.approx(3.0)
    assert result.robust["state_error_ratio"] == pytest.approx(3.0)
    text = " ".join(result.warnings)
    assert "disturbance 0.6 exceeds the bound 0.2" in text and "(3.00x)" in text
    assert "state error 0.15 exceeds the bound 0.05" in text


def test_the_arrival_tolerance_grows_by_the_disturbance_reach():
    scenario = get_scenario("cluttered")
    result = _robust(scenario, 1, RobustBounds(disturbance=0.05, simulate="adversarial"), 60.0)
    assert result.reached
    reach = disturbance_gain(phd_gains(default_roots(1))) * 0.05
    assert np.linalg.norm(result.positions[-1] - scenario.goal) <= 0.01 + reach + 1e-9
    assert any("arrival within" in note for note in result.notes)


@pytest.mark.parametrize("change,message", [
    ({"governor_period": None}, "robust bounds need the sampled-data governor"),
    ({"robust": RobustBounds(disturbance=4.0)}, "is more than the start's clearance"),
])
def test_runs_the_margin_does_not_cover_are_refused(change, message):
    scenario = get_scenario("cluttered")
    config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=2), governor_period=0.05,
                                 robust=RobustBounds(disturbance=0.1))
    with pytest.raises(ValueError, match=message):
        simulate(scenario, config=dataclasses.replace(config, **change))


def test_a_robot_without_a_proved_margin_is_refused():
    scenario = get_scenario("office")
    config = dataclasses.replace(scenario.config, governor_period=0.05, robust=RobustBounds(state_error=0.01))
    with pytest.raises(ValueError, match="no margin is proved for the robot 'unicycle'"):
        simulate(scenario, config=config)


@pytest.mark.parametrize("entry,message", [
    ("{disturbance: -1}", "robust disturbance must be a finite number >= 0"),
    ("{simulate: worst}", "robust simulate must be one of adversarial, random, none"),
    ("{scale: .inf}", "robust scale must be a finite number >= 0"),
    ("{latency: [0.02]}", "robust latency must be \\[tau_1, tau_2\\], two finite numbers >= 0"),
])
def test_bad_robust_entries_name_the_entry(tmp_path, entry, message):
    from helpers import file_error_message

    from drake_gov.config import ScenarioFileError, load_scenario

    text = f"robot_radius: 0.2\npath: [[1, 1], [9, 9]]\ngovernor: {{period: 0.05}}\nrobust: {entry}\n"
    found = file_error_message(tmp_path, text, load_scenario, ScenarioFileError)  # one line, from the file
    assert re.search(message, found) and "robust" in found, found


def test_a_scenario_file_and_the_cli_run_robust(tmp_path, capsys):
    from drake_gov.cli import main

    path = tmp_path / "room.yaml"
    path.write_text("robot_radius: 0.2\nobstacles:\n  - !Box {lower: [4, 4], upper: [6, 6]}\npath: [[1, 2], [9, 2]]\n"
                    "governor: {period: 0.05}\nrobust: {disturbance: 0.1, state_error: 0.02}\nt_final: 40\n")
    out = tmp_path / "run.json"
    code = main(["run", str(path), "--json", str(out), "--state-error", "0.03", "--latency", "0.01", "0.02"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    import json

    summary = json.loads(out.read_text())
    margin = chain_margin(phd_gains(default_roots(2)), 0.1, 0.03)
    assert summary["robust_margin_m"] == pytest.approx(margin)
    assert f"robust: margin {margin:.3f} m" in printed and summary["reached"]


def test_robust_bounds_are_a_campaign_axis(tmp_path):
    """robust: [...] multiplies the runs (each row with its bounds and margin), keeps the ids of a
    campaign without it, and needs governor_periods."""
    from drake_gov.campaign.run import run_one
    from drake_gov.campaign.spec import expand, load_campaign

    text = ("scenarios: [cluttered]\nrobots: [{orders: [2]}]\ngovernor_periods: [0.05]\nt_final: 30\n")
    plain = tmp_path / "plain.yaml"
    plain.write_text(text)
    robust = tmp_path / "robust.yaml"
    robust.write_text(text + "robust: [{state_error: 0.02}, {disturbance: 0.1, simulate: random}]\n")
    runs = expand(load_campaign(robust))
    assert len(runs) == 2 and len({r["run_id"] for r in runs}) == 2
    assert "robust" not in expand(load_campaign(plain))[0]
    rows = [run_one(run) for run in runs]
    gains = phd_gains(default_roots(2))
    for row, (wbar, delta) in zip(rows, [(0.0, 0.02), (0.1, 0.0)], strict=True):
        assert row["error"] == "" and not row["collision"]
        assert (row["disturbance"], row["state_error"]) == (wbar, delta)
        assert row["robust_margin"] == pytest.approx(chain_margin(gains, wbar, delta))
    import pandas as pd

    from drake_gov.campaign.report import statistics

    table = statistics(pd.DataFrame(rows + [run_one(expand(load_campaign(plain))[0])]))
    assert len(table) == 3  # one row per bounds: the exact model's and each robust one apart
    assert sorted(table["state_error"].astype(str)) == ["-", "0.0", "0.02"]
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("governor_periods: [0.05]\n", "") + "robust: [{state_error: 0.02}]\n")
    with pytest.raises(ValueError, match="robust bounds need the sampled-data governor; add governor_periods"):
        expand(load_campaign(bad))


def test_latency_prediction_is_the_state_when_the_reference_applies():
    """tau_1 = one period: the governor reads X(t_k - T) and predicts X(t_k) with y_k held; on an
    exact model (integrated at RK5, 1e-10) that prediction equals the logged state at t_k."""
    from drake_gov.robots.integrator_chain import IntegratorChain as Chain

    predictions = []

    class Recording(Chain):
        def held_state(self, state, y, duration):
            predicted = super().held_state(state, y, duration)
            predictions.append(predicted)
            return predicted

    scenario = get_scenario("cluttered")
    config = dataclasses.replace(scenario.config, governor_period=0.05, t_final=6.0,
                                 robust=RobustBounds(latency=[0.05, 0.0]))
    result = simulate(scenario, Recording(2, 2), config=config, integrator="runge_kutta5", accuracy=1e-10)
    updates = predictions[1:]  # the first is the build's check of the start
    logged = {round(t, 9): s for t, s in zip(result.times, result.states, strict=True)}
    times = [round(0.05 * k, 9) for k in range(len(updates))]
    errors = [np.linalg.norm(p - logged[t]) for t, p in zip(times, updates, strict=True) if t in logged]
    assert len(errors) > 100 and max(errors) < 1e-6
    assert max(np.linalg.norm(result.states[1:] - result.states[:-1], axis=1)) > 1e-3  # the robot moved


@pytest.mark.parametrize("order", [1, 2, 3])
def test_delayed_disturbed_runs_never_touch_an_obstacle(order):
    """Latency [0.02, 0.03] s with a disturbance and an estimate error at their bounds
    (adversarial and random), 3 random worlds: no contact, and the runs arrive."""
    for seed in range(3):
        scenario = random_world(200 + seed, obstacles=10, margin=0.3)
        for mode in ("adversarial", "random"):
            bounds = RobustBounds(disturbance=0.1, state_error=0.02, simulate=mode, seed=seed, latency=[0.02, 0.03])
            result = _robust(scenario, order, bounds, 40.0)
            assert result.reached and not result.collision and result.min_clearance >= 0.0, (seed, mode)


def test_latency_the_proof_does_not_cover_is_refused():
    scenario = get_scenario("cluttered")
    config = dataclasses.replace(scenario.config, robot=IntegratorChainConfig(order=2), governor_period=0.05,
                                 robust=RobustBounds(latency=[0.04, 0.02]))
    with pytest.raises(ValueError, match="robust latency 0.04 \\+ 0.02 s is more than the governor period 0.05"):
        simulate(scenario, config=config)
    unicycle = dataclasses.replace(get_scenario("office").config, governor_period=0.05,
                                   robust=RobustBounds(latency=[0.01, 0.01]))
    with pytest.raises(ValueError, match="no closed-form held motion"):
        simulate(get_scenario("office"), config=unicycle)


@pytest.mark.parametrize("mode", ["adversarial", "random"])
def test_a_unicycle_with_the_ball_prediction_survives_localisation_error(mode):
    """The office, the unicycle with the ball prediction at 20 Hz, its state (position and
    heading) seen 3 cm off: margin delta, no contact, arrival; a disturbance is refused."""
    from drake_gov.config import UnicycleConfig

    scenario = get_scenario("office")
    config = dataclasses.replace(scenario.config, robot=UnicycleConfig(prediction="ball"), governor_period=0.05,
                                 robust=RobustBounds(state_error=0.03, simulate=mode), t_final=120.0)
    result = simulate(scenario, config=config)
    assert result.reached and not result.collision and result.min_clearance > 0.0
    assert result.robust["robust_margin_m"] == pytest.approx(0.03)
    assert result.robust["state_error_ratio"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no margin is proved"):
        simulate(scenario, config=dataclasses.replace(config, robust=RobustBounds(disturbance=0.1)))


def test_a_known_map_path_without_room_for_the_margin_is_replanned():
    """BARN-like world 3 planned with 0.02 m to spare, and the honest robot's margin 0.031 m: the
    run replans with that room (and says so) and arrives; an explicit path that tight is followed
    as given, with a note that the governor holds where it passes closer."""
    import numpy as np

    from drake_gov import IntegratorChain, Scenario, simulate
    from drake_gov.planners.paths import path_clearance
    from drake_gov.scenarios import barn

    scenario = barn.barn_like(3)
    robot = IntegratorChain(2, 2, **{k: v for k, v in barn.HONEST_ROBOT.items() if k != "order"})
    config = scenario.config.replace(robust=RobustBounds(**barn.HONEST_BOUNDS), governor_period=barn.HONEST_PERIOD)
    assert path_clearance(scenario.world, scenario.path) < 0.03
    result = simulate(scenario, robot, config=config)
    assert result.reached and not result.collision, result.notes
    assert any("replanned with that room" in note for note in result.notes), result.notes
    explicit = Scenario(scenario.world, np.asarray(scenario.path), "explicit", config=config)
    notes = simulate(explicit, robot, t_final=1.0).notes
    assert any("the governor holds where it does" in note for note in notes), notes

