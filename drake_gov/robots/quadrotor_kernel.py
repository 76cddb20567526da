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
def chain_state(state, thrust, start, mass, gravity):
    """(12,) (p, p', p'', p''') of a plant state (12,) and (f, f')."""
    R = rotation(state[3], state[4], state[5])
    omega = body_rates(state[3], state[4], state[9:12])
    b3 = R[:, 2]
    out = np.empty(12)
    out[:3] = state[:3] + start
    out[3:6] = state[6:9]
    out[6:9] = thrust[0] * b3 / mass
    out[8] -= gravity
    out[9:12] = (thrust[1] * b3 + thrust[0] * (R @ _cross_e3(omega))) / mass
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
    gyroscopic = -np.cross(omega, inertia @ omega)
    s_matrix = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    # yaw'' = row . (alpha_N - M' rpy'): M' rpy' from the axes' rates.
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    r_dot, p_dot, y_dot = rates[0], rates[1], rates[2]
    m_dot = r_dot * np.array([-sy * cp * y_dot - cy * sp * p_dot, cy * cp * y_dot - sy * sp * p_dot, -cp * p_dot]) \
        + p_dot * np.array([-cy * y_dot, -sy * y_dot, 0.0])
    row = np.array([cy * sp / cp, sy * sp / cp, 1.0])
    base = -(row @ m_dot)
    rs_i = R @ s_matrix @ inverse_inertia
    ri = R @ inverse_inertia
    a = np.empty(4)
    a[:3] = (2.0 * f_dot * (R @ _cross_e3(omega)) + f * (R @ np.cross(omega, _cross_e3(omega)))
             + f * (rs_i @ gyroscopic)) / mass
    a[3] = base + row @ (ri @ gyroscopic)
    b = np.zeros((4, 4))
    b[:3, 0] = R[:, 2] / mass
    b[:3, 1:] = f / mass * rs_i
    b[3, 1:] = row @ ri
    v = np.empty(4)
    v[:3] = snap
    v[3] = -yaw_gains[0] * yaw - yaw_gains[1] * rates[2]
    w_tau = np.linalg.solve(b, v - a)
    forces = np.array([f, w_tau[1], w_tau[2], w_tau[3]])
    return unmix @ forces, w_tau[0], True
