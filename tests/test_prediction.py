"""Motion range predictions: containment along simulated and exact trajectories."""

import numpy as np
import pytest
import scipy.linalg
from helpers import hull_violation
from pydrake.geometry.optimization import Hyperellipsoid, Point, VPolytope
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
from scipy.spatial import ConvexHull

from drake_gov import (
    IntegratorChainPlant,
    LyapunovEllipsoid,
    PhDController,
    VandermondeSimplex,
    companion_matrix,
    default_roots,
    phd_gains,
)

ROBOTS = 200
HORIZON = 20.0


def _batch_trajectories(order, dim, rng):
    """200 robots in one plant: x^(n) = u is decoupled per coordinate, so a plant
    of dimension 200*d is exactly 200 independent d-dimensional robots."""
    big = ROBOTS * dim
    roots = default_roots(order)
    goals = rng.uniform(-3, 3, size=(ROBOTS, dim))
    states = rng.normal(size=(ROBOTS, order, dim))
    states[:, 0, :] += goals
    builder = DiagramBuilder()
    plant = builder.AddSystem(IntegratorChainPlant(order, big))
    controller = builder.AddSystem(PhDController.from_roots(roots, big))
    goal = builder.AddSystem(ConstantVectorSource(goals.reshape(-1)))
    builder.Connect(plant.robot_state_output, controller.robot_state_input)
    builder.Connect(goal.get_output_port(), controller.governor_position_input)
    builder.Connect(controller.u_output, plant.u_input)
    logger = LogVectorOutput(plant.robot_state_output, builder, publish_period=0.02)
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta5", accuracy=1e-10,
                                         max_step_size=0.02), simulator)
    stacked = states.transpose(1, 0, 2).reshape(-1)  # [x0 of all robots; x1 of all; ...]
    plant.set_initial_state(plant.GetMyContextFromRoot(simulator.get_mutable_context()), stacked)
    simulator.AdvanceTo(HORIZON)
    log = logger.FindLog(simulator.get_context())
    times = log.sample_times()
    data = log.data().T.reshape(len(times), order, ROBOTS, dim)  # (T, n, robots, d)
    positions = data[:, 0].transpose(1, 0, 2)  # (robots, T, d)
    # Exact solution: X(t) - Y = expm(K t) (X0 - Y), coordinate by coordinate.
    K = companion_matrix(phd_gains(roots))
    error0 = states.copy()
    error0[:, 0, :] -= goals
    exact = np.stack([np.einsum("j,rjd->rd", scipy.linalg.expm(K * t)[0], error0) for t in times], axis=1)
    exact += goals[:, None, :]
    return roots, goals, states, positions, exact


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("dim", [2, 3])
def test_trajectories_stay_in_both_motion_ranges(order, dim):
    rng = np.random.default_rng(100 * order + dim)
    roots, goals, states, positions, exact = _batch_trajectories(order, dim, rng)
    # The simulator agrees with the matrix exponential.
    assert np.max(np.abs(positions - exact)) < 1e-6
    lyapunov = LyapunovEllipsoid.from_roots(roots, dim)
    vandermonde = VandermondeSimplex(roots, dim)
    ratios = []
    for k in range(ROBOTS):
        state = states[k].reshape(-1)
        y = goals[k]
        radius = lyapunov.radius(state, y)
        vertices = vandermonde.vertices(state, y)
        for trajectory in (positions[k], exact[k]):
            assert np.max(np.linalg.norm(trajectory - y, axis=1)) <= radius + 1e-6
            assert np.max(hull_violation(trajectory, vertices)) <= 1e-6
        if dim == 2 and order >= 2:
            area = ConvexHull(vertices).volume if np.linalg.matrix_rank(vertices - y) == 2 else 0.0
            ratios.append(area / (np.pi * radius ** 2))
    if ratios:
        median = float(np.median(ratios))
        print(f"\nn={order} d=2: median Vandermonde/Lyapunov area ratio {median:.4f}")
        assert median < 0.1


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("dim", [2, 3])
def test_bounding_balls_hold(order, dim):
    rng = np.random.default_rng(7 * order + dim)
    roots = default_roots(order)
    decay = rng.normal(size=(order * dim + 1, order * dim))  # a full, non-Kronecker D too
    predictions = [LyapunovEllipsoid.from_roots(roots, dim),
                   LyapunovEllipsoid.from_roots(roots, dim, decay=decay),
                   VandermondeSimplex(roots, dim)]
    for _ in range(200):
        state = rng.normal(size=order * dim) * rng.uniform(0.01, 5)
        y = rng.normal(size=dim)
        for prediction in predictions:
            bound = prediction.bound(state, y)
            assert prediction.enclosing_radius(state, y) <= bound * (1 + 1e-12)
            # and the set itself, sampled on its boundary, is inside the ball
            region = prediction.motion_range(state, y)
            if isinstance(region, VPolytope):
                points = np.asarray(region.vertices()).T
            else:
                A = np.asarray(region.A())
                w = rng.normal(size=(64, dim))
                w /= np.linalg.norm(w, axis=1)[:, None]
                points = region.center() + np.linalg.solve(A, w.T).T
            assert np.max(np.linalg.norm(points - y, axis=1)) <= bound * (1 + 1e-9)


def test_eta_values_follow_mission_formulas():
    roots = default_roots(3)
    lyapunov = LyapunovEllipsoid.from_roots(roots, 2)
    P = lyapunov.P
    expected = np.sqrt(np.linalg.norm(np.linalg.inv(P)[:2, :2], 2)) * np.sqrt(np.linalg.norm(P, 2))
    assert lyapunov.eta == pytest.approx(expected)
    # kh: (l + 1.5)(l + 2) = l^2 + 3.5 l + 3 -> eta = sqrt(3) * 3.5 / 3
    vandermonde = VandermondeSimplex(roots)
    np.testing.assert_allclose(vandermonde.reduced_gains, [3.0, 3.5, 1.0])
    assert vandermonde.eta == pytest.approx(np.sqrt(3) * 3.5 / 3)


def test_lyapunov_solves_the_lyapunov_equation():
    gains = phd_gains(default_roots(4))
    prediction = LyapunovEllipsoid(gains, 3)
    K = np.kron(companion_matrix(gains), np.eye(3))
    residual = K.T @ prediction.P + prediction.P @ K + np.eye(12)
    assert np.max(np.abs(residual)) < 1e-9
    assert prediction.is_ball


def test_vandermonde_vertices_formula():
    prediction = VandermondeSimplex([-1.0, -2.0, -3.0])  # kh from (l+2)(l+3) = l^2 + 5l + 6
    x = np.array([[1.0, 2.0], [3.0, -1.0], [0.5, 0.5]])
    y = np.array([-1.0, 0.0])
    vertices = prediction.vertices(x.reshape(-1), y)
    expected = np.array([y, x[0], x[0] + 5 / 6 * x[1], x[0] + 5 / 6 * x[1] + 1 / 6 * x[2]])
    np.testing.assert_allclose(vertices, expected)
    region = prediction.motion_range(x.reshape(-1), y)
    assert isinstance(region, VPolytope)


def test_at_rest_at_goal_both_ranges_are_a_point():
    y = np.array([0.3, -0.7])
    state = np.r_[y, np.zeros(4)]
    for prediction in (LyapunovEllipsoid.from_roots(default_roots(3), 2), VandermondeSimplex(default_roots(3))):
        region = prediction.motion_range(state, y)
        assert isinstance(region, Point)
        np.testing.assert_array_equal(region.x(), y)
        assert prediction.bound(state, y) == 0.0


def test_lyapunov_returns_a_hyperellipsoid_centred_at_y():
    prediction = LyapunovEllipsoid.from_roots(default_roots(2), 2)
    state, y = np.array([1.0, 0.0, 0.0, 1.0]), np.array([0.0, 0.0])
    region = prediction.motion_range(state, y)
    assert isinstance(region, Hyperellipsoid)
    np.testing.assert_allclose(region.center(), y)
    radius = prediction.radius(state, y)
    np.testing.assert_allclose(np.asarray(region.A()), np.eye(2) / radius, rtol=1e-12)


def test_custom_decay_gives_an_ellipsoid_without_radius():
    rng = np.random.default_rng(3)
    prediction = LyapunovEllipsoid.from_roots([-1.0, -2.0], 2, decay=rng.normal(size=(5, 4)))
    assert not prediction.is_ball
    with pytest.raises(ValueError, match="ball"):
        prediction.radius(np.ones(4), np.zeros(2))


@pytest.mark.parametrize("roots, match", [
    ([-1 + 1j, -1 - 1j], "real and strictly negative"),
    ([-1.0, 0.0], "strictly negative"),
    ([-1.0, 2.0], "strictly negative"),
    ([-1.0, np.nan], "finite"),
    ([], "non-empty"),
])
def test_vandermonde_refuses_bad_roots(roots, match):
    with pytest.raises(ValueError, match=match):
        VandermondeSimplex(roots)


def test_bad_calls_are_refused():
    lyapunov = LyapunovEllipsoid.from_roots([-1.0, -2.0], 2)
    vandermonde = VandermondeSimplex([-1.0, -2.0], 2)
    for prediction in (lyapunov, vandermonde):
        with pytest.raises(ValueError, match="state must have length 4"):
            prediction.motion_range(np.zeros(3), np.zeros(2))
        with pytest.raises(ValueError, match="y must have length 2"):
            prediction.bound(np.zeros(4), np.zeros(3))
        with pytest.raises(ValueError, match="finite"):
            prediction.motion_range([0, 0, np.inf, 0], np.zeros(2))
        with pytest.raises(ValueError, match="finite"):
            prediction.motion_range(np.zeros(4), [np.nan, 0])
    with pytest.raises(ValueError, match="Hurwitz"):
        LyapunovEllipsoid([1.0, -1.0], 2)
    with pytest.raises(ValueError, match="dim"):
        LyapunovEllipsoid([2.0, 3.0], -1)
    with pytest.raises(ValueError, match="columns"):
        LyapunovEllipsoid([2.0, 3.0], 2, decay=np.eye(3))
    with pytest.raises(ValueError, match="observable"):
        LyapunovEllipsoid([2.0, 3.0], 2, decay=np.zeros((1, 2)))
