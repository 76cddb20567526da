"""Moving obstacles' covers (geometry.moving) and the sliced safety level (sliced_safety)
against brute force: shapely's and scipy's distances at fine times, independent of the code."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from scipy.optimize import nnls

from drake_gov import World
from drake_gov.geometry.moving import Cover, KnownPath, SpeedBound, hull_distance
from drake_gov.robots import IntegratorChain
from drake_gov.sliced_safety import SlicedSafety

SQUARE = np.array([[-0.3, -0.3], [0.3, -0.3], [0.3, 0.3], [-0.3, 0.3]])
CUBE = np.array([[x, y, z] for x in (-0.3, 0.3) for y in (-0.3, 0.3) for z in (-0.3, 0.3)])


def _point_to_hull(point: np.ndarray, vertices: np.ndarray) -> float:
    """dist(point, conv(vertices)): shapely in 2-D; in 3-D scipy's NNLS with the convex
    combination's sum as a heavily weighted row (within about 1e-7 m)."""
    if len(point) == 2:
        return float(shapely.MultiPoint(vertices).convex_hull.distance(shapely.Point(point)))
    weight = 1e5
    matrix = np.vstack([vertices.T, weight * np.ones(len(vertices))])
    lam, _ = nnls(matrix, np.r_[point, weight])
    return float(np.linalg.norm(vertices.T @ lam - point))


def _in_cover(point: np.ndarray, covers: list[Cover]) -> float:
    """How far ``point`` lies outside the union of the covers (0 inside)."""
    return min(max(0.0, _point_to_hull(point, c.points) - c.radius) for c in covers)


def _random_path(rng, dim: int, loop: bool, speed: float = 1.5) -> KnownPath:
    count = int(rng.integers(1, 6))
    times = np.cumsum(rng.uniform(0.3, 2.0, count)) - 1.0
    steps = rng.normal(size=(count, dim))
    steps *= (rng.uniform(0.2, 1.0, count) * speed * np.r_[1.0, np.diff(times)])[:, None] / np.linalg.norm(
        steps, axis=1)[:, None]
    points = np.cumsum(steps, axis=0) + rng.uniform(-3.0, 3.0, dim)
    return KnownPath(SQUARE if dim == 2 else CUBE, times, points, loop=loop and count >= 2)


def test_known_path_position_and_loop():
    path = KnownPath(SQUARE, [0.0, 2.0, 3.0], [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0]], loop=True)
    assert np.allclose(path.position(1.0), [1.0, 0.0])
    assert np.allclose(path.position(2.5), [2.0, 0.5])
    assert np.allclose(path.position(3.0 + 1.0), [1.0, 0.0])  # the second period
    assert np.allclose(path.position(-1.0), [0.0, 0.0])  # before the first keyframe
    assert path.max_speed() == pytest.approx(1.0)
    still = KnownPath(SQUARE, [0.0, 1.0], [[0.0, 0.0], [1.0, 0.0]])
    assert np.allclose(still.position(5.0), [1.0, 0.0])  # after the last, at rest
    assert len(path.covers(1.0, 7.5)) == 3  # jumps at t = 3 and t = 6


def test_vectorised_positions_are_position_to_the_last_bit():
    """KnownPath.positions(times) equals position(t) bit for bit on random paths (loops with jumps,
    one keyframe), at random times and at the keyframes themselves."""
    rng = np.random.default_rng(5)
    for trial in range(40):
        path = _random_path(rng, 2 + trial % 2, loop=bool(trial % 3))
        times = np.r_[rng.uniform(-5.0, 20.0, 200), path.times, path.times + getattr(path, "period", 0.0)]
        times = times[np.isfinite(times)]
        expected = np.array([path.position(t) for t in times])
        assert np.array_equal(path.positions(times), expected), trial


def test_moving_figures_match_a_sample_by_sample_measure():
    """The run's moving figures (one shape per obstacle, the samples moved into its frame, exact only
    where a box bound can matter) against every sample measured on the obstacle's true shape at
    its time (shapely): the same contacts, the same least clearance to 1e-12 m."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED, moving_figures
    from drake_gov.scenarios.moving import crossing, random_moving_world

    hallway, touched = crossing(), 0
    runs = [(random_moving_world(0, obstacles=8, movers=3), {"governor_gain": 8.0}),
            (hallway, {"config": hallway.config.replace(governor_gain=4.0, horizon=3.0)})]  # struck once at rest
    for seed, (scenario, options) in enumerate(runs):
        result = simulate(scenario, 2 - (seed == 0), "vandermonde", **options)
        found = moving_figures(scenario, result.times, result.positions, result.speeds)
        rho, least, contacts = scenario.world.robot_radius, np.inf, []
        for obstacle in scenario.moving:
            gaps = np.array([shapely.MultiPoint(obstacle.shape_at(t)).convex_hull.distance(shapely.Point(x))
                             for t, x in zip(result.times, result.positions, strict=True)]) - rho
            least = min(least, float(gaps.min()))
            touching = gaps < 0.0
            contacts += [(float(result.times[i]), bool(result.speeds[i] <= REST_SPEED))
                         for i in np.flatnonzero(touching & ~np.r_[False, touching[:-1]])]
        assert abs(found["min_clearance_moving"] - least) <= 1e-12, seed
        assert sorted((c["time_s"], c["at_rest"]) for c in found["contacts"]) == sorted(contacts), seed
        assert found["struck_at_rest"] + found["collisions"] == len(contacts)
        touched += len(contacts)
    assert touched >= 1  # not vacuous: a contact found both ways


@pytest.mark.parametrize("dim", [2, 3])
def test_covers_hold_the_obstacle_at_every_time(dim):
    """Every vertex of O(t), at 60 times in [t_a, t_b], lies in the union of the interval's covers
    (known paths, looping or not, intervals across jumps; speed bounds with real motions)."""
    rng = np.random.default_rng(dim)
    for trial in range(60):
        path = _random_path(rng, dim, loop=trial % 2 == 0)
        t_a = float(rng.uniform(-2.0, 8.0))
        t_b = t_a + float(rng.uniform(0.0, 4.0))
        covers = path.covers(t_a, t_b)
        for t in np.linspace(t_a, t_b, 60):
            worst = max(_in_cover(v, covers) for v in path.shape_at(t))
            assert worst < 1e-6, (trial, t, worst)
        # a speed bound measured at t_a, with the path's own speed as the bound
        bound = SpeedBound(path.shape_at(t_a), t_a, max(path.max_speed(), 1e-6))
        covers = bound.covers(t_a, t_b)
        for t in np.linspace(t_a, t_b, 20):
            assert max(_in_cover(v, covers) for v in path.shape_at(t)) < 1e-6, (trial, t)


def test_hull_distance_against_shapely():
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, b = rng.normal(size=(int(rng.integers(1, 7)), 2)), rng.normal(size=(int(rng.integers(1, 7)), 2)) + 2.0
        expected = shapely.MultiPoint(a).convex_hull.distance(shapely.MultiPoint(b).convex_hull)
        assert hull_distance(a, b) == pytest.approx(expected, abs=1e-8)


@pytest.mark.parametrize("dim", [2, 3])
def test_sliced_safety_is_a_certificate(dim):
    """On random (state, y, moving obstacles) triples for chains of orders 1-4 and both
    predictions: sigma_T is no more than the true least clearance on [t_0, t_0 + T] (the robot's
    exact position and the obstacles' true shapes at 300 times), so sigma_T >= 0 means no contact;
    and it is not vacuous (most of the clear cases are certified)."""
    rng = np.random.default_rng(20 + dim)
    world = World([], 0.2, workspace=(np.full(dim, -60.0), np.full(dim, 60.0)))
    certified = clear = 0
    for trial in range(80 if dim == 2 else 40):
        order = 1 + trial % 4
        robot = IntegratorChain(order, dim, prediction="vandermonde" if trial % 3 else "lyapunov")
        y = rng.uniform(-1.0, 1.0, dim)
        state = np.r_[y + rng.normal(scale=0.7, size=dim), rng.normal(scale=0.5, size=(order - 1) * dim)]
        t0 = float(rng.uniform(0.0, 5.0))
        paths = [_random_path(rng, dim, loop=bool(rng.integers(2))) for _ in range(int(rng.integers(1, 4)))]
        models = [p if k % 2 == 0 else SpeedBound(p.shape_at(t0), t0, max(p.max_speed(), 1e-6))
                  for k, p in enumerate(paths)]
        safety = SlicedSafety(robot, world, models, horizon=3.0, slices=10, rest_speed=None)
        sigma = safety.clearance(state, y, t0)
        assert sigma is not None
        times = np.linspace(0.0, 3.0, 300)
        positions = safety.loop.states_between(state[None], y[None], times)[0, :, :dim]
        truth = min(_point_to_hull(x, p.shape_at(t0 + s)) for x, s in zip(positions, times, strict=True)
                    for p in paths) - world.robot_radius
        assert sigma <= truth + 1e-6, (trial, sigma, truth)
        clear += truth > 0.5
        certified += truth > 0.5 and sigma >= 0.0
    assert clear >= 10 and certified >= 0.3 * clear, (certified, clear)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_speed_bound_from_the_horizon_on(order):
    """speed_bound(X, y) bounds the frozen loop's speed at every t >= T (sampled to 10 T, from
    random states), and a reference certified with a rest speed is that slow from T on."""
    rng = np.random.default_rng(order)
    world = World([], 0.2, workspace=(np.full(2, -60.0), np.full(2, 60.0)))
    robot = IntegratorChain(order, 2)
    safety = SlicedSafety(robot, world, [], horizon=2.0, rest_speed=0.05)
    later = np.linspace(2.0, 20.0, 400)
    certified = 0
    for _ in range(100):
        y = rng.uniform(-1.0, 1.0, 2)
        scale = float(rng.choice([0.01, 0.05, 0.3]))  # near rest, moving slowly, moving
        state = np.r_[y + rng.normal(scale=scale, size=2), rng.normal(scale=scale, size=(order - 1) * 2)]
        futures = safety.loop.states_between(state[None], y[None], later)[0]
        speeds = np.linalg.norm((futures - safety.loop.embedding @ y) @ (safety.loop.embedding.T @
                                                                         safety.loop.closed_loop).T, axis=1)
        assert np.max(speeds) <= safety.speed_bound(state, y) + 1e-12
        if safety.clearance(state, y, 0.0) >= 0.0:
            certified += 1
            assert np.max(speeds) <= 0.05
    assert certified >= 10


def test_bad_input_is_one_clear_error():
    with pytest.raises(ValueError, match="strictly increasing"):
        KnownPath(SQUARE, [0.0, 0.0], [[0, 0], [1, 1]])
    with pytest.raises(ValueError, match=r"keyframe points must be \(2, 2\)"):
        KnownPath(SQUARE, [0.0, 1.0], [[0, 0, 0], [1, 1, 1]])
    with pytest.raises(ValueError, match="max_speed"):
        SpeedBound(SQUARE, 0.0, -1.0)
    with pytest.raises(ValueError, match="horizon"):
        SlicedSafety(IntegratorChain(2, 2), World([], 0.2, dim=2), [], horizon=0.0)
    with pytest.raises(ValueError, match="3-D in a 2-D world"):
        SlicedSafety(IntegratorChain(2, 2), World([], 0.2, dim=2), [KnownPath(CUBE, [0.0], [[0, 0, 0]])], 1.0)


def _contact_speeds(scenario, result) -> list[float]:
    """The robot's speed at every logged sample where it overlaps a person's true shape
    (shapely's polygon distance, independent of moving_figures)."""
    speeds, points = [], shapely.points(result.positions)
    for obstacle in scenario.moving:  # each sample's true hull (shapely's vectorised calls: the same measure)
        hulls = shapely.convex_hull(shapely.multipoints(np.stack([obstacle.shape_at(t) for t in result.times])))
        touching = shapely.distance(points, hulls) < scenario.world.robot_radius - 1e-9
        speeds += [float(v) for v in result.speeds[touching]]
    return speeds


@pytest.mark.parametrize("order, gain, horizon", [(1, 20.0, 2.0), (2, 4.0, 3.0), (3, 8.0, 4.0)])
def test_crossing_people_never_meet_a_moving_robot(order, gain, horizon):
    """The hallway crossed by three people (known paths): the robot arrives, and wherever it
    overlaps a person it is slower than the rest speed (the theorem's (ii): a person walked
    into a robot that had stopped); moving_figures says the same."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    result = simulate(scenario, order, "vandermonde", config=scenario.config.replace(governor_gain=gain,
                                                                                   horizon=horizon))
    assert result.reached and not result.collision
    speeds = _contact_speeds(scenario, result)
    assert all(v <= REST_SPEED + 1e-9 for v in speeds), speeds
    assert result.moving["collisions"] == 0 and result.moving["struck_at_rest"] <= len(speeds)


def test_warehouse_traffic_carts_never_meet_a_moving_robot():
    """The warehouse whose two carts turn round where the robot crosses their aisles: the robot
    arrives, evades them (not vacuous), and no cart overlaps it while it moves (checked here from
    the carts' true shapes at every logged sample)."""
    from drake_gov import scenarios, simulate
    from drake_gov.navigation.moving_figures import REST_SPEED

    scenario = scenarios.get_scenario("warehouse_traffic")
    result = simulate(scenario)
    assert result.reached and not result.collision and result.moving["evasions"] > 0
    speeds = _contact_speeds(scenario, result)
    assert all(v <= REST_SPEED + 1e-9 for v in speeds), speeds
    assert result.moving["collisions"] == 0 and result.moving["min_clearance_moving"] < 0.1  # the carts come close


def test_random_moving_worlds_never_meet_a_moving_robot():
    """Random 2-D worlds (scenarios.moving.random_moving_world) with 2-4 people walking across the
    planned path and back with pauses (known paths, looping), chains of orders 1-3: no overlap
    while the robot moves faster than the rest speed."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.scenarios.moving import random_moving_world

    reached = 0
    for seed in range(8):
        scenario = random_moving_world(seed, obstacles=8, movers=2 + seed % 3)
        result = simulate(scenario, 1 + seed % 3, "vandermonde", governor_gain=8.0)
        speeds = _contact_speeds(scenario, result)
        assert all(v <= REST_SPEED + 1e-9 for v in speeds), (seed, speeds)
        assert result.moving["collisions"] == 0 and result.min_clearance >= 0.0, seed
        reached += result.reached
    assert reached >= 4, reached  # not vacuous: most get through


@pytest.mark.parametrize("controller, prediction, gains", [
    ("forward", "icecream", {}), ("forward", "ball", dict(k_v=4.0, k_omega=6.0, max_speed=2.0, max_turn_rate=3.14)),
    ("headway", "headway_triangular", {})])
def test_unicycles_among_moving_obstacles_never_meet_one_while_moving(controller, prediction, gains):
    """Unicycles (futures.UnicycleFuture: bounds in closed form, no integration) in random worlds
    with people walking across the path: no overlap while the robot moves faster than the rest
    speed, checked from the people's true shapes at every logged sample; most arrive."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.robots.unicycle import Unicycle
    from drake_gov.scenarios.moving import random_moving_world

    robot, reached = Unicycle(controller, prediction, **gains), 0
    for seed in range(3):
        scenario = random_moving_world(seed, obstacles=8, movers=2 + seed % 3)
        result = simulate(scenario, robot, governor_gain=8.0)
        speeds = _contact_speeds(scenario, result)
        assert all(v <= REST_SPEED + 1e-9 for v in speeds), (seed, speeds)
        assert result.moving["collisions"] == 0 and result.min_clearance >= 0.0, seed
        reached += result.reached
    assert reached >= 2, reached


def test_a_quadrotor_among_flying_obstacles_never_meets_one_while_moving():
    """Drake's QuadrotorPlant (a fourth-order chain by feedback linearization: futures.ChainFuture)
    in random 3-D worlds with 0.5 m cubes flying across the path: no overlap while it moves faster
    than the rest speed (from the cubes' true boxes at every logged sample, in closed form), its rotor
    forces within their limit, and it arrives."""
    from drake_gov import simulate
    from drake_gov.navigation.moving_figures import REST_SPEED
    from drake_gov.robots.quadrotor import Quadrotor
    from drake_gov.scenarios.moving import random_moving_world

    robot = Quadrotor(roots=[-2.0] * 4)  # faster than the default: a certificate needs it near rest by T
    for seed in range(1, 4):
        scenario = random_moving_world(seed, obstacles=10, movers=2 + seed % 2, dim=3)
        scenario = scenario.replace(config=scenario.config.replace(horizon=4.0, governor_gain=8.0))
        result = simulate(scenario, robot)
        for obstacle in scenario.moving:
            shapes = np.stack([obstacle.shape_at(t) for t in result.times])  # (N, 8, 3): axis-aligned cubes
            low, high = shapes.min(axis=1), shapes.max(axis=1)
            gaps = np.linalg.norm(np.maximum(0.0, np.maximum(low - result.positions, result.positions - high)), axis=1)
            touching = gaps < scenario.world.robot_radius - 1e-9
            assert np.all(result.speeds[touching] <= REST_SPEED + 1e-9), (seed, obstacle.name)
        figures = result.robot_figures
        assert figures["max_rotor_force"] <= figures["rotor_force_limit"] + 1e-9 and figures["min_rotor_force"] >= 0.0
        assert result.reached and result.moving["collisions"] == 0 and result.min_clearance >= 0.0, seed


def test_moving_obstacles_need_the_sampled_data_governor():
    from drake_gov import simulate
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    with pytest.raises(ValueError, match="moving obstacles need the sampled-data governor"):
        simulate(scenario.replace(config=_continuous(scenario.config)), 2)
    with pytest.raises(ValueError, match="horizon 0.05 s is shorter than the governor period"):
        simulate(scenario, 2, config=scenario.config.replace(horizon=0.05))
    with pytest.raises(ValueError, match="below the obstacle's own fastest segment"):
        from drake_gov.geometry.moving import MovingObstacle

        MovingObstacle(KnownPath(SQUARE, [0.0, 1.0], [[0, 0], [2, 0]]), known=False, max_speed=1.0)


def _continuous(config):
    """The config with the continuous governor (replace() keeps a field given as None)."""
    import dataclasses

    return dataclasses.replace(config, governor_period=None)


def _cli(*args, cwd=None):
    from cli_run import cli  # in this process (tests/cli_run.py: what a shell would see)

    return cli(*args, cwd=cwd)


def test_crossing_from_the_command_line():
    """The built-in file runs as the Python scenario does (its rounded keyframes aside) and says
    what the moving obstacles did; a run whose robot was struck at rest exits 5."""
    done = _cli("run", "crossing")
    assert done.returncode == 0, done.stderr
    assert "moving obstacles: 0 collisions, 0 struck at rest" in done.stdout
    slow = _cli("run", "crossing", "--order", "2", "--governor-gain", "4")
    assert slow.returncode == 5 and "struck at rest" in slow.stdout and "COLLISION" not in slow.stdout


@pytest.mark.parametrize("entry, message", [
    ("!MovingDisc {radius: 0.3, keyframes: [[1.0, 4.0, 1.0], [1.0, 4.0, 3.0]]}",
     r"moving_obstacles\[0\] \(line \d+\): keyframe times must be strictly increasing"),
    ("!MovingDisc {radius: 0.3, keyframes: [[0.0, 4.0, 1.0, 2.0]]}",
     r"moving_obstacles\[0\] \(line \d+\): a MovingDisc moves in 2-D"),
    ("!MovingPolygon {vertices: [[0, 0], [1, 0], [0, 1]], keyframes: [[0, 4, 1], [1, 6, 1]], known: false, "
     "max_speed: 1.0}", r"moving_obstacles\[0\] \(line \d+\): max_speed 1 m/s is below"),
])
def test_bad_moving_obstacle_entries_are_one_line(entry, message, tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("name: m\nrobot_radius: 0.3\nworkspace: {lower: [0, 0], upper: [10, 4]}\n"
                    f"path: [[1, 2], [9, 2]]\nmoving_obstacles:\n  - {entry}\ngovernor: {{period: 0.1}}\n")
    done = _cli("run", str(path))
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    import re

    assert re.search(message, done.stderr), done.stderr


def test_moving_obstacles_without_a_governor_period_say_what_to_set(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("name: m\nrobot_radius: 0.3\nworkspace: {lower: [0, 0], upper: [10, 4]}\npath: [[1, 2], [9, 2]]\n"
                    "moving_obstacles:\n  - !MovingDisc {radius: 0.3, keyframes: [[0, 5, 0], [4, 5, 4]]}\n")
    done = _cli("run", str(path))
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "set governor: {period: ...}" in done.stderr


def test_moving_obstacles_are_drawn_and_move_in_meshcat():
    """The visualizer draws each moving obstacle once and moves it by its transform, and a known
    one's path faintly (not an unknown one's: the robot does not know it); the playback's legend
    names them."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from drake_gov import simulate
    from drake_gov.scenarios.moving import crossing
    from drake_gov.visualization.playback import legend_html

    for known in (True, False):
        meshcat = Meshcat(MeshcatParams(port=0))
        simulate(crossing(known=known), 1, "vandermonde", governor_gain=20.0, t_final=2.0, meshcat=meshcat)
        assert all(meshcat.HasPath(f"/drake_gov/moving/{j}") for j in range(3))
        assert all(meshcat.HasPath(f"/drake_gov/moving_paths/{j}") == known for j in range(3)), known
    assert "moving obstacles" in legend_html(moving=True) and "moving obstacles" not in legend_html()


def test_evasion_is_certified_like_any_update():
    """Third-order chain in the crossing: with evasion the governor takes certified evasion
    references where it would have held without a certificate; neither run meets a person
    while moving."""
    from drake_gov import simulate
    from drake_gov.scenarios.moving import crossing

    scenario = crossing()
    runs = {ev: simulate(scenario, 3, "vandermonde", config=scenario.config.replace(
        governor_gain=8.0, horizon=4.0, evasion=ev)) for ev in (False, True)}
    assert runs[False].moving["evasions"] == 0 and runs[True].moving["evasions"] >= 1
    assert runs[True].moving["uncertified"] < runs[False].moving["uncertified"]
    for result in runs.values():
        assert result.reached and result.moving["collisions"] == 0
        assert all(v <= 0.05 + 1e-9 for v in _contact_speeds(scenario, result))


def test_a_speed_bound_cannot_loop_with_a_jump():
    from drake_gov.geometry.moving import MovingObstacle

    jumping = KnownPath(SQUARE, [0.0, 2.0], [[0.0, 0.0], [2.0, 0.0]], loop=True)
    with pytest.raises(ValueError, match="cannot loop with a jump"):
        MovingObstacle(jumping, known=False)
    assert MovingObstacle(jumping, known=True).known  # a known path may jump: its covers split there
    back = KnownPath(SQUARE, [0.0, 2.0, 4.0], [[0.0, 0.0], [2.0, 0.0], [0.0, 0.0]], loop=True)
    assert MovingObstacle(back, known=False).max_speed == pytest.approx(1.0)


def test_a_world_without_static_obstacles_plots_with_its_moving_ones(tmp_path):
    """plot_run on the crossing (no static obstacle: it used to fail on an empty list) draws the
    people's paths and shapes."""
    from drake_gov import simulate
    from drake_gov.scenarios.moving import crossing
    from drake_gov.visualization.plots import plot_run

    scenario = crossing()
    result = simulate(scenario, 1, "vandermonde", governor_gain=20.0, t_final=3.0)
    figure = plot_run(result, scenario, tmp_path / "crossing.png")
    assert (tmp_path / "crossing.png").stat().st_size > 10_000
    scene = figure.axes[0]
    assert sum(line.get_linestyle() == ":" for line in scene.lines) == len(scenario.moving)


def test_a_bare_path_is_not_a_moving_obstacle():
    from drake_gov.scenarios.moving import crossing

    with pytest.raises(ValueError, match=r"moving\[0\] must be a drake_gov.geometry.moving.MovingObstacle.*wrap it"):
        crossing().replace(moving=[KnownPath(SQUARE, [0.0, 1.0], [[4, 1], [4, 3]])])
