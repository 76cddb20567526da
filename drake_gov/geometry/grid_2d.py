"""The 2-D broad phase: a uniform grid over the obstacles' bounding boxes, searched ring by ring, compiled.

``GridBroadPhase.candidates`` answers what ``scene.BroadPhase.candidates``
answers (every obstacle that can be nearer than ``upper`` to a set inside
B(point, reach), with its exact signed distance from the point), but without
SceneGraph: the cells around the point are visited in square rings of growing
Chebyshev radius, each obstacle once, its bounding box first and then its
exact point distance (``narrow_2d.point_distance_kernel``), until a ring lies
farther than every distance still needed.

Why our own index in 2-D: with the narrow phase compiled, SceneGraph's query
and the conversion of its results into Python were most of a 2-D safety level
(the corridor: about 40 of 55 us for twenty wall pieces; 25 us per query in a
tile of 256 random polygons), and registering 10,000 polygons took seconds.
scipy's cKDTree indexes points, not boxes of very different sizes, and costs
about 5 us per query from Python. The grid answers a query in a few
microseconds and builds in milliseconds. 3-D worlds keep SceneGraph (its
distance gradients feed the half-space cull of the 3-D narrow phase), and
``World(..., broad_phase="scenegraph")`` keeps it in 2-D too (the tests check
that both give the same candidates).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from drake_gov.geometry.narrow_2d import EdgeTable, _polygon_distance, point_distance_kernel
from drake_gov.geometry.sort_kernels import median, stable_argsort

#: Cells per obstacle, about, at most: the cell is at least the median obstacle's
#: size, and at least large enough that the grid's area holds no more than this
#: many cells per obstacle (a few small obstacles far apart would otherwise need
#: a huge grid).
CELLS_PER_OBSTACLE = 4
#: Relative slack in the two culling tests (box distance, ring distance): a
#: rounding error there must not drop an obstacle at exactly the limit.
ROUNDING = 1e-9


class GridBroadPhase:
    """Candidate obstacles for 2-D point and set queries (see the module docstring).

    Args:
        table: the world's polygons (``narrow_2d.EdgeTable``).
    """

    culled_only = frozenset()  # every polygon is measured exactly (no SceneGraph slivers)

    def __init__(self, table: EdgeTable):
        self._table = table
        # Compiled with the cells' filling: a sensed run rebuilds its boundary's grid every scan.
        lows, highs, origin, size, nx, ny, self._cell_start, self._items = _grid(
            table.start, table.first, table.count, CELLS_PER_OBSTACLE)
        count = lows.shape[0]
        self.cell_size = size
        self.shape = (int(nx), int(ny))
        self._origin = origin
        self._lows, self._highs = lows, highs
        self._stamp = np.zeros(count, dtype=np.int64)
        self._found_ids = np.empty(count, dtype=np.int64)
        self._found_distances = np.empty(count)
        self._query = np.zeros(1, dtype=np.int64)  # the stamp of the last query
        # Every kernel's arguments after the query's own, once (a query pays only for its own).
        self._arrays = (self._origin, self.cell_size, self.shape[0], self.shape[1], self._cell_start, self._items,
                        self._lows, self._highs, *self._table.arrays(), self._stamp, self._query,
                        self._found_ids, self._found_distances)

    def candidates(self, point: np.ndarray, reach: float, upper: float) -> list[tuple]:
        """(distance from point, index, None), sorted, for every obstacle with distance - reach
        <= min(upper, nearest distance): any other is farther from a set inside B(point, reach)
        than the nearest one is from ``point``. Empty when none is within upper + reach."""
        k = self._search(point, reach, upper)
        ids, distances = self._found_ids[:k], self._found_distances[:k]
        order = np.lexsort((ids, distances))
        return [(d, i, None) for d, i in zip(distances[order].tolist(), ids[order].tolist(), strict=False)]

    def nearest(self, point: np.ndarray, upper: float) -> float:
        """The smallest signed distance from point to an obstacle, if it is <= upper, else inf."""
        k = self._search(point, 0.0, upper)
        return float(self._found_distances[:k].min()) if k else math.inf

    def polygon_distance(self, vertices: np.ndarray, best: float) -> float:
        """min(best, dist(conv(vertices), the obstacles)) [m], exact, in one compiled call: the
        candidates about the vertices' mean (``candidates`` with the set's reach) and the narrow
        phase over them nearest first, as World.polytope_clearance does with the two steps."""
        return _polygon_clearance(np.ascontiguousarray(vertices, dtype=float), float(best), self._origin,
                                  self.cell_size, self.shape[0], self.shape[1], self._cell_start, self._items,
                                  self._lows, self._highs, *self._table.arrays(), self._stamp, self._query,
                                  self._found_ids, self._found_distances)

    def world_point_clearance(self, point: np.ndarray, robot_radius: float, walls: np.ndarray) -> float:
        """World.point_clearance in one compiled call: min(the gap to the walls [lo_x, lo_y, hi_x,
        hi_y] (inf for none), the nearest obstacle within it) - robot_radius."""
        return _world_point_clearance(float(point[0]), float(point[1]), robot_radius, walls, *self._arrays)

    def world_point_clearances(self, points: np.ndarray, robot_radius: float, walls: np.ndarray) -> np.ndarray:
        """world_point_clearance of each of the points (N, 2), in one compiled call."""
        return _world_point_clearances(points, robot_radius, walls, *self._arrays)

    def world_ball_clearance(self, center: np.ndarray, radius: float, robot_radius: float,
                             walls: np.ndarray) -> float:
        """World.ball_clearance in one compiled call (the walls' gap to the ball's box, the
        nearest obstacle within it plus the radius), minus robot_radius."""
        return _world_ball_clearance(float(center[0]), float(center[1]), radius, robot_radius, walls,
                                     *self._arrays)

    def world_polygon_clearance(self, vertices: np.ndarray, upper: float, robot_radius: float,
                                walls: np.ndarray) -> float:
        """World.polytope_clearance in one compiled call: the walls' gap to the vertices' box,
        then polygon_distance below min(it, upper + robot_radius), minus robot_radius."""
        return _world_polygon_clearance(vertices, upper, robot_radius, walls, *self._arrays)

    def _search(self, point: np.ndarray, reach: float, upper: float) -> int:
        """Runs the compiled search; its k results are in _found_ids[:k], _found_distances[:k]."""
        return _candidates(float(point[0]), float(point[1]), float(reach), float(upper), self._origin,
                           self.cell_size, self.shape[0], self.shape[1], self._cell_start, self._items,
                           self._lows, self._highs, *self._table.arrays(), self._stamp, self._query,
                           self._found_ids, self._found_distances)


@njit(cache=True)
def _cell_range(low, high, origin, size, cells):
    first = int(math.floor((low - origin) / size))
    last = int(math.floor((high - origin) / size))
    return max(0, min(first, cells - 1)), max(0, min(last, cells - 1))


@njit(cache=True)
def _grid(starts, first, count, cells_per_obstacle):
    """(lows, highs (c, 2), origin (2,), cell size, nx, ny, cell_start, items) of the polygons'
    bounding boxes: the cell is at least the median box's larger side, and large enough that
    the grid holds about cells_per_obstacle cells per polygon at most; one cell more than the
    span needs on each axis (the top edge floors into the last cell, not past it)."""
    c = first.shape[0]
    lows = np.empty((c, 2))
    highs = np.empty((c, 2))
    for n in range(c):
        for t in range(2):
            low = high = starts[first[n], t]
            for row in range(first[n] + 1, first[n] + count[n]):
                low = min(low, starts[row, t])
                high = max(high, starts[row, t])
            lows[n, t], highs[n, t] = low, high
    origin = np.array([lows[:, 0].min(), lows[:, 1].min()])
    span = np.array([max(highs[:, 0].max() - origin[0], 1e-9), max(highs[:, 1].max() - origin[1], 1e-9)])
    sides = np.empty(c)
    for n in range(c):
        sides[n] = max(highs[n, 0] - lows[n, 0], highs[n, 1] - lows[n, 1])
    size = max(median(sides), math.sqrt(span[0] * span[1] / (cells_per_obstacle * c)), 1e-9)
    nx, ny = int(math.floor(span[0] / size)) + 1, int(math.floor(span[1] / size)) + 1
    cell_start, items = _build(lows, highs, origin, size, nx, ny)
    return lows, highs, origin, size, nx, ny, cell_start, items


@njit(cache=True)
def _build(lows, highs, origin, size, nx, ny):
    """(cell_start (nx ny + 1,), items): cell c = j nx + i holds items[cell_start[c]:cell_start[c + 1]]."""
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    for n in range(lows.shape[0]):
        i0, i1 = _cell_range(lows[n, 0], highs[n, 0], origin[0], size, nx)
        j0, j1 = _cell_range(lows[n, 1], highs[n, 1], origin[1], size, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                count[j * nx + i + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    items = np.empty(start[-1], dtype=np.int64)
    for n in range(lows.shape[0]):
        i0, i1 = _cell_range(lows[n, 0], highs[n, 0], origin[0], size, nx)
        j0, j1 = _cell_range(lows[n, 1], highs[n, 1], origin[1], size, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                items[fill[j * nx + i]] = n
                fill[j * nx + i] += 1
    return start, items


@njit(cache=True)
def _visit_cell(c, px, py, cell_start, items, lows, highs, start, vector, inverse_length2, normal, offset,
                first, count, stamp, query, found_ids, found_distances, k, state):
    """Measures the cell's obstacles not yet seen; state = [limit, nearest, reach, upper]."""
    for slot in range(cell_start[c], cell_start[c + 1]):
        n = items[slot]
        if stamp[n] == query:
            continue
        stamp[n] = query
        gx = max(lows[n, 0] - px, 0.0, px - highs[n, 0])
        gy = max(lows[n, 1] - py, 0.0, py - highs[n, 1])
        if gx * gx + gy * gy > state[0] * state[0] * (1.0 + ROUNDING):
            continue  # the box is beyond every distance still needed (it only shrinks)
        lo = first[n]
        d = point_distance_kernel(px, py, start, vector, inverse_length2, normal, offset, lo, lo + count[n])
        if d <= state[0]:
            found_ids[k] = n
            found_distances[k] = d
            k += 1
            if d < state[1]:
                state[1] = d
                state[0] = min(state[3], max(d, 0.0)) + state[2]
    return k


@njit(cache=True)
def _candidates(px, py, reach, upper, origin, size, nx, ny, cell_start, items, lows, highs, start, vector,
                inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                found_distances):
    query_counter[0] += 1
    query = query_counter[0]
    # limit: the distance still needed, min(upper, nearest) + reach (upper + reach until one is found).
    state = np.array([upper + reach, np.inf, reach, upper])
    cx = int(math.floor((px - origin[0]) / size))
    cy = int(math.floor((py - origin[1]) / size))
    # The first ring that touches the grid, and the last.
    r = max(0, cx - (nx - 1), -cx, cy - (ny - 1), -cy)
    last = max(cx, nx - 1 - cx, cy, ny - 1 - cy)
    k = 0
    while r <= last:
        # Every cell of ring r lies at least (r - 1) cells away from the point's cell.
        if (r - 1 - ROUNDING) * size > state[0]:
            break
        for j in (cy - r, cy + r):
            if 0 <= j < ny:
                for i in range(max(cx - r, 0), min(cx + r, nx - 1) + 1):
                    k = _visit_cell(j * nx + i, px, py, cell_start, items, lows, highs, start, vector,
                                    inverse_length2, normal, offset, first, count, stamp, query, found_ids,
                                    found_distances, k, state)
                if r == 0:
                    break
        if r > 0:
            for i in (cx - r, cx + r):
                if 0 <= i < nx:
                    for j in range(max(cy - r + 1, 0), min(cy + r - 1, ny - 1) + 1):
                        k = _visit_cell(j * nx + i, px, py, cell_start, items, lows, highs, start, vector,
                                        inverse_length2, normal, offset, first, count, stamp, query,
                                        found_ids, found_distances, k, state)
        r += 1
    # Keep those within the final limit (earlier ones were kept under a larger one).
    kept = 0
    for m in range(k):
        if found_distances[m] <= state[0]:
            found_ids[kept] = found_ids[m]
            found_distances[kept] = found_distances[m]
            kept += 1
    return kept


@njit(cache=True)
def _polygon_clearance(vertices, best, origin, size, nx, ny, cell_start, items, lows, highs, start, vector,
                       inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                       found_distances):
    p = vertices.shape[0]
    # The vertex mean lies in the set and near its middle: the ball about it that holds the
    # set is small, so few obstacles are fetched.
    ax = ay = 0.0
    for i in range(p):
        ax += vertices[i, 0]
        ay += vertices[i, 1]
    ax *= 1.0 / p
    ay *= 1.0 / p
    reach2 = 0.0
    for i in range(p):
        reach2 = max(reach2, (vertices[i, 0] - ax) ** 2 + (vertices[i, 1] - ay) ** 2)
    reach = math.sqrt(reach2)
    k = _candidates(ax, ay, reach, best, origin, size, nx, ny, cell_start, items, lows, highs, start, vector,
                    inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                    found_distances)
    if k == 0:
        return best
    # Nearest first, ties by index (the order of GridBroadPhase.candidates).
    ids = found_ids[:k].copy()
    distances = found_distances[:k].copy()
    by_id = stable_argsort(ids)
    ids, distances = ids[by_id], distances[by_id]
    order = stable_argsort(distances)
    ids, distances = ids[order], distances[order]
    best = min(best, max(0.0, distances[0]))
    keep = 0
    for n in range(k):
        if distances[n] - reach < best:
            ids[keep] = ids[n]
            keep += 1
    if keep == 0 or best <= 0.0:
        return best
    return _polygon_distance(vertices, start, vector, inverse_length2, normal, offset, first, count, ids[:keep],
                             best)


@njit(cache=True)
def _world_point_clearance(px, py, robot_radius, walls, origin, size, nx, ny, cell_start, items, lows, highs,
                           start, vector, inverse_length2, normal, offset, first, count, stamp, query_counter,
                           found_ids, found_distances):
    # The same arithmetic as World.point_clearance's Python path (bit for bit).
    gap = min(px - walls[0], py - walls[1], walls[2] - px, walls[3] - py)
    k = _candidates(px, py, 0.0, max(gap, 0.0), origin, size, nx, ny, cell_start, items, lows, highs, start,
                    vector, inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                    found_distances)
    nearest = np.inf
    for m in range(k):
        nearest = min(nearest, found_distances[m])
    return min(gap, nearest) - robot_radius


@njit(cache=True)
def _world_polygon_clearance(vertices, upper, robot_radius, walls, origin, size, nx, ny, cell_start, items, lows,
                             highs, start, vector, inverse_length2, normal, offset, first, count, stamp,
                             query_counter, found_ids, found_distances):
    lx, ly = vertices[0, 0], vertices[0, 1]
    hx, hy = lx, ly
    for i in range(1, vertices.shape[0]):
        lx, hx = min(lx, vertices[i, 0]), max(hx, vertices[i, 0])
        ly, hy = min(ly, vertices[i, 1]), max(hy, vertices[i, 1])
    gap = min(lx - walls[0], ly - walls[1], walls[2] - hx, walls[3] - hy)
    best = max(0.0, min(gap, upper + robot_radius))
    return _polygon_clearance(vertices, best, origin, size, nx, ny, cell_start, items, lows, highs, start, vector,
                              inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                              found_distances) - robot_radius


@njit(cache=True)
def _world_ball_clearance(cx, cy, radius, robot_radius, walls, origin, size, nx, ny, cell_start, items, lows,
                          highs, start, vector, inverse_length2, normal, offset, first, count, stamp,
                          query_counter, found_ids, found_distances):
    # The same arithmetic as World.ball_clearance's Python path (bit for bit).
    gap = max(0.0, min((cx - radius) - walls[0], (cy - radius) - walls[1], walls[2] - (cx + radius),
                       walls[3] - (cy + radius)))
    k = _candidates(cx, cy, 0.0, gap + radius, origin, size, nx, ny, cell_start, items, lows, highs, start,
                    vector, inverse_length2, normal, offset, first, count, stamp, query_counter, found_ids,
                    found_distances)
    nearest = np.inf
    for m in range(k):
        nearest = min(nearest, found_distances[m])
    return min(gap, max(0.0, nearest - radius)) - robot_radius


@njit(cache=True)
def _world_point_clearances(points, robot_radius, walls, origin, size, nx, ny, cell_start, items, lows, highs,
                            start, vector, inverse_length2, normal, offset, first, count, stamp, query_counter,
                            found_ids, found_distances):
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        out[i] = _world_point_clearance(points[i, 0], points[i, 1], robot_radius, walls, origin, size, nx, ny,
                                        cell_start, items, lows, highs, start, vector, inverse_length2, normal,
                                        offset, first, count, stamp, query_counter, found_ids, found_distances)
    return out
