"""The visibility graph's loops over every polytope and every node pair, compiled (numba).

``free_points``: which candidate nodes lie in no polytope's interior; ``valid_pairs``: which
node pairs' segments enter no polytope's interior (the ends' own polytopes excepted, as they
were tested exactly before); ``leaves_own``: which node pairs' lines are tangent to the first
node's own polytope. They are the tests of ``visibility.VisibilityGraph`` and
``visibility.blocked`` (Cyrus-Beck clipping against each polytope shrunk by the grazing
tolerance; ``blocked`` stays for polylines and the tests) as loops: one pass over the pairs,
each stopping at the first polytope that blocks it, instead of a numpy pass per polytope
(about 20 us of numpy calls each, which made a replan among 120 seen wall pieces cost tens
of milliseconds) or (n, k, n) blocks of products (most of a 3-D plan).

The polytopes come stacked: facet rows A (m, d), b (m,), polytope i owning rows
first[i]:first[i] + count[i]; their bounding boxes low, high (P, d).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def stack(polytopes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A (m, d), b (m,), first (P,), count (P,)) of a list of (A, b, corners)."""
    count = np.array([len(b) for _, b, _ in polytopes], dtype=np.int64)
    A = np.ascontiguousarray(np.vstack([A for A, _, _ in polytopes]), dtype=float)
    b = np.ascontiguousarray(np.concatenate([b for _, b, _ in polytopes]), dtype=float)
    return A, b, np.cumsum(count) - count, count


@njit(cache=True)
def free_points(points, keep, low, high, A, b, first, count, graze):
    """keep (p,) narrowed to the points in no polytope's interior (each shrunk by ``graze``):
    only a point strictly inside a polytope's bounding box is tested against its facets."""
    out = keep.copy()
    d = points.shape[1]
    for j in range(points.shape[0]):
        if not out[j]:
            continue
        for i in range(first.shape[0]):
            inside_box = True
            for t in range(d):
                if not (low[i, t] < points[j, t] < high[i, t]):
                    inside_box = False
                    break
            if not inside_box:
                continue
            worst = -np.inf
            for k in range(first[i], first[i] + count[i]):
                value = 0.0
                for t in range(d):
                    value += points[j, t] * A[k, t]
                worst = max(worst, value - (b[k] - graze))
            if worst < 0.0:
                out[j] = False
                break
    return out


@njit(cache=True)
def _enters(nodes, a, c, A, b, start, stop, graze):
    """True when the segment nodes[a] -> nodes[c] enters {x : A x <= b - graze} (rows start:stop)."""
    low, high = -np.inf, np.inf
    d = nodes.shape[1]
    for k in range(start, stop):
        rate = 0.0
        offset = 0.0
        for t in range(d):
            rate += (nodes[c, t] - nodes[a, t]) * A[k, t]
            offset += nodes[a, t] * A[k, t]
        slack = (b[k] - graze) - offset
        if rate < 0.0:
            low = max(low, slack / rate)
        elif rate > 0.0:
            high = min(high, slack / rate)
        elif slack < 0.0:  # parallel to the facet and outside it
            return False
    return max(low, 0.0) < min(high, 1.0)


@njit(cache=True)
def valid_pairs(nodes, first_nodes, second_nodes, owner, sides, A, b, first, count, graze):
    """(q,) True for each pair (first_nodes[j], second_nodes[j]) whose segment enters no
    polytope but its ends' own; ``sides[i, n]``: the bits of the bounding-box sides of
    polytope i that node n lies beyond (a segment whose ends share one cannot meet the box)."""
    out = np.ones(first_nodes.shape[0], dtype=np.bool_)
    for j in range(first_nodes.shape[0]):
        a, c = first_nodes[j], second_nodes[j]
        for i in range(first.shape[0]):
            if (sides[i, a] & sides[i, c]) != 0 or owner[a] == i or owner[c] == i:
                continue
            if _enters(nodes, a, c, A, b, first[i], first[i] + count[i], graze):
                out[j] = False
                break
    return out


@njit(cache=True)
def leaves_own(active, offsets, nodes, graze):
    """(n, n) True where the line from node i through node j is tangent to i's own polytope:
    max_k a_k . (q - p) >= -tol and min_k a_k . (q - p) <= tol over the facets a_k (n, k, d)
    active at p, offsets[i, k] = a_k . p, tol = graze |q - p| (VisibilityGraph._leaves_own,
    whose (rows, k, n) blocks of numpy products were most of a 3-D plan)."""
    n, width, d = active.shape
    squares = np.empty(n)
    for i in range(n):
        total = 0.0
        for t in range(d):
            total += nodes[i, t] * nodes[i, t]
        squares[i] = total
    result = np.empty((n, n), dtype=np.bool_)
    for i in range(n):
        for j in range(n):
            product = 0.0
            for t in range(d):
                product += nodes[i, t] * nodes[j, t]
            tol = graze * np.sqrt(max(squares[i] + squares[j] - 2.0 * product, 0.0))
            high, low = -np.inf, np.inf
            for k in range(width):
                value = 0.0
                for t in range(d):
                    value += active[i, k, t] * nodes[j, t]
                value -= offsets[i, k]
                high = max(high, value)
                low = min(low, value)
            result[i, j] = high >= -tol and low <= tol
    return result
