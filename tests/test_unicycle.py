"""The unicycle: containment of every prediction, nesting, exact clearances, closed loops, bad input."""

import numpy as np
import pytest

from drake_gov import scenarios, simulate
from drake_gov.robots import Unicycle
from drake_gov.robots.unicycle_predictions import Ball, BoundedCone, HeadwayTriangular, IceCream, TruncatedIceCream

TOL = 1e-6
N = 300


# ------------------------------------------------ an independent closed loop
def _closed_loop(states, goals, controller, k_v, k_omega, k_r=1.0, epsilon=0.5, t_final=25.0, dt=2e-3):
    """All robots at once, RK4 at a small fixed step: (T, N, 2) positions (the laws written anew here)."""
    def f(s):
        rel = goals - s[:, :2]
        c, si = np.cos(s[:, 2]), np.sin(s[:, 2])
        along, across = c * rel[:, 0] + si * rel[:, 1], -si * rel[:, 0] + c * rel[:, 1]
        phi = np.arctan2(across, along)
        if controller == "forward":
            v, w = k_v * np.maximum(0.0, along), k_omega * phi
        else:
            d = np.hypot(rel[:, 0], rel[:, 1])
            cp = np.cos(phi)
            v, w = k_r * d * (cp - epsilon) / (1 - epsilon * cp), k_r / epsilon * np.sin(phi)
        return np.column_stack([v * c, v * si, w])

    s, out = states.copy(), [states[:, :2].copy()]
    for k in range(int(t_final / dt)):
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if k % 5 == 4:
            out.append(s[:, :2].copy())
    return np.array(out)


def _poses(rng, count=N):
    states = np.column_stack([rng.uniform(-3, 3, (count, 2)), rng.uniform(-np.pi, np.pi, count)])
    return states, rng.uniform(-3, 3, (count, 2))


def _frame(state, goal):
    x, theta = state[:2], state[2]
    rel = goal - x
    d = np.hypot(*rel)
    phi = np.arctan2(-np.sin(theta) * rel[0] + np.cos(theta) * rel[1], np.cos(theta) * rel[0] + np.sin(theta) * rel[1])
    return x, theta, d, phi


def _in_triangle(p, a, b, c):
    out = np.zeros(len(p))
    for u, v, w in ((a, b, c), (b, c, a), (c, a, b)):
        e = v - u
        n = np.array([-e[1], e[0]])
        norm = np.linalg.norm(n)
        if norm < 1e-12:
            continue
        n = n / norm * np.sign(n @ (w - u) or 1.0)
        out = np.maximum(out, -((p - u) @ n))
    return out <= TOL


def _member(name, state, goal, p, epsilon=0.5):
    """Membership written from the set definitions (independent of the library's construction)."""
    x, theta, d, phi = _frame(state, goal)
    ball = np.linalg.norm(p - goal, axis=1) <= d + TOL
    t = lambda a: np.array([np.cos(a), np.sin(a)])  # noqa: E731
    if name.startswith("headway"):
        c = np.cos(phi)
        s = d * (1 - epsilon * c) / np.sqrt(1 - 2 * epsilon * c + epsilon ** 2)
        radius = d if c >= epsilon else s / np.sqrt(1 - epsilon ** 2)
        circle = np.linalg.norm(p - goal, axis=1) <= radius + TOL
        if name == "headway_circular" or c < epsilon:
            return circle
        return _in_triangle(p, x, x + epsilon * d * t(theta), goal)
    if name == "ball" or abs(phi) >= np.pi / 2:
        return ball
    r = d * abs(np.sin(phi))
    if name == "bounded_cone":
        rel = p - x
        first, second = t(theta), t(theta + 2 * phi)
        cross = lambda a, b: a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]  # noqa: E731
        if phi < 0:
            first, second = second, first
        return ball & (cross(first, rel) >= -TOL) & (cross(rel, second) >= -TOL)
    disk = np.linalg.norm(p - goal, axis=1) <= r + TOL
    if name == "icecream":
        # p = (1 - l) x + l (g + r u) for some l in [0, 1], |u| <= 1: the convex function
        # f(l) = |p - x - l (g - x)| - l r has min <= 0; ternary search on all points at once.
        def f(weight):
            return np.linalg.norm(p - x - weight[:, None] * (goal - x), axis=1) - weight * r
        low, high = np.zeros(len(p)), np.ones(len(p))
        for _ in range(80):
            a, b = low + (high - low) / 3, high - (high - low) / 3
            left = f(a) < f(b)
            high, low = np.where(left, b, high), np.where(left, low, a)
        return disk | (f(0.5 * (low + high)) <= TOL)
    return disk | _in_triangle(p, goal, x, x + d * np.cos(phi) * t(theta))


FORWARD = ("ball", "bounded_cone", "icecream", "truncated_icecream")


def test_forward_predictions_contain_the_closed_loop():
    rng = np.random.default_rng(0)
    states, goals = _poses(rng)
    k_omega = rng.uniform(1.0, 4.0, N)  # k_v = 1: k_omega from k_v to 4 k_v
    trajectories = _closed_loop(states, goals, "forward", 1.0, k_omega)
    for name in FORWARD:
        outside = [i for i in range(N) if not _member(name, states[i], goals[i], trajectories[:, i]).all()]
        assert not outside, (name, outside[:5])


@pytest.mark.parametrize("epsilon", [0.3, pytest.param(0.5, marks=pytest.mark.slow), 0.8])
def test_headway_predictions_contain_the_closed_loop(epsilon):
    rng = np.random.default_rng(1)
    states, goals = _poses(rng)
    trajectories = _closed_loop(states, goals, "headway", 1.0, 1.5, k_r=1.0, epsilon=epsilon)
    for name in ("headway_circular", "headway_triangular"):
        outside = [i for i in range(N) if not _member(name, states[i], goals[i], trajectories[:, i], epsilon).all()]
        assert not outside, (name, epsilon, outside[:5])


def _boundary(prediction, state, goal, count=400):
    return prediction.outline(state, goal, count)


def test_library_sets_match_their_definitions_and_nest():
    rng = np.random.default_rng(2)
    predictions = {"ball": Ball(), "bounded_cone": BoundedCone(), "icecream": IceCream(),
                   "truncated_icecream": TruncatedIceCream()}
    order = ["truncated_icecream", "icecream", "bounded_cone", "ball"]
    for _ in range(100):
        state, goal = np.r_[rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi)], rng.uniform(-3, 3, 2)
        for name, prediction in predictions.items():
            # The outline lies in the set as defined here.
            assert _member(name, state, goal, _boundary(prediction, state, goal)).all(), name
        for inner, outer in zip(order, order[1:], strict=False):
            assert _member(outer, state, goal, _boundary(predictions[inner], state, goal)).all(), (inner, outer)


def test_facing_away_gives_the_ball():
    goal = np.array([2.0, 1.0])
    for heading in (np.pi - 0.2, -np.pi / 2 - 0.4, np.pi):
        state = np.array([0.0, 0.0, heading])
        _, _, d, phi = _frame(state, goal)
        assert abs(phi) >= np.pi / 2
        for prediction in (BoundedCone(), IceCream(), TruncatedIceCream()):
            ball = prediction.motion_range(state, goal)
            assert np.allclose(np.linalg.inv(ball.A()), d * np.eye(2)) and np.allclose(ball.center(), goal)


def _curves(name, state, goal, epsilon=0.5):
    """Parametric curves c(s), s in [0, 1], inside the set that cover its boundary (from the definitions)."""
    x, theta, d, phi = _frame(state, goal)
    t = lambda a: np.array([np.cos(a), np.sin(a)])  # noqa: E731
    segment = lambda a, b: (lambda s: a + s * (b - a))  # noqa: E731
    circle = lambda c, r, a0=0.0, span=2 * np.pi: (lambda s: c + r * t(a0 + s * span))  # noqa: E731
    if name.startswith("headway"):
        c = np.cos(phi)
        if name == "headway_circular" or c < epsilon:
            sv = d * (1 - epsilon * c) / np.sqrt(1 - 2 * epsilon * c + epsilon ** 2)
            return [circle(goal, d if c >= epsilon else sv / np.sqrt(1 - epsilon ** 2))]
        h = x + epsilon * d * t(theta)
        return [segment(x, h), segment(h, goal), segment(goal, x)]
    if name == "ball" or abs(phi) >= np.pi / 2:
        return [circle(goal, d)]
    r = d * abs(np.sin(phi))
    if name == "bounded_cone":
        p1, p2 = x + 2 * d * np.cos(phi) * t(theta), x + 2 * d * np.cos(phi) * t(theta + 2 * phi)
        a1, a2 = (np.arctan2(*(p - goal)[::-1]) for p in (p1, p2))
        # The far arc from p1 to p2: the way round that does not pass x.
        ax = np.arctan2(*(x - goal)[::-1])
        span = np.mod(a2 - a1, 2 * np.pi)
        if np.mod(ax - a1, 2 * np.pi) < span:
            a1, span = a2, 2 * np.pi - span
        return [segment(x, p1), segment(x, p2), circle(goal, d, a1, span)]
    if name == "icecream":
        ax, gamma = np.arctan2(*(x - goal)[::-1]), np.arccos(r / d)
        return [segment(x, goal + r * t(ax + gamma)), segment(x, goal + r * t(ax - gamma)), circle(goal, r)]
    tip = x + d * np.cos(phi) * t(theta)
    return [segment(goal, x), segment(x, tip), segment(tip, goal), circle(goal, r)]


def _brute_clearance(world, name, state, goal):
    """min over dense samples of curves covering the set's boundary of the exact point distance,
    polished by a 1-D search on the best curve; 0 when a sample or an obstacle vertex is inside."""
    from scipy.optimize import minimize_scalar

    rho = world.robot_radius
    s = np.linspace(0.0, 1.0, 1501)
    best, walls = np.inf, np.inf
    for curve in _curves(name, state, goal):
        points = np.array([curve(v) for v in s])
        distances = np.array([world.point_clearance(p) for p in points]) + rho
        if distances.min() <= 0.0:
            return -rho
        k = int(np.argmin(distances))
        found = minimize_scalar(lambda v, curve=curve: world.point_clearance(curve(v)), method="bounded",
                                bounds=(s[max(k - 1, 0)], s[min(k + 1, len(s) - 1)]), options={"xatol": 1e-12})
        best = min(best, distances.min(), found.fun + rho)
        lower, upper = world.workspace
        walls = min(walls, float(min((points - lower).min(), (upper - points).min())))
    for vertices in world.obstacles:
        if _member(name, state, goal, vertices).any():
            return -rho
    return min(best, max(0.0, walls)) - rho


@pytest.mark.parametrize("name, make", [("ball", Ball), ("bounded_cone", BoundedCone), ("icecream", IceCream),
                                        ("truncated_icecream", TruncatedIceCream),
                                        ("headway_triangular", lambda: HeadwayTriangular(0.5))])
def test_set_clearance_is_exact(name, make):
    world = scenarios.office().world
    prediction = make()
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(40):
        goal = rng.uniform(1, 9, 2)
        state = np.r_[goal + rng.uniform(-1.5, 1.5, 2), rng.uniform(-np.pi, np.pi)]
        exact = prediction.set_clearance(world, state, goal)
        brute = _brute_clearance(world, name, state, goal)
        assert exact <= brute + 1e-9, (name, state, goal, exact, brute)
        worst = max(worst, brute - exact)
    assert worst <= 1e-6, (name, worst)


@pytest.fixture(scope="module")
def office_runs():
    office = scenarios.office()
    runs = {}
    for name in FORWARD + ("headway_circular", "headway_triangular"):
        controller = "headway" if name.startswith("headway") else "forward"
        runs[name] = simulate(office, robot=Unicycle(controller, name, heading=-np.pi / 2 + 0.01))
    return runs


def test_closed_loop_on_office(office_runs):
    for name, result in office_runs.items():
        assert result.reached and result.min_clearance > 0.0, name
        # The governor never moves while sigma = 0.
        still = result.safety_level[:-1] == 0.0
        moved = np.linalg.norm(np.diff(result.governor, axis=0), axis=1)
        assert np.all(moved[still] == 0.0), name
    times = [office_runs[n].travel_time for n in ("truncated_icecream", "icecream", "bounded_cone", "ball")]
    assert all(a <= b for a, b in zip(times, times[1:], strict=False)), times


def test_closed_loop_on_cluttered():
    cluttered = scenarios.cluttered()
    times = {}
    for name in FORWARD + ("headway_circular", "headway_triangular"):
        controller = "headway" if name.startswith("headway") else "forward"
        result = simulate(cluttered, robot=Unicycle(controller, name, heading=np.pi / 2))
        assert result.reached and result.min_clearance > 0.0, name
        times[name] = result.travel_time
    ordered = [times[n] for n in ("truncated_icecream", "icecream", "bounded_cone", "ball")]
    assert all(a <= b for a, b in zip(ordered, ordered[1:], strict=False)), times


def test_bad_input():
    with pytest.raises(ValueError, match="k_omega >= k_v"):
        Unicycle("forward", "icecream", k_v=2.0, k_omega=1.0)
    Unicycle("forward", "ball", k_v=2.0, k_omega=1.0)  # the ball needs no such condition
    for epsilon in (0.0, 1.0, -0.5, 1.5):
        with pytest.raises(ValueError, match="epsilon"):
            Unicycle("headway", epsilon=epsilon)
    with pytest.raises(ValueError, match="one of .*ball.*truncated_icecream"):
        Unicycle("forward", "cone")
    with pytest.raises(ValueError, match="belongs to headway control"):
        Unicycle("forward", "headway_circular")
    with pytest.raises(ValueError, match="robot has dimension 2 but the world has dimension 3"):
        simulate(scenarios.forest3d(), robot=Unicycle())
    from drake_gov import config

    with pytest.raises(ValueError, match="a unicycle drives in a 2-D world"):
        simulate(scenarios.forest3d(), robot=config.UnicycleConfig())
    with pytest.raises(ValueError, match="controller must be one of"):
        Unicycle("pure_pursuit")


def test_cli_unicycle_and_yaml(tmp_path):
    import json

    from cli_run import cli  # in this process (tests/cli_run.py: what a shell would see)

    out = tmp_path / "run.json"
    result = cli("run", "office", "--robot", "unicycle", "--prediction", "truncated_icecream", "--json", out)
    assert result.returncode == 0, result.stderr
    summary = json.loads(out.read_text())
    assert summary["reached"] and summary["robot"] == "unicycle" and summary["prediction"] == "truncated_icecream"
    chain_keys = set(json.loads(out.read_text()))
    assert cli("run", "cluttered", "--order", "2", "--json", out).returncode == 0
    assert set(json.loads(out.read_text())) == chain_keys  # the same keys for every robot
    bad = cli("run", "office", "--robot", "unicycle", "--prediction", "lyapunov")
    assert bad.returncode == 2 and "is not one of the unicycle robot's" in bad.stderr
    room = tmp_path / "room.yaml"
    room.write_text("robot_radius: 0.3\nworkspace: {lower: [0, 0], upper: [6, 4]}\n"
                    "obstacles: [!Box {lower: [2.5, 0], upper: [3.5, 2.5]}]\n"
                    "path: [[1, 1], [1, 3.3], [5, 3.3], [5, 1]]\n"
                    "robot: !Unicycle {controller: headway, prediction: headway_triangular, heading: 1.57}\n")
    from drake_gov import load_scenario

    result = simulate(load_scenario(room))
    assert result.reached and result.robot == "unicycle" and result.prediction == "headway_triangular"


@pytest.mark.parametrize("controller", ["forward", "headway"])
def test_speed_limits_keep_the_path_and_only_slow_it(controller):
    """max_speed and max_turn_rate scale (v, omega) by one factor: towards a fixed goal the
    limited robot drives the unlimited robot's very path (so every prediction holds), slower,
    within its limits."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from drake_gov.robots.unicycle import UnicycleController, UnicyclePlant

    goal = np.array([2.0, 1.5])
    runs = {}
    for limits in ({}, {"max_speed": 0.3, "max_turn_rate": 0.5}):
        builder = DiagramBuilder()
        plant = builder.AddSystem(UnicyclePlant([0.0, 0.0], 2.5))
        control = builder.AddSystem(UnicycleController(controller, **limits))
        builder.Connect(plant.robot_state_output, control.robot_state_input)
        builder.Connect(control.u_output, plant.u_input)
        builder.Connect(builder.AddSystem(ConstantVectorSource(goal)).get_output_port(),
                        control.governor_position_input)
        states = LogVectorOutput(plant.robot_state_output, builder, publish_period=0.01)
        commands = LogVectorOutput(control.u_output, builder, publish_period=0.01)
        simulator = Simulator(builder.Build())
        simulator.get_mutable_integrator().set_target_accuracy(1e-6)
        simulator.AdvanceTo(40.0 if limits else 15.0)
        context = simulator.get_context()
        runs[bool(limits)] = (states.FindLog(context).data().T, commands.FindLog(context).data().T)
    free, _ = runs[False]
    limited, u = runs[True]
    assert np.max(np.abs(u[:, 0])) <= 0.3 + 1e-12 and np.max(np.abs(u[:, 1])) <= 0.5 + 1e-12
    assert np.max(np.abs(u[:, 0])) > 0.29  # the limit bound
    # Every limited position lies on the unlimited path (its dense samples' polyline).
    starts, vectors = free[:-1, :2], np.diff(free[:, :2], axis=0)
    for p in limited[::10, :2]:
        t = np.clip(np.einsum("kd,kd->k", p - starts, vectors) / np.maximum(np.einsum("kd,kd->k", vectors, vectors),
                                                                            1e-300), 0, 1)
        assert np.min(np.linalg.norm(starts + t[:, None] * vectors - p, axis=1)) < 2e-3
    assert np.linalg.norm(limited[-1, :2] - goal) < 0.05
