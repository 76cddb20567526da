"""Safety assessment: the safety level sigma(X, y) of the predicted motion range.

sigma = max(0, set_clearance(M(X, y))) when x0 is in F, else 0. The position
x0 lies in M(X, y) for both predictions (it is a simplex vertex; X itself lies
in the Lyapunov ellipsoid), so set_clearance(M) > 0 already implies x0 in F and
no separate point query is needed: sigma = max(0, set_clearance(M)) exactly.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_gov._log import WarnOnce
from drake_gov._validation import as_finite_vector
from drake_gov.world import SolverFailure, World


class SafetyAssessment(LeafSystem):
    """sigma(X, y): distance from the predicted motion range to the boundary of F.

    Input ports:
        state: (n*d,) robot state X.
        governor: (d,) governor position y [m].
    Output ports:
        safety_level: (1,) sigma >= 0 [m]; 0 means unsafe (the governor stops).

    A distance solver that fails, or non-finite inputs, give sigma = 0 (the
    safe side) and a warning logged once; nothing raises mid-simulation.
    """

    def __init__(self, world: World, prediction):
        """
        Args:
            world: the World (obstacles, workspace, robot radius).
            prediction: a LyapunovEllipsoid, VandermondeSimplex, or any object
                with ``order``, ``motion_range`` and ``set_clearance(world, state, y)``.
        """
        super().__init__()
        if not isinstance(world, World):
            raise ValueError(f"world must be a drake_gov.World, got {type(world).__name__}")
        for attribute in ("order", "motion_range", "set_clearance"):
            if not hasattr(prediction, attribute):
                raise ValueError(f"prediction must have {attribute}; got {prediction!r}")
        dim = getattr(prediction, "dim", None)
        if dim is not None and dim != world.dim:
            raise ValueError(f"prediction has dimension {dim} but the world has dimension {world.dim}")
        self.world = world
        self.prediction = prediction
        self.dim = world.dim
        self.order = int(prediction.order)
        self.warn = WarnOnce("SafetyAssessment")
        self.set_name("safety")
        self.state_input = self.DeclareVectorInputPort("state", self.order * self.dim)
        self.governor_input = self.DeclareVectorInputPort("governor", self.dim)
        self._sigma_cache = self.DeclareCacheEntry(
            "safety level sigma(X, y)",
            ValueProducer(allocate=lambda: AbstractValue.Make(BasicVector(1)), calc=self._calc_cache),
            {self.state_input.ticket(), self.governor_input.ticket()})
        self.safety_level_output = self.DeclareVectorOutputPort(
            "safety_level", 1, self._calc_output,
            prerequisites_of_calc={self._sigma_cache.ticket()})

    def safety_level(self, state, y) -> float:
        """sigma for a state (n*d,) and a governor position y (d,) (checked inputs)."""
        state = as_finite_vector(state, "state", self.order * self.dim)
        y = as_finite_vector(y, "y", self.dim)
        return self._sigma(state, y)

    def _sigma(self, state: np.ndarray, y: np.ndarray) -> float:
        if not (np.all(np.isfinite(state)) and np.all(np.isfinite(y))):
            self.warn("nonfinite", "non-finite state or governor position; safety level set to 0 "
                      "(the governor stops)")
            return 0.0
        try:
            clearance = self.prediction.set_clearance(self.world, state, y)
        except (SolverFailure, RuntimeError, ValueError, np.linalg.LinAlgError) as error:
            self.warn("solver", f"distance computation failed ({error}); safety level set to 0 "
                      "(the governor stops)")
            return 0.0
        if not np.isfinite(clearance):
            if clearance == np.inf:  # an empty, unbounded world: nothing to hit
                return float(clearance)
            self.warn("nan", "safety level came out NaN; set to 0 (the governor stops)")
            return 0.0
        return max(0.0, float(clearance))

    def _calc_cache(self, context, value) -> None:
        value.get_mutable_value().SetAtIndex(
            0, self._sigma(self.state_input.Eval(context), self.governor_input.Eval(context)))

    def _calc_output(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._sigma_cache.Eval(context).GetAtIndex(0))

