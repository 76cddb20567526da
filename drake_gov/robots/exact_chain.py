"""The integrator chain under PhD control, stepped exactly at a sampled-data governor's period.

With the governor position y held, the closed loop of x^(n) = u and
u = -sum_i kappa_i x^(i) + kappa_0 y is linear and autonomous about its rest state
Y = E y (E (n*d, d) puts y in the position slots):

    dX/dt = A (X - Y),   A = K kron I_d   (K the companion matrix, robots.phd),

so X(t_k + s) = Y + e^{A s} (X_k - Y) exactly, for every s >= 0. A sampled-data governor
holds y over each period [t_k, t_k + T], so the robot's state at the next update is

    X_(k+1) = Ad X_k + Bd y_(k+1),   Ad = e^{A T},   Bd = (I - Ad) E,

one discrete Drake ``LinearSystem`` at the period (matrices from ``scipy.linalg.expm``):
no integrator, no integration error, no Python between updates. The same exponentials at
offsets s in [0, T] give the exact states inside a period after the run (``states_between``).

Safety between updates needs nothing new: the governor's check of y_(k+1) certifies
M(X_k, y_(k+1)), which contains the robot's whole motion towards the held y_(k+1), so the
certificate covers the whole held interval whatever the positions inside it are. The run's
reported clearance is measured independently at exact intra-period positions
(navigation.exact_samples), not only at the updates.

Why the governor's update can use the state the plant reaches (the ordering): Drake handles
a time's unrestricted updates before its discrete updates, and the discrete updates see the
unrestricted ones' results. The governor decides y_(k+1) from X_k in an unrestricted update
at t_k; the plant's discrete update at t_k then steps X_k to X_(k+1) with that y_(k+1), the
reference the governor certified for the interval [t_k, t_(k+1)]. (With both as discrete
updates Drake would step the plant with the previous y_k: the certified reference would be
applied one period late, from a state it was not checked at.)
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem, MatrixGain
from scipy.linalg import expm

from drake_gov._validation import as_finite_vector, check_positive_float, check_positive_int
from drake_gov.robots.base import RobotSystems, system_name
from drake_gov.robots.phd import check_hurwitz_gains, companion_matrix

#: ExactChainLoops kept per process (exact_chain_loop): a campaign's few robots and periods.
LOOPS_KEPT = 64
#: Offsets per period on which ``displacement_bound`` maximises ||C (e^{A s} - I)|| before its
#: Lipschitz correction: enough that the correction is a few percent of the bound.
BOUND_GRID = 64


@functools.lru_cache(maxsize=LOOPS_KEPT)
def exact_chain_loop(gains: tuple, dim: int, period: float) -> ExactChainLoop:
    """The ExactChainLoop of these gains, dimension and period, made once per process (a campaign
    runs thousands of runs of a few robots: their exponentials and bound are computed once)."""
    return ExactChainLoop(np.asarray(gains, float), dim, period)


class ExactChainLoop:
    """The chain + PhD closed loop at a governor period T, in closed form.

    Args:
        gains: (n,) PhD gains kappa_0..kappa_(n-1) (a Hurwitz companion matrix).
        dim: workspace dimension d.
        period: T > 0 [s], the governor's period.
    """

    def __init__(self, gains, dim: int, period: float):
        self.gains = check_hurwitz_gains(gains)
        self.dim = check_positive_int(dim, "dim")
        self.period = check_positive_float(period, "governor_period")
        self.order = self.gains.size
        self.state_size = self.order * self.dim
        #: A (n*d, n*d): dX/dt = A (X - E y).
        self.closed_loop = np.kron(companion_matrix(self.gains), np.eye(self.dim))
        #: E (n*d, d): the rest state at y is E y.
        self.embedding = np.zeros((self.state_size, self.dim))
        self.embedding[:self.dim] = np.eye(self.dim)
        self.step_matrix = expm(self.closed_loop * self.period)  # Ad
        self.input_matrix = (np.eye(self.state_size) - self.step_matrix) @ self.embedding  # Bd
        self._propagators = {}
        self._bound = None

    def discrete_system(self, start) -> LinearSystem:
        """X_(k+1) = Ad X_k + Bd y as a Drake ``LinearSystem`` at the period, at rest at ``start``.

        Input port: (d,) the held governor position y. Output port: (n*d,) X.
        """
        system = LinearSystem(self.step_matrix, self.input_matrix, np.eye(self.state_size),
                              np.zeros((self.state_size, self.dim)), self.period)
        rest = np.zeros(self.state_size)
        rest[:self.dim] = as_finite_vector(start, "start", self.dim)
        system.configure_default_state(rest)
        return system

    def add_to_builder(self, builder, start, name: str = "") -> RobotSystems:
        """Adds the closed loop, named ``plant`` (it is plant and controller in one), and a
        C++ gain picking its position out. Returns RobotSystems (controller None)."""
        inner = DiagramBuilder()
        loop = inner.AddNamedSystem("closed_loop", self.discrete_system(start))
        pick = inner.AddNamedSystem("position", MatrixGain(np.eye(self.dim, self.state_size)))
        inner.Connect(loop.get_output_port(), pick.get_input_port())
        inner.ExportInput(loop.get_input_port(), "governor_position")
        inner.ExportOutput(loop.get_output_port(), "robot_state")
        inner.ExportOutput(pick.get_output_port(), "robot_position")
        plant = builder.AddNamedSystem(system_name(name, "plant"), inner.Build())
        return RobotSystems(plant=plant, controller=None,
                            governor_position=plant.GetInputPort("governor_position"),
                            robot_state=plant.GetOutputPort("robot_state"),
                            robot_position=plant.GetOutputPort("robot_position"),
                            update_period=self.period)

    def propagators(self, offsets) -> np.ndarray:
        """(m, n*d, n*d) e^{A s} at the offsets s (m,) [s] (kept for offsets asked again:
        a run asks for the same few sets of offsets in every period)."""
        key = tuple(float(s) for s in np.atleast_1d(offsets))
        found = self._propagators.get(key)
        if found is None:
            found = np.stack([expm(self.closed_loop * s) for s in key])
            self._propagators[key] = found
        return found

    def states_between(self, states, held, offsets) -> np.ndarray:
        """The exact states inside each period.

        Args:
            states: (K, n*d) X_k at the updates t_k.
            held: (K, d) y_(k+1), held over [t_k, t_k + T].
            offsets: (m,) s in [0, T] [s].

        Returns:
            (K, m, n*d) X(t_k + s_j) = E y + e^{A s_j} (X_k - E y).
        """
        rest = np.asarray(held, float) @ self.embedding.T
        error = np.asarray(states, float) - rest
        return rest[:, None, :] + np.einsum("mij,kj->kmi", self.propagators(offsets), error)

    def state_at(self, state, held, offset: float) -> np.ndarray:
        """(n*d,) X(t_k + s) = E y + e^{A s}(X_k - E y) at one offset s [s] (not kept, unlike
        ``propagators``: a root search asks for many offsets once each)."""
        rest = self.embedding @ np.asarray(held, float)
        return rest + expm(self.closed_loop * float(offset)) @ (np.asarray(state, float) - rest)

    def displacement_bound(self) -> float:
        """beta with ||x(t_k + s) - x_k|| <= beta ||X_k - E y|| for every s in [0, T].

        x(t_k + s) - x_k = C (e^{A s} - I)(X_k - E y) with C the position rows, so beta =
        max over s of ||C (e^{A s} - I)||_2. Maximised on BOUND_GRID offsets and raised by the
        largest change between them: d/ds ||C (e^{A s} - I)|| <= ||C A e^{A s}|| <=
        ||C A|| e^{||A|| T}, times half the grid spacing (a rigorous upper bound).
        """
        if self._bound is not None:
            return self._bound
        offsets = np.linspace(0.0, self.period, BOUND_GRID + 1)
        position = self.embedding.T
        grid = max(np.linalg.norm(position @ (e - np.eye(self.state_size)), 2)
                   for e in self.propagators(offsets))
        norm = np.linalg.norm(self.closed_loop, 2)
        slope = np.linalg.norm(position @ self.closed_loop, 2) * np.exp(norm * self.period)
        if self._bound is None:
            self._bound = float(grid + slope * 0.5 * self.period / BOUND_GRID)
        return self._bound
