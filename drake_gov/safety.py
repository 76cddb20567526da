"""Safety assessment: the safety level sigma(X, y) of the predicted motion range.

sigma = max(0, set_clearance(M(X, y))) when x0 is in F, else 0. A motion range
contains the robot's current position (every prediction's set holds the whole
trajectory from now on), so set_clearance(M) > 0 already implies x0 in F and no
separate point query is needed: sigma = max(0, set_clearance(M)) exactly.

With a robust margin m (robust.margins: the true robot stays within m of the motion
range predicted from its estimate), the level is set_clearance(M) - m, the clearance
of M + B(m): set_clearance is the distance from M to the boundary of F (or a lower
bound of it), so it is >= m exactly when every point within m of M is in F.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._log import WarnOnce
from drake_gov._validation import InputError, as_finite_vector, check_positive_int
from drake_gov.geometry import SolverFailure
from drake_gov.robots.base import check_prediction


class SafetyAssessment(LeafSystem):
    """sigma(X, y): distance from the predicted motion range to the boundary of F.

    Input ports:
        robot_state: (state_size,) robot state X.
        governor_position: (d,) governor position y [m].
    Output ports:
        safety_level: (1,) sigma >= 0 [m]; 0 means unsafe (the governor stops);
            +inf in an empty, unbounded world.

    A numerical failure (``SolverFailure`` from a distance program or geometry
    query, a ``LinAlgError``) or a non-finite input or result gives sigma = 0
    (the safe side) and a warning logged once. Any other exception raised by
    the prediction is a bug and propagates.
    """

    def __init__(self, world, prediction, state_size: int | None = None, margin: float = 0.0):
        """
        Args:
            world: a World (or any drake_gov.geometry.WorldLike).
            prediction: a drake_gov.robots.Prediction.
            state_size: length of the robot state; None for order * d when the
                prediction has an ``order`` (an integrator-chain prediction).
            margin: m >= 0 [m] the motion range is grown by (a robust run's, robust.margins).
        """
        super().__init__()
        for member in ("dim", "robot_radius", "set_clearance"):
            if not hasattr(world, member):
                raise InputError(f"world must be a drake_gov.World (or WorldLike); "
                                 f"{type(world).__name__} has no {member}")
        check_prediction(prediction)
        dim = getattr(prediction, "dim", None)
        if dim is not None and dim != world.dim:
            raise InputError(f"prediction has dimension {dim} but the world has dimension {world.dim}")
        if state_size is None:
            if not hasattr(prediction, "order"):
                raise InputError("state_size is needed for a prediction without an order")
            state_size = int(prediction.order) * world.dim
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not 0.0 <= margin < math.inf:
            raise InputError(f"margin must be a finite number >= 0 [m], got {margin!r}")
        #: m [m]: every level is the clearance of M + B(m).
        self.margin = float(margin)
        self.world = world
        self.prediction = prediction
        self.dim = world.dim
        self.state_size = check_positive_int(state_size, "state_size")
        self.warn = WarnOnce("SafetyAssessment")
        self.robot_state_input = self.DeclareVectorInputPort("robot_state", self.state_size)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", self.dim)
        self._declare_more_inputs()
        # An output port is cached already: no separate cache entry.
        self.safety_level_output = self.DeclareVectorOutputPort(
            "safety_level", 1, self._calc_output, prerequisites_of_calc=self._prerequisites())

    def _declare_more_inputs(self) -> None:
        """A subclass's extra input ports (sensing.safety: the known map), declared before the output."""

    def _prerequisites(self) -> set:
        """The tickets safety_level depends on (narrow: no feedthrough from anything else)."""
        return {self.robot_state_input.ticket(), self.governor_position_input.ticket()}

    @property
    def warnings(self) -> list[str]:
        """Every distinct warning logged so far."""
        return list(self.warn.warnings)

    def safety_level(self, state, y) -> float:
        """sigma for a state (n*d,) and a governor position y (d,) (checked inputs)."""
        state = as_finite_vector(state, "state", self.state_size)
        y = as_finite_vector(y, "y", self.dim)
        return self.sigma(state, y)

    def sigma(self, state: np.ndarray, y: np.ndarray) -> float:
        """sigma for float arrays state (state_size,) and y (d,), unchecked: the
        simulation's own path (non-finite entries give 0 and a warning)."""
        clearance = self.clearance(state, y)
        return 0.0 if clearance is None else max(0.0, clearance)

    def clearance(self, state: np.ndarray, y: np.ndarray, world=None) -> float | None:
        """set_clearance(M(X, y)) [m] (negative inside an inflated obstacle), or None
        when it cannot be computed (a numerical failure or a non-finite input or
        result, logged once): callers treat None as unsafe. +inf in an empty,
        unbounded world. Unchecked float arrays state (state_size,) and y (d,);
        ``world``: measure in this WorldLike instead (a sensed world's known map)."""
        value = self._guarded(state, y, self._set_clearance, world, "safety level set to 0 (the governor stops)")
        return value - self.margin if self.margin and value is not None else value

    def _set_clearance(self, state: np.ndarray, y: np.ndarray, world) -> float:
        return float(self.prediction.set_clearance(self.world if world is None else world, state, y))

    def _guarded(self, state: np.ndarray, y: np.ndarray, measure, argument, then: str) -> float | None:
        """``measure(state, y, argument)``, or None (with a warning, once, ending in ``then``) for
        a non-finite input, a numerical failure (SolverFailure, LinAlgError) or a NaN result: the
        one place every safety check's failures become "unsafe"; anything else propagates."""
        # One dot product each, not isfinite's two calls: NaN or inf anywhere makes it non-finite
        # (so does a state beyond 1e154, which no robot has: the safe side, and said so).
        if not math.isfinite(float(state @ state) + float(y @ y)):
            self.warn("nonfinite", f"non-finite state or governor position; {then}")
            return None
        try:
            value = measure(state, y, argument)
        except (SolverFailure, np.linalg.LinAlgError) as error:
            self.warn("solver", f"distance computation failed ({error}); {then}")
            return None
        if value is not None and math.isnan(value):
            self.warn("nan", f"safety level came out NaN; {then}")
            return None
        return value

    def clearance_at(self, state: np.ndarray, y: np.ndarray, t: float) -> float | None:
        """``clearance`` of a check made at time t [s]: the same in a static world (a moving
        world's assessment, sliced_safety.MovingSafetyAssessment, measures over its horizon)."""
        return self.clearance(state, y)

    def declare_governor_inputs(self, governor):
        """Declares on a SampledDataGovernor the input ports its checks need beyond robot_state
        and returns a reader of them (``reader(context) -> inputs``), or None: none needed here
        (a sensed assessment needs the known map: sensing.safety)."""
        return None

    def clearance_with(self, inputs, state: np.ndarray, y: np.ndarray, t: float) -> float | None:
        """``clearance_at`` given the inputs ``declare_governor_inputs``' reader read."""
        return self.clearance_at(state, y, t)

    def _calc_output(self, context, output: BasicVector) -> None:
        output.SetAtIndex(
            0, self.sigma(self.robot_state_input.Eval(context), self.governor_position_input.Eval(context)))

