"""The n-th order, fully actuated robot x^(n) = u (an integrator chain)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._validation import as_finite_vector, check_positive_int


class IntegratorChainPlant(LeafSystem):
    """x^(n) = u in R^d, the n-th order robot. Order 1 is velocity control.

    Continuous state: (n*d,) stacked [x^(0); x^(1); ...; x^(n-1)], position first.

    Input ports:
        u: (d,) the n-th derivative of position.
    Output ports:
        state: (n*d,) the full state (no direct feedthrough).
        position: (d,) x^(0) [m] (no direct feedthrough).
    """

    def __init__(self, order: int, dim: int, initial_position=None):
        """
        Args:
            order: n >= 1, the number of integrators.
            dim: d >= 1, the workspace dimension.
            initial_position: (d,) x(0) [m] of the default state (at rest);
                zeros if None.
        """
        super().__init__()
        self.order = check_positive_int(order, "order")
        self.dim = check_positive_int(dim, "dim")
        self.set_name("plant")
        self.u_input = self.DeclareVectorInputPort("u", self.dim)
        initial = np.zeros(self.order * self.dim)
        if initial_position is not None:
            initial[:self.dim] = as_finite_vector(initial_position, "initial_position", self.dim)
        # The model vector makes "at rest at initial_position" every context's default.
        state_index = self.DeclareContinuousState(BasicVector(initial))
        self.state_output = self.DeclareStateOutputPort("state", state_index)
        self.position_output = self.DeclareVectorOutputPort(
            "position", self.dim, self._calc_position,
            prerequisites_of_calc={self.xc_ticket()})

    def set_initial_state(self, context, state) -> None:
        """Writes a (n*d,) state into ``context`` (checked for size and finiteness)."""
        context.SetContinuousState(as_finite_vector(state, "state", self.order * self.dim))

    def _calc_position(self, context, output: BasicVector) -> None:
        output.SetFromVector(context.get_continuous_state_vector().CopyToVector()[:self.dim])

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:
        x = context.get_continuous_state_vector().CopyToVector()
        xdot = np.empty_like(x)
        xdot[:-self.dim] = x[self.dim:]
        xdot[-self.dim:] = self.u_input.Eval(context)
        derivatives.get_mutable_vector().SetFromVector(xdot)
