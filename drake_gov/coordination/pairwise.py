"""Pairwise safety levels between robots: the distance between two motion ranges.

Robots i and j (radii rho_i, rho_j) with motion ranges M_i = M_i(X_i, y_i) and M_j have the
pairwise level

    sigma_ij = dist(M_i, M_j) - rho_i - rho_j.

If sigma_ij >= 0 the two robots never touch while both references are held: robot i's position
stays in M_i and robot j's in M_j (the defining property of a motion range prediction), and
any two points of the two sets are at least rho_i + rho_j apart.

Each range is taken as (points, radius), conv(points) + B(radius) (``motion_range``), a
superset of the prediction's set: the Vandermonde simplex exactly (its vertices), a Lyapunov
ball exactly, a general Lyapunov ellipsoid by its enclosing ball about y; a unicycle's (x its
position, g = y, d = ||g - x||, phi the angle from its heading to g):
- ``ball``, ``headway_circular``: their ball about g exactly;
- ``headway_triangular``: its triangle conv{x, h, g} exactly (its ball where it falls back);
- ``icecream``, ``truncated_icecream`` (the latter's set lies in the former's): the ice cream
  conv({x} U B(g, r)), r = d |sin phi|, lies in the capsule conv{x, g} + B(r) (both x and the
  disk do, and the capsule is convex) and in the ball B(g, d) (the sets nest, robots/
  unicycle_predictions.py); the range is the capsule where its area 2 d r + pi r^2 is below the
  ball's pi d^2 (r / d below (sqrt(1 + pi^2) - 1) / pi, about 0.73), else the ball: either
  holds the set, the choice only keeps it small;
- ``bounded_cone``: its set lies in B(g, d): that ball.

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
from drake_gov.geometry.moving import hull_distance
from drake_gov.robots.limits import LimitedPrediction
from drake_gov.robots.unicycle_kinematics import goal_geometry

#: Chain predictions sliced_safety.range_points covers (their sets as points and a radius).
CHAIN_PREDICTIONS = ("vandermonde", "lyapunov")
#: Unicycle predictions whose set is the ball B(g, radius(state, y)) about the goal g = y.
BALL_PREDICTIONS = ("ball", "headway_circular")
#: Unicycle predictions whose set lies in the capsule conv{x, g} + B(d |sin phi|) and in B(g, d).
ICECREAM_PREDICTIONS = ("icecream", "truncated_icecream")
#: The ice cream's range is the capsule below this r / d (where the capsule's area is the ball's).
CAPSULE_RATIO = (math.sqrt(1.0 + math.pi ** 2) - 1.0) / math.pi
#: Every unicycle prediction a team takes.
UNICYCLE_PREDICTIONS = BALL_PREDICTIONS + ICECREAM_PREDICTIONS + ("bounded_cone", "headway_triangular")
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


def _set_of(prediction):
    """The prediction whose set is the motion range: a LimitedPrediction's base (its limits are a
    margin in the static clearance, robots.limits: the set itself is the base's)."""

    return prediction.base if isinstance(prediction, LimitedPrediction) else prediction


def check_prediction(prediction, label: str) -> None:
    """Raises InputError unless ``motion_range`` covers this prediction (label: the agent's)."""
    prediction = _set_of(prediction)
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
    return getattr(_set_of(prediction), "name", None) in NESTING_PREDICTIONS


def motion_range(prediction, state: np.ndarray, y: np.ndarray) -> Range:
    """The Range containing M(X, y) for a prediction ``check_prediction`` accepts."""
    prediction = _set_of(prediction)
    name = getattr(prediction, "name", None)
    if name in BALL_PREDICTIONS:
        points, radius = np.asarray(y, float)[None, :].copy(), float(prediction.radius(state, y))
    elif name in UNICYCLE_PREDICTIONS:
        points, radius = _unicycle_range(prediction, name, np.asarray(state, float), np.asarray(y, float))
    else:
        from drake_gov.sliced_safety import range_points  # the same sets as among moving obstacles

        points, radius = range_points(prediction, state, y)
    radius = float(radius)
    return Range(points, radius, np.array([points.min(axis=0) - radius, points.max(axis=0) + radius]))


def _unicycle_range(prediction, name: str, state: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """(points, radius) of a cone or triangle unicycle prediction's range (the module docstring)."""
    d, phi = goal_geometry(state, y)
    if name == "headway_triangular":
        triangle = prediction.shape(state, y)
        if triangle is None:  # its circular fallback
            return y[None, :].copy(), float(prediction.fallback.radius(state, y))
        return np.asarray(triangle, float), 0.0
    if name in ICECREAM_PREDICTIONS and d > 0.0 and abs(phi) < 0.5 * math.pi:
        r = d * abs(math.sin(phi))
        if r < CAPSULE_RATIO * d:
            return np.array([state[:2], y]), r
    return y[None, :].copy(), d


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
