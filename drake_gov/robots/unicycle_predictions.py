"""Motion range predictions of the unicycle's closed loop towards a fixed goal g.

With x the position, theta the heading, d = ||g - x|| and phi the signed angle
from the heading to the goal (see drake_gov.robots.unicycle), each set holds
the whole trajectory towards g; for |phi| >= pi/2 the forward-control sets are
the ball. Forward control (they nest: truncated within ice-cream within
bounded cone within ball):

- ``ball``: B(g, d).
- ``bounded_cone``: B(g, d) cut by the cone at x between the heading ray and its
  mirror image about the ray x -> g: conv({x} U the far arc between the two
  chords' ends), measured exactly by World.arc_hull_clearance.
- ``icecream``: conv({x} U B(g, d |sin phi|)) = the triangle of x and the two
  tangent points, united with the disk.
- ``truncated_icecream``: conv{g, x, x + d cos(phi) t(theta)} U B(g, d |sin phi|)
  (not convex: the union of a triangle and a disk).

Adaptive headway control (epsilon in (0, 1), c = cos phi):

- ``headway_circular``: B(g, d) if c >= epsilon, else B(g, s / sqrt(1 - epsilon^2))
  with s = d (1 - epsilon c) / sqrt(1 - 2 epsilon c + epsilon^2).
- ``headway_triangular``: conv{x, h, g} with h = x + epsilon d t(theta) the
  headway point, while cos phi >= epsilon (the robot drives forwards: the
  headway point runs straight to g and the robot follows inside the triangle);
  else (the robot first backs up) the circular set. Our construction, checked
  numerically (tests/test_unicycle.py) rather than taken from the paper.

How fast each set's clearance can fall per metre of goal motion (its
``governor_lipschitz`` L, which bounds the continuous governor's step, see
drake_gov.governor), with d = ||g - x|| and the perpendicular part of a goal
move changing phi by at most |delta|/d:
- ball: the centre and the radius move by at most |delta| each: L = 2.
- icecream, truncated icecream: the disk's radius d |sin phi| is g's distance
  from the heading line and the triangle's far vertex x + d cos(phi) t(theta)
  is g's projection onto it (both 1-Lipschitz): L = 2.
- bounded cone: its points x + lambda r(beta) e(beta), r(beta) = 2 d cos(beta - psi)
  (the circle through x about g, psi the direction of g - x), beta from the
  heading theta to 2 psi - theta, move by at most 2 |delta_par| + 4 |delta_perp|:
  L = 2 sqrt(5).
- headway circular: the radius d f(cos phi) has gradient sqrt(f^2 + f'^2 sin^2 phi)
  (the two parts are orthogonal): L = 1 + its maximum over cos phi in [-1, epsilon].
- headway triangular: the triangle's vertices move by at most |delta|: L is the
  circular set's.
Two sets switch shape where the goal crosses a line through x (bounded cone at
|phi| = pi/2, headway triangular at cos phi = epsilon): the switch is a jump
to a larger set that no step limit can see; the sampled-data governor checks
every update and stays safe across it.

Every set's clearance is exact: closed forms for disks and triangles, the
exact arc distance for the bounded cone; a union's is the minimum over its
pieces. The cone predictions need k_omega >= k_v: the heading must turn
towards the goal at least as fast as the robot advances, or the trajectory
can leave the cone (the papers' assumption; tests/test_unicycle.py checks
containment for k_omega from k_v to 4 k_v).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry.optimization import HPolyhedron, Hyperellipsoid, Intersection, Point, VPolytope

from drake_gov._validation import InputError
from drake_gov.robots.base import check_prediction

# The names live with the kind's registration (no Drake there); re-exported here.
from drake_gov.robots.names import FORWARD_PREDICTIONS, HEADWAY_PREDICTIONS, UNICYCLE_PREDICTIONS, controller_of  # noqa: F401
from drake_gov.robots.unicycle_kinematics import goal_geometry

TWO_PI = 2.0 * math.pi


def _unit(angle: float) -> np.ndarray:
    return np.array([np.cos(angle), np.sin(angle)])


def _disk(center, radius):
    return Point(center) if radius <= 0.0 else Hyperellipsoid.MakeHypersphere(radius, center)


def _triangle(points):
    points = np.asarray(points, float)
    return VPolytope(points.T)


def _circle_points(center, radius, start, span, count):
    angles = start + np.linspace(0.0, span, max(count, 2))
    return center + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def _polyline_points(points, count):
    """``count`` points along the closed polyline ``points`` (for outlines)."""
    closed = np.vstack([points, points[:1]])
    lengths = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    if lengths.sum() <= 0.0:
        return np.repeat(points[:1], count, axis=0)
    s = np.linspace(0.0, lengths.sum(), count, endpoint=False)
    edge = np.clip(np.searchsorted(np.cumsum(lengths), s, side="right"), 0, len(lengths) - 1)
    start = np.r_[0.0, np.cumsum(lengths)][edge]
    t = (s - start) / np.maximum(lengths[edge], 1e-300)
    return closed[edge] + t[:, None] * (closed[edge + 1] - closed[edge])


class _UnicyclePrediction:
    name = ""

    def _geometry(self, state, y):
        state, y = np.asarray(state, float), np.asarray(y, float)
        d, phi = goal_geometry(state, y)
        return state[:2], float(state[2]), y, d, phi

    def set_clearance(self, world, state, y) -> float:
        return world.set_clearance(self.motion_range(state, y))

    def outline(self, state, y, count: int) -> np.ndarray:
        """(count, 2) points on the boundary of the set's pieces (for drawing)."""
        pieces = self._outline_pieces(state, y)
        shares = np.full(len(pieces), count // len(pieces))
        shares[:count - shares.sum()] += 1
        return np.vstack([p(int(k)) for p, k in zip(pieces, shares, strict=False) if k > 0])


class Ball(_UnicyclePrediction):
    """B(g, d)."""

    name = "ball"
    governor_lipschitz = 2.0

    def radius(self, state, y) -> float:
        return self._geometry(state, y)[3]

    def motion_range(self, state, y):
        return _disk(np.asarray(y, float), self.radius(state, y))

    def set_clearance(self, world, state, y) -> float:
        return world.ball_clearance(np.asarray(y, float), self.radius(state, y))

    def _outline_pieces(self, state, y):
        g, r = np.asarray(y, float), self.radius(state, y)
        return [lambda k: _circle_points(g, r, 0.0, 2 * np.pi, k + 1)[:k]]


def _faces_away(d: float, phi: float) -> bool:
    """Forward control's cone sets are the ball at the goal itself or for |phi| >= pi/2."""
    return d == 0.0 or abs(phi) >= 0.5 * np.pi


class _ShapeOrFallback(_UnicyclePrediction):
    """A set that is a shape of the pose, except where it falls back to another prediction.

    Subclasses give ``shape(state, y)`` (None where the fallback applies) and
    ``_range``, ``_clearance`` and ``_pieces`` of that shape.
    """

    fallback: _UnicyclePrediction = Ball()

    def motion_range(self, state, y):
        shape = self.shape(state, y)
        return self.fallback.motion_range(state, y) if shape is None else self._range(shape, state, y)

    def set_clearance(self, world, state, y) -> float:
        shape = self.shape(state, y)
        return self.fallback.set_clearance(world, state, y) if shape is None else self._clearance(world, shape)

    def _outline_pieces(self, state, y):
        shape = self.shape(state, y)
        return self.fallback._outline_pieces(state, y) if shape is None else self._pieces(shape)


class BoundedCone(_ShapeOrFallback):
    """B(g, d) cut by the cone at x between the heading and its mirror about x -> g."""

    name = "bounded_cone"
    governor_lipschitz = 2.0 * math.sqrt(5.0)

    def arc(self, state, y):
        """(apex x, centre g, radius d, start angle, span) of conv({x} U arc), or None for the ball."""
        x, theta, g, d, phi = self._geometry(state, y)
        if _faces_away(d, phi):
            return None
        # Plain floats (a few scalars: numpy's per-call cost would dominate).
        chord = 2.0 * d * math.cos(phi)
        (px, py), (gx, gy) = x.tolist(), g.tolist()
        a1 = math.atan2(py + chord * math.sin(theta) - gy, px + chord * math.cos(theta) - gx)
        a2 = math.atan2(py + chord * math.sin(theta + 2.0 * phi) - gy, px + chord * math.cos(theta + 2.0 * phi) - gx)
        ax = math.atan2(py - gy, px - gx)
        span = (a2 - a1) % TWO_PI
        if (ax - a1) % TWO_PI <= span:  # that way round passes x: take the other arc
            a1, span = a2, TWO_PI - span
        return x, g, d, a1, span

    shape = arc

    def _range(self, arc, state, y):
        x, g, d = arc[:3]
        _, theta, _, _, phi = self._geometry(state, y)
        # Inward normals of the cone's two rays (heading theta and mirror theta + 2 phi).
        side = np.sign(phi) if phi != 0.0 else 1.0
        normals = [side * np.array([-np.sin(theta), np.cos(theta)]),
                   -side * np.array([-np.sin(theta + 2 * phi), np.cos(theta + 2 * phi)])]
        A = -np.array(normals)
        return Intersection(Hyperellipsoid.MakeHypersphere(d, g), HPolyhedron(A, A @ x))

    def _clearance(self, world, arc) -> float:
        return world.arc_hull_clearance(*arc)

    def _pieces(self, arc):
        x, g, r, start, span = arc

        def draw(k):
            curve = _circle_points(g, r, start, span, max(k // 2, 2))
            return _polyline_points(np.vstack([x, curve]), k)
        return [draw]


class IceCream(_ShapeOrFallback):
    """conv({x} U B(g, d |sin phi|)): a triangle and a disk."""

    name = "icecream"
    governor_lipschitz = 2.0

    def pieces(self, state, y):
        """(triangle vertices (3, 2), disk centre, disk radius), or None for the ball."""
        x, theta, g, d, phi = self._geometry(state, y)
        if _faces_away(d, phi):
            return None
        # Plain floats (a few scalars: numpy's per-call cost would dominate).
        r = d * abs(math.sin(phi))
        (px, py), (gx, gy) = x.tolist(), g.tolist()
        ax = math.atan2(py - gy, px - gx)
        gamma = math.acos(min(1.0, max(-1.0, r / d)))
        return np.array([[px, py], [gx + r * math.cos(ax + gamma), gy + r * math.sin(ax + gamma)],
                         [gx + r * math.cos(ax - gamma), gy + r * math.sin(ax - gamma)]]), g, r

    def shape(self, state, y):
        return self.pieces(state, y)

    def _range(self, pieces, state, y):
        triangle, g, r = pieces
        return [_triangle(triangle), _disk(g, r)]

    def _clearance(self, world, pieces) -> float:
        triangle, g, r = pieces
        # The disk first (one point query): the triangle then only needs obstacles nearer than it.
        disk = world.ball_clearance(g, r)
        return min(disk, world.polytope_clearance(triangle, upper=disk))

    def _pieces(self, pieces):
        triangle, g, r = pieces
        return [lambda k: _polyline_points(triangle, k),
                lambda k: _circle_points(g, r, 0.0, 2 * np.pi, k + 1)[:k]]


class TruncatedIceCream(IceCream):
    """conv{g, x, x + d cos(phi) t(theta)} U B(g, d |sin phi|)."""

    name = "truncated_icecream"

    def pieces(self, state, y):
        x, theta, g, d, phi = self._geometry(state, y)
        if _faces_away(d, phi):
            return None
        return np.array([g, x, x + d * np.cos(phi) * _unit(theta)]), g, d * abs(np.sin(phi))


#: Points of cos phi in [-1, epsilon] at which headway_lipschitz evaluates the
#: smooth radius gradient, and the margin on their maximum (the grid's spacing
#: of 1e-4 misses the maximum by far less than 1%).
_HEADWAY_GRID = 20001
_HEADWAY_MARGIN = 1.01


def headway_lipschitz(epsilon: float) -> float:
    """L of the headway circular set: 1 + max sqrt(f^2 + f'^2 (1 - c^2)), c <= epsilon,
    for its radius d f(c) = d (1 - e c) / sqrt((1 - 2 e c + e^2)(1 - e^2))."""
    e = float(epsilon)
    c = np.linspace(-1.0, e, _HEADWAY_GRID)
    q = 1.0 - 2.0 * e * c + e * e
    f = (1.0 - e * c) / np.sqrt(q * (1.0 - e * e))
    # d/dc of (1 - e c) q^(-1/2): -e q^(-1/2) + e (1 - e c) q^(-3/2).
    df = (-e / np.sqrt(q) + e * (1.0 - e * c) / q ** 1.5) / np.sqrt(1.0 - e * e)
    gradient = np.sqrt(f * f + df * df * (1.0 - c * c))
    return float(1.0 + _HEADWAY_MARGIN * max(1.0, float(gradient.max())))


class HeadwayCircular(Ball):
    """B(g, d) if cos phi >= epsilon, else B(g, s / sqrt(1 - epsilon^2))."""

    name = "headway_circular"

    def __init__(self, epsilon: float):
        self.epsilon = epsilon
        self.governor_lipschitz = headway_lipschitz(epsilon)

    def radius(self, state, y) -> float:
        _, _, _, d, phi = self._geometry(state, y)
        c, e = np.cos(phi), self.epsilon
        if c >= e:
            return d
        s = d * (1.0 - e * c) / np.sqrt(1.0 - 2.0 * e * c + e * e)
        return float(s / np.sqrt(1.0 - e * e))


class HeadwayTriangular(_ShapeOrFallback):
    """conv{x, h, g} (h the headway point) while cos phi >= epsilon, else the circular set."""

    name = "headway_triangular"

    def __init__(self, epsilon: float):
        self.epsilon = epsilon
        self.fallback = HeadwayCircular(epsilon)
        self.governor_lipschitz = self.fallback.governor_lipschitz

    def shape(self, state, y):
        """The (3, 2) triangle x, h, g, or None for the circular set."""
        x, theta, g, d, phi = self._geometry(state, y)
        if d == 0.0 or np.cos(phi) < self.epsilon:
            return None
        return np.array([x, x + self.epsilon * d * _unit(theta), g])

    def _range(self, triangle, state, y):
        return _triangle(triangle)

    def _clearance(self, world, triangle) -> float:
        return world.polytope_clearance(triangle)

    def _pieces(self, triangle):
        return [lambda k: _polyline_points(triangle, k)]


def make_unicycle_prediction(prediction, controller: str, *, k_v: float, k_omega: float, k_r: float,
                             epsilon: float):
    """A unicycle prediction from its name (checked against the controller) or an object."""

    if not isinstance(prediction, str):
        return check_prediction(prediction)
    names = FORWARD_PREDICTIONS if controller == "forward" else HEADWAY_PREDICTIONS
    if prediction not in names:
        raise InputError(f"prediction for {controller} control must be one of {names}, got {prediction!r}"
                         + ("" if prediction not in UNICYCLE_PREDICTIONS else
                            f" (that one belongs to {'headway' if controller == 'forward' else 'forward'} control)"))
    if prediction in ("bounded_cone", "icecream", "truncated_icecream") and k_omega < k_v:
        raise InputError(f"the {prediction} prediction needs k_omega >= k_v (the heading must turn "
                         f"towards the goal at least as fast as the robot advances), got k_omega = "
                         f"{k_omega} < k_v = {k_v}")
    return {"ball": Ball, "bounded_cone": BoundedCone, "icecream": IceCream,
            "truncated_icecream": TruncatedIceCream,
            "headway_circular": lambda: HeadwayCircular(epsilon),
            "headway_triangular": lambda: HeadwayTriangular(epsilon)}[prediction]()
