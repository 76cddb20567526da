"""A quadrotor (Drake's QuadrotorPlant) governed as a fourth-order chain by dynamic feedback linearization.

Drake's QuadrotorPlant, used as it is: state (12) = position p, roll-pitch-yaw, and their
rates; input the four propeller forces u_i (force kF u_i along the body z axis b3 = R e3;
torques Mx = L kF (u1 - u3), My = L kF (u2 - u0), Mz = kM (u0 - u1 + u2 - u3) in the body
frame; Euler's equations for the body's angular acceleration alpha).

Dynamic extension: the controller's own state is the thrust f and its rate f', with
f'' = w. Then m p'' = f b3 - m g e3 and, differentiating twice,

    m p'''' = w b3 + 2 f' R (omega x e3) + f R (omega x (omega x e3)) + f R (alpha x e3),

with omega, alpha the body's angular velocity and acceleration in its own frame and
alpha = I^-1 (tau - omega x I omega). Only alpha_x, alpha_y reach the position, so with
the yaw's second derivative psi'' (affine in alpha through Drake's
CalcRpyDDtFromRpyDtAndAngularAccelInParent) as the fourth output,

    [p''''; psi''] = A + B [w; tau],   B = [[b3 / m, (f / m) R S I^-1], [0, c R I^-1]],

S alpha = alpha x e3 = (alpha_y, -alpha_x, 0), c the yaw row of the map from the angular
acceleration to rpy''. Its determinant is f^2 cos(roll) / (m^3 cos(pitch) Ixx Iyy Izz)
(tests/test_quadrotor.py checks it against the numerical one), so B is invertible exactly
when f != 0 and cos(roll) != 0, away from the Euler angles' own singularity cos(pitch) = 0
(where the plant's rpy rates are undefined). Choosing [w; tau] = B^-1 (v - A), with v = [the PhD
law of order 4 towards the governor; a PD law holding the yaw at 0], makes p'''' = v
exactly: in the chain coordinates (p, p', p'', p''') = (p, p', f b3 / m - g e3,
(f' b3 + f R (omega x e3)) / m) the closed loop is the fourth-order integrator chain, so
the chain's motion range predictions hold unchanged while the linearization stays valid.
The robot starts hovering at rest (f = m g, f' = 0): the chain state (p0, 0, 0, 0).

Limits in the safety level: with a = p'' + g e3 the thrust is f = m |a| and the tilt the
angle between a and e3, so |p''| <= A guarantees f in [m (g - A), m (g + A)] and a tilt of
at most asin(A / g). The rotor forces carry the torques too, which the bounds on p''' and
p'''' bound (rotor_force_range). The margin (robots.limits) bounds all three along the whole
predicted motion by one Lyapunov level, s_k ||X - Y||_P, so every limit is a cap on that
level; the robot keeps the smallest: |p''| <= A2 = min(g sin(tilt_max), (1 - r_min) g,
(T/W - 1) g, s_2 times the level at which a rotor force would leave [0, T/W m g / 4]). So the
thrust stays within [r_min m g, T/W m g] (positive: B stays invertible while the roll stays
below 90 degrees, which the tilt limit keeps), the tilt within tilt_max and every rotor force
within [0, u_max], at every instant. Assumed: the exact model (no drag, no motor lag), the
full state, rho covering the arms and rotors. The run logs the rotor forces and reports
``max_rotor_force``, ``min_rotor_force`` and ``rotor_force_limit``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RollPitchYaw
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_gov._validation import InputError, as_finite_vector
from drake_gov.robots.base import RobotDefaults, RobotSystems, Series, system_name
from drake_gov.robots.integrator_chain import default_step
from drake_gov.robots.limits import DerivativeLimits, LimitedPrediction
from drake_gov.robots.phd import default_roots, phd_gains
from drake_gov.robots.predictions import make_prediction

#: The chain's order: a quadrotor's position is flat with relative degree four.
ORDER = 4
#: PD gains of the yaw hold (psi'' = -k_p psi - k_d psi', double root at -2).
YAW_GAINS = (4.0, 4.0)
#: B is refused as singular when |f cos(roll)| [N] or |cos(pitch)| falls below this.
SINGULAR = 1e-6


class QuadrotorFailure(RuntimeError):
    """The feedback linearization failed (thrust or cos(pitch) reached 0): the model broke."""


def _skew_e3(vector: np.ndarray) -> np.ndarray:
    """vector x e3 (3,)."""
    return np.array([vector[1], -vector[0], 0.0])


class FeedbackLinearization(LeafSystem):
    """Dynamic feedback linearization of a QuadrotorPlant to x'''' = v (see the module docstring).

    Input ports:
        quadrotor_state: (12,) the plant's state, its position relative to ``start``.
        governor_position: (3,) y [m].
    Output ports:
        propeller_force: (4,) u [N / kF].
        robot_state: (12,) the chain state (p, p', p'', p''') the prediction sees.
        robot_position: (3,) p [m].
    Continuous state: (f, f') [N, N/s], starting at (m g, 0).
    """

    def __init__(self, plant, roots, start):
        super().__init__()
        self.m, self.g = float(plant.m()), float(plant.g())
        self.length, self.kf, self.km = float(plant.length()), float(plant.force_constant()), \
            float(plant.moment_constant())
        self.inertia = np.asarray(plant.inertia(), float)
        self.inverse_inertia = np.linalg.inv(self.inertia)
        self.gains = phd_gains(roots)
        self.start = np.asarray(start, float)
        # [f; Mx; My; Mz] = mix u.
        kf, km, arm = self.kf, self.km, self.length
        self.mix = np.array([[kf, kf, kf, kf], [0.0, arm * kf, 0.0, -arm * kf],
                             [-arm * kf, 0.0, arm * kf, 0.0], [km, -km, km, -km]])
        self.unmix = np.linalg.inv(self.mix)
        from drake_gov.robots import quadrotor_kernel  # numba: loaded with the first quadrotor

        self._kernel = quadrotor_kernel
        self.quadrotor_state_input = self.DeclareVectorInputPort("quadrotor_state", 12)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", 3)
        # Hovering at rest: f = m g, f' = 0 (the model vector is the default state).
        self._thrust = self.DeclareContinuousState(BasicVector([self.m * self.g, 0.0]), 0, 0, 2)
        state_tickets = {self.quadrotor_state_input.ticket(), self.all_state_ticket()}
        # (u, w) once per state: the plant's input and this system's derivatives share it.
        self._command = self.DeclareCacheEntry(
            "command", ValueProducer(allocate=AbstractValue.Make(np.zeros(5)).Clone, calc=self._calc_command),
            prerequisites_of_calc=state_tickets | {self.governor_position_input.ticket()})
        self.propeller_force_output = self.DeclareVectorOutputPort(
            "propeller_force", 4, self._calc_force,
            prerequisites_of_calc=state_tickets | {self.governor_position_input.ticket()})
        self.robot_state_output = self.DeclareVectorOutputPort("robot_state", 12, self._calc_chain,
                                                               prerequisites_of_calc=state_tickets)
        self.robot_position_output = self.DeclareVectorOutputPort(
            "robot_position", 3, self._calc_position, prerequisites_of_calc={self.quadrotor_state_input.ticket()})

    # ----------------------------------------------------------- the math
    def kinematics(self, quadrotor_state: np.ndarray):
        """(R, omega_B, rpy) of a plant state."""
        rpy = RollPitchYaw(quadrotor_state[3:6])
        rotation = rpy.ToRotationMatrix().matrix()
        omega = rpy.CalcAngularVelocityInChildFromRpyDt(quadrotor_state[9:12])
        return rotation, omega, rpy

    def chain_state(self, quadrotor_state: np.ndarray, thrust: np.ndarray) -> np.ndarray:
        """(12,) (p, p', p'', p''') from the plant's state and (f, f') (compiled)."""
        return self._kernel.chain_state(np.asarray(quadrotor_state, float), np.asarray(thrust, float),
                                        self.start, self.m, self.g)

    def reference_chain_state(self, quadrotor_state: np.ndarray, thrust: np.ndarray) -> np.ndarray:
        """chain_state with Drake's RollPitchYaw (the compiled one's reference)."""
        rotation, omega, _ = self.kinematics(quadrotor_state)
        f, f_dot = thrust
        b3 = rotation[:, 2]
        acceleration = f * b3 / self.m - np.array([0.0, 0.0, self.g])
        jerk = (f_dot * b3 + f * rotation @ _skew_e3(omega)) / self.m
        return np.concatenate([quadrotor_state[:3] + self.start, quadrotor_state[6:9], acceleration, jerk])

    def decoupling(self, quadrotor_state: np.ndarray, thrust: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A (4,), B (4, 4)): [p''''; psi''] = A + B [w; tau]."""
        rotation, omega, rpy = self.kinematics(quadrotor_state)
        f, f_dot = thrust
        m = self.m
        gyroscopic = -np.cross(omega, self.inertia @ omega)  # alpha = I^-1 (tau + this)
        b3 = rotation[:, 2]
        rpy_dot = quadrotor_state[9:12]
        # psi'' is affine in the angular acceleration (world frame): its constant and its row.
        base = rpy.CalcRpyDDtFromRpyDtAndAngularAccelInParent(rpy_dot, np.zeros(3))[2]
        # The yaw row of the inverse map from world angular velocity to rpy rates (its
        # derivative's part is in ``base``): (cos y tan p, sin y tan p, 1).
        pitch, yaw = quadrotor_state[4], quadrotor_state[5]
        row = np.array([math.cos(yaw) * math.tan(pitch), math.sin(yaw) * math.tan(pitch), 1.0])
        s = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # S alpha = alpha x e3
        drift = (2.0 * f_dot * rotation @ _skew_e3(omega) + f * rotation @ np.cross(omega, _skew_e3(omega))
                 + f * rotation @ s @ self.inverse_inertia @ gyroscopic) / m
        a = np.r_[drift, base + row @ rotation @ self.inverse_inertia @ gyroscopic]
        b = np.zeros((4, 4))
        b[:3, 0] = b3 / m
        b[:3, 1:] = f / m * rotation @ s @ self.inverse_inertia
        b[3, 1:] = row @ rotation @ self.inverse_inertia
        return a, b

    def command(self, quadrotor_state, thrust, y) -> tuple[np.ndarray, float]:
        """(u (4,), w): the propeller forces and f'' that make p'''' the PhD law towards y
        (compiled, robots.quadrotor_kernel)."""
        u, w, ok = self._kernel.command(np.asarray(quadrotor_state, float), np.asarray(thrust, float),
                                        np.asarray(y, float), self.start, self.gains, self.m, self.g, self.inertia,
                                        self.inverse_inertia, self.unmix, np.asarray(YAW_GAINS))
        if not ok:
            raise QuadrotorFailure(f"thrust {thrust[0]:.3g} N, roll {quadrotor_state[3]:.3g} rad, pitch "
                                   f"{quadrotor_state[4]:.3g} rad: the feedback linearization is singular")
        return u, w

    def reference_command(self, quadrotor_state, thrust, y) -> tuple[np.ndarray, float]:
        """command with Drake's RollPitchYaw and numpy (the compiled one's reference)."""
        chain = self.reference_chain_state(quadrotor_state, thrust)
        levels = chain.reshape(ORDER, 3)
        snap = -self.gains @ levels + self.gains[0] * np.asarray(y, float)
        yaw, yaw_rate = quadrotor_state[5], quadrotor_state[11]
        a, b = self.decoupling(quadrotor_state, thrust)
        if abs(thrust[0] * math.cos(quadrotor_state[3])) < SINGULAR or abs(math.cos(quadrotor_state[4])) < SINGULAR:
            raise QuadrotorFailure(f"thrust {thrust[0]:.3g} N, roll {quadrotor_state[3]:.3g} rad, pitch "
                                   f"{quadrotor_state[4]:.3g} rad: the feedback linearization is singular")
        w_tau = np.linalg.solve(b, np.r_[snap, -YAW_GAINS[0] * yaw - YAW_GAINS[1] * yaw_rate] - a)
        u = self.unmix @ np.r_[thrust[0], w_tau[1:]]
        return u, float(w_tau[0])

    # ------------------------------------------------------------ ports
    def _inputs(self, context):
        return (self.quadrotor_state_input.Eval(context), context.get_continuous_state_vector().CopyToVector(),
                self.governor_position_input.Eval(context))

    def _calc_command(self, context, value) -> None:
        u, w = self.command(*self._inputs(context))
        value.set_value(np.r_[u, w])

    def _calc_force(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._command.Eval(context)[:4])

    def _calc_chain(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.chain_state(self.quadrotor_state_input.Eval(context),
                                              context.get_continuous_state_vector().CopyToVector()))

    def _calc_position(self, context, output: BasicVector) -> None:
        output.SetFromVector(self.quadrotor_state_input.Eval(context)[:3] + self.start)

    def DoCalcTimeDerivatives(self, context, derivatives) -> None:  # noqa: N802 (Drake's name)
        thrust = context.get_continuous_state_vector().CopyToVector()
        derivatives.get_mutable_vector().SetFromVector([thrust[1], self._command.Eval(context)[4]])

def rotor_force_range(level: float, scales: np.ndarray, plant: dict) -> tuple[float, float]:
    """(lowest, highest) rotor force kF u_i [N] along any motion whose chain derivatives stay
    within |p''| <= A2, |p'''| <= A3, |p''''| <= A4, (A2, A3, A4) = scales * level, the yaw held
    at 0 (it is: its PD loop starts at rest at 0). With a = p'' + g e3, n = |a| >= g - A2:
    f = m n; |omega_xy| = |b3'| <= A3 / n; omega_z = -tan(roll) omega_y with |roll| <= the tilt
    <= asin(A2 / g); |b3''| <= 2 A4 / n + 5 A3^2 / n^2 (differentiating b3 = a / n twice);
    |alpha x e3| <= |b3''| + |omega| |omega_xy|; alpha_z = -roll' omega_y / cos^2 roll - tan(roll)
    alpha_y; tau = I alpha + omega x I omega; and u_i = f / 4 +- tau_x|y / (2 L) +- tau_z kF / (4 kM)
    in newtons (the mixer of QuadrotorPlant). Returns (-inf, inf) when A2 >= g."""
    a2, a3, a4 = (float(v) * level for v in scales)
    g, m = plant["g"], plant["m"]
    if a2 >= g:
        return -math.inf, math.inf
    low = g - a2
    tilt = math.asin(a2 / g)
    w_xy = a3 / low
    w_z = math.tan(tilt) * w_xy
    b3_dd = 2.0 * a4 / low + 5.0 * a3 * a3 / (low * low)
    alpha_xy = b3_dd + math.hypot(w_xy, w_z) * w_xy
    alpha_z = w_xy * w_xy / math.cos(tilt) ** 2 + math.tan(tilt) * alpha_xy
    ixx, iyy, izz = plant["inertia"]
    tau_x = ixx * alpha_xy + abs(izz - iyy) * w_xy * w_z
    tau_y = iyy * alpha_xy + abs(ixx - izz) * w_xy * w_z
    tau_z = izz * alpha_z + abs(iyy - ixx) * 0.5 * w_xy * w_xy
    spread = max(tau_x, tau_y) / (2.0 * plant["length"]) + tau_z * plant["kf"] / (4.0 * plant["km"])
    return m * low / 4.0 - spread, m * (g + a2) / 4.0 + spread


def rotor_level_cap(scales: np.ndarray, plant: dict, high: float) -> float:
    """The largest Lyapunov level at which every rotor force stays within [0, high] [N] along
    the motion (rotor_force_range is monotone in the level: bisection to 1e-12 relative)."""
    def within(level: float) -> bool:
        low, top = rotor_force_range(level, scales, plant)
        return low >= 0.0 and top <= high

    upper = 1.0
    while within(upper):
        upper *= 2.0
    lower = 0.0
    for _ in range(200):
        middle = 0.5 * (lower + upper)
        if within(middle):
            lower = middle
        else:
            upper = middle
        if upper - lower <= 1e-12 * upper:
            break
    return lower


class Quadrotor(RobotDefaults):
    """Drake's QuadrotorPlant under dynamic feedback linearization (a Robot): its chain
    state (p, p', p'', p''') follows the fourth-order PhD law, so the chain's predictions apply.

    Args:
        roots: (4,) PhD roots; None for the paper's four over [-2, -1].
        prediction: "vandermonde" (default) or "lyapunov" (order 4, 3-D), or a Prediction.
        thrust_to_weight: T/W > 1 (each rotor gives at most T/W m g / 4).
        max_tilt_deg: the tilt limit in (0, 90) [deg].
        min_thrust_ratio: the least thrust, a fraction of m g in (0, 1).
        limits: False to leave every actuator limit out of the safety level (the plant has none).
        dim: must be 3.
    """

    kind = "quadrotor"

    def __init__(self, roots=None, prediction="vandermonde", *, thrust_to_weight: float = 2.0,
                 max_tilt_deg: float = 35.0, min_thrust_ratio: float = 0.2, limits: bool = True, dim: int = 3):
        if dim != 3:
            raise InputError(f"a quadrotor flies in a 3-D world, got a {dim}-D one")
        if not (isinstance(thrust_to_weight, (int, float)) and 1.0 < thrust_to_weight < math.inf):
            raise InputError(f"thrust_to_weight must be a number > 1 (it must lift itself), got {thrust_to_weight!r}")
        if not (isinstance(max_tilt_deg, (int, float)) and 0.0 < max_tilt_deg < 90.0):
            raise InputError(f"max_tilt_deg must be in (0, 90) degrees, got {max_tilt_deg!r}")
        if not (isinstance(min_thrust_ratio, (int, float)) and 0.0 < min_thrust_ratio < 1.0):
            raise InputError(f"min_thrust_ratio must be in (0, 1), got {min_thrust_ratio!r}")
        self.thrust_to_weight, self.max_tilt_deg = float(thrust_to_weight), float(max_tilt_deg)
        self.min_thrust_ratio = float(min_thrust_ratio)
        self.dim, self.order, self.state_size = 3, ORDER, 3 * ORDER
        self.roots = default_roots(ORDER) if roots is None else np.atleast_1d(np.asarray(roots, float))
        if self.roots.size != ORDER:
            raise InputError(f"roots must have 4 entries (a quadrotor is a fourth-order chain), got {self.roots.size}")
        # The chain's own step: exactly linearized, the attitude has no faster mode of its own
        # (forest3d at 0.05 s: within 0.4 mm and 4 ms of travel time of an accurate run).

        self.max_step_size = default_step(self.roots)
        self.gains = phd_gains(self.roots)
        from pydrake.examples import QuadrotorPlant

        plant = QuadrotorPlant()  # its parameters (the plant the robot adds is this one's twin)
        self.plant = {"m": plant.m(), "g": plant.g(), "length": plant.length(), "kf": plant.force_constant(),
                      "km": plant.moment_constant(), "inertia": np.diag(plant.inertia()).copy()}
        g = self.plant["g"]
        #: The rotor force limit kF u_max [N]: the thrust-to-weight ratio over four rotors.
        self.rotor_force_limit = self.thrust_to_weight * self.plant["m"] * g / 4.0
        # |p''| kept along the motion [m/s^2]: the tilt, the least and the most thrust ...
        acceleration = min(g * math.sin(math.radians(self.max_tilt_deg)), (1.0 - self.min_thrust_ratio) * g,
                           (self.thrust_to_weight - 1.0) * g)
        # ... and every rotor force within [0, kF u_max]: a cap on the Lyapunov level, which as a
        # bound on |p''| reads s_2 level (the same margin, DerivativeLimits).
        scales = DerivativeLimits(self.gains, 3, {2: 1.0, 3: 1.0, 4: 1.0}).scales
        cap = rotor_level_cap(scales[:3], self.plant, self.rotor_force_limit)
        #: |p''| [m/s^2] the margin keeps along the motion (every limit folded into it).
        self.max_acceleration = min(acceleration, scales[0] * cap)
        self.prediction = make_prediction(prediction, ORDER, 3, self.roots)
        self.limited = bool(limits)
        if limits:
            self.prediction = LimitedPrediction(self.prediction,
                                                DerivativeLimits(self.gains, 3, {2: self.max_acceleration}))

    def attitudes(self, states: np.ndarray) -> np.ndarray:
        """(N, 3, 3) body rotations of chain states (N, 12): b3 along p'' + g e3, the yaw held at 0
        (so b3 = (sin p cos r, -sin r, cos p cos r) gives the roll and the pitch)."""
        a = np.asarray(states, float)[:, 6:9] + np.array([0.0, 0.0, self.plant["g"]])
        b3 = a / np.linalg.norm(a, axis=1)[:, None]
        roll = np.arcsin(np.clip(-b3[:, 1], -1.0, 1.0))
        pitch = np.arctan2(b3[:, 0], b3[:, 2])
        cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
        zero = np.zeros_like(cr)
        # Ry(pitch) Rx(roll): Drake's roll-pitch-yaw with yaw 0.
        return np.stack([np.stack([cp, sp * sr, sp * cr], axis=1),
                         np.stack([zero, cr, -sr], axis=1),
                         np.stack([-sp, cp * sr, cp * cr], axis=1)], axis=1)

    def figures(self, states: np.ndarray, logged: dict | None = None) -> dict:
        """The run's thrust and tilt from its chain states (N, 12) (f = m |p'' + g e3|), and the
        rotor forces kF u_i [N] from the logged propeller forces."""
        m, g = self.plant["m"], self.plant["g"]
        a = np.asarray(states)[:, 6:9] + np.array([0.0, 0.0, g])
        norm = np.linalg.norm(a, axis=1)
        tilt = np.degrees(np.arccos(np.clip(a[:, 2] / norm, -1.0, 1.0)))
        found = {"max_tilt_deg": float(tilt.max()), "min_thrust_n": float(m * norm.min()),
                 "max_thrust_n": float(m * norm.max())}
        forces = (logged or {}).get("propeller_force")
        if forces is not None and len(forces):
            forces = self.plant["kf"] * forces  # kF u_i [N]
            found.update(max_rotor_force=float(forces.max()), min_rotor_force=float(forces.min()),
                         rotor_force_limit=float(self.rotor_force_limit))
        return found

    def series(self, states: np.ndarray, logged: dict | None = None) -> list:
        """The tilt [deg] and, when logged, the four rotor forces kF u_i [N] over a run, each with
        the limits the safety level keeps it within (none when built with limits=False)."""

        a = np.asarray(states)[:, 6:9] + np.array([0.0, 0.0, self.plant["g"]])
        tilt = np.degrees(np.arccos(np.clip(a[:, 2] / np.linalg.norm(a, axis=1), -1.0, 1.0)))
        limited = self.limited
        found = [Series("tilt [deg]", tilt[:, None], (self.max_tilt_deg,) if limited else ())]
        forces = (logged or {}).get("propeller_force")
        if forces is not None and len(forces):
            found.append(Series("rotor forces [N]", self.plant["kf"] * np.asarray(forces),
                                (0.0, float(self.rotor_force_limit)) if limited else (),
                                tuple(f"rotor {i + 1}" for i in range(4))))
        return found

    def __repr__(self) -> str:
        return f"Quadrotor(prediction={getattr(self.prediction, 'name', 'custom')!r})"

    def add_to_builder(self, builder, start, name: str = "") -> RobotSystems:
        """Adds the QuadrotorPlant (hovering at rest at ``start``: its state is relative to it)
        and the feedback linearization."""
        from pydrake.examples import QuadrotorPlant

        start = as_finite_vector(start, "start", 3)
        plant = builder.AddNamedSystem(system_name(name, "plant"), QuadrotorPlant())
        controller = builder.AddNamedSystem(system_name(name, "controller"),
                                            FeedbackLinearization(plant, self.roots, start))
        builder.Connect(plant.get_output_port(0), controller.quadrotor_state_input)
        builder.Connect(controller.propeller_force_output, plant.get_input_port(0))
        return RobotSystems(plant=plant, controller=controller,
                            governor_position=controller.governor_position_input,
                            robot_state=controller.robot_state_output, robot_position=controller.robot_position_output,
                            logged={"propeller_force": controller.propeller_force_output})

    def rest_state(self, position) -> np.ndarray:
        """The chain state at rest: [position; 0; 0; 0]."""
        return np.r_[as_finite_vector(position, "position", 3), np.zeros(9)]

    def speeds(self, states: np.ndarray, governor: np.ndarray) -> np.ndarray:
        """(N,) ||p'|| [m/s]."""
        return np.linalg.norm(np.asarray(states)[:, 3:6], axis=1)

    def moving_future(self, horizon: float, slices: int):
        """Its chain's future with y held (futures.ChainFuture: the closed loop is the chain)."""
        from drake_gov.futures import ChainFuture  # scipy.linalg: only among moving obstacles

        return ChainFuture(self, horizon, slices)

    def describe(self) -> dict:
        return {"robot": self.kind, "order": ORDER,
                "prediction": getattr(self.prediction, "name", type(self.prediction).__name__)}
