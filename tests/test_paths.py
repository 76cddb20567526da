"""plan_path against analytic shortest paths, passages, bad input, gcs, and governed runs."""

import numpy as np
import pytest

from drake_gov import Scenario, World, plan_path, scenarios, simulate
from drake_gov.planners import free_space
from drake_gov.planners.paths import VISIBILITY_TOLERANCE, path_clearance, path_length

RHO, MARGIN = 0.3, 0.05
R = RHO + MARGIN


def _box(lower, upper):
    (x0, y0), (x1, y1) = lower, upper
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], float)


def _tangent_arc_length(start, goal, centre, radius, side):
    """Length of start -> tangent -> arc about centre -> tangent -> goal (side +1: counter-clockwise)."""
    def touch(p, sign):
        rel = p - centre
        distance = np.linalg.norm(rel)
        return np.arctan2(rel[1], rel[0]) + sign * np.arccos(radius / distance), np.sqrt(distance ** 2 - radius ** 2)

    a, ta = touch(start, side)
    b, tb = touch(goal, -side)
    sweep = (side * (b - a)) % (2 * np.pi)
    return ta + tb + radius * sweep


def _check(world, path, start, goal, margin=MARGIN):
    np.testing.assert_array_equal(path[0], start)
    np.testing.assert_array_equal(path[-1], goal)
    assert path_clearance(world, path) >= margin - 1e-9
    Scenario(world, path)  # the path checks pass


def test_square_between_start_and_goal_two_tangent_detour():
    world = World([_box((-1, -1), (1, 1))], RHO, workspace=([-6, -6], [6, 6]))
    start, goal = np.array([-4.0, 0.0]), np.array([4.0, 0.0])
    path = plan_path(world, start, goal, margin=MARGIN)
    _check(world, path, start, goal)
    # Over the top: tangent to the corner circle at (-1, 1), its arc to the top,
    # the flat top (2 m), the arc of (1, 1), and the tangent to the goal.
    half = _tangent_arc_length(start, np.array([-1.0, 1.0 + R]), np.array([-1.0, 1.0]), R, -1)
    exact = 2.0 * half + 2.0
    length = path_length(path)
    assert exact * (1 - 1e-12) <= length <= exact * (1 + VISIBILITY_TOLERANCE), (length, exact)


def test_more_directions_never_make_the_path_longer():
    world = scenarios.cluttered().world
    start, goal = (0.7, 0.7), (9.2, 9.2)
    lengths = [path_length(plan_path(world, start, goal, angle_step_deg=step)) for step in (45, 20, 10, 5, 2.5)]
    assert all(b <= a + 1e-12 for a, b in zip(lengths, lengths[1:], strict=False)), lengths
    assert lengths[0] > lengths[-1]  # coarse polygons cost length
    with pytest.raises(ValueError, match="angle_step_deg must be a number in"):
        plan_path(world, start, goal, angle_step_deg=60)


def test_a_polytope_cache_gives_the_same_paths(monkeypatch):
    """plan_path's polytope_cache (a replanner's) returns the path planned without it, bit for
    bit, from starts just beyond the margin too (some inside a circumscribed polytope, which
    then gets the start's own direction), keeps one entry per obstacle and reuses them."""
    extra = []
    nearest = free_space._nearest_point
    monkeypatch.setattr(free_space, "_nearest_point", lambda *args: extra.append(1) or nearest(*args))
    for seed in range(4):
        scenario = scenarios.random_world(seed, 2)
        world, goal = scenario.world, scenario.path[-1]
        rng = np.random.default_rng(seed)
        cache, starts = {}, [scenario.path[0]]
        while len(starts) < 10:
            point = rng.uniform(*world.workspace)
            if MARGIN < world.point_clearance(point) < MARGIN + 0.006:
                starts.append(point)
        for start in starts:
            plain = plan_path(world, start, goal, angle_step_deg=22.5)
            kept = {key: entry[2] for key, entry in cache.items()}
            cached = plan_path(world, start, goal, angle_step_deg=22.5, polytope_cache=cache)
            np.testing.assert_array_equal(cached, plain)
            assert len(cache) == len(world.convex_obstacles)
            assert all(cache[key][2] is polytope for key, polytope in kept.items())
    assert len(extra) >= 2  # both with and without the cache: the start's direction was needed
    with pytest.raises(ValueError, match="polytope_cache must be a dict"):
        plan_path(world, starts[0], goal, polytope_cache=[])


@pytest.mark.parametrize("step", [45.0, 22.5, 11.25, 4.5])
def test_circumscribed_corners_stay_on_their_polygon_whatever_the_step(step):
    # A facet normal at angle -pi (an edge running along -y) used to sit at the other end of
    # the sorted directions from the circle's pi: both were kept, and the two parallel lines
    # met at a bogus corner off the polygon, which cut valid edges from the graph (a sensed
    # replan then went round the wrong obstacle). Every corner must lie on the polytope.
    from drake_gov.planners.visibility import circle_directions, outer_polytope

    thin = np.array([[1.999, 3.5], [1.999, 1.0], [2.0, 0.999], [2.001, 1.0], [2.001, 3.5], [2.0, 3.501]])
    edges = np.roll(thin, -1, axis=0) - thin
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    assert normals[0, 0] == -1.0 and np.signbit(normals[0, 1])  # (-1, -0): angle -pi
    A, b, corners = outer_polytope(thin, normals, 0.25, circle_directions(int(np.ceil(360 / step))))
    assert (corners @ A.T - b).max() <= 1e-9
    assert len(corners) == len(A) == len(np.unique(np.round(corners, 9), axis=0))
    start, goal = np.array([1.72943911, 3.40189566]), np.array([9.2, 9.2])
    world = World([thin], 0.2, workspace=([0, 0], [10, 10]))  # inflated by 0.25, as A, b
    path = plan_path(world, start, goal, margin=MARGIN, angle_step_deg=step)
    assert path[1, 1] < 3.8  # round the top of the wall, not off elsewhere


def test_straight_corridor():
    walls = [_box((0, 0), (10, 1)), _box((0, 3), (10, 4))]
    world = World(walls, RHO, workspace=([0, 0], [10, 4]))
    start, goal = np.array([0.5, 2.0]), np.array([9.5, 2.0])
    path = plan_path(world, start, goal)
    _check(world, path, start, goal)
    assert path_length(path) == pytest.approx(9.0, abs=1e-12)


def test_l_shaped_passage_around_a_block_touching_two_walls():
    world = World([_box((0, 0), (10, 10))], RHO, workspace=([0, 0], [12, 12]))
    start, goal = np.array([11.0, 1.0]), np.array([1.0, 11.0])
    path = plan_path(world, start, goal)
    _check(world, path, start, goal)
    exact = _tangent_arc_length(start, goal, np.array([10.0, 10.0]), R, +1)
    assert exact * (1 - 1e-12) <= path_length(path) <= exact * (1 + VISIBILITY_TOLERANCE)


@pytest.mark.parametrize("extra, found", [(0.01, True), (-0.01, False)])
def test_passage_one_centimetre_wider_or_narrower_than_needed(extra, found):
    width = 2 * RHO + 2 * MARGIN + extra
    low, high = 2.0 - width / 2, 2.0 + width / 2
    walls = [_box((4.5, 0), (5.5, low)), _box((4.5, high), (5.5, 4))]  # touching the walls
    world = World(walls, RHO, workspace=([0, 0], [10, 4]))
    start, goal = np.array([1.0, 2.0]), np.array([9.0, 2.0])
    if found:
        path = plan_path(world, start, goal)
        _check(world, path, start, goal)
    else:
        with pytest.raises(ValueError, match="no path .* narrower than the robot's diameter plus 2 margin"):
            plan_path(world, start, goal)


def test_obstacles_touching_each_other():
    world = World([_box((2, 0), (3, 3)), _box((3, 2), (4, 5)), _box((3, -0.5), (3.5, 1))], RHO,
                  workspace=([0, -1], [7, 7]))
    start, goal = np.array([1.0, 1.0]), np.array([6.0, 1.0])
    path = plan_path(world, start, goal)
    _check(world, path, start, goal)


def test_goal_walled_off_and_bad_ends():
    room = [_box((5, 5), (9, 5.5)), _box((5, 8.5), (9, 9)), _box((5, 5), (5.5, 9)), _box((8.5, 5), (9, 9))]
    world = World(room, RHO, workspace=([0, 0], [10, 10]))
    with pytest.raises(ValueError, match="no path"):
        plan_path(world, (1, 1), (7, 7))
    with pytest.raises(ValueError, match="goal .* is not free"):
        plan_path(world, (1, 1), (5.2, 7))
    with pytest.raises(ValueError, match="start .* outside the workspace"):
        plan_path(world, (-1, 1), (2, 2))
    with pytest.raises(ValueError, match="start .* closer than margin"):
        plan_path(world, (0.32, 1), (2, 2))
    with pytest.raises(ValueError, match="method must be one of"):
        plan_path(world, (1, 1), (2, 2), method="rrt")
    with pytest.raises(ValueError, match="margin"):
        plan_path(world, (1, 1), (2, 2), margin=-0.1)
    with pytest.raises(ValueError, match="start must have length 2"):
        plan_path(world, (1, 1, 1), (2, 2))


def test_forest3d_and_its_refinement(monkeypatch):
    scenario = scenarios.forest3d()
    plan = plan_path(scenario.world, scenario.start, scenario.goal, details=True)
    _check(scenario.world, plan.waypoints, scenario.start, scenario.goal)
    assert plan.length < path_length(scenario.path)  # shorter than the hand-drawn path
    monkeypatch.setattr(free_space, "FIRST_EDGE_SPACING", free_space.FIRST_EDGE_SPACING / 4)
    finer = plan_path(scenario.world, scenario.start, scenario.goal)
    assert path_length(finer) >= plan.length * (1 - free_space.REFINE_TOLERANCE)


def test_pillar_in_3d_matches_the_2d_detour():
    pillar = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (0, 5)], float)
    world = World([pillar], RHO, workspace=([-6, -6, 0], [6, 6, 5]))
    start, goal = np.array([-4.0, 0.0, 2.5]), np.array([4.0, 0.0, 2.5])
    path = plan_path(world, start, goal)
    _check(world, path, start, goal)
    half = _tangent_arc_length(start[:2], np.array([-1.0, 1.0 + R]), np.array([-1.0, 1.0]), R, -1)
    exact = 2.0 * half + 2.0
    # The 3-D circumscribed polytopes are coarser (42 directions): within 1%.
    assert exact * (1 - 1e-12) <= path_length(path) <= exact * 1.01


def test_gcs_bound_determinism_and_no_path():
    world = scenarios.cluttered().world
    first = plan_path(world, (0.7, 0.7), (9.2, 9.2), method="gcs", details=True, seed=0)
    second = plan_path(world, (0.7, 0.7), (9.2, 9.2), method="gcs", details=True, seed=0)
    np.testing.assert_array_equal(first.waypoints, second.waypoints)
    assert first.length >= first.lower_bound
    _check(world, first.waypoints, np.array([0.7, 0.7]), np.array([9.2, 9.2]))
    visibility = plan_path(world, (0.7, 0.7), (9.2, 9.2), details=True)
    assert visibility.length <= first.length <= 1.10 * visibility.length
    width = 2 * R - 0.01
    walls = [_box((4.5, 0), (5.5, 2 - width / 2)), _box((4.5, 2 + width / 2), (5.5, 4))]
    narrow = World(walls, RHO, workspace=([0, 0], [10, 4]))
    with pytest.raises(ValueError, match="no path"):
        plan_path(narrow, (1, 2), (9, 2), method="gcs")
    with pytest.raises(ValueError, match="max_regions"):
        plan_path(world, (0.7, 0.7), (9.2, 9.2), method="gcs", max_regions=1)


def test_random_world_is_reproducible_and_checked():
    a, b = scenarios.random_world(7, 2), scenarios.random_world(7, 2)
    np.testing.assert_array_equal(a.path, b.path)
    assert len(a.world.obstacles) == 15
    c = scenarios.random_world(8, 2)
    assert not np.array_equal(a.path, c.path)
    for bad, message in (({"obstacles": -1}, "obstacles"), ({"robot_radius": 0}, "robot_radius"),
                         ({"obstacle_size": (1.0, 0.5)}, "obstacle_size"), ({"size": [1, 1]}, "too small")):
        with pytest.raises(ValueError, match=message):
            scenarios.random_world(0, 2, **bad)
    with pytest.raises(ValueError, match="dim must be 2 or 3"):
        scenarios.random_world(0, 4)


@pytest.mark.parametrize("half", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_governed_runs_on_planned_paths(half):
    """Planned paths in cluttered and forest3d (the first half) and six random worlds (three in
    each half; the second half with --slow), orders 1-4 and both predictions: every run arrives
    with clearance > 0."""
    cases = []
    if half == 0:
        cases = [Scenario(scenarios.cluttered().world, plan_path(scenarios.cluttered().world, (0.7, 0.7),
                                                                 (9.2, 9.2)), name="cluttered-planned")]
        forest = scenarios.forest3d()
        cases.append(Scenario(forest.world, plan_path(forest.world, forest.start, forest.goal), name="forest-planned"))
    failures = []
    for order, prediction in ((2, "vandermonde"), (3, "lyapunov")):
        for scenario in cases:
            result = simulate(scenario, order, prediction)
            if not (result.reached and result.min_clearance > 0):
                failures.append((scenario.name, order, prediction))
    for seed in range(half, 6, 2):
        scenario = scenarios.random_world(seed, 2, obstacles=12)
        for order in (1, 2, 3, 4):
            for prediction in ("lyapunov", "vandermonde"):
                result = simulate(scenario, order, prediction)
                if not (result.reached and result.min_clearance > 0):
                    failures.append((scenario.name, order, prediction))
    assert not failures


def test_the_compiled_visibility_tests_agree_with_the_vectorised_ones():
    """visibility_kernel.valid_pairs, free_points and leaves_own against visibility.blocked,
    the facet test and the tangency test in numpy, on random polygons and 3-D polytopes."""
    from drake_gov.planners.free_space import inflated_obstacles
    from drake_gov.planners.visibility import GRAZE, VisibilityGraph, blocked, polytope_edges
    from drake_gov.planners.visibility_kernel import free_points, stack, valid_pairs
    from drake_gov.scenarios.random import random_world

    rng = np.random.default_rng(8)
    for dim in (2, 3):
        world = random_world(3, dim, obstacles=12).world
        polytopes = inflated_obstacles(world, 0.25)
        stacked = stack(polytopes)
        low, high = world.workspace
        nodes = rng.uniform(low, high, (300, dim))
        first, second = rng.integers(0, 300, 2000), rng.integers(0, 300, 2000)
        owner = np.full(300, -1)
        sides = np.zeros((len(polytopes), 300), np.uint8)  # no box cull: every polytope tested
        got = valid_pairs(nodes, first, second, owner, sides, *stacked, GRAZE)
        expected = np.ones(2000, bool)
        for A, b, _ in polytopes:
            expected &= ~blocked(nodes[first], nodes[second], A, b, GRAZE)
        assert np.array_equal(got, expected) and 0.1 < got.mean() < 0.9
        boxes = [(c.min(axis=0) - 1.0, c.max(axis=0) + 1.0) for _, _, c in polytopes]  # hold each polytope
        free = free_points(nodes, np.ones(300, bool), np.array([b[0] for b in boxes]),
                           np.array([b[1] for b in boxes]), *stacked, GRAZE)
        inside = np.zeros(300, bool)
        for A, b, _ in polytopes:
            inside |= (nodes @ A.T - (b - GRAZE)).max(axis=1) < 0.0
        assert np.array_equal(free, ~inside) and inside.any()
        graph = VisibilityGraph(polytopes, None, nodes[:2], edges_per_polytope=(
            [polytope_edges(c) for _, _, c in polytopes] if dim == 3 else None), edge_spacing=0.5 if dim == 3 else None)
        dots = np.einsum("nkd,md->nkm", graph.active, graph.nodes) - np.einsum(
            "nkd,nd->nk", graph.active, graph.nodes)[:, :, None]
        tol = GRAZE * np.linalg.norm(graph.nodes[:, None, :] - graph.nodes[None, :, :], axis=2)
        expected = (dots.max(axis=1) >= -tol) & (dots.min(axis=1) <= tol)
        got = graph._leaves_own()
        assert (got != expected).sum() <= 1e-4 * got.size and 0.01 < got.mean() < 0.99  # ties at exactly the tolerance


@pytest.mark.timeout(300)
def test_gcs_finds_the_slot_visibility_passes():
    """A 0.7 m slot for a robot of diameter 0.6 m with margin 0.03: sampled Iris seeds miss it;
    seeded along the visibility path, gcs finds a path through it too."""
    import numpy as np

    from drake_gov import World, plan_path
    from drake_gov.planners import gcs

    walls = [np.array([[4.8, 0], [5.2, 0], [5.2, 4.65], [4.8, 4.65]]),
             np.array([[4.8, 5.35], [5.2, 5.35], [5.2, 10], [4.8, 10]])]
    world = World(walls, 0.3, (np.zeros(2), np.full(2, 10.0)))
    visibility = plan_path(world, [1, 2], [9, 8], margin=0.03, details=True)
    found = plan_path(world, [1, 2], [9, 8], margin=0.03, method="gcs", details=True)
    assert found.clearance >= 0.03 - 1e-9 and found.length <= 1.05 * visibility.length
    points = found.waypoints
    crossings = [a[1] + (5.0 - a[0]) / (b[0] - a[0]) * (b[1] - a[1])
                 for a, b in zip(points[:-1], points[1:], strict=True)
                 if (a[0] - 5.0) * (b[0] - 5.0) <= 0 and a[0] != b[0]]
    # Through the slot, with the robot radius plus margin to spare on both sides.
    assert crossings and all(4.65 + 0.33 - 1e-9 <= y <= 5.35 - 0.33 + 1e-9 for y in crossings)
    original = gcs.PATH_SEED_FRACTIONS
    try:
        gcs.PATH_SEED_FRACTIONS = ()  # without path seeds: the message says gcs found none
        with pytest.raises(ValueError, match="gcs found no path.*visibility"):
            plan_path(world, [1, 2], [9, 8], margin=0.03, method="gcs")
    finally:
        gcs.PATH_SEED_FRACTIONS = original
