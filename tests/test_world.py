"""World clearances against an independent brute force (scipy, sampling)."""

import numpy as np
import pytest
import scipy.optimize
import scipy.spatial
from helpers import sample_hull_boundary, sample_triangles, support, unit_directions
from pydrake.geometry.optimization import HPolyhedron, Hyperellipsoid, Point, VPolytope
from scipy.spatial import ConvexHull

from drake_gov import LyapunovEllipsoid, VandermondeSimplex, World, default_roots

RHO = 0.2
#: Random sets per dimension in the set-clearance test (each a brute force of a second or so).
TRIALS = 80
#: Random points of the point-clearance test (each against a brute-force distance).
POINT_TRIALS = 150
LOWER, UPPER = -6.0, 6.0


def random_world(dim, rng, count=6):
    obstacles = []
    while len(obstacles) < count:
        centre = rng.uniform(LOWER + 1, UPPER - 1, dim)
        points = centre + rng.normal(size=(rng.integers(dim + 2, 9), dim)) * rng.uniform(0.3, 1.0)
        hull = ConvexHull(points)
        obstacles.append(points[hull.vertices] if dim == 2 else points[np.unique(hull.simplices)])
    return World(obstacles, RHO, workspace=(np.full(dim, LOWER), np.full(dim, UPPER))), obstacles


# ------------------------------------------------------------- brute force
def set_support(kind, data, w):
    """max over M of w.x for each row of w; M is ('points', V) or ('ellipsoid', c, L)."""
    if kind == "points":
        return support(data[0], w)
    c, L = data
    return w @ c + np.linalg.norm(w @ L, axis=1)


def gap(kind, data, obstacle, w):
    """min over M of w.x - max over O of w.x for unit rows w: a lower bound of dist(M, O)."""
    return -set_support(kind, data, -w) - support(obstacle, w)


def _normalise(w):
    norms = np.linalg.norm(w, axis=1)
    return w[norms > 1e-12] / norms[norms > 1e-12][:, None]


def _facet_normals(points):
    rank = np.linalg.matrix_rank(points - points[0], tol=1e-9)
    if points.shape[0] <= points.shape[1] or rank < points.shape[1]:
        return np.zeros((0, points.shape[1]))
    return ConvexHull(points).equations[:, :-1]


def exact_directions(kind, data, obstacle):
    """Directions among which the optimal separating one lies, for points, balls and
    polytopes: facet normals, vertex-vertex differences, edge-edge normals (3-D),
    and for a ball centre c the directions from each edge's closest point to c."""
    dim = obstacle.shape[1]
    parts = [_facet_normals(obstacle), -_facet_normals(obstacle)]
    if kind == "points":
        V = data[0]
        parts += [_facet_normals(V), -_facet_normals(V)]
        parts.append((V[:, None, :] - obstacle[None, :, :]).reshape(-1, dim))
        mine, theirs = V, obstacle
    else:
        c, L = data
        if not np.allclose(L @ L.T, (L @ L.T)[0, 0] * np.eye(dim)):
            return np.zeros((0, dim))
        parts.append(c - obstacle)
        mine, theirs = c[None, :], obstacle
    # closest points between every segment of one set's vertices and each vertex/segment of the other
    k = theirs.shape[0]
    for i in range(k):
        for j in range(i + 1, k):
            a, d = theirs[i], theirs[j] - theirs[i]
            t = np.clip((mine - a) @ d / (d @ d), 0, 1)
            parts.append(mine - (a + t[:, None] * d))
            if dim == 3 and kind == "points":
                m = mine.shape[0]
                for p in range(m):
                    for q in range(p + 1, m):
                        n = np.cross(d, mine[q] - mine[p])
                        parts += [n[None, :], -n[None, :]]
    if kind == "points":
        m = mine.shape[0]
        for p in range(m):
            for q in range(p + 1, m):
                a, d = mine[p], mine[q] - mine[p]
                if d @ d > 0:
                    t = np.clip((theirs - a) @ d / (d @ d), 0, 1)
                    parts.append((a + t[:, None] * d) - theirs)
    return _normalise(np.vstack(parts))


def dense_lower_bound(kind, data, obstacle, dim, rng):
    dense = (20000 if dim == 2 else 40000) if kind == "ellipsoid" else 500
    w = np.vstack([unit_directions(dim, dense, rng),
                   exact_directions(kind, data, obstacle)])
    return float(gap(kind, data, obstacle, w).max())


def primal_closest_points(kind, data, obstacle):
    """(a, b), a in M and b in O, minimising ||a - b|| with SLSQP (feasible by construction)."""
    k = obstacle.shape[0]
    if kind == "points":
        V = data[0]
        p = V.shape[0]

        def point_a(z):
            return V.T @ z[:p]
        z0 = np.r_[np.full(p, 1 / p), np.full(k, 1 / k)]
        cons = [{"type": "eq", "fun": lambda z: z[:p].sum() - 1}, {"type": "eq", "fun": lambda z: z[p:].sum() - 1}]
        bounds = [(0, 1)] * (p + k)
        split = p
    else:
        c, L = data
        dim = c.size

        def point_a(z):
            return c + L @ z[:dim]
        z0 = np.r_[np.zeros(dim), np.full(k, 1 / k)]
        cons = [{"type": "ineq", "fun": lambda z: 1 - z[:dim] @ z[:dim]},
                {"type": "eq", "fun": lambda z: z[dim:].sum() - 1}]
        bounds = [(None, None)] * dim + [(0, 1)] * k
        split = dim
    def fun(z):
        return float(np.sum((point_a(z) - obstacle.T @ z[split:]) ** 2))
    result = scipy.optimize.minimize(fun, z0, method="SLSQP", bounds=bounds, constraints=cons,
                                     options={"ftol": 1e-16, "maxiter": 500})
    z = result.x
    z[split:] = np.clip(z[split:], 0, None)
    z[split:] /= z[split:].sum()  # project back to feasibility so the bound is valid
    if kind == "points":
        z[:split] = np.clip(z[:split], 0, None)
        z[:split] /= z[:split].sum()
    else:
        norm = np.linalg.norm(z[:split])
        if norm > 1:
            z[:split] /= norm
    return point_a(z), obstacle.T @ z[split:]


def common_point(kind, data, obstacle):
    """A point of M and the obstacle, checked by evaluating both sets' own inequalities, or None.

    Where M meets an obstacle, SLSQP's squared distance creeps towards zero and stops at 1e-5 or
    so, differently with each scipy build: a point in both sets pins the distance to 0 exactly.
    The candidate is the obstacle's point deepest in M (M's facets: an LP; M an ellipsoid: the
    QP min ||L^-1 (x - c)||^2), a convex combination of the obstacle's vertices, so in it by
    construction; it counts only if M's own inequalities hold at it.
    """
    k, dim = obstacle.shape
    if kind == "points":
        try:
            equations = ConvexHull(data[0]).equations  # rows [n, e]: n . x + e <= 0 inside
        except scipy.spatial.QhullError:  # M flat (a segment): no interior to certify in
            return None
        # Variables (lambda (k), t): max t s.t. n . (O^T lambda) + e + t <= 0, lambda in the simplex.
        A_ub = np.column_stack([equations[:, :-1] @ obstacle.T, np.ones(len(equations))])
        result = scipy.optimize.linprog(np.r_[np.zeros(k), -1.0], A_ub=A_ub, b_ub=-equations[:, -1],
                                        A_eq=np.r_[np.ones(k), 0.0][None], b_eq=[1.0],
                                        bounds=[(0, None)] * k + [(None, 1.0)])
        if not result.success:
            return None
        weights = result.x[:k] / result.x[:k].sum()
        x = obstacle.T @ weights
        return x if float(np.max(equations[:, :-1] @ x + equations[:, -1])) <= 0.0 else None
    c, L = data
    inverse = np.linalg.inv(L)

    def fun(weights):
        u = inverse @ (obstacle.T @ weights - c)
        return float(u @ u)
    result = scipy.optimize.minimize(fun, np.full(k, 1.0 / k), method="SLSQP", bounds=[(0, 1)] * k,
                                     constraints=[{"type": "eq", "fun": lambda w: w.sum() - 1}],
                                     options={"ftol": 1e-14, "maxiter": 500})
    weights = np.clip(result.x, 0.0, None)
    x = obstacle.T @ (weights / weights.sum())
    u = inverse @ (x - c)
    return x if float(u @ u) <= 1.0 else None


def brute_set_clearance(kind, data, obstacles, dim, rng):
    """(lower, upper) bounds of min over walls and obstacles of dist(M, .) - rho.

    Lower: separating directions (dense, plus the primal solution's direction);
    upper: the primal SLSQP solution's distance, or 0 where a point common to M and an
    obstacle is found (common_point).
    """
    eye = np.eye(dim)
    walls = min(float(np.min(-set_support(kind, data, -eye) - LOWER)),
                float(np.min(UPPER - set_support(kind, data, eye))))
    walls = max(0.0, walls)
    lowers = [dense_lower_bound(kind, data, o, dim, rng) for o in obstacles]
    upper = np.inf
    for i in np.argsort(lowers)[:2]:
        a, b = primal_closest_points(kind, data, obstacles[i])
        distance = float(np.linalg.norm(a - b))
        upper = min(upper, distance)
        if distance > 1e-9:
            lowers[i] = max(lowers[i], float(gap(kind, data, obstacles[i], ((a - b) / distance)[None])[0]))
        # Only where SLSQP left a spread that matters (it mostly reaches 1e-8 or better).
        if lowers[i] <= 0.0 and upper > 1e-7 and common_point(kind, data, obstacles[i]) is not None:
            upper = 0.0
    lower = max(0.0, min(lowers))
    return min(walls, lower) - RHO, min(walls, upper) - RHO


def sampled_upper_bound(kind, data, obstacles, dim):
    """Dense boundary samples of M and of each obstacle: a pure-sampling upper bound."""
    if kind == "points":
        m = sample_hull_boundary(data[0], 60)
    else:
        c, L = data
        m = c + unit_directions(dim, 600, np.random.default_rng(0)) @ L.T
    best = np.inf
    for o in obstacles:
        samples = sample_hull_boundary(o, 200) if dim == 2 else sample_triangles(o, 15)
        diff = m[:, None, :] - samples[None, :, :]
        best = min(best, float(np.sqrt(np.min(np.einsum("abk,abk->ab", diff, diff)))))
    return best - RHO


# ------------------------------------------------------------------- tests
#: Each brute-force sweep in two halves of its trials (their own seeds): the second with --slow.
HALVES = [0, pytest.param(1, marks=pytest.mark.slow)]


@pytest.mark.parametrize("half", HALVES)
@pytest.mark.parametrize("dim", [2, 3])
def test_point_clearance_matches_brute_force(dim, half):
    rng = np.random.default_rng([dim, half])
    world, obstacles = random_world(dim, rng)
    worst = 0.0
    for trial in range(POINT_TRIALS // 2):
        p = rng.uniform(LOWER - 0.5, UPPER + 0.5, dim)
        depths = []
        for o in obstacles:
            hull = ConvexHull(o)
            depths.append(float(np.max(hull.equations[:, :-1] @ p + hull.equations[:, -1])))
        walls = float(min(np.min(p - LOWER), np.min(UPPER - p)))
        inside = [d for d in depths if d <= 0]
        if inside:
            expected = min(walls, min(inside)) - RHO
        else:
            lower, upper = brute_set_clearance("points", (p[None, :],), obstacles, dim, rng)
            assert upper - lower < 1e-6
            expected = min(walls, lower + RHO) - RHO if walls < 0 else lower
        got = world.clearance(p)
        worst = max(worst, abs(got - expected))
        assert got == pytest.approx(expected, abs=1e-6), (trial, p)
        assert world.contains(p) == (got >= 0)
    print(f"\n{dim}-D point clearance: worst error {worst:.2e} over {POINT_TRIALS // 2} points")


@pytest.mark.parametrize("half", HALVES)
@pytest.mark.parametrize("dim", [2, 3])
def test_set_clearance_matches_brute_force(dim, half):
    rng = np.random.default_rng([10 + dim, half])
    world, obstacles = random_world(dim, rng)
    worst = 0.0
    kinds = ["vandermonde", "ball", "ellipsoid", "point"]
    for trial in range(TRIALS // 2):
        kind = kinds[trial % 4]
        y = rng.uniform(LOWER + 0.5, UPPER - 0.5, dim)
        order = int(rng.integers(1, 5))
        state = np.r_[y + rng.normal(size=dim) * 0.5, rng.normal(size=(order - 1) * dim) * 0.7]
        if kind == "vandermonde":
            region = VandermondeSimplex(default_roots(order), dim).motion_range(state, y)
        elif kind == "ball":
            region = LyapunovEllipsoid.from_roots(default_roots(order), dim).motion_range(state, y)
        elif kind == "ellipsoid":
            L = rng.normal(size=(dim, dim)) * 0.6
            region = Hyperellipsoid(np.linalg.inv(L), y)
        else:
            region = Point(y)
        if isinstance(region, VPolytope):
            data = ("points", (np.asarray(region.vertices()).T,))
        elif isinstance(region, Point):
            data = ("points", (np.asarray(region.x())[None, :],))
        else:
            data = ("ellipsoid", (np.asarray(region.center()), np.linalg.inv(np.asarray(region.A()))))
        got = world.set_clearance(region)
        lower, upper = brute_set_clearance(*data, obstacles, dim, rng)
        # The brute force pins the answer to 1e-6: separated sets by a separating direction and
        # SLSQP's closest points, touching ones by a common point (distance 0 exactly).
        assert upper - lower < 1e-6, (trial, kind, lower, upper)
        assert lower - 1e-6 <= got <= upper + 1e-6, (trial, kind, got, lower, upper)
        if trial % 10 == 0:
            assert got <= sampled_upper_bound(*data, obstacles, dim) + 1e-6
        if lower > -RHO:  # separated: the brute force is tight there
            worst = max(worst, abs(got - 0.5 * (lower + upper)))
    print(f"\n{dim}-D set clearance: worst error {worst:.2e} over the separated sets of {TRIALS // 2}")


def test_prediction_fast_path_equals_set_clearance():
    rng = np.random.default_rng(5)
    for dim in (2, 3):
        world, _ = random_world(dim, rng)
        for order in (1, 2, 3, 4):
            for prediction in (LyapunovEllipsoid.from_roots(default_roots(order), dim),
                               LyapunovEllipsoid.from_roots(default_roots(order), dim,
                                                            decay=rng.normal(size=(order * dim, order * dim))),
                               VandermondeSimplex(default_roots(order), dim)):
                for _ in range(10):
                    y = rng.uniform(-5, 5, dim)
                    state = np.r_[y + rng.normal(size=dim), rng.normal(size=(order - 1) * dim)]
                    slow = world.set_clearance(prediction.motion_range(state, y))
                    fast = prediction.set_clearance(world, state, y)
                    assert fast == pytest.approx(slow, abs=1e-7)


def test_touching_an_inflated_obstacle_gives_non_positive_clearance():
    world = World([np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)], RHO)
    assert world.set_clearance(VPolytope(np.array([[1.1, 0.5], [3, 0.5]]).T)) < 0
    assert world.set_clearance(VPolytope(np.array([[1.2, 0.5], [3, 0.5]]).T)) == pytest.approx(0.0, abs=1e-12)
    assert world.set_clearance(VPolytope(np.array([[-1, -1], [2, 2]]).T)) == pytest.approx(-RHO)
    assert world.clearance([0.5, 0.5]) == pytest.approx(-0.5 - RHO)


def test_sliver_polygons_are_exact_without_drake_mesh_distance():
    """Drake's mesh distance refuses very sharp edges; such polygons are culled by a
    bounding box in SceneGraph and measured in closed form."""
    from drake_gov.geometry.obstacles import min_interior_angle
    from drake_gov.geometry.scene import MIN_MESH_ANGLE

    sliver = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 0.05]])
    assert min_interior_angle(sliver) < MIN_MESH_ANGLE
    world = World([sliver, np.array([[6, 0], [7, 0], [7, 1], [6, 1]], float)], RHO)
    # distance to the long side y = 0.0125 x
    assert world.clearance([2.0, 1.0]) == pytest.approx((1.0 - 0.025) / np.hypot(1.0, 0.0125) - RHO, abs=1e-12)
    rng = np.random.default_rng(2)
    for _ in range(100):
        p = rng.uniform(-1, 8, 2)
        expected = min(dense_lower_bound("points", (p[None, :],), o, 2, rng) for o in world.obstacles)
        if expected > 0:
            assert world.clearance(p) == pytest.approx(expected - RHO, abs=1e-6)
    segment = VPolytope(np.array([[1.0, 1.0], [3.0, 0.5]]).T)
    lower, upper = brute_set_clearance("points", (np.asarray(segment.vertices()).T,), world.obstacles, 2, rng)
    assert lower - 1e-6 <= world.set_clearance(segment) <= upper + 1e-6


def test_3d_slivers_are_exact_without_drake_mesh_distance():
    """A flat tetrahedron and a needle, which Drake's mesh distance refuses, are culled
    by their bounding boxes and measured by the distance QP."""
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 0.001]], float)
    needle = np.array([[2, 0, 0], [5, 0, 0], [5, 0.02, 0], [3.5, 0.01, 0.5]], float)
    world = World([flat, needle], RHO, workspace=(np.full(3, LOWER), np.full(3, UPPER)))
    assert world.culled_only_count >= 1  # Drake refuses at least the flat one
    rng = np.random.default_rng(4)
    for _ in range(60):
        p = rng.uniform(-1, 6, 3)
        lower, upper = brute_set_clearance("points", (p[None, :],), world.obstacles, 3, rng)
        got = world.clearance(p)
        if lower > -RHO:
            assert lower - 1e-6 <= got <= upper + 1e-6
        else:
            assert got <= 1e-6 - RHO
    vertices = VandermondeSimplex([-1.0, -2.0], 3).vertices([0.5, 0.5, 0.8, 1.0, 0.5, -0.6], [1.5, 0.5, 1.0])
    lower, upper = brute_set_clearance("points", (vertices,), world.obstacles, 3, rng)
    assert lower - 1e-6 <= world.set_clearance(VPolytope(vertices.T)) <= upper + 1e-6


def test_unbounded_world_far_from_obstacles():
    world = World([np.array([[0, 0], [1, 0], [0, 1]], float)], RHO)
    assert world.clearance([100.0, 0.0]) == pytest.approx(99.0 - RHO)
    assert world.clearance([0.25, -50.0]) == pytest.approx(50.0 - RHO)


def test_drake_sets_are_accepted_as_obstacles():
    box = HPolyhedron.MakeBox([0, 0], [1, 1])
    triangle = VPolytope(np.array([[3, 0], [4, 0], [3, 1]], float).T)
    world = World([box, triangle], RHO)
    assert world.clearance([2.0, 0.5]) == pytest.approx(1.0 - RHO)
    assert world.clearance([-1.0, 0.5]) == pytest.approx(1.0 - RHO)
    assert len(world.obstacle_sets) == 2


def test_workspace_walls():
    world = World([], RHO, workspace=([0, 0, 0], [10, 10, 5]))
    assert world.dim == 3
    assert world.clearance([5, 5, 1]) == pytest.approx(1 - RHO)
    assert world.clearance([5, 5, 6]) == pytest.approx(-1 - RHO)
    assert not world.contains([0.1, 5, 2])


@pytest.mark.parametrize("obstacles, kwargs, match", [
    ([np.array([[0, 0], [2, 0], [1, 0.3], [2, 2], [0, 2]], float)], {}, "not convex.*split"),
    ([np.array([[0, 0], [1, 1], [2, 2]], float)], {}, "degenerate"),
    ([np.array([[0, 0], [1, 0]], float)], {}, "degenerate"),
    ([np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)], {}, "degenerate"),
    ([np.array([[0, 0], [1, 0], [0, np.nan]])], {}, "finite"),
    ([np.array([[0, 0], [1, 0], [0, 1]], float), np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)],
     {}, "dimension"),
    ([np.array([[0, 0], [1, 0], [0, 1]], float)], {"workspace": ([0, 0, 0], [5, 5, 5])}, "dimension"),
    ([], {}, "dimension"),
    ([np.array([[0, 0], [1, 0], [0, 1]], float)], {"workspace": ([5, 5], [0, 0])}, "workspace"),
    ([np.array([[0, 0, 0, 0], [1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], float)], {},
     "\\(k, 2\\) or \\(k, 3\\)"),
])
def test_bad_worlds_are_refused(obstacles, kwargs, match):
    with pytest.raises(ValueError, match=match):
        World(obstacles, RHO, **kwargs)


@pytest.mark.parametrize("rho", [0.0, -0.1, np.nan, np.inf, "a"])
def test_bad_robot_radius_is_refused(rho):
    with pytest.raises(ValueError, match="robot_radius"):
        World([np.array([[0, 0], [1, 0], [0, 1]], float)], rho)


def test_bad_queries_are_refused():
    world = World([np.array([[0, 0], [1, 0], [0, 1]], float)], RHO)
    with pytest.raises(ValueError, match="p must have length 2"):
        world.clearance([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="finite"):
        world.clearance([np.nan, 0.0])
    with pytest.raises(ValueError, match="dimension"):
        world.set_clearance(Point(np.zeros(3)))
    with pytest.raises(ValueError, match="convex_set"):
        world.set_clearance(np.zeros(2))


def test_a_world_of_polygons_given_as_corners_answers_as_the_checked_world():
    # World.from_convex_polygons (the sensed world's fast path) against World on the same
    # polygons, and its segments (k = 2) against the closed-form point-segment distance.
    rng = np.random.default_rng(21)
    boxes = rng.uniform(-5, 5, (40, 1, 2)) + np.array([[0, 0], [0.4, 0], [0.4, 0.3], [0, 0.3]])
    checked = World(list(boxes), RHO, merge=False)
    fast = World.from_convex_polygons(boxes, RHO)
    starts, ends = rng.uniform(-5, 5, (60, 2)), rng.uniform(-5, 5, (60, 2))
    segments = World.from_convex_polygons(np.stack([starts, ends], axis=1), RHO)
    assert len(fast.obstacles) == 40 and np.array_equal(fast.obstacles[3], boxes[3])
    prediction = VandermondeSimplex(default_roots(2), 2)
    for _ in range(200):
        p = rng.uniform(-6, 6, 2)
        assert fast.point_clearance(p) == checked.point_clearance(p)
        state, y = np.r_[p, rng.normal(size=2)], p + rng.normal(size=2) * 0.5
        assert prediction.set_clearance(fast, state, y) == pytest.approx(
            prediction.set_clearance(checked, state, y), abs=1e-12)
        t = np.clip(np.einsum("sd,sd->s", p - starts, ends - starts)
                    / np.einsum("sd,sd->s", ends - starts, ends - starts), 0.0, 1.0)
        nearest = np.linalg.norm(starts + t[:, None] * (ends - starts) - p, axis=1).min()
        assert segments.point_clearance(p) == pytest.approx(nearest - RHO, abs=2e-9)  # 1 nm rectangles
    # A point on a segment's line beyond its end is the end's distance away (a 2-gon would hold
    # its whole line: the polygon tests need an interior, so segments are thin rectangles).
    ahead = ends + 0.7 * (ends - starts) / np.linalg.norm(ends - starts, axis=1)[:, None]
    for k in range(20):
        single = World.from_convex_polygons(np.stack([starts[k:k + 1], ends[k:k + 1]], axis=1), RHO)
        assert single.point_clearance(ahead[k]) == pytest.approx(0.7 - RHO, abs=2e-9)
        assert prediction.set_clearance(single, np.r_[ahead[k], 0.0, 0.0], ahead[k]) == pytest.approx(0.7 - RHO,
                                                                                                       abs=2e-9)
    with pytest.raises(ValueError, match="corners must be an"):
        World.from_convex_polygons(np.zeros((3, 2)), RHO)


def test_the_compiled_polygon_clearance_is_the_two_step_one_bit_for_bit(monkeypatch):
    """World.polytope_clearance in 2-D runs the grid's candidates and the narrow phase in one
    compiled call (GridBroadPhase.polygon_distance); without it, the same two steps run from
    Python. Both give the same float on random sets of 1-6 points, with and without an upper
    bound, among walls and overlapping boxes; single points match the closed form."""
    from drake_gov.geometry.grid_2d import GridBroadPhase

    rng = np.random.default_rng(5)
    boxes = rng.uniform(0, 9, (60, 1, 2)) + np.array([[0, 0], [0.6, 0], [0.6, 0.2], [0, 0.2]])
    world = World(list(boxes), RHO, workspace=([-1, -1], [10, 10]), merge=False)
    sets = [rng.uniform(-1, 10, 2) + rng.normal(0, rng.uniform(0.01, 1.0), (rng.integers(1, 7), 2))
            for _ in range(400)]
    uppers = [np.inf if k % 2 else rng.uniform(0, 1) for k in range(400)]
    compiled = [world.polytope_clearance(v, upper) for v, upper in zip(sets, uppers, strict=True)]
    monkeypatch.delattr(GridBroadPhase, "polygon_distance")
    stepped = [world.polytope_clearance(v, upper) for v, upper in zip(sets, uppers, strict=True)]
    assert compiled == stepped
    singles = 0
    for v, value, upper in zip(sets, compiled, uppers, strict=True):  # single points: the closed form
        if len(v) == 1:
            gaps = [np.linalg.norm(v[0] - np.clip(v[0], box[0], box[2])) for box in boxes]
            walls = max(0.0, min((v[0] + 1).min(), (10 - v[0]).min()))
            assert value == pytest.approx(min(min(gaps), walls) - RHO if upper == np.inf
                                          else min(min(min(gaps), walls) - RHO, upper), abs=1e-9)
            singles += 1
    assert singles >= 30


def test_compiled_2d_queries_equal_the_python_path_bit_for_bit():
    """World's one-call 2-D kernels (walls and grid together) give exactly what the Python
    path gives (the wall gap in Python, then the grid's own queries), with and without walls."""
    import copy

    from drake_gov.scenarios.random import random_polygons

    rng = np.random.default_rng(7)
    for workspace in (None, (np.zeros(2), np.full(2, 12.0))):
        world = World(random_polygons(40, rng, side=12.0), 0.2, workspace)
        python = copy.copy(world)
        python._grid = None  # the same World answering through its Python path
        for _ in range(300):
            point = rng.uniform(-1.0, 13.0, 2)
            radius = float(rng.uniform(0.0, 2.0))
            polygon = point + rng.normal(scale=0.5, size=(int(rng.integers(1, 6)), 2))
            upper = float(rng.choice([np.inf, rng.uniform(0.0, 1.0)]))
            assert world.point_clearance(point) == python.point_clearance(point)
            assert world.ball_clearance(point, radius) == python.ball_clearance(point, radius)
            assert world.polytope_clearance(polygon, upper) == python.polytope_clearance(polygon, upper)
