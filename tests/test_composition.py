"""add_navigation composes: two governed robots in one DiagramBuilder."""

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from drake_gov import IntegratorChain, add_loggers, add_navigation, scenarios, simulate

T_FINAL = 15.0


def _config(step):
    return SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=step,
                           use_error_control=False)


def test_two_navigations_in_one_builder_match_each_alone():
    cluttered, corridor = scenarios.cluttered(), scenarios.corridor()
    first = IntegratorChain(2, 2, prediction="vandermonde")
    second = IntegratorChain(3, 2, prediction="lyapunov")
    builder = DiagramBuilder()
    a = add_navigation(builder, cluttered, first, name="a")
    b = add_navigation(builder, corridor, second, name="b")
    logs_a, logs_b = add_loggers(builder, a), add_loggers(builder, b)
    diagram = builder.Build()
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"a/plant", "a/safety", "a/governor", "a/planner", "b/plant", "b/safety", "b/governor",
            "b/planner"} <= names
    simulator = Simulator(diagram)
    ApplySimulatorConfig(_config(0.05), simulator)
    simulator.AdvanceTo(T_FINAL)
    context = simulator.get_context()
    for scenario, robot, logs in ((cluttered, first, logs_a), (corridor, second, logs_b)):
        alone = simulate(scenario, robot=robot, t_final=T_FINAL, simulator_config=_config(0.05),
                         stop_at_arrival=False)
        together = logs["robot_state"].FindLog(context).data().T
        governor = logs["governor_position"].FindLog(context).data().T
        assert together.shape == alone.states.shape
        np.testing.assert_allclose(together, alone.states, rtol=0, atol=1e-12)
        np.testing.assert_allclose(governor, alone.governor, rtol=0, atol=1e-12)
        assert np.linalg.norm(together[-1, :2] - together[0, :2]) > 1.0  # it moved


def test_handles_give_ports_and_systems():
    builder = DiagramBuilder()
    handles = add_navigation(builder, scenarios.cluttered(), IntegratorChain(2, 2))
    assert handles.plant.get_name() == "plant" and handles.governor.get_name() == "governor"
    assert handles.robot_state.size() == 4 and handles.robot_position.size() == 2
    assert handles.governor_position.get_name() == "governor_position"
    assert handles.safety_level.size() == 1 and handles.reference.get_name() == "reference"
    assert len(handles.systems) == 4 and handles.controller is None  # the closed loop, safety, governor, planner


def test_same_name_twice_is_refused():
    builder = DiagramBuilder()
    add_navigation(builder, scenarios.cluttered(), IntegratorChain(2, 2))
    with pytest.raises(ValueError, match="already has a navigation named ''"):
        add_navigation(builder, scenarios.cluttered(), IntegratorChain(2, 2))


@pytest.mark.parametrize("order, dim", [(1, 2), (2, 2), (3, 3), (4, 2), (6, 3)])
@pytest.mark.parametrize("separate", [False, True])
def test_compiled_chain_equals_the_python_blocks(order, dim, separate):
    """IntegratorChain.add_to_builder's C++ closed loop (one LinearSystem) and its C++ plant and
    controller (separate_controller) follow the same trajectory as IntegratorChainPlant +
    PhDController (the documented equations), to 1e-12."""
    from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

    from drake_gov.robots import IntegratorChainPlant, PhDController

    robot = IntegratorChain(order, dim, separate_controller=separate)
    rng = np.random.default_rng(order)
    start, goal = rng.normal(size=dim), rng.normal(size=dim)
    runs = []
    for compiled in (True, False):
        builder = DiagramBuilder()
        if compiled:
            parts = robot.add_to_builder(builder, start)
            assert (parts.controller is None) != separate
            state, goal_in = parts.robot_state, parts.governor_position
        else:
            plant = builder.AddSystem(IntegratorChainPlant(order, dim, initial_position=start))
            controller = builder.AddSystem(PhDController(robot.gains, dim))
            builder.Connect(plant.robot_state_output, controller.robot_state_input)
            builder.Connect(controller.u_output, plant.u_input)
            state, goal_in = plant.robot_state_output, controller.governor_position_input
        builder.Connect(builder.AddSystem(ConstantVectorSource(goal)).get_output_port(), goal_in)
        logger = LogVectorOutput(state, builder, publish_period=0.05)
        simulator = Simulator(builder.Build())
        ApplySimulatorConfig(_config(0.05), simulator)
        simulator.AdvanceTo(8.0)
        runs.append(logger.FindLog(simulator.get_context()).data())
    np.testing.assert_allclose(runs[0], runs[1], rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs[0][:dim, 0], start, rtol=0, atol=0)  # at rest at the start
    assert np.linalg.norm(runs[0][:dim, -1] - goal) < 0.05 * np.linalg.norm(start - goal)
