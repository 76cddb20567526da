"""Motion range predictions for PhD control: where can the robot go from X towards y?

Both predictions are plain objects (not systems). ``motion_range(state, y)``
returns a Drake ``pydrake.geometry.optimization`` convex set that contains the
robot position x(t) for all t >= 0 while the controller steers the robot from
``state`` towards the fixed goal ``y``; ``bound(state, y)`` is the radius
eta * ||X - Y|| of a ball about y that contains that set.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from pydrake.geometry.optimization import Hyperellipsoid, Point, VPolytope

from drake_gov._validation import InputError, as_finite_matrix, as_finite_vector, check_positive_int
from drake_gov.robots.base import check_prediction

# The names make_prediction accepts, kept with the kind's registration.
from drake_gov.robots.names import CHAIN_PREDICTIONS as PREDICTIONS
from drake_gov.robots.phd import check_hurwitz_gains, companion_matrix, default_roots, phd_gains


def _error(state: np.ndarray, y: np.ndarray) -> np.ndarray:
    """X - Y with Y = (y, 0, ..., 0): the state relative to rest at y."""
    error = state.copy()
    error[:y.size] -= y
    return error


class _Prediction:
    """Shared argument checks; subclasses set ``order``, ``dim`` and ``eta``."""

    order: int
    dim: int | None
    eta: float
    name: str

    def _check(self, state, y) -> tuple[np.ndarray, np.ndarray]:
        dim = self.dim
        if dim is None:
            y = as_finite_vector(y, "y")
            dim = y.size
        else:
            y = as_finite_vector(y, "y", dim)
        state = as_finite_vector(state, "state", self.order * dim)
        return state, y

    def bound(self, state, y) -> float:
        """Radius eta * ||X - Y|| of the ball about y that contains the motion range."""
        state, y = self._check(state, y)
        return float(self.eta * np.linalg.norm(_error(state, y)))


class LyapunovEllipsoid(_Prediction):
    """The position projection of the Lyapunov ellipsoid {Z : ||Z - Y||_P <= ||X - Y||_P}.

    P solves K^T P + P K + D^T D = 0 for the closed loop dX/dt = (K kron I_d)(X - Y).
    With D = I (the default) the projection is a ball of radius
    sqrt((P^-1)_00) ||X - Y||_P about y.
    """

    name = "lyapunov"

    def __init__(self, gains, dim: int, decay=None):
        """
        Args:
            gains: (n,) PhD gains kappa_0..kappa_{n-1} (companion matrix Hurwitz).
            dim: workspace dimension d >= 1.
            decay: D, either (m, n) (applied as D kron I_d) or (m, n*d); None
                for the identity. (K kron I_d, D) must be observable.
        """
        self.gains = check_hurwitz_gains(gains)
        self.dim = check_positive_int(dim, "dim")
        self.order = n = self.gains.size
        d = self.dim
        companion = companion_matrix(self.gains)
        if decay is None:
            decay = np.eye(n)
        decay = as_finite_matrix(decay, "decay")
        if decay.shape[1] == n:
            p_small = scipy.linalg.solve_continuous_lyapunov(companion.T, -decay.T @ decay)
            lyapunov = np.kron(p_small, np.eye(d))
        elif decay.shape[1] == n * d:
            big = np.kron(companion, np.eye(d))
            lyapunov = scipy.linalg.solve_continuous_lyapunov(big.T, -decay.T @ decay)
        else:
            raise InputError(
                f"decay must have {n} (order) or {n * d} (order*dim) columns, got shape {decay.shape}")
        lyapunov = 0.5 * (lyapunov + lyapunov.T)
        eigenvalues = np.linalg.eigvalsh(lyapunov)
        if eigenvalues[0] <= 1e-12 * max(1.0, eigenvalues[-1]):
            raise InputError(
                "decay must make (K kron I_d, D) observable so that P is positive definite; "
                f"P has eigenvalues {eigenvalues}")
        #: (n*d, n*d) Lyapunov matrix P.
        self.P = lyapunov
        shape = np.linalg.inv(lyapunov)[:d, :d]
        shape = 0.5 * (shape + shape.T)
        #: (d, d) position block of P^-1: the ellipsoid is {y + r S^(1/2) u, ||u|| <= 1}.
        self.shape = shape
        w, v = np.linalg.eigh(shape)
        self._shape_sqrt = (v * np.sqrt(w)) @ v.T
        self._shape_inv_sqrt = (v / np.sqrt(w)) @ v.T
        self._max_axis = float(np.sqrt(w[-1]))
        #: True when the projected ellipsoid is a ball (always for D = I).
        self.is_ball = bool(np.allclose(shape, shape[0, 0] * np.eye(d), rtol=1e-12, atol=0.0))
        #: L = 1 + ||S||^(1/2) ||P_pos||^(1/2): moving y by delta moves the centre by
        #: ||delta|| and the level ||X - Y||_P by at most ||P_pos||^(1/2) ||delta||
        #: (drake_gov.governor).
        self.governor_lipschitz = float(
            1.0 + np.sqrt(np.linalg.norm(shape, 2)) * np.sqrt(np.linalg.norm(lyapunov[:d, :d], 2)))
        #: eta = ||(P^-1)_pos||^(1/2) ||P||^(1/2), MISSION.md "bounding balls".
        self.eta = float(np.sqrt(np.linalg.norm(shape, 2)) * np.sqrt(np.linalg.norm(lyapunov, 2)))

    @classmethod
    def from_roots(cls, roots, dim: int, decay=None) -> LyapunovEllipsoid:
        """The prediction for the PhD controller with characteristic ``roots``."""
        return cls(phd_gains(roots), dim, decay)

    def level(self, state, y) -> float:
        """||X - Y||_P, the Lyapunov level of the state relative to y."""
        state, y = self._check(state, y)
        return self._level(state, y)

    def _level(self, state: np.ndarray, y: np.ndarray) -> float:
        error = _error(state, y)
        return float(np.sqrt(max(error @ self.P @ error, 0.0)))

    def radius(self, state, y) -> float:
        """Radius [m] of the ball motion range (only when ``is_ball``)."""
        if not self.is_ball:
            raise InputError("radius() needs a ball motion range; this decay D gives an ellipsoid")
        return self.level(state, y) * float(np.sqrt(self.shape[0, 0]))

    def enclosing_radius(self, state, y) -> float:
        """Smallest radius of a ball about y containing the motion range (<= bound)."""
        return self.level(state, y) * self._max_axis

    def motion_range(self, state, y):
        """The projected Lyapunov ellipsoid: a ``Hyperellipsoid`` (or ``Point`` at rest at y)."""
        state, y = self._check(state, y)
        level = self._level(state, y)
        if level == 0.0:
            return Point(y)
        return Hyperellipsoid(self._shape_inv_sqrt / level, y)

    def set_clearance(self, world, state: np.ndarray, y: np.ndarray) -> float:
        """world.set_clearance(motion_range(state, y)) without building the set.

        Unchecked fast path for the safety assessment: state (n*d,), y (d,).
        """
        level = self._level(state, y)
        if self.is_ball:
            return world.ball_clearance(y, level * float(np.sqrt(self.shape[0, 0])))
        return world.ellipsoid_clearance(y, level * self._shape_sqrt)


class VandermondeSimplex(_Prediction):
    """conv(y, x0, x0 + (kh_1/kh_0) x1, ..., sum_i (kh_i/kh_0) x^(i)), n + 1 points.

    kh_0..kh_{n-1} are the coefficients of prod over every root but the largest
    of (lambda - r_i). Valid only for non-overshooting PhD control.
    """

    name = "vandermonde"
    #: sigma falls at most 1 m per metre of governor motion: y is the only
    #: vertex that depends on y (drake_gov.governor).
    governor_lipschitz = 1.0

    def __init__(self, roots, dim: int | None = None):
        """
        Args:
            roots: (n,) real, strictly negative PhD characteristic roots.
            dim: workspace dimension d, or None to take it from each call's y.
        """
        try:
            array = np.atleast_1d(np.asarray(roots))
        except (TypeError, ValueError) as error:
            raise InputError(f"roots must be a list of real numbers, got {roots!r}") from error
        if array.ndim != 1 or array.size == 0:
            raise InputError(f"roots must be a non-empty 1-D list, got {roots!r}")
        if np.iscomplexobj(array):
            if np.any(np.imag(array) != 0.0):
                raise InputError(
                    "roots must be real and strictly negative: the Vandermonde simplex bounds "
                    f"only non-overshooting PhD control, got complex roots {array}")
            array = np.real(array)
        try:
            array = array.astype(float)
        except (TypeError, ValueError) as error:
            raise InputError(f"roots must be real numbers, got {roots!r}") from error
        if not np.all(np.isfinite(array)):
            raise InputError(f"roots must be finite (no NaN or inf), got {array}")
        if np.any(array >= 0.0):
            raise InputError(
                "roots must be real and strictly negative: the Vandermonde simplex bounds "
                f"only non-overshooting PhD control, got {array}")
        self.roots = array
        self.order = n = array.size
        self.dim = None if dim is None else check_positive_int(dim, "dim")
        self.gains = phd_gains(array)
        rest = np.delete(array, np.argmax(array))
        #: (n,) kh_0..kh_{n-1}, coefficients of prod over all roots but the largest.
        self.reduced_gains = np.atleast_1d(np.poly(rest))[::-1].astype(float)
        ratios = self.reduced_gains / self.reduced_gains[0]
        # Row j (j >= 1) maps the stacked state to vertex j: sum_{i<j} (kh_i/kh_0) x^(i).
        self._vertex_map = np.tril(np.tile(ratios, (n, 1)))
        #: eta = sqrt(n) max(kh) / kh_0, MISSION.md "bounding balls".
        self.eta = float(np.sqrt(n) * np.max(self.reduced_gains) / self.reduced_gains[0])

    def _vertices(self, state: np.ndarray, y: np.ndarray) -> np.ndarray:
        vertices = np.empty((self.order + 1, y.size))
        vertices[0] = y
        vertices[1:] = self._vertex_map @ state.reshape(self.order, y.size)
        return vertices

    def vertices(self, state, y) -> np.ndarray:
        """The (n+1, d) simplex vertices, y first."""
        state, y = self._check(state, y)
        return self._vertices(state, y)

    def enclosing_radius(self, state, y) -> float:
        """Smallest radius of a ball about y containing the simplex (<= bound)."""
        vertices = self.vertices(state, y)
        return float(np.max(np.linalg.norm(vertices - vertices[0], axis=1)))

    def motion_range(self, state, y):
        """The simplex as a ``VPolytope`` (or a ``Point`` when at rest at y)."""
        vertices = self.vertices(state, y)
        if not np.any(vertices != vertices[0]):
            return Point(vertices[0])
        return VPolytope(vertices.T)

    def set_clearance(self, world, state: np.ndarray, y: np.ndarray) -> float:
        """world.set_clearance(motion_range(state, y)) without building the set (unchecked)."""
        return world.polytope_clearance(self._vertices(state, y))


def make_prediction(prediction, order: int, dim: int, roots=None, *, decay=None):
    """A prediction object from a name ("lyapunov", "vandermonde") or an object.

    Args:
        prediction: a name, or an object implementing drake_gov.robots.Prediction
            (returned as it is after checking its members and, if it has one, its order).
        order: n >= 1.
        dim: d.
        roots: PhD roots; None for the paper's default (evenly over [-2, -1]).
        decay: the Lyapunov D (see LyapunovEllipsoid); only with "lyapunov".
    """

    order = check_positive_int(order, "order")
    if roots is None:
        roots = default_roots(order)
    if isinstance(prediction, str):
        key = prediction.strip().lower()
        if decay is not None and key != "lyapunov":
            raise InputError(f"decay applies only to the lyapunov prediction, not {prediction!r}")
        if key == "lyapunov":
            return LyapunovEllipsoid.from_roots(roots, dim, decay)
        if key == "vandermonde":
            return VandermondeSimplex(roots, dim)
        raise InputError(
            f"prediction must be one of {PREDICTIONS} or a prediction object, got {prediction!r}")
    check_prediction(prediction)
    if getattr(prediction, "order", order) != order:
        raise InputError(f"prediction has order {prediction.order} but order is {order}")
    return prediction

