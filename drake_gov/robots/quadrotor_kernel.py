"""The quadrotor's feedback linearization compiled: the same equations as
FeedbackLinearization.decoupling (which uses Drake's RollPitchYaw and is kept as the
reference: tests/test_quadrotor.py compares the two at random states).

Why compiled (numba): the law runs at every integrator stage; with Drake's RollPitchYaw
calls and small numpy products it cost about 90 us in Python (forest3d: 14x real time),
compiled a few microseconds.

Closed forms for Drake's roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll)): the body rates
omega_B = (r' - sp y', cr p' + sr cp y', -sr p' + cr cp y'); the world angular velocity
omega_N = M rpy' with M's columns the roll axis (cy cp, sy cp, -sp), the pitch axis
(-sy, cy, 0) and e3, so yaw'' = row . (alpha_N - M' rpy') with row = (cy tp, sy tp, 1).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def rotation(roll, pitch, yaw):
    """R = Rz(yaw) Ry(pitch) Rx(roll) (3, 3)."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), \
        math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


@njit(cache=True)
def body_rates(roll, pitch, rates):
    """omega_B (3,) from the rpy rates."""
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    r, p, y = rates[0], rates[1], rates[2]
    return np.array([r - sp * y, cr * p + sr * cp * y, -sr * p + cr * cp * y])


@njit(cache=True)
def _cross_e3(v):
    """v x e3."""
    return np.array([v[1], -v[0], 0.0])


@njit(cache=True)
def _mat_vec(m, v):
    """m (r, c) @ v (c,). Why by hand here and below: numba's ``@`` and np.cross compile for
    0.6 s each per shape (BLAS wrappers); these loops compile in milliseconds."""
    out = np.zeros(m.shape[0])
    for i in range(m.shape[0]):
        for k in range(m.shape[1]):
            out[i] += m[i, k] * v[k]
    return out


@njit(cache=True)
def _vec_mat(v, m):
    """v (r,) @ m (r, c)."""
    out = np.zeros(m.shape[1])
    for k in range(m.shape[1]):
        for i in range(m.shape[0]):
            out[k] += v[i] * m[i, k]
    return out


@njit(cache=True)
def _mat_mat(a, b):
    """a (r, s) @ b (s, c)."""
    out = np.zeros((a.shape[0], b.shape[1]))
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            for j in range(b.shape[1]):
                out[i, j] += a[i, k] * b[k, j]
    return out


@njit(cache=True)
def _cross(a, b):
    """a x b (3,)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@njit(cache=True)
def _solve(matrix, rhs):
    """matrix^-1 rhs by Gaussian elimination with partial pivoting (matrix (n, n) invertible).

    Why by hand: numba's np.linalg.solve (LAPACK's gesv) takes about 4.5 s to compile, on every
    machine's first run; this 4 x 4 system's answer differs from LAPACK's only in rounding."""
    n = rhs.shape[0]
    m = matrix.copy()
    x = rhs.copy()
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(m[row, col]) > abs(m[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(n):
                m[col, k], m[pivot, k] = m[pivot, k], m[col, k]
            x[col], x[pivot] = x[pivot], x[col]
        for row in range(col + 1, n):
            factor = m[row, col] / m[col, col]
            for k in range(col, n):
                m[row, k] -= factor * m[col, k]
            x[row] -= factor * x[col]
    for row in range(n - 1, -1, -1):
        total = x[row]
        for k in range(row + 1, n):
            total -= m[row, k] * x[k]
        x[row] = total / m[row, row]
    return x


@njit(cache=True)
def chain_state(state, thrust, start, mass, gravity):
    """(12,) (p, p', p'', p''') of a plant state (12,) and (f, f')."""
    R = rotation(state[3], state[4], state[5])
    omega = body_rates(state[3], state[4], state[9:12])
    turn = _mat_vec(R, _cross_e3(omega))
    out = np.empty(12)
    # Element by element: numba compiles each slice assignment for about 0.8 s.
    for i in range(3):
        out[i] = state[i] + start[i]
        out[3 + i] = state[6 + i]
        out[6 + i] = thrust[0] * R[i, 2] / mass
        out[9 + i] = (thrust[1] * R[i, 2] + thrust[0] * turn[i]) / mass
    out[8] -= gravity
    return out


@njit(cache=True)
def command(state, thrust, y, start, gains, mass, gravity, inertia, inverse_inertia, unmix, yaw_gains):
    """(u (4,), w, ok): propeller forces and f'' making p'''' the PhD law towards y and
    psi'' the yaw hold; ok False where B is singular (|f cos roll| or |cos pitch| tiny)."""
    roll, pitch, yaw = state[3], state[4], state[5]
    f, f_dot = thrust[0], thrust[1]
    out_u = np.zeros(4)
    if abs(f * math.cos(roll)) < 1e-6 or abs(math.cos(pitch)) < 1e-6:
        return out_u, 0.0, False
    chain = chain_state(state, thrust, start, mass, gravity)
    snap = gains[0] * (y - chain[:3])
    for k in range(1, 4):
        snap -= gains[k] * chain[3 * k:3 * k + 3]
    R = rotation(roll, pitch, yaw)
    rates = state[9:12]
    omega = body_rates(roll, pitch, rates)
    gyroscopic = -_cross(omega, _mat_vec(inertia, omega))
    s_matrix = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    # yaw'' = row . (alpha_N - M' rpy'): M' rpy' from the axes' rates.
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    r_dot, p_dot, y_dot = rates[0], rates[1], rates[2]
    m_dot = r_dot * np.array([-sy * cp * y_dot - cy * sp * p_dot, cy * cp * y_dot - sy * sp * p_dot, -cp * p_dot]) \
        + p_dot * np.array([-cy * y_dot, -sy * y_dot, 0.0])
    row = np.array([cy * sp / cp, sy * sp / cp, 1.0])
    base = -np.dot(row, m_dot)
    rs_i = _mat_mat(_mat_mat(R, s_matrix), inverse_inertia)
    ri = _mat_mat(R, inverse_inertia)
    top = (2.0 * f_dot * _mat_vec(R, _cross_e3(omega)) + f * _mat_vec(R, _cross(omega, _cross_e3(omega)))
           + f * _mat_vec(rs_i, gyroscopic)) / mass
    bottom = _vec_mat(row, ri)
    a = np.empty(4)
    b = np.zeros((4, 4))
    v = np.empty(4)
    for i in range(3):  # element by element, as in chain_state
        a[i] = top[i]
        b[i, 0] = R[i, 2] / mass
        for j in range(3):
            b[i, 1 + j] = f / mass * rs_i[i, j]
        b[3, 1 + i] = bottom[i]
        v[i] = snap[i]
    a[3] = base + np.dot(row, _mat_vec(ri, gyroscopic))
    v[3] = -yaw_gains[0] * yaw - yaw_gains[1] * rates[2]
    w_tau = _solve(b, v - a)
    forces = np.array([f, w_tau[1], w_tau[2], w_tau[3]])
    return _mat_vec(unmix, forces), w_tau[0], True
