"""The compiled ellipsoid-polytope distance (duality over facet, vertex and edge directions)
against the certified second-order cone program and dense samples."""

import math

import numpy as np
import pytest
from helpers import unit_directions
from scipy.spatial import ConvexHull
from socp_reference import ellipsoid_distance as socp_distance

from drake_gov.geometry import narrow_qp
from drake_gov.geometry.narrow_ellipsoid import _nearest_offset, ellipsoid_distance, principal_axes, stack_polytopes
from drake_gov.geometry.obstacles import box_vertices, parse_obstacle


def random_polytope(rng, dim, index, spread=2.0):
    if index % 4 == 0:  # a box
        lower = rng.uniform(-spread, spread, dim)
        return parse_obstacle(box_vertices(lower, lower + rng.uniform(0.1, 1.5, dim)), index, dim)
    points = rng.normal(size=(int(rng.integers(dim + 1, 9)), dim)) * rng.uniform(0.2, 1.0)
    points += rng.uniform(-spread, spread, dim)
    return parse_obstacle(points[ConvexHull(points).vertices], index, dim)


def random_axes(rng, dim, trial):
    """Rotated, sometimes very elongated or flat (semi-axes 0.01 to 1.5)."""
    rotation = np.linalg.qr(rng.normal(size=(dim, dim)))[0]
    if trial % 3 == 0:
        return rotation @ np.diag(rng.uniform(0.01, 1.5, dim))
    return rng.normal(size=(dim, dim)) * rng.uniform(0.05, 1.0)


def sampled_distance(center, axes, polytope, rng):
    """A pure-sampling upper bound: E's boundary and the polytope's hull boundary, densely."""
    dim = center.size
    boundary = center + unit_directions(dim, 2000 if dim == 3 else 720, rng) @ axes.T
    hull = ConvexHull(polytope.vertices)
    gaps = boundary @ hull.equations[:, :-1].T + hull.equations[:, -1]
    if (gaps <= 0.0).all(axis=1).any():
        return 0.0
    # Distance from the boundary samples to the polytope, by its facets' closest points is
    # not closed form in 3-D; sample the polytope's surface instead.
    weights = rng.dirichlet(np.ones(polytope.vertices.shape[0]), 4000)
    surface = weights @ polytope.vertices
    diff = boundary[:, None, :] - np.vstack([surface, polytope.vertices])[None]
    return float(np.sqrt(np.einsum("abk,abk->ab", diff, diff).min()))


@pytest.mark.parametrize("dim", [2, 3])
def test_ellipsoid_distance_matches_the_socp(dim):
    """300 random ellipsoids against random polytopes and boxes (about a sixth overlapping):
    within 1e-8 of the certified SOCP; never above a sampled upper bound."""
    rng = np.random.default_rng(20 + dim)
    solver = narrow_qp.default_solver()
    options = narrow_qp.solver_options(solver)
    worst, overlaps = 0.0, 0
    for trial in range(300):
        polytope = random_polytope(rng, dim, trial)
        center, axes = rng.uniform(-2.0, 2.0, dim), random_axes(rng, dim, trial)
        got = ellipsoid_distance(center, axes, stack_polytopes([polytope]), [0])
        expected = socp_distance(center, axes, polytope, solver, options)
        assert got == pytest.approx(expected, abs=1e-8), (trial, got, expected)
        worst = max(worst, abs(got - expected))
        overlaps += expected <= 1e-9
        if trial % 10 == 0:
            assert got <= sampled_distance(center, axes, polytope, rng) + 1e-9, trial
    assert 10 < overlaps < 200, overlaps
    print(f"\n{dim}-D ellipsoid distance: worst {worst:.1e} against the SOCP, {overlaps} overlaps")


@pytest.mark.parametrize("dim", [2, 3])
def test_ellipsoid_distance_is_the_capped_minimum_in_any_order(dim):
    rng = np.random.default_rng(30 + dim)
    polytopes = [random_polytope(rng, dim, i, spread=4.0) for i in range(20)]
    stacked = stack_polytopes(polytopes)
    for trial in range(100):
        center, axes = rng.uniform(-4.0, 4.0, dim), random_axes(rng, dim, trial)
        each = [ellipsoid_distance(center, axes, stacked, [i]) for i in range(20)]
        ids = rng.permutation(20)[:int(rng.integers(1, 21))]
        best = float(rng.choice([math.inf, rng.uniform(0.0, 2.0)]))
        expected = min(best, min(each[i] for i in ids))
        assert ellipsoid_distance(center, axes, stacked, ids, best) == expected
        assert ellipsoid_distance(center, axes, stacked, ids[::-1], best) == expected


def test_nearest_point_of_an_axis_aligned_ellipsoid():
    """The secular equation's root: the nearest point is on the surface and the offset is normal to
    it there (parallel to the gradient x / semi^2); inside gives False; flat and on-axis cases."""
    rng = np.random.default_rng(40)
    out = np.empty(3)
    for trial in range(500):
        semi = rng.uniform(0.01, 2.0, 3) if trial % 5 else np.array([1.0, 1e-4, 0.5])
        y = rng.normal(size=3) * rng.uniform(0.1, 10.0)
        if trial % 7 == 0:
            y[int(rng.integers(3))] = 0.0  # on a principal plane
        outside = _nearest_offset(y, semi, out)
        assert outside == (np.sum((y / semi) ** 2) > 1.0)
        if not outside:
            continue
        x = y + out
        assert np.sum((x / semi) ** 2) == pytest.approx(1.0, abs=1e-10)
        normal = x / semi ** 2
        cosine = -out @ normal / (np.linalg.norm(out) * np.linalg.norm(normal))
        assert cosine == pytest.approx(1.0, abs=1e-9), trial
        # No sampled surface point is nearer.
        z = unit_directions(3, 400, rng) * semi
        assert np.linalg.norm(out) <= np.linalg.norm(z - y, axis=1).min() + 1e-12


def test_principal_axes_describe_the_same_ellipsoid():
    rng = np.random.default_rng(41)
    for dim in (2, 3):
        axes = rng.normal(size=(dim, dim))
        semi, frame = principal_axes(axes)
        rebuilt = frame @ np.diag(semi ** 2) @ frame.T
        assert rebuilt == pytest.approx(axes @ axes.T, abs=1e-12)
