"""Large worlds: SceneGraph tiles give the same answers as one SceneGraph, and building grows linearly."""

import gc
import time

import numpy as np
import pytest
from pydrake.geometry.optimization import VPolytope

from drake_gov import VandermondeSimplex, World
from drake_gov.geometry import scene
from drake_gov.scenarios.random import random_boxes, random_polygons


def test_tile_partition_covers_every_obstacle_once_in_compact_groups():
    rng = np.random.default_rng(0)
    centres = rng.uniform(0, 100, (1000, 2))
    groups = scene.tile_partition(centres, 64)
    assert sorted(np.concatenate(groups).tolist()) == list(range(1000))
    assert all(1 <= g.size <= 64 for g in groups)
    # k-d halves: each group spans far less than the whole square
    assert max(np.ptp(centres[g], axis=0).max() for g in groups) < 50.0


def test_many_tiles_give_the_answers_of_one(monkeypatch):
    """The same worlds with one SceneGraph and with tiles of 7 obstacles (2-D and 3-D):
    point clearances, simplex clearances and ball clearances agree to 1e-12."""
    rng = np.random.default_rng(1)
    for dim, make, side in ((2, random_polygons, 14.0), (3, random_boxes, 8.0)):
        obstacles = make(60, rng, side)
        one = World(obstacles, 0.2, broad_phase="scenegraph")
        monkeypatch.setattr(scene, "TILE_SIZE", 7)
        tiled = World(obstacles, 0.2, broad_phase="scenegraph")
        monkeypatch.undo()
        assert len(one.broad_phase.tiles) == 1 and len(tiled.broad_phase.tiles) >= 9
        simplex = VandermondeSimplex([-1.0, -2.0], dim)
        for _ in range(150):
            p = rng.uniform(-1.0, side + 1.0, dim)
            assert tiled.clearance(p) == one.clearance(p) or abs(tiled.clearance(p) - one.clearance(p)) < 1e-12
            vertices = simplex.vertices(np.r_[p, rng.uniform(-1, 1, dim)], p + rng.uniform(-0.5, 0.5, dim))
            m = VPolytope(vertices.T)
            assert abs(tiled.set_clearance(m) - one.set_clearance(m)) < 1e-12
            radius = rng.uniform(0.0, 2.0)
            assert abs(tiled.ball_clearance(p, radius) - one.ball_clearance(p, radius)) < 1e-12


def test_a_sliver_in_a_tiled_world_is_still_measured_exactly(monkeypatch):
    """A flat tetrahedron (Drake's mesh distance refuses it) among boxes in small tiles:
    only it is boxed, and its distance is still exact."""
    rng = np.random.default_rng(2)
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, 0.001]], float)
    monkeypatch.setattr(scene, "TILE_SIZE", 5)
    boxes = random_boxes(20, rng, 6.0)
    world = World([flat] + boxes, 0.2)
    assert world.culled_only_count == 1
    monkeypatch.undo()
    alone, others = World([flat], 0.2), World(boxes, 0.2)
    for p in rng.uniform(-1, 6, (60, 3)):
        assert abs(world.clearance(p) - min(alone.clearance(p), others.clearance(p))) < 1e-12


def _build_time(obstacles):
    gc.collect()
    gc.disable()  # a collection of the suite's garbage mid-build is not the build's cost
    try:
        start = time.perf_counter()
        World(obstacles, 0.2)
        return time.perf_counter() - start
    finally:
        gc.enable()


@pytest.mark.timing
def test_building_grows_linearly_with_the_obstacles():
    """4,000 boxes build in at most about 2.5x the time of 2,000 (one SceneGraph was
    quadratic: 6x). Best of three builds each, interleaved, against scheduling noise."""
    rng = np.random.default_rng(3)
    small_world = random_boxes(2000, rng, 3.0 * 2000 ** (1 / 3))
    large_world = random_boxes(4000, rng, 3.0 * 4000 ** (1 / 3))
    small, large = np.inf, np.inf
    for _ in range(3):
        small = min(small, _build_time(small_world))
        large = min(large, _build_time(large_world))
    assert large <= 2.5 * small, (small, large)


def test_reused_set_query_lists_give_the_fresh_answers():
    """Slowly moving simplexes in the corridor (many wall pieces per query), SceneGraph's broad
    phase: answers from the reused candidate list equal a fresh SceneGraph query's, bit for bit,
    and reuse happens."""
    from drake_gov import scenarios

    corridor = scenarios.corridor().world
    reusing, fresh = (World(corridor.obstacles, corridor.robot_radius, broad_phase="scenegraph")
                      for _ in range(2))
    simplex = VandermondeSimplex([-1.0, -2.0, -3.0], 2)
    rng = np.random.default_rng(5)
    state = np.r_[5.0, 0.3, 0.6, 0.4, 0.0, 0.0]
    for step in range(300):
        angle = 0.1 + 0.01 * step
        y = 5.0 * np.array([np.cos(angle), np.sin(angle)])
        state[:2] = y + rng.uniform(-0.05, 0.05, 2)
        state[2:] = np.clip(state[2:] + rng.uniform(-0.05, 0.05, 4), -1.0, 1.0)
        vertices = simplex.vertices(state, y)
        fresh.caches.clear()
        assert reusing.polytope_clearance(vertices) == fresh.polytope_clearance(vertices)
    assert reusing.broad_phase.reuse_count > 100 and fresh.broad_phase.reuse_count == 0


def _square(x, y, size=1.0):
    return np.array([[x, y], [x + size, y], [x + size, y + size], [x, y + size]], float)


def test_pieces_whose_union_is_convex_are_merged_exactly():
    """A wall of twenty collinear pieces is one obstacle to the queries and answers exactly as
    the whole wall does; a 3 x 3 grid of cells becomes one square; two triangles one square."""
    rng = np.random.default_rng(6)
    pieces = [np.array([[x, 0.0], [x + 0.5, 0.0], [x + 0.5, 0.1], [x, 0.1]]) for x in np.arange(20) * 0.5]
    wall = [np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.1], [0.0, 0.1]])]
    merged, whole = World(pieces, 0.2), World(wall, 0.2)
    assert merged.merged_count == 19 and len(merged.obstacles) == 20 and len(merged.convex_obstacles) == 1
    simplex = VandermondeSimplex([-1.0, -2.0], 2)
    for _ in range(100):
        p = rng.uniform(-1.0, 11.0, 2) + [0.0, rng.choice([-1.0, 1.0])]
        assert abs(merged.clearance(p) - whole.clearance(p)) < 1e-12
        vertices = simplex.vertices(np.r_[p, rng.uniform(-1, 1, 2)], p + rng.uniform(-0.3, 0.3, 2))
        assert abs(merged.polytope_clearance(vertices) - whole.polytope_clearance(vertices)) < 1e-12
    grid = World([_square(i, j) for i in range(3) for j in range(3)], 0.2)
    assert len(grid.convex_obstacles) == 1 and grid.convex_obstacles[0].vertices.shape[0] == 4
    triangles = World([np.array([[0, 0], [1, 0], [1, 1]], float), np.array([[0, 0], [1, 1], [0, 1]], float)], 0.2)
    assert triangles.merged_count == 1


def test_cells_merged_in_closed_form_cover_the_same_cells_and_no_pair_is_left():
    """Random grids of unit cells (as a map gives them, one obstacle per cell): the closed-form
    box merge keeps every occupied cell's centre inside and every free one outside, and no two
    boxes it leaves have a convex union (checked pairwise with the hull test)."""
    from drake_gov.geometry.merge import convex_union

    rng = np.random.default_rng(12)
    for _ in range(5):
        occupied = rng.uniform(size=(9, 9)) < 0.5
        cells = [_square(c, r) for r, c in zip(*np.nonzero(occupied), strict=True)]
        merged = World(cells, 0.2).convex_obstacles
        assert len(merged) < len(cells)
        centres = np.array([[c + 0.5, r + 0.5] for r in range(9) for c in range(9)])
        inside = np.zeros(len(centres), bool)
        for o in merged:
            inside |= np.all(centres @ o.normals.T <= o.offsets, axis=1)
        assert np.array_equal(inside, occupied.ravel())
        assert sum(len(o.vertices) == 4 for o in merged) == len(merged)
        for i in range(len(merged)):
            for j in range(i + 1, len(merged)):
                assert convex_union(merged[i], merged[j]) is None


def test_pieces_whose_union_is_not_convex_stay_apart():
    """An L of three cells keeps two pieces; cells touching at a corner, overlapping cells and
    a gap of 1e-6 m stay apart; clearances match the pieces' own minimum."""
    ell = World([_square(0, 0), _square(1, 0), _square(0, 1)], 0.2)
    assert len(ell.convex_obstacles) == 2
    assert World([_square(0, 0), _square(1, 1)], 0.2).merged_count == 0
    assert World([_square(0, 0), _square(0.5, 0)], 0.2).merged_count == 0
    assert World([_square(0, 0), _square(1.000001, 0)], 0.2).merged_count == 0
    rng = np.random.default_rng(7)
    alone = [World([_square(0, 0)], 0.2), World([_square(1, 0)], 0.2), World([_square(0, 1)], 0.2)]
    for p in rng.uniform(-1, 3, (200, 2)):
        pieces = min(w.clearance(p) for w in alone)
        if pieces > -ell.robot_radius:  # outside every piece: the same distance
            assert abs(ell.clearance(p) - pieces) < 1e-12
        else:  # inside: negative either way (the depth in the merged piece can be larger)
            assert ell.clearance(p) <= pieces + 1e-12


def test_the_grid_finds_what_scenegraph_finds():
    """2-D worlds (random polygons with a long wall and slivers, the corridor, two tiny obstacles
    far apart, no workspace): the grid's candidate lists hold the same obstacles with the same
    distances (to 1e-12) as SceneGraph's, for points and sets inside, beside and far outside the
    obstacles, and every clearance agrees."""
    from drake_gov import scenarios
    from drake_gov.geometry.grid_2d import GridBroadPhase

    rng = np.random.default_rng(11)
    wall = np.array([[-1.0, -2.0], [15.0, -2.0], [15.0, -1.9], [-1.0, -1.9]])
    sliver = np.array([[2.0, 15.0], [9.0, 15.0], [9.0, 15.03]])
    tiny = [np.array([[0.0, 0.0], [0.01, 0.0], [0.0, 0.01]]),
            np.array([[500.0, 300.0], [500.02, 300.0], [500.0, 300.01]])]
    worlds = [random_polygons(80, rng, 14.0) + [wall, sliver], scenarios.corridor().world.obstacles, tiny]
    simplex = VandermondeSimplex([-1.0, -2.0], 2)
    for obstacles in worlds:
        grid, drake = World(obstacles, 0.2), World(obstacles, 0.2, broad_phase="scenegraph")
        assert isinstance(grid.broad_phase, GridBroadPhase)
        points = np.vstack(obstacles)
        low, high = points.min(axis=0), points.max(axis=0)
        span = high - low
        for trial in range(200):
            far = trial % 10 == 0  # far outside the grid
            p = low + rng.uniform(-20, 20, 2) * span if far else rng.uniform(low - 0.5 * span, high + 0.5 * span)
            reach = float(rng.choice([0.0, rng.uniform(0.0, 2.0)]))
            upper = float(rng.choice([np.inf, rng.uniform(0.0, 3.0)]))
            mine = {i: d for d, i, _ in grid.broad_phase.candidates(p, reach, upper)}
            theirs = {i: d for d, i, _ in drake.broad_phase.candidates(p, reach, upper)}
            # The same obstacles, except one tied with the cut-off to rounding (two corridor
            # pieces whose shared corner is the nearest point: 1e-15 apart, on either side).
            need = min(upper, max(min(mine.values(), default=np.inf), 0.0)) + reach
            for i in set(mine) ^ set(theirs):
                assert abs({**mine, **theirs}[i] - need) < 1e-12, (trial, p, i)
            for i in set(mine) & set(theirs):
                assert abs(mine[i] - theirs[i]) < 1e-12
            assert abs(grid.clearance(p) - drake.clearance(p)) < 1e-12
            vertices = simplex.vertices(np.r_[p, rng.uniform(-1, 1, 2)], p + rng.uniform(-0.5, 0.5, 2))
            assert abs(grid.polytope_clearance(vertices) - drake.polytope_clearance(vertices)) < 1e-12
