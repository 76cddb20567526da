"""A carrot: a point moving along the path at a set speed, for a tracking controller to follow."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._validation import InputError, as_finite_matrix, check_positive_float


def path_point(path: np.ndarray, cumulative: np.ndarray, s: float) -> np.ndarray:
    """(d,) the point at arc length s along the path (clamped to [0, length])."""
    s = min(max(s, 0.0), float(cumulative[-1]))
    j = int(np.searchsorted(cumulative, s, side="right")) - 1
    j = min(max(j, 0), path.shape[0] - 2)
    length = cumulative[j + 1] - cumulative[j]
    t = 0.0 if length <= 0.0 else (s - cumulative[j]) / length
    return path[j] + t * (path[j + 1] - path[j])


class CarrotReference(LeafSystem):
    """A point at arc length s along the path, ds/dt = v (stopping at the goal).

    With ``max_lead`` the carrot waits for the robot: ds/dt = v clip(2 (1 - (e - lag) / max_lead), 0, 1)
    with e the distance from the carrot to the robot and ``lag`` the distance by which the
    robot's controller trails a reference moving at v anyway (kappa_1 v / kappa_0 for PhD
    control): full speed while the robot tracks as it would without obstacles, slower
    once it is held back by more than max_lead / 2, still at max_lead. So the carrot
    cannot run away from a robot a safety filter holds back; without max_lead it is
    the time-parametrised reference of constant-speed tracking.

    Continuous state: s (1,) [m].

    Input ports:
        robot_position: (d,) [m] (read only with max_lead).
    Output ports:
        carrot_position: (d,) [m] (no direct feedthrough).

    Args:
        path: (m, d) waypoints, m >= 2.
        speed: v > 0 [m/s].
        max_lead: None, or the lead beyond ``lag`` > 0 [m] at which the carrot stops.
        lag: the robot's tracking lag at speed v [m], >= 0.
    """

    def __init__(self, path, speed: float, max_lead: float | None = None, lag: float = 0.0):
        super().__init__()
        self.path = as_finite_matrix(path, "path")
        if self.path.shape[0] < 2:
            raise InputError(f"path must have at least 2 waypoints, got {self.path.shape[0]}")
        self.speed = check_positive_float(speed, "speed")
        self.max_lead = None if max_lead is None else check_positive_float(max_lead, "max_lead")
        if not (isinstance(lag, (int, float)) and 0.0 <= lag < math.inf):
            raise InputError(f"lag must be a finite number >= 0 [m], got {lag!r}")
        self.lag = float(lag)
        self.cumulative = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(self.path, axis=0), axis=1))])
        self.length = float(self.cumulative[-1])
        dim = self.path.shape[1]
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", dim)
        self.DeclareContinuousState(1)
        self.carrot_position_output = self.DeclareVectorOutputPort(
            "carrot_position", dim, self._calc_position, prerequisites_of_calc={self.xc_ticket()})

    def _calc_position(self, context, output: BasicVector) -> None:
        output.SetFromVector(path_point(self.path, self.cumulative, context.get_continuous_state_vector()[0]))

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        s = context.get_continuous_state_vector()[0]
        rate = self.speed if s < self.length else 0.0
        if rate and self.max_lead is not None:
            lead = np.linalg.norm(path_point(self.path, self.cumulative, s) - self.robot_position_input.Eval(context))
            rate *= min(1.0, max(0.0, 2.0 * (1.0 - (lead - self.lag) / self.max_lead)))
        derivatives.get_mutable_vector().SetAtIndex(0, rate)
