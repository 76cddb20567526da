"""The 3-D narrow phase (NNLS least distance + certificate) against Clarabel and a brute force."""

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from test_world import dense_lower_bound, primal_closest_points

from drake_gov.geometry import narrow_qp
from drake_gov.geometry.narrow_3d import polytope_distance
from drake_gov.geometry.obstacles import parse_obstacle

CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)


def random_obstacle(rng):
    if rng.uniform() < 0.4:
        rotation = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        points = (CORNERS * rng.uniform(0.3, 1.5, 3)) @ rotation.T + rng.uniform(-1, 1, 3)
    else:
        points = rng.normal(size=(rng.integers(4, 13), 3)) * rng.uniform(0.3, 1.0) + rng.uniform(-1, 1, 3)
        points = points[ConvexHull(points).vertices]
    return parse_obstacle(points, 0, 3)


def random_set(rng, count):
    """count points (1-5) near the obstacles: a point, segment, triangle or simplex."""
    return rng.uniform(-1.2, 1.2, 3) + rng.normal(size=(count, 3)) * rng.uniform(0.05, 1.2)


def qp_distance(vertices, obstacle):
    solver = narrow_qp.default_solver()
    return narrow_qp.polytope_distance(vertices, obstacle, {}, solver, narrow_qp.solver_options(solver))


@pytest.mark.parametrize("half", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_nnls_matches_clarabel_and_brute_force(half):
    """150 random (set, obstacle) pairs per half (the second half's own seed, with --slow), sets of
    1-5 vertices, boxes and random hulls, many overlapping: within 1e-6 of Clarabel's certified
    distance and the SLSQP/separating-direction brute force, never above a feasible pair's
    distance, never a fallback (NaN)."""
    rng = np.random.default_rng([0, half])
    overlaps = 0
    for trial in range(150):
        obstacle = random_obstacle(rng)
        vertices = random_set(rng, 1 + trial % 5)
        got = polytope_distance(vertices, obstacle.vertices)
        assert np.isfinite(got)
        assert got == pytest.approx(qp_distance(vertices, obstacle), abs=1e-6)
        a, b = primal_closest_points("points", (vertices,), obstacle.vertices)
        assert got <= np.linalg.norm(a - b) + 1e-12  # a feasible pair: never above the truth
        assert got >= dense_lower_bound("points", (vertices,), obstacle.vertices, 3, rng) - 1e-6
        overlaps += got == 0.0
    assert 15 < overlaps < 125  # both cases exercised


def test_containment_either_way_is_distance_zero():
    rng = np.random.default_rng(1)
    inside = np.array([[0.5, 0.5, 0.5], [1.5, 0.6, 0.5], [0.7, 1.4, 0.6], [0.8, 0.8, 1.5]])
    assert polytope_distance(inside, CORNERS * 2.0) == 0.0
    big = np.array([[0, 0, 0], [3, 0, 0], [0, 3, 0], [0, 0, 3]], float)
    assert polytope_distance(big, CORNERS * 0.1 + 0.3) == 0.0
    for _ in range(50):  # points inside random hulls
        obstacle = random_obstacle(rng)
        assert polytope_distance(obstacle.vertices.mean(axis=0)[None, :], obstacle.vertices) == 0.0


def test_parallel_faces_and_edges_and_tiny_gaps():
    """Degenerate closest sets (parallel faces, parallel edges) and gaps down to 1e-6 m: exact."""
    above = np.array([[0.2, 0.2, 1.5], [0.8, 0.2, 1.5], [0.2, 0.8, 1.5]])  # parallel to the top face
    assert polytope_distance(above, CORNERS) == pytest.approx(0.5, abs=1e-12)
    beside = np.array([[1.3, -0.5, 0.5], [1.3, 1.5, 0.5]])  # a segment parallel to a face
    assert polytope_distance(beside, CORNERS) == pytest.approx(0.3, abs=1e-12)
    edge = np.array([[1.4, 1.4, -1.0], [1.4, 1.4, 2.0]])  # parallel to the box's vertical edge
    assert polytope_distance(edge, CORNERS) == pytest.approx(0.4 * np.sqrt(2.0), abs=1e-12)
    for gap in (1e-2, 1e-4, 1e-6):
        point = np.array([[0.5, 0.5, 1.0 + gap]])
        assert polytope_distance(point, CORNERS) == pytest.approx(gap, abs=1e-9)
        assert polytope_distance(point, CORNERS) <= gap
        far = np.array([[20.0, 0.5, 0.5], [1.0 + gap, 0.3, 0.4]])
        assert polytope_distance(far, CORNERS) == pytest.approx(gap, abs=1e-9)


def test_world_never_needs_the_qp_fallback(monkeypatch):
    """A governed 3-D scene's simplex queries are all answered by NNLS."""
    from drake_gov import VandermondeSimplex, World
    from drake_gov.geometry import world as world_module

    calls = []
    monkeypatch.setattr(world_module.World, "_qp_polytope_distance",
                        lambda self, v, i: calls.append(i) or 0.0)
    rng = np.random.default_rng(3)
    world = World([rng.uniform(0, 8, 3) + CORNERS * rng.uniform(0.3, 1.0, 3) for _ in range(40)], 0.2)
    simplex = VandermondeSimplex([-1.0, -2.0, -3.0], 3)
    values = []
    for _ in range(300):
        y = rng.uniform(0, 9, 3)
        vertices = simplex.vertices(np.r_[y + rng.uniform(-0.5, 0.5, 3), rng.uniform(-1, 1, 6)], y)
        values.append(world.polytope_clearance(vertices))
    assert calls == [] and min(values) < 0.0 < max(values)
