import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_gov import (
    IntegratorChainPlant,
    PhDController,
    companion_matrix,
    default_roots,
    is_non_overshooting,
    phd_gains,
)


def test_gains_match_polynomial():
    np.testing.assert_allclose(phd_gains([-1.0, -2.0]), [2.0, 3.0])  # l^2 + 3l + 2
    np.testing.assert_allclose(phd_gains([-1.0, -1.5, -2.0]), [3.0, 6.5, 4.5])
    np.testing.assert_allclose(phd_gains([-1.0]), [1.0])
    # complex-conjugate roots give real gains: (l + 1)^2 + 4
    np.testing.assert_allclose(phd_gains([-1 + 2j, -1 - 2j]), [5.0, 2.0])


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_companion_matrix_eigenvalues_are_the_roots(order):
    roots = default_roots(order)
    eig = np.sort(np.linalg.eigvals(companion_matrix(phd_gains(roots))).real)
    np.testing.assert_allclose(eig, np.sort(roots), atol=1e-6)


def test_default_roots():
    np.testing.assert_allclose(default_roots(1), [-1.0])
    np.testing.assert_allclose(default_roots(3), [-1.0, -1.5, -2.0])


def test_non_overshooting():
    assert is_non_overshooting(phd_gains([-1.0, -2.0, -3.0]))
    assert is_non_overshooting(phd_gains([-1.0, -1.0, -1.0]))  # repeated real roots
    assert not is_non_overshooting(phd_gains([-1 + 1j, -1 - 1j]))
    assert not is_non_overshooting([-1.0, 1.0])  # l^2 + l - 1 has a positive root


def test_controller_output_matches_formula():
    rng = np.random.default_rng(0)
    gains = phd_gains([-1.0, -1.5, -2.0])
    controller = PhDController(gains, 2)
    context = controller.CreateDefaultContext()
    x = rng.normal(size=6)
    y = rng.normal(size=2)
    controller.robot_state_input.FixValue(context, x)
    controller.governor_position_input.FixValue(context, y)
    expected = -(gains[0] * x[0:2] + gains[1] * x[2:4] + gains[2] * x[4:6]) + gains[0] * y
    np.testing.assert_allclose(controller.u_output.Eval(context), expected, atol=1e-14)


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_closed_loop_is_hurwitz_and_converges(order):
    dim = 2
    controller = PhDController.from_roots(default_roots(order), dim)
    builder = DiagramBuilder()
    plant = builder.AddSystem(IntegratorChainPlant(order, dim))
    builder.AddSystem(controller)
    goal = builder.AddSystem(ConstantVectorSource(np.array([1.5, -0.5])))
    builder.Connect(plant.robot_state_output, controller.robot_state_input)
    builder.Connect(goal.get_output_port(), controller.governor_position_input)
    builder.Connect(controller.u_output, plant.u_input)
    diagram = builder.Build()
    # The closed loop is linear in (X - Y): probe its matrix column by column
    # through the diagram's own derivatives, then check it is Hurwitz.
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    y_state = np.zeros(order * dim)
    y_state[:dim] = [1.5, -0.5]
    columns = []
    for k in range(order * dim):
        plant.set_initial_state(plant_context, y_state + np.eye(order * dim)[k])
        columns.append(diagram.EvalTimeDerivatives(context).CopyToVector())
    closed_loop = np.column_stack(columns)
    np.testing.assert_allclose(closed_loop, np.kron(companion_matrix(controller.gains), np.eye(dim)),
                               atol=1e-12)
    assert np.max(np.linalg.eigvals(closed_loop).real) < 0
    simulator = Simulator(diagram)
    plant_context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    plant.set_initial_state(plant_context, np.random.default_rng(order).normal(size=order * dim))
    simulator.AdvanceTo(30.0)
    final = plant_context.get_continuous_state_vector().CopyToVector()
    np.testing.assert_allclose(final[:dim], [1.5, -0.5], atol=1e-4)
    np.testing.assert_allclose(final[dim:], 0.0, atol=1e-4)


def test_non_hurwitz_gains_are_refused():
    with pytest.raises(ValueError, match="Hurwitz"):
        PhDController([-1.0, 2.0], 2)
    with pytest.raises(ValueError, match="Hurwitz"):
        PhDController.from_roots([0.5, -1.0], 2)


@pytest.mark.parametrize("gains, match", [([], "at least one"), ([1.0, np.nan], "finite"),
                                          ([[1.0, 2.0], [3.0, 4.0]], "1-D")])
def test_bad_gains_are_refused(gains, match):
    with pytest.raises(ValueError, match=match):
        PhDController(gains, 2)


def test_bad_roots_are_refused():
    with pytest.raises(ValueError, match="conjugate"):
        phd_gains([-1 + 1j, -2.0])
    with pytest.raises(ValueError, match="finite"):
        phd_gains([np.nan, -1.0])
    with pytest.raises(ValueError, match="dim"):
        PhDController.from_roots([-1.0, -2.0], 0)
