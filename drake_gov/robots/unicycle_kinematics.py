"""The unicycle's goal geometry and control laws as plain functions (no Drake):
what the controller, the predictions and the plots share.

With x the position, theta the heading, d = ||g - x|| and phi the signed angle
from the heading to the goal g (see drake_gov.robots.unicycle for the laws).
"""

from __future__ import annotations

import numpy as np

from drake_gov._validation import InputError

CONTROLLERS = ("forward", "headway")


def goal_geometry(state: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
    """(d, phi): the distance to the goal and the signed angle from the heading to it."""
    rel = goal - state[:2]
    c, s = np.cos(state[2]), np.sin(state[2])
    along, across = c * rel[0] + s * rel[1], -s * rel[0] + c * rel[1]
    return float(np.hypot(rel[0], rel[1])), float(np.arctan2(across, along))


def command(controller: str, state: np.ndarray, goal: np.ndarray, k_v: float, k_omega: float,
            k_r: float, epsilon: float) -> np.ndarray:
    """(v, omega) of forward or adaptive headway control (see the module docstring)."""
    d, phi = goal_geometry(state, goal)
    if d == 0.0:
        return np.zeros(2)
    if controller == "forward":
        return np.array([k_v * max(0.0, d * np.cos(phi)), k_omega * phi])
    c = np.cos(phi)
    return np.array([k_r * d * (c - epsilon) / (1.0 - epsilon * c), k_r / epsilon * np.sin(phi)])


def check_controller(controller) -> str:
    if controller not in CONTROLLERS:
        raise InputError(f"controller must be one of {CONTROLLERS}, got {controller!r}")
    return controller


def check_epsilon(epsilon) -> float:
    try:
        value = float(epsilon)
    except (TypeError, ValueError):
        raise InputError(f"epsilon must be a number in (0, 1), got {epsilon!r}") from None
    if not 0.0 < value < 1.0:
        raise InputError(f"epsilon must be in (0, 1) (the headway distance is epsilon d), got {epsilon!r}")
    return value


def limit_speeds(u: np.ndarray, max_speed: float | None, max_turn_rate: float | None) -> np.ndarray:
    """(v, omega) scaled by one common factor s = min(1, v_max/|v|, omega_max/|omega|).

    Scaling both by the same s > 0 is a change of time along the same closed-loop
    path (d/dtau = s d/dt): the robot drives the very same curve towards a fixed goal,
    only slower. Every motion prediction holds the path, not the timing, so each one
    stays valid unchanged (tests/test_unicycle.py checks the path is the same).
    """
    scale = 1.0
    if max_speed is not None and abs(u[0]) > max_speed:
        scale = max_speed / abs(u[0])
    if max_turn_rate is not None and abs(u[1]) > max_turn_rate:
        scale = min(scale, max_turn_rate / abs(u[1]))
    return u * scale if scale < 1.0 else u

