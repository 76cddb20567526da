"""Pairwise safety levels between robots: the distance between two motion ranges.

Robots i and j (radii rho_i, rho_j) with motion ranges M_i = M_i(X_i, y_i) and M_j have the
pairwise level

    sigma_ij = dist(M_i, M_j) - rho_i - rho_j.

If sigma_ij >= 0 the two robots never touch while both references are held: robot i's position
stays in M_i and robot j's in M_j (the defining property of a motion range prediction), and
any two points of the two sets are at least rho_i + rho_j apart.

Each range is taken as (points, radius), conv(points) + B(radius) (``motion_range``), a
superset of the prediction's set (the same sets as among moving obstacles: futures.range_points
for the chains, futures.unicycle_range_points for the unicycles, which say which set each is).

The distance between two such sets is the certified hull distance (geometry.moving.hull_distance:
1e-9 m) minus both radii, so sigma_ij is exact for the simplices, balls and triangles and a lower
bound (the safe side) for a general ellipsoid, an ice cream and a bounded cone. Where the
hull distance cannot be certified it is NaN and the caller treats the pair as unsafe.

A broad phase over axis-aligned boxes (``box_reaches``) skips pairs that cannot lower a level:
the distance between two sets is at least the gap between their boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from drake_gov._validation import InputError
from drake_gov.futures import (  # noqa: F401 (BALL_, ICECREAM_PREDICTIONS, CAPSULE_RATIO re-exported)
    BALL_PREDICTIONS,
    CAPSULE_RATIO,
    ICECREAM_PREDICTIONS,
    UNICYCLE_PREDICTIONS,
    range_points,
    set_of,
    unicycle_range_points,
)
from drake_gov.geometry.moving import hull_distance

#: Chain predictions futures.range_points covers (their sets as points and a radius).
CHAIN_PREDICTIONS = ("vandermonde", "lyapunov")
#: Predictions whose Range nests along the closed loop towards a held y (the Range from a later
#: state lies in the Range from an earlier one): the Vandermonde simplex and the Lyapunov level
#: sets (their enclosing balls shrink with the level), and the forward-control ball B(g, d)
#: (d' = -v cos phi <= 0 as v = k_v max(0, d cos phi)). For the others (a capsule or a ball, a
#: shape that switches to its fallback) this is not proved, and a held robot keeps the Range it
#: was accepted with (CoordinatedGovernors).
NESTING_PREDICTIONS = CHAIN_PREDICTIONS + ("ball",)


@dataclass(frozen=True)
class Range:
    """conv(points) + B(radius) [m], with its axis-aligned box (2, d): the set a robot stays in.

    Attributes:
        points: (m, d).
        radius: >= 0 [m].
        box: (2, d) the set's lower and upper corners.
    """

    points: np.ndarray
    radius: float
    box: np.ndarray

    def __deepcopy__(self, memo):
        return self  # immutable: Drake's copies of the coordinator's abstract state share it


def check_prediction(prediction, label: str) -> None:
    """Raises InputError unless ``motion_range`` covers this prediction (label: the agent's)."""
    prediction = set_of(prediction)
    name = getattr(prediction, "name", None)
    if name in BALL_PREDICTIONS and callable(getattr(prediction, "radius", None)):
        return
    if name in UNICYCLE_PREDICTIONS and callable(getattr(prediction, "shape", None)):  # the built-in sets
        return
    if name in CHAIN_PREDICTIONS and (hasattr(prediction, "_vertices") or hasattr(prediction, "_level")):
        return
    raise InputError(f"{label}: many robots need a vandermonde or lyapunov chain prediction or a unicycle "
                     f"prediction ({', '.join(UNICYCLE_PREDICTIONS)}), got {name!r}")


def range_nests(prediction) -> bool:
    """Whether ``motion_range`` of this prediction nests along a held loop (NESTING_PREDICTIONS)."""
    return getattr(set_of(prediction), "name", None) in NESTING_PREDICTIONS


def motion_range(prediction, state: np.ndarray, y: np.ndarray) -> Range:
    """The Range containing M(X, y) for a prediction ``check_prediction`` accepts."""
    prediction = set_of(prediction)
    if getattr(prediction, "name", None) in UNICYCLE_PREDICTIONS:
        points, radius = unicycle_range_points(prediction, state, y)
    else:
        points, radius = range_points(prediction, state, y)
    radius = float(radius)
    return Range(points, radius, np.array([points.min(axis=0) - radius, points.max(axis=0) + radius]))


@njit(cache=True)
def box_reaches(low, high, boxes, separations, skip):
    """(N,) the gap between the box [low, high] (d,) and each of ``boxes`` (N, 2, d), minus
    ``separations`` (N,); +inf where ``skip`` (N,) is true. The gap between two boxes is at most
    the distance between any sets inside them. Compiled: one call per candidate (numpy's dozen
    small calls cost about 15 us)."""
    out = np.empty(boxes.shape[0])
    for j in range(boxes.shape[0]):
        if skip[j]:
            out[j] = np.inf
            continue
        total = 0.0
        for a in range(low.shape[0]):
            gap = max(low[a] - boxes[j, 1, a], boxes[j, 0, a] - high[a], 0.0)
            total += gap * gap
        out[j] = math.sqrt(total) - separations[j]
    return out


def pair_level(a: Range, b: Range, separation: float) -> float:
    """dist(a, b) - separation [m] (separation = rho_i + rho_j); NaN where the distance could
    not be certified."""
    if len(a.points) == 1 and len(b.points) == 1:  # two balls: in closed form
        distance = float(np.linalg.norm(a.points[0] - b.points[0])) - a.radius - b.radius
    else:
        distance = hull_distance(a.points, b.points) - a.radius - b.radius
    return max(0.0, distance) - separation if not math.isnan(distance) else math.nan
