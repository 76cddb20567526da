"""The closed loop: wiring, the paper's claims, safety along runs, bad input."""

import json

import numpy as np
import pytest
from helpers import hull_violation
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from drake_gov import (
    IntegratorChain,
    IntegratorChainPlant,
    NavigationResult,
    PhDController,
    Scenario,
    build_navigation_diagram,
    default_roots,
    make_prediction,
    scenarios,
    simulate,
)

ORDERS = (2, 3, 4)
PREDICTIONS = ("lyapunov", "vandermonde")


@pytest.fixture(scope="module")
def paper_runs():
    runs = {}
    for name in ("corridor", "cluttered"):
        scenario = scenarios.get_scenario(name)
        for order in ORDERS:
            for prediction in PREDICTIONS:
                runs[name, order, prediction] = simulate(scenario, order, prediction)
    return runs


def _wiring(diagram) -> dict:
    return {(dst.get_name(), dst.get_input_port(i).get_name()): (src.get_name(), src.get_output_port(o).get_name())
            for (dst, i), (src, o) in diagram.connection_map().items()}


def test_separate_controller_wiring():
    """IntegratorChain(separate_controller=True): plant and controller as two systems, wired."""
    diagram = build_navigation_diagram(scenarios.cluttered(), IntegratorChain(3, 2, separate_controller=True))
    wiring = _wiring(diagram)
    assert wiring[("plant", "u")] == ("controller", "u")
    assert wiring[("controller", "robot_state")] == ("plant", "robot_state")
    assert wiring[("controller", "governor_position")] == ("governor", "governor_position")


def test_diagram_wiring_and_names():
    scenario = scenarios.cluttered()
    diagram = build_navigation_diagram(scenario, 3, "vandermonde")
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"plant", "safety", "governor", "planner"} <= names and "controller" not in names  # one closed loop
    wiring = _wiring(diagram)
    assert wiring[("plant", "governor_position")] == ("governor", "governor_position")
    assert wiring[("safety", "robot_state")] == ("plant", "robot_state")
    assert wiring[("safety", "governor_position")] == ("governor", "governor_position")
    assert wiring[("governor", "reference")] == ("planner", "reference")
    assert wiring[("governor", "safety_level")] == ("safety", "safety_level")
    assert wiring[("planner", "governor_position")] == ("governor", "governor_position")
    context = diagram.CreateDefaultContext()
    plant = diagram.GetSubsystemByName("plant")
    governor = diagram.GetSubsystemByName("governor")
    start = scenario.path[0]
    np.testing.assert_array_equal(plant.GetMyContextFromRoot(context).get_continuous_state_vector()
                                  .CopyToVector(), np.r_[start, np.zeros(4)])
    np.testing.assert_array_equal(governor.governor_position_output.Eval(governor.GetMyContextFromRoot(context)), start)


def test_paper_claims(paper_runs):
    table = []
    for (name, order, prediction), result in paper_runs.items():
        table.append(f"{name:9s} n={order} {prediction:11s} T={result.travel_time:7.2f} s "
                     f"clearance {result.min_clearance:.3f} m  {result.realtime_factor:.0f}x")
        assert result.reached, (name, order, prediction)
        assert result.min_clearance > 0.0
        assert np.all(result.safety_level >= 0.0)
    print("\n" + "\n".join(table))
    for name in ("corridor", "cluttered"):
        for order in ORDERS:
            lyapunov = paper_runs[name, order, "lyapunov"].travel_time
            vandermonde = paper_runs[name, order, "vandermonde"].travel_time
            assert vandermonde < lyapunov, (name, order)
        for prediction in PREDICTIONS:
            times = [paper_runs[name, order, prediction].travel_time for order in ORDERS]
            assert all(a < b for a, b in zip(times, times[1:], strict=False)), (name, prediction, times)


def test_travel_times_unchanged_by_the_refactors(paper_runs):
    """The 12-run table as measured before the open-architecture refactor (tests/data)."""
    import os

    with open(os.path.join(os.path.dirname(__file__), "data", "table_reference.json")) as f:
        reference = json.load(f)["runs"]
    checked = 0
    for row in reference:
        key = (row["scenario"], row["order"], row["prediction"])
        if key in paper_runs:
            result = paper_runs[key]
            assert abs(result.travel_time - row["travel_time"]) <= 1e-9, key
            assert abs(result.min_clearance - row["min_clearance"]) <= 1e-9, key
            checked += 1
    assert checked == 12


@pytest.mark.parametrize("order", [1, 5])
@pytest.mark.parametrize("prediction", PREDICTIONS)
def test_orders_one_and_five_on_the_corridor(order, prediction):
    result = simulate(scenarios.corridor(), order, prediction)
    assert result.reached and result.min_clearance > 0.0


@pytest.mark.parametrize("prediction", PREDICTIONS)
def test_forest3d_end_to_end(prediction):
    scenario = scenarios.forest3d()
    result = simulate(scenario, 3, prediction)
    assert result.dim == 3 and result.states.shape[1] == 9
    assert result.reached and result.min_clearance > 0.0
    assert np.linalg.norm(result.positions[-1] - scenario.goal) < 0.02


def _frozen_trajectory(order, dim, state, y, horizon=25.0):
    """Plant + controller from state towards a fixed y: what the robot does once the governor stops."""
    builder = DiagramBuilder()
    plant = builder.AddSystem(IntegratorChainPlant(order, dim))
    controller = builder.AddSystem(PhDController.from_roots(default_roots(order), dim))
    goal = builder.AddSystem(ConstantVectorSource(y))
    builder.Connect(plant.robot_state_output, controller.robot_state_input)
    builder.Connect(goal.get_output_port(), controller.governor_position_input)
    builder.Connect(controller.u_output, plant.u_input)
    logger = LogVectorOutput(plant.robot_position_output, builder, publish_period=0.02)
    simulator = Simulator(builder.Build())
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    plant.set_initial_state(plant.GetMyContextFromRoot(simulator.get_mutable_context()), state)
    simulator.AdvanceTo(horizon)
    return logger.FindLog(simulator.get_context()).data().T


@pytest.mark.parametrize("case", [("corridor", 3, "lyapunov"), ("cluttered", 2, "vandermonde"),
                                  ("cluttered", 4, "vandermonde")])
def test_robot_stays_in_ranges_predicted_while_governor_still(paper_runs, case):
    name, order, prediction_name = case
    result = paper_runs[case]
    world = scenarios.get_scenario(name).world
    prediction = make_prediction(prediction_name, order, 2)
    # (a) natural intervals where the governor did not move: later samples stay
    # in the range predicted at the interval's start.
    steps = np.linalg.norm(np.diff(result.governor, axis=0), axis=1)
    still = np.flatnonzero(steps == 0.0)
    for k in still[:20]:
        end = k + 1
        while end < len(steps) and steps[end] == 0.0:
            end += 1
        positions = result.positions[k:end + 1]
        if prediction_name == "vandermonde":
            assert hull_violation(positions, prediction.vertices(result.states[k], result.governor[k])).max() < 1e-6
        else:
            radius = prediction.radius(result.states[k], result.governor[k])
            assert np.linalg.norm(positions - result.governor[k], axis=1).max() < radius + 1e-6
    # (b) spot checks: stop the governor at a few logged times; the robot then
    # stays in that time's predicted range, which the positive safety level keeps in F.
    rng = np.random.default_rng(0)
    for k in rng.choice(len(result.times) - 1, size=4, replace=False):
        state, y = result.states[k], result.governor[k]
        trajectory = _frozen_trajectory(order, 2, state, y)
        if prediction_name == "vandermonde":
            assert hull_violation(trajectory, prediction.vertices(state, y)).max() < 1e-6
        else:
            assert np.linalg.norm(trajectory - y, axis=1).max() < prediction.radius(state, y) + 1e-6
        if result.safety_level[k] > 0:
            assert min(world.clearance(p) for p in trajectory[::10]) >= -1e-9


def test_travel_time_converged():
    """The default integrator's travel times agree with RK5 at accuracy 1e-8 to 0.5%."""
    for name, order, prediction in (("cluttered", 2, "vandermonde"), ("corridor", 3, "lyapunov")):
        scenario = scenarios.get_scenario(name)
        default = simulate(scenario, order, prediction).travel_time
        precise = simulate(scenario, order, prediction, integrator="runge_kutta5", accuracy=1e-8,
                           max_step_size=0.1).travel_time
        assert abs(default - precise) / precise < 0.005, (name, default, precise)


def test_not_reaching_by_t_final(tmp_path):
    result = simulate(scenarios.cluttered(), 2, "vandermonde", t_final=3.0)
    assert not result.reached and result.travel_time is None
    assert result.times[-1] == pytest.approx(3.0)
    summary = result.summary()
    json.dumps(summary)
    assert summary["reached"] is False and summary["travel_time"] is None


def test_result_save_load_and_summary(tmp_path):
    result = simulate(scenarios.cluttered(), 2, "vandermonde")
    summary = result.summary()
    for key in ("travel_time", "reached", "min_clearance", "max_speed", "wall_time_s", "steps",
                "realtime_factor"):
        assert key in summary
    json.dumps(summary)
    assert summary["realtime_factor"] == pytest.approx(result.sim_time / result.wall_time_s)
    assert np.all(np.diff(result.times) >= 0.05 - 1e-9)  # samples at most every 0.05 s
    assert result.max_speed == pytest.approx(np.linalg.norm(result.states[:, 2:4], axis=1).max())
    path = tmp_path / "run.npz"
    result.save(path)
    loaded = NavigationResult.load(path)
    np.testing.assert_array_equal(loaded.states, result.states)
    np.testing.assert_array_equal(loaded.governor, result.governor)
    np.testing.assert_array_equal(loaded.speeds, result.speeds)
    assert result.max_speed == result.speeds.max()
    assert loaded.summary() == summary


def test_order_one_max_speed_is_the_command():
    result = simulate(scenarios.cluttered(), 1, "lyapunov")
    speeds = np.linalg.norm(result.governor - result.states, axis=1)  # |u| = k0 |y - x| with k0 = 1
    assert result.max_speed == pytest.approx(speeds.max())
    np.testing.assert_allclose(result.speeds, speeds, atol=1e-12)
    fast = simulate(scenarios.cluttered(), 1, "lyapunov", roots=[-2.0])  # k0 = 2
    np.testing.assert_allclose(fast.speeds, 2.0 * np.linalg.norm(fast.governor - fast.states, axis=1),
                               atol=1e-12)


def test_custom_prediction_object():
    scenario = scenarios.cluttered()
    prediction = make_prediction("vandermonde", 2, 2)
    result = simulate(scenario, 2, prediction)
    assert result.reached and result.prediction == "vandermonde"


def test_bad_input():
    scenario = scenarios.cluttered()
    with pytest.raises(ValueError, match="order"):
        simulate(scenario, 0, "lyapunov")
    with pytest.raises(ValueError, match="lyapunov.*vandermonde"):
        simulate(scenario, 2, "ellipse")
    with pytest.raises(ValueError, match="strictly negative"):
        simulate(scenario, 2, "vandermonde", roots=[-1 + 1j, -1 - 1j])
    with pytest.raises(ValueError, match="t_final"):
        simulate(scenario, 2, "vandermonde", t_final=0.0)
    with pytest.raises(ValueError, match="t_final"):
        simulate(scenario, 2, "vandermonde", t_final=-5.0)
    with pytest.raises(ValueError, match="integrator must be one of.*runge_kutta3"):
        simulate(scenario, 2, "vandermonde", integrator="rk45")
    with pytest.raises(ValueError, match="settle_time"):
        simulate(scenario, 2, "vandermonde", settle_time=-1.0)
    with pytest.raises(ValueError, match="roots must have order"):
        simulate(scenario, 2, "vandermonde", roots=[-1.0])
    with pytest.raises(ValueError, match="dimension"):
        Scenario(scenario.world, [[1, 1, 1], [2, 2, 2]])
    with pytest.raises(ValueError, match="scenario"):
        build_navigation_diagram("corridor", 2, "lyapunov")  # a name, not a Scenario
    with pytest.raises(ValueError, match="segment"):
        Scenario(scenario.world, [[4.5, 2.0], [6.5, 2.0]])
