"""PhD (proportional-higher-order-derivative) motion control of x^(n) = u.

u = -sum_i kappa_i x^(i) + kappa_0 y drives the n-th order robot to rest at the
governor position y. In state space, dX/dt = (K kron I_d)(X - Y) with K the
companion matrix of prod(lambda - r_i) = lambda^n + sum kappa_i lambda^i.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._validation import InputError, as_finite_vector, check_positive_int

#: Imaginary parts below this (relative to the root's size) count as real in
#: :func:`is_non_overshooting`. A root of multiplicity m computed by np.roots
#: carries an error of about eps**(1/m) (1e-4 for m = 4), so tighter would
#: misjudge repeated real roots.
REAL_ROOT_TOLERANCE = 1e-4


def default_roots(order: int) -> np.ndarray:
    """The paper's PhD roots: ``order`` values evenly spaced over [-2, -1].

    Args:
        order: n >= 1. For n = 1 the root is -1.

    Returns:
        (n,) array, from -1 down to -2.
    """
    order = check_positive_int(order, "order")
    if order == 1:
        return np.array([-1.0])
    return np.linspace(-1.0, -2.0, order)


def _check_roots(roots) -> np.ndarray:
    try:
        array = np.atleast_1d(np.asarray(roots, dtype=complex))
    except (TypeError, ValueError) as error:
        raise InputError(f"roots must be a list of numbers, got {roots!r}") from error
    if array.ndim != 1 or array.size == 0:
        raise InputError(f"roots must be a non-empty 1-D list, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InputError(f"roots must be finite (no NaN or inf), got {array}")
    return array


def phd_gains(roots) -> np.ndarray:
    """Gains kappa_0..kappa_{n-1} whose characteristic polynomial has ``roots``.

    prod(lambda - r_i) = lambda^n + sum_i kappa_i lambda^i.

    Args:
        roots: (n,) characteristic roots; complex roots must come in conjugate
            pairs so that the gains are real.

    Returns:
        (n,) gains, kappa_0 first.
    """
    array = _check_roots(roots)
    coefficients = np.poly(array)  # highest power first, leading 1
    if np.max(np.abs(np.imag(coefficients))) > 1e-9 * max(1.0, np.max(np.abs(coefficients))):
        raise InputError(
            f"roots must be real or come in complex-conjugate pairs (real gains), got {array}")
    return np.real(coefficients[::-1][:-1]).copy()


def companion_matrix(gains) -> np.ndarray:
    """The n x n companion matrix K of x^(n) = -sum_i kappa_i x^(i).

    Args:
        gains: (n,) kappa_0..kappa_{n-1}.

    Returns:
        (n, n) K with ones on the superdiagonal and -kappa in the last row, so
        that d/dt [x; x'; ...] = K [x; x'; ...] for a scalar robot at y = 0.
    """
    gains = as_finite_vector(gains, "gains")
    if gains.size == 0:
        raise InputError("gains must have at least one entry (order >= 1)")
    order = gains.size
    matrix = np.zeros((order, order))
    matrix[:-1, 1:] = np.eye(order - 1)
    matrix[-1, :] = -gains
    return matrix


def characteristic_roots(gains) -> np.ndarray:
    """Roots of lambda^n + sum_i kappa_i lambda^i (the eigenvalues of K)."""
    gains = as_finite_vector(gains, "gains")
    return np.roots(np.r_[1.0, gains[::-1]])


def is_hurwitz(gains) -> bool:
    """True when every characteristic root has a strictly negative real part."""
    return bool(np.all(np.real(characteristic_roots(gains)) < 0.0))


def is_non_overshooting(gains) -> bool:
    """True when all characteristic roots are real and strictly negative.

    Roots whose imaginary part is below REAL_ROOT_TOLERANCE times their size
    count as real (repeated real roots come out of np.roots slightly complex).
    """
    roots = characteristic_roots(gains)
    scale = np.maximum(1.0, np.abs(roots))
    real = np.all(np.abs(np.imag(roots)) <= REAL_ROOT_TOLERANCE * scale)
    return bool(real and np.all(np.real(roots) < 0.0))


def check_hurwitz_gains(gains) -> np.ndarray:
    """Returns the gains as an array, or raises if K is not Hurwitz."""
    gains = as_finite_vector(gains, "gains")
    if gains.size == 0:
        raise InputError("gains must have at least one entry (order >= 1)")
    if not is_hurwitz(gains):
        raise InputError(
            "gains must make the companion matrix Hurwitz (every characteristic root "
            f"with negative real part); gains {gains} have roots {characteristic_roots(gains)}")
    return gains


class PhDController(LeafSystem):
    """PhD control u = -sum_i kappa_i x^(i) + kappa_0 y as a Drake system.

    Input ports:
        robot_state: (n*d,) robot state [x; x'; ...; x^(n-1)], position first.
        governor_position: (d,) the goal y [m].
    Output ports:
        u: (d,) the n-th derivative command x^(n).
    """

    def __init__(self, gains, dim: int):
        """
        Args:
            gains: (n,) kappa_0..kappa_{n-1}; the companion matrix must be Hurwitz.
            dim: workspace dimension d >= 1.
        """
        super().__init__()
        self.gains = check_hurwitz_gains(gains)
        self.dim = check_positive_int(dim, "dim")
        self.order = self.gains.size
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", self.order * self.dim)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", self.dim)
        self.u_output = self.DeclareVectorOutputPort(
            "u", self.dim, self._calc_u,
            prerequisites_of_calc={self.robot_state_input.ticket(),
                                   self.governor_position_input.ticket()})

    @classmethod
    def from_roots(cls, roots, dim: int) -> PhDController:
        """A controller whose closed loop has the characteristic ``roots``."""
        return cls(phd_gains(roots), dim)

    def control(self, state: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The command u (d,) for a state (n*d,) and a goal y (d,)."""
        x = np.reshape(state, (self.order, self.dim))
        return self.gains[0] * goal - self.gains @ x

    def _calc_u(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.control(
            self.robot_state_input.Eval(context), self.governor_position_input.Eval(context)))
