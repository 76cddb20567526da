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
        inputs = self._read(self, context)
        clearance = self.clearance_with(inputs, self.robot_state_input.Eval(context),
                                        self.governor_position_input.Eval(context), context.get_time())
        output.SetAtIndex(0, 0.0 if clearance is None else max(0.0, clearance))

    @staticmethod
    def _read(ports, context) -> tuple:
        """(K_t, x, looking) from the known_map, robot_position and looking inputs of ``ports``
        (this system, or a sampled-data governor given the same ports)."""
        looking = ports.looking_input.HasValue(context) and ports.looking_input.Eval(context)[0] != 0.0
        return ports.known_map_input.Eval(context), ports.robot_position_input.Eval(context), looking

    def declare_governor_inputs(self, governor):
        """The sampled-data governor checks each update against K_t as this system does: it is
        given known_map, robot_position and looking inputs of its own (wired as this system's)."""
        governor.known_map_input = governor.DeclareAbstractInputPort("known_map", Value[object](None))
        governor.robot_position_input = governor.DeclareVectorInputPort("robot_position", 2)
        governor.looking_input = governor.DeclareVectorInputPort("looking", 1)
        return lambda context: self._read(governor, context)

    #: True to ask whether y, not the robot's position, is inside K_t: a governor that predicts
    #: across a delay checks M(Xtilde, y) from a predicted state whose position it does not read
    #: (robust latency). Either point serves: M is connected and holds both (the robot's whole
    #: motion from its state towards y, whose limit is y; M is closed), so M away from K's
    #: boundary with one of them inside K lies in K's interior.
    anchor_at_goal = False

    def clearance_with(self, inputs, state, y, t: float) -> float | None:
        """dist(M(X, y), boundary of K_t) - rho (less the robust margin) while x (or y, with
        ``anchor_at_goal``) is inside K_t; None (unsafe) before the first scan, while looking
        around, or with that point outside K_t.

        Why a sampled-data governor may hold a y checked against an earlier K: the check puts
        the held motion inside K_(t_k), which lies in the free space F; F does not move, so the
        certificate stays true whatever K becomes (with memory off too)."""
        known, x, looking = inputs
        if known is None or looking:
            return None
        point = y if self.anchor_at_goal else x
        if not known.holds(float(point[0]), float(point[1])):  # outside K (or on its boundary): unsafe
            return None
        return self.clearance(state, y, known.world)
