"""Margins that keep a motion range certificate true for a robot the model does not describe exactly.

The integrator chain under PhD control (robots.phd), with the governor position y held and the
state measured with error, in the workspace R^d:

    x^(n) = u + w,   u = -sum_i kappa_i x^(i) + kappa_0 y,   ||w(t)|| <= wbar for all t,
    the governor sees Xhat with ||Xhat - X|| <= delta (the whole stacked state, 2-norm).

Write the closed loop as dX/dt = A (X - E y) + G w with A = K kron I_d (K the companion matrix),
E the position slots, G = b kron I_d the highest-derivative slots (b = e_n), and C = c^T kron I_d
the position rows (c = e_1).

**Disturbance.** From X(t0) with y held, X(t) - E y = e^{A(t - t0)}(X(t0) - E y) + the
convolution of e^{A s} G with w, so x(t) = x_nom(t) + e(t) with x_nom the undisturbed motion and

    e(t) = int_0^(t - t0) h(s) w(t - s) ds,   h(s) = c^T e^{K s} b   (a scalar: A is K kron I_d),

hence ||e(t)|| <= wbar int_0^inf |h(s)| ds = wbar gamma for every t >= t0. gamma is also the
smallest such number (w = wbar sign(h(t - s)) u for a unit u attains it as t grows), and gamma >=
|int h| = 1/kappa_0, the DC gain, with equality when h >= 0 (real roots: h is then a convolution
of decaying exponentials). ``disturbance_gain`` computes gamma from above with a certified error:
- tail: P with K^T P + P K = -I gives d/dt ||z||_P^2 = -||z||^2 <= -||z||_P^2 / lambda_max(P) for
  z(s) = e^{K s} b, so ||z(s)||_P <= e^{-mu (s - S)} ||z(S)||_P, mu = 1 / (2 lambda_max(P)), and
  |h(s)| <= ||c||_(P^-1) ||z(s)||_P (Cauchy-Schwarz in the P inner product): int_S^inf |h| <=
  ||c||_(P^-1) ||z(S)||_P / mu;
- on [0, S], cells of width D: linear interpolation of h is within D^2/8 max|h''| of h and |the
  interpolant| is at most the interpolant of |h|, so each cell's int |h| is at most the trapezoid
  of |h| plus D^3 max|h''| / 8, with |h''(s)| <= ||K^T K^T c||_(P^-1) ||z(a)||_P on a cell that
  starts at a (the P-norm never grows); D is chosen from the envelope ||b||_P e^{-mu s} so that the
  corrections sum to at most half the tolerance.

**Estimation error.** The governor predicts from Xhat; the nominal futures from X and Xhat differ
by C e^{A s}(X - Xhat), of norm at most beta delta with beta = sup_(s >= 0) ||c^T e^{K s}||_2 >= 1
(s = 0). ``estimation_gain`` maximises f(s) = ||v(s)||, v(s) = e^{K^T s} c, by branch and bound:
with Q from K Q + Q K^T = -I, f(s) <= ||v(s)||_Q / sqrt(lambda_min(Q)) decays at rate
1/(2 lambda_max(Q)), so the supremum is reached before the time S where that bound falls below
f(0) = 1; on a cell [a, b] of [0, S], g = f^2 has |g''| <= 4 ||K||^2 ||v(a)||_Q^2 / lambda_min(Q),
so g exceeds the larger of g(a), g(b) by at most (b - a)^2 / 8 of that; cells whose bound is above
the best value found (times 1 + TOLERANCE) are split until none is.

**The robust certificate.** Together: every position the true robot reaches from X(t0) with y
held lies in M(Xhat(t0), y) + B(wbar gamma + beta delta), whatever M's prediction is (it contains
the nominal motion from Xhat). The sampled-data governor's commit-or-hold rule (governor.py)
then keeps the true robot in the free space at all times when it accepts an update y' only if
that set is clear, i.e. set_clearance(M(Xhat, y')) >= wbar gamma + beta delta (safety.py's
margin): between updates the robot moves towards the accepted y' from the state it was checked
at; a held y keeps the certificate of the update that accepted it, which covers the whole
disturbed future while y stays held (the bound on e(t) holds for every t >= t0, not only over
one period). **Latency.** The state reaches the governor tau_1 late and the reference reaches the controller
tau_2 late, tau_1 + tau_2 <= T (the period). At t_k the governor reads Xhat(t_k - tau_1); over
[t_k - tau_1, t_k + tau_2] the controller follows y_k (chosen at t_(k-1), applied from t_(k-1) +
tau_2, and the interval ends before the next switch because tau_1 + tau_2 <= T), so the governor
predicts Xtilde = E y_k + e^{A (tau_1 + tau_2)}(Xhat - E y_k), the nominal state when a reference
chosen now takes effect, and checks M(Xtilde, y') grown by the same margin. The margin does not
grow: the nominal motion from Xtilde with y' after t_k + tau_2 is the nominal motion from Xhat
with y_k then y', the state error's effect C e^{A (t + tau)}(X - Xhat) is still at most beta
delta (the supremum over t >= tau is at most the one over t >= 0), and the disturbance's effect
is one convolution from t_k - tau_1 on, at most gamma wbar (the references do not enter it: the
closed loop is linear). Until t_k + tau_2 the robot follows y_k, inside y_k's certificate; a held
y_k changes nothing. In the simulation a SampleHold reads the state tau_1 before each update and
another switches the controller's reference tau_2 after it (robust.systems).

The same holds in an unknown world, with the free space replaced by the known space K_t (the
certificate puts the grown motion range inside K_(t_k), which lies in the static free space;
a noisy sensor's scans are eroded first: sensing.known); with latency the known-space check
asks whether y, which every motion range holds, is inside K (sensing.safety's anchor_at_goal).

Among moving obstacles (sliced_safety, Robust) the same margin grows every slice's set, and the
rest-speed condition adds the disturbance's part of the speed (velocity_disturbance_gain) and the
state error's; with latency the slices start at t_k + tau_2 from the predicted state and the
obstacles are known as of t_k - tau_1 (sliced_safety, Latency). Sensor noise is not covered there yet.

**Unicycles: wheel slip** (forward control, the ball prediction M(X, y) = B(g, ||x - g||), g = y;
robots.unicycle). The wheels realise v (1 + eta_v(t)) and omega (1 + eta_omega(t)) for the commanded
(v, omega), any eta_omega and any eta_v > -1 (``slip`` < 1 bounds |eta|; the sign is all that is
needed). With d = ||g - x|| and phi the angle from the heading to g, d' = -v (1 + eta_v) cos phi, and
forward control commands v = s k_v max(0, d cos phi) >= 0 (s > 0 the speed limits' scale), which is
0 unless cos phi > 0; so d' <= 0 at every instant, whatever the heading does: the robot stays in
B(g, d(t_0)) while y is held. The certificate needs no margin for slip (with a state error it keeps
delta, as above), the sampled-data governor's commit-or-hold rule applies unchanged, and a held y
keeps its ball. Not covered: a slip of 1 or more (the wheels could stop or reverse: then d' may be
positive), sideways skid (a velocity across the heading: d' gains a term of either sign), the other
predictions (each uses the nominal heading dynamics), headway control (its v changes sign). Among
moving obstacles the future's bounds take the slip's slowest decay (futures, Wheel slip: it needs
(1 - eta_bar) k_omega > (1 + eta_bar) k_v). The commanded limits hold; the realised speed may exceed
them by the factor 1 + eta_v.

What it does not cover: the continuous-time governor (its integrator-step
proof uses that the robot's own motion never lowers sigma, false under a disturbance), and the
derivative limits of robots.limits (kept along the nominal motion only).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.linalg import expm, solve_continuous_lyapunov

from drake_gov.robots.phd import check_hurwitz_gains, companion_matrix

#: Relative accuracy of gamma and beta: both are upper bounds, within it of the true values where
#: MAX_CELLS allows (gamma of the paper's roots of order 6 is within 5e-6).
TOLERANCE = 1e-7
#: Samples computed per block of propagators (their product with e^{K D} is exact arithmetic's).
BLOCK = 256
#: The most cells of gamma's quadrature (a loose bound stays rigorous: it is only less tight).
MAX_CELLS = 1 << 20
#: beta's first grid, and how many parts each cell it cannot yet rule out is split into.
COARSE_CELLS = 4096
SPLIT = 16
#: Gains whose gamma and beta are kept per process (a campaign's few robots).
CACHED = 64


def _lyapunov(matrix: np.ndarray) -> np.ndarray:
    """P with matrix^T P + P matrix = -I (symmetric, positive definite for a Hurwitz matrix)."""
    p = solve_continuous_lyapunov(matrix.T, -np.eye(matrix.shape[0]))
    return 0.5 * (p + p.T)


def _norm(vector: np.ndarray, weight: np.ndarray) -> float:
    return math.sqrt(float(vector @ weight @ vector))


def _orbit(matrix: np.ndarray, start: np.ndarray, step: float, count: int) -> np.ndarray:
    """(count, n) e^{matrix k step} start for k = 0..count-1, in blocks of BLOCK."""
    inner = np.empty((BLOCK, start.size))
    inner[0] = start
    one = expm(matrix * step)
    for k in range(1, BLOCK):
        inner[k] = one @ inner[k - 1]
    jump = expm(matrix * step * BLOCK)
    blocks = [inner]
    while len(blocks) * BLOCK < count:
        blocks.append(blocks[-1] @ jump.T)
    return np.concatenate(blocks)[:count]


@functools.lru_cache(maxsize=CACHED)
def _cached_gain(gains: tuple, which: str) -> float:
    return {"gamma": disturbance_gain, "beta": estimation_gain, "gamma_v": velocity_disturbance_gain}[which](gains)


def disturbance_gain(gains) -> float:
    """gamma = int_0^inf |c^T e^{K s} b| ds from above (module docstring), within TOLERANCE.

    ||x(t) - x_nom(t)|| <= gamma wbar for an input disturbance ||w|| <= wbar, y held.

    Args:
        gains: (n,) PhD gains kappa_0..kappa_(n-1) (Hurwitz).

    Returns:
        gamma [s^n] (1/kappa_0 when every root is real).
    """
    gains = check_hurwitz_gains(gains)
    floor = 1.0 / gains[0]  # gamma >= 1/kappa_0: the tolerance is relative to it
    return max(floor, _response_integral(gains, 0, TOLERANCE * floor))


def velocity_disturbance_gain(gains) -> float:
    """gamma_v from above: ||x'(t) - x_nom'(t)|| <= gamma_v wbar for an input disturbance ||w|| <=
    wbar, y held, at every t (sliced_safety: a disturbed robot's speed after the horizon).

    For n = 1, x' - x_nom' = w - kappa_0 e with ||e|| <= wbar / kappa_0: gamma_v = 2. For n >= 2 the
    velocity is the error state's second slot, int_0^t (e_2^T e^{K s} b) w(t - s) ds (its first slot
    e_1^T b = 0 adds no w(t) term), so gamma_v = int_0^inf |e_2^T e^{K s} b| ds, computed as gamma
    is (an upper bound whatever its tolerance; within about 1e-5 of it relative).

    Args:
        gains: (n,) PhD gains kappa_0..kappa_(n-1) (Hurwitz).

    Returns:
        gamma_v [s^(n - 1)].
    """
    gains = check_hurwitz_gains(gains)
    if gains.size == 1:
        return 2.0
    # The tolerance in the integral's units (s^(n - 1)), scaled by kappa_0^(-(n - 1) / n): the size
    # of gamma_v for equal roots. Tighter would hit MAX_CELLS without gaining (tests: within 1e-4).
    return _response_integral(gains, 1, TOLERANCE * (1.0 / gains[0]) ** ((gains.size - 1) / gains.size))


def _response_integral(gains: np.ndarray, row: int, tol: float) -> float:
    """int_0^inf |e_row^T e^{K s} b| ds from above, within about ``tol`` (module docstring's
    quadrature: trapezoids with their interpolation error, and a Lyapunov tail)."""
    k = companion_matrix(gains)
    n = gains.size
    c, b = np.eye(n)[row], np.eye(n)[-1]
    p = _lyapunov(k)
    p_inv = np.linalg.inv(p)
    mu = 0.5 / float(np.linalg.eigvalsh(p)[-1])
    scale = _norm(c, p_inv)
    curvature = _norm(k.T @ k.T @ c, p_inv) * _norm(b, p)
    step = math.sqrt(8.0 * mu * 0.5 * tol / curvature)  # half the tolerance for the cells
    # The a-priori tail bound scale ||b||_P e^{-mu S} / mu <= tol / 2 gives S.
    span = max(0.0, math.log(2.0 * scale * _norm(b, p) / (mu * tol)) / mu)
    cells = max(1, math.ceil(span / step))
    if cells > MAX_CELLS:
        cells = MAX_CELLS
        step = span / cells
    z = _orbit(k, b, step, cells + 1)
    h = np.abs(z[:, row])
    trapezoid = step * (float(h.sum()) - 0.5 * (h[0] + h[-1]))
    # Each cell's |h''| <= ||K^T K^T c||_(P^-1) ||z(a)||_P at its start a (the P-norm never grows).
    starts = np.sqrt(np.maximum(np.einsum("ij,jk,ik->i", z[:-1], p, z[:-1]), 0.0))  # >= 0 once it underflows
    interpolation = step ** 3 / 8.0 * _norm(k.T @ k.T @ c, p_inv) * float(starts.sum())
    tail = scale * math.sqrt(max(float(z[-1] @ p @ z[-1]), 0.0)) / mu
    bound = trapezoid + interpolation + tail
    if not math.isfinite(bound):  # a bug, not a numerical failure of a run: the gains were checked
        raise ArithmeticError(f"the response integral came out {bound} for gains {gains}")
    return bound


def estimation_gain(gains) -> float:
    """beta = sup_(s >= 0) ||c^T e^{K s}||_2 from above (module docstring), within TOLERANCE.

    ||x_nom(t; X) - x_nom(t; Xhat)|| <= beta ||X - Xhat|| for every t, y held.

    Args:
        gains: (n,) PhD gains kappa_0..kappa_(n-1) (Hurwitz).

    Returns:
        beta >= 1 (dimensionless when the state error is measured in one norm).
    """
    gains = check_hurwitz_gains(gains)
    k = companion_matrix(gains)
    c = np.eye(gains.size)[0]
    q = _lyapunov(k.T)  # K Q + Q K^T = -I: the Lyapunov matrix of v' = K^T v
    eig = np.linalg.eigvalsh(q)
    envelope = _norm(c, q) / math.sqrt(eig[0])  # ||v(s)|| <= envelope e^{-s / (2 lambda_max(Q))}
    if envelope <= 1.0:
        return 1.0
    span = 2.0 * eig[-1] * math.log(envelope)  # beyond it ||v|| < 1 = ||v(0)||
    # g = ||v||^2 has g'' = 2 ||K^T v||^2 + 2 v^T K^T K^T v, and on a cell [a, b] ||v(s)|| <=
    # ||v(a)||_Q / sqrt(lambda_min(Q)) (the Q-norm never grows), so |g''| <= 4 ||K||^2 ||v(a)||_Q^2 /
    # lambda_min(Q) there, and g exceeds its linear interpolant by at most (b - a)^2 / 8 of that.
    # Cells whose bound is above the best value found are split (branch and bound).
    weight = 4.0 * float(np.linalg.norm(k, 2)) ** 2 / eig[0]
    step = span / COARSE_CELLS
    points = _orbit(k.T, c, step, COARSE_CELLS + 1)[None]  # (cells, points per cell, n)
    best = 1.0
    while True:
        g = np.einsum("cpi,cpi->cp", points, points)
        best = max(best, float(g.max()))
        firsts, lows, highs = points[:, :-1].reshape(-1, c.size), g[:, :-1].ravel(), g[:, 1:].ravel()
        curvature = weight * np.einsum("ij,jk,ik->i", firsts, q, firsts)
        firsts = firsts[np.maximum(lows, highs) + step * step * curvature / 8.0 > best * (1.0 + TOLERANCE)]
        if firsts.shape[0] == 0:
            return math.sqrt(best * (1.0 + TOLERANCE))
        step /= SPLIT
        one = expm(k.T * step)
        inner = [firsts]
        for _ in range(SPLIT):
            inner.append(inner[-1] @ one.T)
        points = np.stack(inner, axis=1)


def chain_margin(gains, disturbance: float, state_error: float) -> float:
    """wbar gamma + beta delta [m]: how far the true robot may be from the motion range
    predicted from its estimate (module docstring), for a chain with these PhD gains."""
    key = tuple(float(g) for g in check_hurwitz_gains(gains))
    margin = 0.0
    if disturbance > 0.0:
        margin += disturbance * _cached_gain(key, "gamma")
    if state_error > 0.0:
        margin += state_error * _cached_gain(key, "beta")
    return margin


def chain_velocity_gain(gains) -> float:
    """gamma_v (velocity_disturbance_gain) for these PhD gains, cached per process."""
    return _cached_gain(tuple(float(g) for g in check_hurwitz_gains(gains)), "gamma_v")
