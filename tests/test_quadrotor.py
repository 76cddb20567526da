"""The quadrotor: Drake's QuadrotorPlant by dynamic feedback linearization, a fourth-order chain."""

import numpy as np
import pytest
from pydrake.systems.analysis import SimulatorConfig

from drake_gov import scenarios, simulate
from drake_gov.robots.quadrotor import FeedbackLinearization, Quadrotor

#: No actuator limits in sigma: the closed loop is the chain's exactly.
LOOSE = dict(limits=False)
#: Both runs integrated to this accuracy, so that what is compared is the closed loop, not the step.
ACCURATE = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-8, max_step_size=0.01,
                           use_error_control=True)


def test_the_decoupling_matrix_determinant_is_the_closed_form():
    """det B = f^2 cos(roll) / (m^3 cos(pitch) Ixx Iyy Izz) at random states: B is singular
    exactly at f = 0 or cos(roll) = 0."""
    from pydrake.examples import QuadrotorPlant

    plant = QuadrotorPlant()
    law = FeedbackLinearization(plant, [-1.0, -1.25, -1.5, -2.0], np.zeros(3))
    inertia = np.diag(plant.inertia()).prod()
    rng = np.random.default_rng(0)
    for _ in range(50):
        state = np.r_[rng.normal(size=3), rng.uniform(-1.2, 1.2, 3), rng.normal(size=6)]
        thrust = np.array([rng.uniform(0.5, 15.0), rng.normal()])
        _, b = law.decoupling(state, thrust)
        roll, pitch = state[3], state[4]
        expected = thrust[0] ** 2 * np.cos(roll) / (plant.m() ** 3 * np.cos(pitch) * inertia)
        assert np.linalg.det(b) == pytest.approx(expected, rel=1e-9)


def test_the_compiled_law_is_the_reference_one():
    """The numba kernel's chain state and command equal the reference built on Drake's
    RollPitchYaw (body rates, rotation, rpy'' from the angular acceleration) at random states."""
    from pydrake.examples import QuadrotorPlant

    law = FeedbackLinearization(QuadrotorPlant(), [-1.0, -1.25, -1.5, -2.0], np.array([1.0, 2.0, 0.5]))
    rng = np.random.default_rng(2)
    for _ in range(50):
        state = np.r_[rng.normal(size=3), rng.uniform(-1.2, 1.2, 3), rng.normal(size=6)]
        thrust, y = np.array([rng.uniform(0.5, 15.0), rng.normal()]), rng.normal(size=3)
        np.testing.assert_allclose(law.chain_state(state, thrust), law.reference_chain_state(state, thrust),
                                   rtol=1e-12, atol=1e-12)
        u, w = law.command(state, thrust, y)
        u_ref, w_ref = law.reference_command(state, thrust, y)
        np.testing.assert_allclose(np.r_[u, w], np.r_[u_ref, w_ref], rtol=1e-9, atol=1e-9)


def test_the_snap_is_the_commanded_one():
    """At random states the plant's own dynamics (Drake's QuadrotorPlant, differentiated by
    finite differences of its derivatives) give p'''' = the PhD law and psi'' = the yaw hold."""
    from pydrake.examples import QuadrotorPlant

    plant = QuadrotorPlant()
    law = FeedbackLinearization(plant, [-1.0, -1.25, -1.5, -2.0], np.zeros(3))
    context = plant.CreateDefaultContext()
    rng = np.random.default_rng(1)

    def chain_rate(state, thrust, w, u):
        """d/dt of the chain state, by a tiny explicit step of the plant and of (f, f')."""
        h = 1e-7
        plant.get_input_port(0).FixValue(context, u)
        context.SetContinuousState(state)
        rate = plant.EvalTimeDerivatives(context).CopyToVector()
        after = law.chain_state(state + h * rate, thrust + h * np.array([thrust[1], w]))
        return (after - law.chain_state(state, thrust)) / h, rate

    for _ in range(10):
        state = np.r_[rng.normal(size=3), rng.uniform(-0.5, 0.5, 3), 0.3 * rng.normal(size=6)]
        thrust = np.array([rng.uniform(4.0, 12.0), rng.normal()])
        y = rng.normal(size=3)
        u, w = law.command(state, thrust, y)
        rate, plant_rate = chain_rate(state, thrust, w, u)
        chain = law.chain_state(state, thrust).reshape(4, 3)
        snap = -law.gains @ chain + law.gains[0] * y
        np.testing.assert_allclose(rate[9:], snap, atol=2e-4 * max(1.0, np.abs(snap).max()))
        np.testing.assert_allclose(rate[:9], law.chain_state(state, thrust)[3:], atol=1e-5)
        assert plant_rate[11] == pytest.approx(-4.0 * state[5] - 4.0 * state[11], abs=1e-3)  # yaw hold


def test_the_quadrotor_flies_forest3d_as_the_fourth_order_chain():
    """Hovering at the start, it follows the n = 4 chain run with the same roots, governor and
    world: the same positions to 1e-6 m, the same travel time (both integrated accurately)."""
    scenario = scenarios.forest3d()
    drone = simulate(scenario, Quadrotor(**LOOSE), simulator_config=ACCURATE, t_final=3.0)
    chain = simulate(scenario, 4, "vandermonde", simulator_config=ACCURATE, t_final=3.0)
    assert drone.times.size == chain.times.size
    assert np.abs(drone.positions - chain.positions).max() <= 1e-6
    assert np.abs(drone.states - chain.states).max() <= 1e-5
    np.testing.assert_allclose(drone.positions[0], scenario.start)


def test_quadrotor_runs_and_bad_input():
    result = simulate(scenarios.forest3d(), Quadrotor(prediction="lyapunov"), t_final=5.0)
    assert not result.collision and result.robot == "quadrotor" and result.order == 4
    figures = result.robot_figures  # the logged rotor forces: within [0, u_max] on this run (not yet a guarantee)
    assert 0.0 < figures["min_rotor_force"] <= figures["max_rotor_force"] < figures["rotor_force_limit"]
    with pytest.raises(ValueError, match="a quadrotor flies in a 3-D world"):
        simulate(scenarios.cluttered(), Quadrotor(dim=2))
    with pytest.raises(ValueError, match="roots must have 4 entries"):
        Quadrotor(roots=[-1.0, -2.0])
    with pytest.raises(ValueError, match="thrust_to_weight must be a number > 1"):
        Quadrotor(thrust_to_weight=1.0)
    with pytest.raises(ValueError, match=r"max_tilt_deg must be in \(0, 90\)"):
        Quadrotor(max_tilt_deg=90.0)


def test_the_thrust_margin_matters():
    """Aggressive roots and a thrust-to-weight ratio of 1.02: without the margin the run asks its
    rotors for more than they give; with it every logged rotor force stays within [0, u_max],
    the thrust within [0.2, 1.02] m g and the tilt within 35 degrees, without a collision."""
    scenario = scenarios.forest3d()
    roots = [-3.0, -4.0, -5.0, -6.0]
    free = simulate(scenario, Quadrotor(roots=roots, **LOOSE), t_final=20.0)
    kept_robot = Quadrotor(roots=roots, thrust_to_weight=1.02)
    kept = simulate(scenario, kept_robot, t_final=20.0)
    weight = kept_robot.plant["m"] * kept_robot.plant["g"]
    assert free.robot_figures["max_rotor_force"] > kept_robot.rotor_force_limit
    assert free.robot_figures["max_thrust_n"] > 1.02 * weight
    figures = kept.robot_figures
    assert not kept.collision and kept.max_speed > 0.02  # it moves, slowly
    assert 0.0 <= figures["min_rotor_force"] and figures["max_rotor_force"] <= kept_robot.rotor_force_limit
    assert 0.2 * weight <= figures["min_thrust_n"] and figures["max_thrust_n"] <= 1.02 * weight
    assert figures["max_tilt_deg"] <= 35.0


def test_rotor_force_range_bounds_random_flat_states():
    """rotor_force_range bounds the rotor forces the law commands at random states whose chain
    derivatives are within its A2, A3, A4 (the yaw at rest at 0): never outside the range."""
    from pydrake.examples import QuadrotorPlant

    from drake_gov.robots.quadrotor import rotor_force_range

    robot = Quadrotor()
    law = FeedbackLinearization(QuadrotorPlant(), robot.roots, np.zeros(3))
    rng = np.random.default_rng(5)
    scales = np.array([1.0, 1.0, 1.0])
    checked = 0
    for _ in range(300):
        roll, pitch = rng.uniform(-0.3, 0.3, 2)
        rates = np.r_[rng.uniform(-0.5, 0.5, 2), 0.0]
        state = np.r_[np.zeros(3), roll, pitch, 0.0, rng.normal(size=3), rates]
        thrust = np.array([rng.uniform(5.0, 10.0), rng.normal()])
        y = rng.normal(size=3) * 0.5
        u, _ = law.command(state, thrust, y)
        chain = law.chain_state(state, thrust).reshape(4, 3)
        snap = -law.gains @ chain + law.gains[0] * y
        a2, a3, a4 = np.linalg.norm(chain[2]), np.linalg.norm(chain[3]), np.linalg.norm(snap)
        level = max(a2, a3, a4)
        low, high = rotor_force_range(level, scales * np.array([a2, a3, a4]) / level, robot.plant)
        if not np.isfinite(low):
            continue
        checked += 1
        assert low - 1e-9 <= u.min() and u.max() <= high + 1e-9
    assert checked > 200


def test_chain_speed_and_acceleration_limits_hold():
    """!IntegratorChain {max_speed: 1, max_acceleration: 1} on cluttered: never exceeded at a
    logged sample, reached, and no sooner than without limits."""
    from drake_gov import IntegratorChain

    scenario = scenarios.cluttered()
    free = simulate(scenario, IntegratorChain(3, 2))
    kept = simulate(scenario, IntegratorChain(3, 2, max_speed=1.0, max_acceleration=1.0))
    assert np.linalg.norm(free.states[:, 2:4], axis=1).max() > 1.0  # the limit would bind
    assert np.linalg.norm(kept.states[:, 2:4], axis=1).max() <= 1.0
    assert np.linalg.norm(kept.states[:, 4:6], axis=1).max() <= 1.0
    assert kept.reached and not kept.collision and kept.travel_time >= free.travel_time


def test_the_body_is_drawn_with_its_attitude():
    """attitudes() are rotations whose z axis is the thrust direction p'' + g e3 (the yaw at 0),
    and the meshcat body is posed with them, where the robot is, every frame."""
    from pydrake.geometry import Meshcat, MeshcatParams

    poses = {}

    class Recording:
        def __init__(self, meshcat):
            self._meshcat = meshcat

        def __getattr__(self, name):
            return getattr(self._meshcat, name)

        def SetTransform(self, path, pose, time=None):  # noqa: N802 (meshcat's name)
            if path.endswith("body_of_robot/body") and time is not None:
                poses[round(time, 6)] = (pose.rotation().matrix(), pose.translation())
            return self._meshcat.SetTransform(path, pose) if time is None else \
                self._meshcat.SetTransform(path, pose, time)

    robot = Quadrotor()
    result = simulate(scenarios.forest3d(), robot, t_final=4.0,
                      meshcat=Recording(Meshcat(MeshcatParams(host="localhost", port=0))))
    rotations = robot.attitudes(result.states)
    identity = np.broadcast_to(np.eye(3), rotations.shape)
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", rotations, rotations), identity, atol=1e-12)
    thrust = result.states[:, 6:9] + [0.0, 0.0, robot.plant["g"]]
    np.testing.assert_allclose(rotations[:, :, 2], thrust / np.linalg.norm(thrust, axis=1)[:, None], atol=1e-12)
    checked = 0
    for k, t in enumerate(result.times):
        if round(t, 6) in poses:
            rotation, where = poses[round(t, 6)]
            np.testing.assert_allclose(rotation, rotations[k], atol=1e-9)
            np.testing.assert_allclose(where, result.positions[k], atol=1e-9)
            checked += 1
    assert checked >= 30


def test_campaign_rows_carry_the_quadrotor_figures():
    """A campaign's rows hold each quadrotor run's tilt, thrust and rotor forces (JSON), and the
    report counts the runs outside the rotor limit."""
    import json

    from drake_gov.campaign.report import markdown
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import CampaignSpec, RobotEntry
    from drake_gov.robots.kinds import QuadrotorConfig

    spec = CampaignSpec(scenarios=["forest3d"], robots=[RobotEntry(robot=QuadrotorConfig())], t_final=3.0)
    rows = run_campaign(spec, serial=True)
    figures = json.loads(rows["robot_figures"][0])
    assert 0.0 < figures["min_rotor_force"] <= figures["max_rotor_force"] <= figures["rotor_force_limit"]
    assert "Quadrotor runs: 1;" in markdown(rows) and "outside [0, the rotor limit]: 0" in markdown(rows)


def test_tilt_and_rotor_forces_over_time_are_plotted_with_their_limits(tmp_path):
    """The run's figure gains the tilt and the rotor forces against time, each the logged run's
    (the tilt from the attitudes' b3, the forces kF times the logged propeller commands), with
    the limits the safety level keeps dashed; the .npz file keeps the logged forces."""
    from drake_gov import NavigationResult
    from drake_gov.visualization.plots import plot_run

    robot = Quadrotor()
    scenario = scenarios.forest3d()
    result = simulate(scenario, robot, t_final=3.0)
    tilt, rotors = result.series
    b3 = robot.attitudes(result.states)[:, :, 2]
    np.testing.assert_allclose(tilt.values[:, 0], np.degrees(np.arccos(b3[:, 2])), atol=1e-9)
    np.testing.assert_allclose(rotors.values, robot.plant["kf"] * result.logs["propeller_force"])
    assert tilt.limits == (robot.max_tilt_deg,) and rotors.limits == (0.0, robot.rotor_force_limit)
    assert rotors.values.max() <= robot.rotor_force_limit and rotors.values.min() >= 0.0
    figure = plot_run(result, scenario, tmp_path / "run.png")
    labels = [ax.get_ylabel() for ax in figure.axes]
    assert "tilt [deg]" in labels and "rotor forces [N]" in labels
    axis = figure.axes[labels.index("rotor forces [N]")]
    np.testing.assert_allclose(axis.lines[2].get_ydata(), rotors.values[:, 2])
    result.save(tmp_path / "run.npz")
    np.testing.assert_array_equal(NavigationResult.load(tmp_path / "run.npz").logs["propeller_force"],
                                  result.logs["propeller_force"])
    assert Quadrotor(limits=False).series(result.states)[0].limits == ()


@pytest.mark.parametrize("half", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_every_flight_of_a_3d_campaign_keeps_its_limits(half):
    """forest3d, drone_warehouse and 12 random 3-D worlds (8-16 obstacles, robot radius 0.2-0.3 m;
    half of them in each of the two tests; the second runs with --slow), each flown with
    both predictions (examples/campaigns/drones.yaml flies 100 such worlds): every flight
    arrives without touching an obstacle, every logged rotor force within [0, u_max], the
    thrust at least its minimum and at most T/W m g, the tilt within its limit."""
    from drake_gov.scenarios.random import random_world

    robots = [Quadrotor(prediction=prediction) for prediction in ("vandermonde", "lyapunov")]
    weight = robots[0].plant["m"] * robots[0].plant["g"]
    worlds = [scenarios.forest3d() if half == 0 else scenarios.get_scenario("drone_warehouse")]
    for seed in range(half, 12, 2):
        rng = np.random.default_rng(2000 + seed)
        worlds.append(random_world(seed, 3, obstacles=int(rng.integers(8, 17)),
                                   robot_radius=float(rng.uniform(0.2, 0.3))))
    for scenario in worlds:
        for robot in robots:
            result = simulate(scenario, robot)
            figures = result.robot_figures
            assert result.reached and not result.collision and result.min_clearance > 0.0, scenario.name
            assert 0.0 <= figures["min_rotor_force"] and figures["max_rotor_force"] <= robot.rotor_force_limit
            assert robot.min_thrust_ratio * weight <= figures["min_thrust_n"]
            assert figures["max_thrust_n"] <= robot.thrust_to_weight * weight
            assert figures["max_tilt_deg"] <= robot.max_tilt_deg, scenario.name
