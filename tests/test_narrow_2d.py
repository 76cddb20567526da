"""The 2-D arc-hull distance (duality over finitely many directions) against a brute force."""

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial import ConvexHull

from drake_gov.geometry.narrow_2d import EdgeTable, arc_hull_distances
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
        found = minimize_scalar(lambda s: _point_polygon(curve(s)[None], polygon)[0], method="bounded",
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
        group = EdgeTable.build([polygon]).group((0,))
        exact = float(arc_hull_distances(apex, center, radius, start, span, group)[0])
        expected = brute(apex, center, radius, start, span, polygon.vertices)
        assert exact <= expected + 1e-9, (trial, exact, expected)
        worst = max(worst, expected - exact)
        overlaps += expected == 0.0
    assert worst <= 1e-6 and 20 < overlaps < 280, (worst, overlaps)
