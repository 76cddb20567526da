"""Derivative limits inside the safety level: |x^(k)| <= limit_k along the whole predicted motion.

For the PhD closed loop e' = (K kron I_d) e towards a fixed governor position y (e the
stacked levels x - y, x', ..., x^(n-1)), V = e^T (P1 kron I_d) e with
K^T P1 + P1 K = -I never grows. For any vector c, |c^T E| <= sqrt(c^T P1^-1 c) sqrt(V)
(Cauchy-Schwarz in the P1 inner product, E the (n, d) matrix of levels), so for every
t >= now

    |x^(k)(t)| <= s_k ||X - Y||_P,   s_k = sqrt((P1^-1)_kk) for k < n,
    |x^(n)(t)| = |u(t)| <= s_n ||X - Y||_P,   s_n = sqrt(K P1^-1 K^T).

The margin m(X, y) = min_k (limit_k - s_k ||X - Y||_P) >= 0 therefore guarantees every
limit now and along the whole motion towards y, whichever motion range prediction the
obstacles are measured with. LimitedPrediction folds it into the safety level,
sigma = min(sigma_obstacles, KAPPA m): the governor moves y only while sigma > 0, so m
stays >= 0 at every instant and the limits hold at every instant. ||X - Y||_P moves by at
most sqrt((P1)_00) per metre of governor motion, so the margin's term adds
KAPPA max_k s_k sqrt((P1)_00) to the prediction's governor_lipschitz (the integrator's step
limit, drake_gov.governor, then covers it too). Assumed: the exact closed loop (a chain, or
a quadrotor whose linearization holds, which these limits keep).

**Exact limits for the sampled-data governor** (``ExactDerivativeLimits``). The bound above
holds for every state on the Lyapunov level, so it is far above what the one motion from X does
(BARN, n = 2 with limits of 2 m/s and 2 m/s^2: twice the travel time of the unlimited chain).
The sampled-data governor holds each reference it accepts, so the future it must keep within the
limits is that one motion, in closed form: with Z = X - E y as the (n, d) matrix of levels,
x^(k)(t) = r_k e^{K t} Z with r_k = e_k^T for k < n and r_n = -kappa^T (u = x^(n)). Its supremum
over t >= 0 is bounded from above on a grid t_0 = 0 < t_1 < ... of [0, S]: on a
cell ||f(t)|| <= max(||f(t_i)||, ||f(t_(i+1))||) + D_i^2 / 8 max ||f''|| (the linear
interpolant's error; its norm is at most the larger end's), and with P1 as above ||r e^{K t} Z||
<= ||r||_(P1^-1) ||e^{K t} Z||_(P1) (Cauchy-Schwarz, the P1-norm taken column by column, which
falls at least as e^{-mu t}), so on cell i max ||f''|| <= ||K^T K^T r^T||_(P1^-1) ||Z||_(P1)
e^{-mu t_i}: cells of width D_i = D e^{mu t_i / 2} all have the first cell's term. Beyond S, ||f(t)|| <=
||r||_(P1^-1) e^{-mu S} ||Z||_(P1) (mu = 1 / (2 lambda_max(P1))). The margin min_k (limit_k -
that bound) >= 0 then keeps every limit along the whole held motion, and the commit-or-hold
rule keeps it at all times: an accepted y is checked from the state it starts from, a held y
continues a motion already checked (the derivatives x^(k), k < n, are states and do not jump;
u jumps with y, and its value just after is the t = 0 term of the new motion).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from drake_gov._validation import InputError
from drake_gov.robots.phd import companion_matrix

#: Converts a limit's margin [m/s^k] to the safety level's metres [s^k]: 1, so that a robot
#: within a metre-per-second-squared of its limit slows as near an obstacle would.
KAPPA = 1.0


class DerivativeLimits:
    """The margin of |x^(k)| <= limit_k (k = 1..n) along the predicted motion of a PhD chain.

    Args:
        gains: (n,) PhD gains.
        dim: d.
        limits: {k: limit_k > 0} for derivative orders 1 <= k <= n (k = n is the input).
    """

    def __init__(self, gains, dim: int, limits: dict):
        self.gains = np.asarray(gains, float)
        n = self.gains.size
        self.dim = int(dim)
        p1 = scipy.linalg.solve_continuous_lyapunov(companion_matrix(self.gains).T, -np.eye(n))
        self.p1 = 0.5 * (p1 + p1.T)
        inverse = np.linalg.inv(self.p1)
        self.limits, self.scales, self.orders = [], [], []
        for k, limit in sorted(limits.items()):
            if not 1 <= k <= n:
                raise InputError(f"a limit on derivative {k} needs an order of at least {k} (this chain's is {n})")
            if not (isinstance(limit, (int, float)) and 0 < limit < math.inf):
                raise InputError(f"the limit on derivative {k} must be a number > 0, got {limit!r}")
            scale = math.sqrt(inverse[k, k]) if k < n else math.sqrt(self.gains @ inverse @ self.gains)
            self.limits.append(float(limit))
            self.scales.append(scale)
            self.orders.append(int(k))
        self.limits, self.scales = np.array(self.limits), np.array(self.scales)
        #: Per metre of governor motion, how fast the margin can fall [m/s^k per m].
        self.lipschitz = float(self.scales.max() * math.sqrt(self.p1[0, 0])) if self.scales.size else 0.0

    def level(self, state: np.ndarray, y: np.ndarray) -> float:
        """||X - Y||_P with P = P1 kron I_d."""
        levels = np.asarray(state, float).reshape(self.gains.size, self.dim).copy()
        levels[0] -= y
        return math.sqrt(max(0.0, float(np.einsum("ij,id,jd->", self.p1, levels, levels))))

    def margin(self, state: np.ndarray, y: np.ndarray) -> float:
        """min_k (limit_k - s_k ||X - Y||_P): >= 0 guarantees every limit along the motion."""
        return float((self.limits - self.scales * self.level(state, y)).min())

    def bounds(self, state: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(k,) the bounds s_k ||X - Y||_P on |x^(k)| along the motion."""
        return self.scales * self.level(state, y)


#: First grid spacing [s] of the exact limits' supremum: its interpolation term is D^2 / 8 of the
#: curvature bound, a few 1e-5 of the limit for the paper's roots. Later spacings grow as
#: e^{mu t / 2}, as fast as the P1-norm bound on the curvature falls, so every cell's term is
#: at most the first's.
EXACT_STEP = 0.01
#: e^{-mu S} at the grid's end: beyond it the Lyapunov bound, shrunk by this, covers the motion.
EXACT_TAIL = 1e-3


class ExactDerivativeLimits(DerivativeLimits):
    """The margin of |x^(k)| <= limit_k along the one motion from X with y held (the module
    docstring): what the sampled-data governor checks. Same arguments as DerivativeLimits."""

    def __init__(self, gains, dim: int, limits: dict):
        super().__init__(gains, dim, limits)
        n = self.gains.size
        k = companion_matrix(self.gains)
        inverse = np.linalg.inv(self.p1)
        rows = np.array([np.eye(n)[order] if order < n else -self.gains for order, _ in sorted(limits.items())])
        mu = 0.5 / float(np.linalg.eigvalsh(self.p1)[-1])
        span = math.log(1.0 / EXACT_TAIL) / mu
        times = [0.0]
        while times[-1] < span:  # cell i's curvature term: D_i^2 e^{-mu t_i} <= EXACT_STEP^2
            times.append(times[-1] + EXACT_STEP * math.exp(0.5 * mu * times[-1]))
        #: (limits, grid, n) r_k e^{K t_i}.
        self.rows = np.stack([rows @ scipy.linalg.expm(k * t) for t in times], axis=1)
        curvature = np.array([math.sqrt(r @ k @ k @ inverse @ k.T @ k.T @ r) for r in rows])
        #: (limits,) what multiplies ||Z||_P1: the interpolation term and the tail's.
        self.slack = curvature * EXACT_STEP ** 2 / 8.0
        self.tail = self.scales * EXACT_TAIL

    def bounds(self, state: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(k,) upper bounds on sup over t >= 0 of |x^(k)(t)| along the motion towards y."""
        levels = np.asarray(state, float).reshape(self.gains.size, self.dim).copy()
        levels[0] -= y
        size = math.sqrt(max(0.0, float(np.einsum("ij,id,jd->", self.p1, levels, levels))))
        values = np.linalg.norm(self.rows @ levels, axis=2)  # (limits, grid)
        highest = np.maximum(values[:, :-1], values[:, 1:]).max(axis=1)
        # Both this and the Lyapunov bound hold: the smaller one is kept (order 1's is exact).
        return np.minimum(np.maximum(highest + self.slack * size, self.tail * size), self.scales * size)

    def margin(self, state: np.ndarray, y: np.ndarray) -> float:
        """min_k (limit_k - sup |x^(k)|): >= 0 keeps every limit along the held motion."""
        return float((self.limits - self.bounds(state, y)).min())


class LimitedPrediction:
    """A prediction whose clearance is min(its own, KAPPA * margin) (see the module docstring).

    Args:
        prediction: the motion range prediction the obstacles are measured with.
        limits: the DerivativeLimits kept.
        exact_when_held: True when the limits are all that is asked of the motion, so that a
            sampled-data governor may check them exactly along the held motion
            (``for_sampled_data``); False where the Lyapunov level bounds more than the limits
            say (a quadrotor's rotor forces need its jerk and snap bounded by the same level).
    """

    def __init__(self, prediction, limits: DerivativeLimits, exact_when_held: bool = False):
        self.base, self.limits = prediction, limits
        self.exact_when_held = bool(exact_when_held)
        self.name = getattr(prediction, "name", "custom")
        self.order, self.dim = getattr(prediction, "order", None), getattr(prediction, "dim", None)
        self.governor_lipschitz = max(float(getattr(prediction, "governor_lipschitz", 1.0)),
                                      KAPPA * limits.lipschitz)

    def for_sampled_data(self) -> LimitedPrediction:
        """The same limits checked exactly along the one held motion (ExactDerivativeLimits):
        what a sampled-data governor's commit-or-hold rule allows (the module docstring)."""
        limits = self.limits
        if isinstance(limits, ExactDerivativeLimits) or not self.exact_when_held:
            return self
        exact = ExactDerivativeLimits(limits.gains, limits.dim, dict(zip(limits.orders, limits.limits, strict=True)))
        return LimitedPrediction(self.base, exact)

    def motion_range(self, state, y):
        return self.base.motion_range(state, y)

    def set_clearance(self, world, state: np.ndarray, y: np.ndarray) -> float:
        clearance = float(self.base.set_clearance(world, state, y))
        if isinstance(self.limits, ExactDerivativeLimits) and \
                KAPPA * DerivativeLimits.margin(self.limits, state, y) >= clearance:
            return clearance  # the exact margin is at least the Lyapunov one: it cannot bind
        return min(clearance, KAPPA * self.limits.margin(state, y))

    def __getattr__(self, name):  # everything else (vertices, level, ...) is the base prediction's
        if name == "base":  # not yet set (a copy being made): no recursion
            raise AttributeError(name)
        return getattr(self.base, name)


def sampled_data_prediction(prediction):
    """The prediction a sampled-data governor's safety check uses: a LimitedPrediction's limits
    checked exactly along the held motion (``for_sampled_data``), any other prediction as it is."""
    return prediction.for_sampled_data() if isinstance(prediction, LimitedPrediction) else prediction
