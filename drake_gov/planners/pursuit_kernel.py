"""The projected path goal's search, compiled (numba).

Why compiled: the planner needs P*(y) at every derivative evaluation; in numpy
the search over the path's segments cost about 16 us (a dozen calls on arrays
of a few dozen segments), the loop below well under one, and it stops at the
last segment the ball reaches. Imported on first use (numba loads in 0.2 s).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def last_hit(starts, vectors, lengths2, center, radius):
    """(j, t) of P(a_max) = starts[j] + t vectors[j], or (-1, 0.0) if the ball misses the path.

    |a + t (b - a) - c|^2 <= radius^2 is the quadratic inequality
    A t^2 + 2 B t + C <= 0 per segment; the last segment with a solution in
    [0, 1] holds the answer at its largest such t (a zero-length segment: t = 1
    when its point is inside the ball).

    Args:
        starts, vectors: (s, d) segment starts and vectors.
        lengths2: (s,) squared segment lengths A.
        center: (d,) ball centre.
        radius: ball radius >= 0.
    """
    for j in range(starts.shape[0] - 1, -1, -1):
        b = 0.0
        c = 0.0
        for k in range(starts.shape[1]):
            rel = starts[j, k] - center[k]
            b += vectors[j, k] * rel
            c += rel * rel
        c -= radius * radius
        a = lengths2[j]
        disc = b * b - a * c
        if disc < 0.0:
            continue
        root = math.sqrt(disc)
        if a > 0.0:
            high, low = (-b + root) / a, (-b - root) / a
        else:
            high, low = (1.0 if c <= 0.0 else -1.0), 0.0
        top = min(high, 1.0)
        if top >= max(low, 0.0) and top >= 0.0:
            return j, top
    return -1, 0.0


@njit(cache=True)
def pursuit_reference(starts, vectors, lengths2, y, radius, gain):
    """r(y) = -k_P (y - P*(y)) (d,) with P*(y) = last_hit's point, or an empty array when the
    ball B(y, radius) misses the path (the planner then falls back in Python). The same
    arithmetic as PathPursuit.path_goal and .reference, in one compiled call."""
    j, t = last_hit(starts, vectors, lengths2, y, radius)
    d = y.shape[0]
    if j < 0:
        return np.empty(0)
    out = np.empty(d)
    scale = -gain
    for k in range(d):
        out[k] = scale * (y[k] - (starts[j, k] + t * vectors[j, k]))
    return out
