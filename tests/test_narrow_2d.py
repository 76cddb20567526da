"""The compiled 2-D narrow phase against independent answers: the arc-hull distance (duality
over finitely many directions) against a brute force, polygon and point distances against
Drake's QP and closed forms."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from scipy.spatial import ConvexHull

from drake_gov.geometry import narrow_qp
from drake_gov.geometry.narrow_2d import (
    EdgeTable,
    arc_hull_distance,
    point_distances,
    polygon_distance,
    polygon_distances,
)
from drake_gov.geometry.obstacles import parse_obstacle


def _point_polygon(points, polygon):
    """Distances (N,) from points (N, 2) to a convex polygon (k, 2, counter-clockwise), 0 inside."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    ab = b - a
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * ab).sum(axis=2) / (ab * ab).sum(axis=1), 0.0, 1.0)
    gaps = np.linalg.norm(rel - t[:, :, None] * ab, axis=2).min(axis=1)
    inside = ((ab[None, :, 0] * rel[:, :, 1] - ab[None, :, 1] * rel[:, :, 0]) >= 0.0).all(axis=1)
    return np.where(inside, 0.0, gaps)


def _in_hull_set(points, apex, center, radius, start, span):
    """Membership of points (N, 2) in conv({apex} U arc), from the arc's dense polygon (inner
    approximation, so a True is certain)."""
    arc = center + radius * np.column_stack([np.cos(start + np.linspace(0, span, 400)),
                                             np.sin(start + np.linspace(0, span, 400))])
    hull = ConvexHull(np.vstack([apex, arc]))
    return (points @ hull.equations[:, :2].T + hull.equations[:, 2] <= 1e-12).all(axis=1)


def brute(apex, center, radius, start, span, polygon):
    """Dense samples of K's boundary (two sides and the arc), refined by a 1-D search; 0 when
    they meet (a sample inside the polygon or a polygon vertex inside K)."""
    ends = [center + radius * np.array([np.cos(a), np.sin(a)]) for a in (start, start + span)]
    curves = [lambda s, e=e: apex + s * (e - apex) for e in ends]
    curves.append(lambda s: center + radius * np.array([np.cos(start + s * span), np.sin(start + s * span)]))
    grid = np.linspace(0.0, 1.0, 2001)
    best = np.inf
    for curve in curves:
        points = np.array([curve(s) for s in grid])
        distances = _point_polygon(points, polygon)
        if distances.min() == 0.0:
            return 0.0
        k = int(np.argmin(distances))
        found = minimize_scalar(lambda s, curve=curve: _point_polygon(curve(s)[None], polygon)[0], method="bounded",
                                bounds=(grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]),
                                options={"xatol": 1e-12})
        best = min(best, distances.min(), found.fun)
    if _in_hull_set(polygon, apex, center, radius, start, span).any():
        return 0.0
    return best


def test_arc_hull_distance_matches_brute_force():
    """300 random cones (apex on the circle: the bounded cone) and ice-cream hulls (apex outside,
    the arc between the tangent points) against random polygons, many overlapping: within 1e-6
    of the brute force, never above it."""
    rng = np.random.default_rng(0)
    worst, overlaps = 0.0, 0
    for trial in range(300):
        center, radius = rng.uniform(-1, 1, 2), rng.uniform(0.2, 2.0)
        if trial % 2:
            start, span = rng.uniform(-np.pi, np.pi), rng.uniform(0.1, 1.8 * np.pi)
            gap = rng.uniform(0.05, 2 * np.pi - span - 0.05) if span < 2 * np.pi - 0.1 else 0.05
            a = start + span + gap
            apex = center + radius * np.array([np.cos(a), np.sin(a)])
        else:
            d = radius * rng.uniform(1.05, 4.0)
            ax = rng.uniform(-np.pi, np.pi)
            apex = center + d * np.array([np.cos(ax), np.sin(ax)])
            gamma = np.arccos(radius / d)
            start, span = ax + gamma, 2 * np.pi - 2 * gamma
        points = rng.normal(size=(rng.integers(3, 8), 2)) * rng.uniform(0.1, 1.0) + rng.uniform(-3, 3, 2)
        polygon = parse_obstacle(points[ConvexHull(points).vertices], 0, 2)
        exact = arc_hull_distance(apex, center, radius, start, span, EdgeTable.build([polygon]), [0])
        expected = brute(apex, center, radius, start, span, polygon.vertices)
        assert exact <= expected + 1e-9, (trial, exact, expected)
        worst = max(worst, expected - exact)
        overlaps += expected == 0.0
    assert worst <= 1e-6 and 20 < overlaps < 280, (worst, overlaps)


def random_polygons(rng, count, spread):
    polygons = []
    for index in range(count):
        points = (rng.normal(size=(rng.integers(3, 8), 2)) * rng.uniform(0.1, 1.0)
                  + rng.uniform(-spread, spread, 2))
        polygons.append(parse_obstacle(points[ConvexHull(points).vertices], index, 2))
    return polygons


def random_motion_range(rng, trial, spread):
    """1-5 points; every seventh all at one point, every eleventh on one line (degenerate hulls)."""
    points = (rng.normal(size=(int(rng.integers(1, 6)), 2)) * rng.uniform(0.01, 1.5)
              + rng.uniform(-spread, spread, 2))
    if trial % 7 == 0:
        points[:] = points[0]
    elif trial % 11 == 0:
        points = points[0] + np.outer(rng.uniform(-1, 1, points.shape[0]), rng.normal(size=2))
    return points


def test_polygon_distances_match_the_qp():
    """400 sets (points, segments, polygons; many overlapping) against 12 random polygons:
    within 1e-7 of Clarabel's certified distance; 0 exactly where the QP finds them touching."""
    rng = np.random.default_rng(3)
    polygons = random_polygons(rng, 12, 3.0)
    table = EdgeTable.build(polygons)
    solver = narrow_qp.default_solver()
    options = narrow_qp.solver_options(solver)
    worst, overlaps = 0.0, 0
    for trial in range(400):
        points = random_motion_range(rng, trial, 3.0)
        exact = polygon_distances(points, table, range(12))
        for i, polygon in enumerate(polygons):
            expected = narrow_qp.polytope_distance(points, polygon, {}, solver, options)
            assert exact[i] == pytest.approx(expected, abs=1e-7), (trial, i)
            if expected > 1e-6:
                worst = max(worst, abs(exact[i] - expected))
            else:
                overlaps += 1
                assert exact[i] <= 1e-6
    assert 100 < overlaps < 4000, overlaps
    print(f"\npolygon distances: worst {worst:.1e} against the QP, {overlaps} overlaps")


def test_polygon_distance_is_the_capped_minimum_in_any_order():
    """polygon_distance(best) = min(best, min of the per-polygon distances), bit for bit,
    whatever the order of the ids and the bound (the bound only skips work)."""
    rng = np.random.default_rng(4)
    polygons = random_polygons(rng, 30, 4.0)
    table = EdgeTable.build(polygons)
    for trial in range(300):
        points = random_motion_range(rng, trial, 4.0)
        ids = rng.permutation(30)[:int(rng.integers(1, 31))]
        each = polygon_distances(points, table, ids)
        best = float(rng.choice([math.inf, rng.uniform(0.0, 2.0)]))
        assert polygon_distance(points, table, ids, best) == min(best, float(each.min()))
        assert polygon_distance(points, table, ids[::-1], best) == min(best, float(each.min()))


def test_point_distances_are_signed_and_exact():
    """Outside: the distance to the nearest edge (closed form per edge); inside: minus the depth."""
    rng = np.random.default_rng(5)
    polygons = random_polygons(rng, 8, 2.0)
    table = EdgeTable.build(polygons)
    for _ in range(300):
        point = rng.uniform(-3.0, 3.0, 2)
        got = point_distances(point, table, range(8))
        for i, polygon in enumerate(polygons):
            depth = float(np.max(polygon.normals @ point - polygon.offsets))
            expected = _point_polygon(point[None], polygon.vertices)[0] if depth > 0 else depth
            assert got[i] == pytest.approx(expected, abs=1e-12)
