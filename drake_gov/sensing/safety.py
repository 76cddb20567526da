"""The sensed safety level sigma_K: the safety assessment measured against the known free space."""

from __future__ import annotations

from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector

from drake_gov.safety import SafetyAssessment


class SensedSafetyAssessment(SafetyAssessment):
    """sigma_K(X, y) = max(0, dist(M(X, y), complement of K_t) - rho) (sensing.known: sigma_K <= sigma).

    Input ports:
        robot_state: (state_size,) X; governor_position: (d,) y [m];
        known_map: the KnownMap K_t (abstract; None before the first scan gives 0).
    Output ports:
        safety_level: (1,) sigma_K >= 0 [m].

    ``world`` is the true world: only its dimension and robot radius are used. ``hold_until``
    [s]: the level is 0 before then (the governor holds while a unicycle looks around).
    """

    def __init__(self, world, prediction, state_size: int | None = None, hold_until: float = 0.0):
        self.hold_until = float(hold_until)
        super().__init__(world, prediction, state_size)

    def _declare_more_inputs(self) -> None:
        self.known_map_input = self.DeclareAbstractInputPort("known_map", Value[object](None))

    def _prerequisites(self) -> set:
        return super()._prerequisites() | {self.known_map_input.ticket(), self.time_ticket()}

    def _calc_output(self, context, output: BasicVector) -> None:
        known = self.known_map_input.Eval(context)
        if known is None or context.get_time() < self.hold_until:
            output.SetAtIndex(0, 0.0)
            return
        clearance = self.clearance(self.robot_state_input.Eval(context), self.governor_position_input.Eval(context),
                                   known.world)
        output.SetAtIndex(0, 0.0 if clearance is None else max(0.0, clearance))
