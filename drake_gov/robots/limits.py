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
        self.limits, self.scales = [], []
        for k, limit in sorted(limits.items()):
            if not 1 <= k <= n:
                raise InputError(f"a limit on derivative {k} needs an order of at least {k} (this chain's is {n})")
            if not (isinstance(limit, (int, float)) and 0 < limit < math.inf):
                raise InputError(f"the limit on derivative {k} must be a number > 0, got {limit!r}")
            scale = math.sqrt(inverse[k, k]) if k < n else math.sqrt(self.gains @ inverse @ self.gains)
            self.limits.append(float(limit))
            self.scales.append(scale)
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


class LimitedPrediction:
    """A prediction whose clearance is min(its own, KAPPA * margin) (see the module docstring)."""

    def __init__(self, prediction, limits: DerivativeLimits):
        self.base, self.limits = prediction, limits
        self.name = getattr(prediction, "name", "custom")
        self.order, self.dim = getattr(prediction, "order", None), getattr(prediction, "dim", None)
        self.governor_lipschitz = max(float(getattr(prediction, "governor_lipschitz", 1.0)),
                                      KAPPA * limits.lipschitz)

    def motion_range(self, state, y):
        return self.base.motion_range(state, y)

    def set_clearance(self, world, state: np.ndarray, y: np.ndarray) -> float:
        return min(float(self.base.set_clearance(world, state, y)), KAPPA * self.limits.margin(state, y))

    def __getattr__(self, name):  # everything else (vertices, level, ...) is the base prediction's
        if name == "base":  # not yet set (a copy being made): no recursion
            raise AttributeError(name)
        return getattr(self.base, name)
