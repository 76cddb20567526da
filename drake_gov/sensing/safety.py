"""The sensed safety level sigma_K: the safety assessment measured against the known free space."""

from __future__ import annotations

from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector

from drake_gov.safety import SafetyAssessment


class SensedSafetyAssessment(SafetyAssessment):
    """sigma_K(X, y) = max(0, dist(M(X, y), boundary of K_t) - rho) while the robot's position x is
    inside K_t, else 0 (sensing.known: sigma_K <= sigma).

    Input ports:
        robot_state: (state_size,) X; governor_position: (d,) y [m];
        known_map: the KnownMap K_t (abstract; None before the first scan gives 0);
        robot_position: (2,) x [m];
        looking: (1,) non-zero while the robot looks around (sensing.look_around): the level
            is then 0, the governor held; may stay unconnected.
    Output ports:
        safety_level: (1,) sigma_K >= 0 [m].

    ``world`` is the true world: only its dimension and robot radius are used.
    """

    def _declare_more_inputs(self) -> None:
        self.known_map_input = self.DeclareAbstractInputPort("known_map", Value[object](None))
        self.robot_position_input = self.DeclareVectorInputPort("robot_position", 2)
        self.looking_input = self.DeclareVectorInputPort("looking", 1)

    def _prerequisites(self) -> set:
        return super()._prerequisites() | {self.known_map_input.ticket(), self.robot_position_input.ticket(),
                                           self.looking_input.ticket()}

    def _calc_output(self, context, output: BasicVector) -> None:
        known = self.known_map_input.Eval(context)
        looking = self.looking_input.HasValue(context) and self.looking_input.Eval(context)[0] != 0.0
        if known is None or looking:
            output.SetAtIndex(0, 0.0)
            return
        x = self.robot_position_input.Eval(context)
        if not known.holds(float(x[0]), float(x[1])):  # outside K (or on its boundary): unsafe
            output.SetAtIndex(0, 0.0)
            return
        clearance = self.clearance(self.robot_state_input.Eval(context), self.governor_position_input.Eval(context),
                                   known.world)
        output.SetAtIndex(0, 0.0 if clearance is None else max(0.0, clearance))
