"""Stable sorting inside compiled kernels: an argsort, a sort and a median that compile fast.

Why by hand: numba compiles its own ``np.argsort(kind="mergesort")``, ``np.sort`` and
``np.median`` for 1.4-1.7 s each per key type and call site (measured here: a first run on
a new machine spent about 10 of its 47 s of compiling in them), and every user's first run,
and every CI run, pays that. The merge sort below compiles in a fraction of a second and
gives the same answers: a *stable* argsort's permutation is unique (equal keys keep their
order), so ``stable_argsort`` returns exactly ``np.argsort(keys, kind="mergesort")``;
``sorted_values`` equals ``np.sort`` for keys without NaN (keys that compare equal, like
0.0 and -0.0, may come out in either order there, and here keep their input order); and
``median`` is numpy's (the middle value, or the mean of the two middle ones).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Runs shorter than this are sorted by insertion before merging (fewer passes for the
#: short arrays these kernels sort: tens to thousands of keys).
_RUN = 16


@njit(cache=True)
def stable_argsort(keys):
    """Indices (n,) int64 that sort ``keys`` (n,) ascending, equal keys in their input order."""
    n = keys.shape[0]
    order = np.arange(n)
    for lo in range(0, n, _RUN):  # insertion sort of each run: stable (strict comparison)
        hi = min(lo + _RUN, n)
        for i in range(lo + 1, hi):
            item = order[i]
            j = i - 1
            while j >= lo and keys[order[j]] > keys[item]:
                order[j + 1] = order[j]
                j -= 1
            order[j + 1] = item
    spare = np.empty(n, np.int64)
    width = _RUN
    while width < n:  # bottom-up merges; the left run wins ties (stable)
        for lo in range(0, n, 2 * width):
            mid, hi = min(lo + width, n), min(lo + 2 * width, n)
            i, j = lo, mid
            for k in range(lo, hi):
                if i < mid and (j >= hi or keys[order[j]] >= keys[order[i]]):
                    spare[k] = order[i]
                    i += 1
                else:
                    spare[k] = order[j]
                    j += 1
        order, spare = spare, order
        width *= 2
    return order


@njit(cache=True)
def sorted_values(values):
    """``values`` (n,) ascending, a new array."""
    return values[stable_argsort(values)]


@njit(cache=True)
def median(values):
    """numpy's median of ``values`` (n,), n >= 1."""
    ordered = sorted_values(values)
    n = ordered.shape[0]
    if n % 2 == 1:
        return ordered[n // 2]
    return (ordered[n // 2 - 1] + ordered[n // 2]) / 2.0
