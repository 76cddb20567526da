"""Obstacles that move, and where each can be over a time interval, as exact convex covers.

An obstacle is a convex shape O^0 (the true shape, not inflated: (k, d) vertices, d = 2 or 3)
translated by p(t). A **cover** of it over [t_a, t_b] is a set that holds O(t) for every t in
the interval, given as (points (m, d), radius r): the set conv(points) + B(r).

Models (issue 34's (a) and (b)):
- ``KnownPath``: p(t) piecewise linear through keyframes (t_i, p_i), t_0 < t_1 < ... (at p_0
  before t_0, at the last point after the last time), or looping with period P = t_last - t_0:
  p(t) = p(t_0 + ((t - t_0) mod P)), which jumps back to p_0 at each period's end.
  *Cover.* On a piece of [t_a, t_b] without a jump, p(t) lies on the polyline through p(t_a),
  the keyframe points with times inside, and p(t_b); each point of it is a convex combination
  of two consecutive ones of these points S, so O(t) = O^0 + p(t) lies in O^0 + conv S =
  conv(O^0 + S) (the Minkowski sum of two hulls is the hull of the pairwise sums). A jump splits
  the interval into pieces, one cover each (a union of convex covers). Exact: computed from the
  keyframes, not sampled.
- ``SpeedBound``: only the shape measured at t_m and a bound vbar on the speed: every point of
  the obstacle moves at most vbar |t - t_m|, so O(t) lies in O(t_m) + B(vbar |t - t_m|), and over
  [t_a, t_b] in O(t_m) + B(vbar max(|t_a - t_m|, |t_b - t_m|)) (one convex set plus a ball).
- *Announced jumps* (``MovingObstacle(..., jumps_announced=True)``): an unknown obstacle whose
  loop jumps back to p_0 at t_j = t_0 + j P, the robot told t_j and p_0 but nothing else of
  its motion. Between jumps its speed is at most vbar, so on [now, t_j1] it lies in
  O(now) + B(vbar (t - now)) and on [t_j, t_(j+1)] in (O^0 + p_0) + B(vbar (t - t_j)): an
  interval's covers are these sets on its pieces, each over the piece as above.

``range_distance`` measures the distance between a motion range given the same way and a cover
exactly: dist(conv P + B(a), conv Q + B(b)) = max(0, dist(conv P, conv Q) - a - b), the first
distance by the certified least-distance solve of the 3-D narrow phase (2-D points padded with a
zero coordinate: the same distance), a certified lower bound within 1e-9 m.
"""

from __future__ import annotations

import bisect
import math

import numpy as np

from drake_gov._validation import InputError, as_finite_matrix, as_finite_vector, check_positive_float
from drake_gov.geometry.narrow_3d import CERTIFICATE_TOLERANCE, TOUCHING_RESIDUAL


def _shape(vertices, name: str) -> np.ndarray:
    vertices = as_finite_matrix(vertices, name)
    if vertices.shape[1] not in (2, 3) or vertices.shape[0] < 1:
        raise InputError(f"{name} must be (k, 2) or (k, 3) vertices, got shape {vertices.shape}")
    return vertices


class Cover:
    """conv(points) + B(radius): where an obstacle can be over an interval.

    ``Cover(points, radius)``, or ``Cover(shape=O, path=S)`` for conv(O + S) = conv({o + s}):
    the pairwise sums are then formed only when ``points`` is first read (a cull by ``box``
    often makes that unnecessary; the box of the sums is the sum of the boxes, exactly, as
    floating-point addition is monotone).

    Attributes:
        points: (m, d) [m].
        radius: r >= 0 [m].
        box: (2, d) [lower, upper] of the set.
    """

    __slots__ = ("_points", "radius", "_shape", "_path", "_box", "_shape_box")

    def __init__(self, points=None, radius: float = 0.0, *, shape=None, path=None, shape_box=None):
        self._points, self.radius, self._shape, self._path, self._box = points, float(radius), shape, path, None
        self._shape_box = shape_box  # (2, d) the shape's own box, when its owner keeps it

    @property
    def points(self) -> np.ndarray:
        if self._points is None:
            self._points = (self._shape[None, :, :] + self._path[:, None, :]).reshape(-1, self._shape.shape[1])
        return self._points

    @property
    def box(self) -> np.ndarray:
        if self._box is None:
            if self._points is None:
                shape = self._shape_box if self._shape_box is not None else np.array(
                    [self._shape.min(axis=0), self._shape.max(axis=0)])
                self._box = np.array([self._path.min(axis=0) + shape[0] - self.radius,
                                      self._path.max(axis=0) + shape[1] + self.radius])
            else:
                self._box = np.array([self._points.min(axis=0) - self.radius, self._points.max(axis=0) + self.radius])
        return self._box


class KnownPath:
    """A convex obstacle translated along a known piecewise-linear path (model (a)).

    Args:
        vertices: (k, d) O^0, the obstacle's vertices with p = 0 (the shape about its reference point).
        times: (n,) keyframe times [s], strictly increasing, n >= 1.
        points: (n, d) keyframe positions p_i [m].
        loop: True to repeat the path with period times[-1] - times[0] (a jump back to p_0).
    """

    def __init__(self, vertices, times, points, loop: bool = False):
        self.vertices = _shape(vertices, "vertices")
        self.dim = self.vertices.shape[1]
        self.times = as_finite_vector(times, "keyframe times")
        self.points = as_finite_matrix(points, "keyframe points")
        if self.points.shape != (self.times.size, self.dim):
            raise InputError(f"keyframe points must be ({self.times.size}, {self.dim}) for {self.times.size} "
                             f"keyframe times in {self.dim}-D, got shape {self.points.shape}")
        if np.any(np.diff(self.times) <= 0.0):
            raise InputError(f"keyframe times must be strictly increasing, got {self.times.tolist()}")
        if not isinstance(loop, bool):
            raise InputError(f"loop must be true or false, got {loop!r}")
        if loop and self.times.size < 2:
            raise InputError("a looping path needs at least 2 keyframes")
        self.loop = loop
        self.period = float(self.times[-1] - self.times[0]) if loop else math.inf
        self._time_list = self.times.tolist()  # bisect's list: the covers' searches
        self._point_list = self.points.tolist()
        self._shape_box = np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])

    def max_speed(self) -> float:
        """The fastest keyframe segment's speed [m/s] (0 for one keyframe; a loop's jump is not motion)."""
        if self.times.size < 2:
            return 0.0
        return float(np.max(np.linalg.norm(np.diff(self.points, axis=0), axis=1) / np.diff(self.times)))

    def _local(self, t: float) -> float:
        """The time within the first period (loops), or t itself."""
        if not self.loop or t <= self.times[0]:
            return t
        return float(self.times[0] + math.fmod(t - self.times[0], self.period))

    def position(self, t: float) -> np.ndarray:
        """p(t) (d,) [m]."""
        return self._at(self._local(float(t)))

    def _at(self, t: float) -> np.ndarray:
        """p at a local time t (held at the ends)."""
        return np.array(self._at_list(t))

    def _at_list(self, t: float) -> list:
        """p at a local time t as a list, by bisection on the keyframe times and float
        arithmetic (numpy's interp per coordinate, or its ufuncs on arrays of 2, cost ten times
        more on these few keyframes), with numpy.interp's own formula, slope (x - x_k) + y_k:
        the same values to the last bit."""
        times, points = self._time_list, self._point_list
        if t <= times[0]:
            return points[0]
        if t >= times[-1]:
            return points[-1]
        k = bisect.bisect_right(times, t) - 1
        t0, t1, p0, p1 = times[k], times[k + 1], points[k], points[k + 1]
        return [(b - a) / (t1 - t0) * (t - t0) + a for a, b in zip(p0, p1, strict=True)]

    def positions(self, times) -> np.ndarray:
        """(N, d) p(t) [m] at each of ``times`` (N,): position's values, vectorised (numpy's fmod
        and interp: the same formulas, so the same values to the last bit)."""
        times = np.asarray(times, float)
        local = times
        if self.loop:
            start = self.times[0]
            local = np.where(times <= start, times, start + np.fmod(times - start, self.period))
        return np.column_stack([np.interp(local, self.times, self.points[:, k]) for k in range(self.dim)])

    def shape_at(self, t: float) -> np.ndarray:
        """(k, d) the obstacle's vertices at time t."""
        return self.vertices + self.position(t)

    def covers(self, t_a: float, t_b: float, now: float | None = None) -> list[Cover]:
        """Covers whose union holds O(t) for every t in [t_a, t_b] (one per piece between jumps);
        ``now`` is unused (the path is known at every time)."""
        if not t_b >= t_a:
            raise InputError(f"a cover's interval must have t_b >= t_a, got [{t_a}, {t_b}]")
        first = float(self.times[0])
        if not self.loop or t_b <= first:
            return [self._cover(t_a, t_b)]
        # Period m is [first + m P, first + (m + 1) P); its local time is t - m P. The pieces
        # are mapped by their period's index (not by fmod of each end, which rounds a time on a
        # jump into either period).
        m = math.floor((max(t_a, first) - first) / self.period)
        pieces, start = [], t_a
        while True:
            end = first + (m + 1) * self.period
            shift = m * self.period
            if t_b <= end:
                pieces.append(self._cover(start - shift, t_b - shift))
                return pieces
            pieces.append(self._cover(start - shift, float(self.times[-1])))  # up to the jump
            start, m = end, m + 1

    def _cover(self, a: float, b: float) -> Cover:
        """The hull of O^0 + {p(a), the keyframe points with times in (a, b), p(b)}, for local
        times a <= b of one period (or any times of a path that does not loop)."""
        times = self._time_list
        first, last = bisect.bisect_right(times, a), bisect.bisect_left(times, b)  # times[first:last] in (a, b)
        path = np.array([self._at_list(a), *self._point_list[first:max(first, last)], self._at_list(b)])
        return Cover(shape=self.vertices, path=path, shape_box=self._shape_box)


class SpeedBound:
    """A convex obstacle seen at t_m whose every point moves at most ``max_speed`` (model (b)).

    Args:
        vertices: (k, d) the obstacle's vertices as measured at ``measured_at``.
        measured_at: t_m [s].
        max_speed: vbar > 0 [m/s].
    """

    def __init__(self, vertices, measured_at: float, max_speed: float):
        self.vertices = _shape(vertices, "vertices")
        self.dim = self.vertices.shape[1]
        self.measured_at = float(as_finite_vector([measured_at], "measured_at")[0])
        self.max_speed = check_positive_float(max_speed, "max_speed")

    def covers(self, t_a: float, t_b: float, now: float | None = None) -> list[Cover]:
        """[O(t_m) + B(vbar max(|t_a - t_m|, |t_b - t_m|))] (``now`` unused: measured at t_m)."""
        if not t_b >= t_a:
            raise InputError(f"a cover's interval must have t_b >= t_a, got [{t_a}, {t_b}]")
        return [_speed_cover(self.vertices, self.measured_at, self.max_speed, t_a, t_b)]


def _speed_cover(vertices: np.ndarray, measured_at: float, speed: float, t_a: float, t_b: float) -> Cover:
    """O(t_m) + B(vbar max(|t_a - t_m|, |t_b - t_m|)): SpeedBound's cover, from checked inputs."""
    return Cover(vertices, speed * max(abs(t_a - measured_at), abs(t_b - measured_at)))


class MovingObstacle:
    """A moving obstacle of a scenario: how it truly moves, and what the robot is told.

    Args:
        path: the KnownPath it truly follows (its shape and motion).
        known: True when the robot knows the path (model (a)); False when it only sees the
            obstacle's shape at each governor update and knows a bound on its speed (model (b)).
        max_speed: the bound vbar [m/s] of an unknown obstacle; None for the path's fastest
            segment. A bound below that is refused: the guarantee would rest on a false bound.
        name: a label for results.
        jumps_announced: for an unknown obstacle whose loop jumps back to its first keyframe:
            True when the robot is told each jump (its time and the restart point: DynaBARN's
            obstacles leave the arena on one side and re-enter on another); the speed bound then
            holds between jumps, about the shape seen and after each jump about the restart shape.
    """

    def __init__(self, path: KnownPath, known: bool = True, max_speed: float | None = None, name: str = "",
                 jumps_announced: bool = False):
        if not isinstance(path, KnownPath):
            raise InputError(f"path must be a drake_gov.geometry.moving.KnownPath, got {type(path).__name__}")
        for flag, value in (("known", known), ("jumps_announced", jumps_announced)):
            if not isinstance(value, bool):
                raise InputError(f"{flag} must be true or false, got {value!r}")
        self.path, self.known, self.name, self.dim = path, known, str(name), path.dim
        fastest = path.max_speed()
        self.max_speed = fastest if max_speed is None else check_positive_float(max_speed, "max_speed")
        if self.max_speed < fastest * (1.0 - 1e-12):
            raise InputError(f"max_speed {self.max_speed:g} m/s is below the obstacle's own fastest segment "
                             f"({fastest:g} m/s): the speed bound would be false")
        self.jumps = path.loop and bool(np.any(path.points[-1] != path.points[0]))
        if not known and self.jumps and not jumps_announced:
            raise InputError("an obstacle known only by its speed bound cannot loop with a jump (its last keyframe "
                             f"{path.points[-1].tolist()} is not its first {path.points[0].tolist()}): the jump "
                             "would break the bound; end the loop where it starts, or announce its jumps "
                             "(jumps_announced)")
        self.jumps_announced = jumps_announced

    def shape_at(self, t: float) -> np.ndarray:
        """(k, d) its true vertices at time t."""
        return self.path.shape_at(t)

    def covers(self, t_a: float, t_b: float, now: float) -> list[Cover]:
        """Covers over [t_a, t_b] from what the robot knows at ``now``: the path's, or the speed
        bound's about the shape seen at ``now``."""
        if self.known:
            return self.path.covers(t_a, t_b)
        speed = max(self.max_speed, 1e-12)
        if not self.jumps:
            if not t_b >= t_a:
                raise InputError(f"a cover's interval must have t_b >= t_a, got [{t_a}, {t_b}]")
            # SpeedBound's cover without its input checks (they cost more than the cover; the
            # governor asks for thousands a second).
            return [_speed_cover(self.path.shape_at(now), now, speed, t_a, t_b)]
        # Announced jumps: between two jumps the speed bound holds about the last shape known,
        # the one seen now, then after each jump the restart shape O^0 + p_0 at the jump's time.
        path, covers = self.path, []
        first, period = float(path.times[0]), path.period
        m = max(0, math.floor((now - first) / period))  # jumps are at first + j P, j >= 1
        start, shape, seen = now, path.shape_at(now), now
        while start <= t_b:
            jump = first + (m + 1) * period
            a, b = max(t_a, start), min(t_b, jump)
            if a <= b:
                covers.append(_speed_cover(shape, seen, speed, a, b))
            start, shape, seen, m = jump, path.vertices + path.points[0], jump, m + 1
        return covers


#: The least-distance solves (geometry.least_distance), loaded on first use (numba).
_solve = _solve_2d = None


def hull_distance(points: np.ndarray, others: np.ndarray) -> float:
    """dist(conv(points), conv(others)) [m], (p, d) and (q, d) with d = 2 or 3: certified to
    1e-9 m, 0 where they meet; NaN where the solve could not certify it (callers fail safe)."""
    global _solve, _solve_2d
    if _solve is None:
        from drake_gov.geometry.least_distance import least_distance as _solve  # numba: on first use
        from drake_gov.geometry.least_distance import (
            least_distance_2d as _solve_2d,  # numba: with the first 2-D hull distance
        )

    points, others = np.ascontiguousarray(points, float), np.ascontiguousarray(others, float)
    solve = _solve if points.shape[1] == 3 else _solve_2d  # 2-D: the plane z = 0, padded in the kernel
    return float(solve(points, others, TOUCHING_RESIDUAL, CERTIFICATE_TOLERANCE))


def range_distance(points: np.ndarray, radius: float, cover: Cover) -> float:
    """dist(conv(points) + B(radius), cover) [m] = max(0, hull distance - radius - cover radius);
    NaN where the hull distance is uncertified."""
    gap = hull_distance(points, cover.points) - radius - cover.radius
    return gap if math.isnan(gap) else max(0.0, gap)
