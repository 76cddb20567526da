import logging

import numpy as np
import pytest

from drake_gov import LyapunovEllipsoid, SafetyAssessment, VandermondeSimplex, World, default_roots

SQUARE = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)


def _system(prediction, world):
    safety = SafetyAssessment(world, prediction)
    return safety, safety.CreateDefaultContext()


def _sigma(safety, context, state, y):
    safety.robot_state_input.FixValue(context, state)
    safety.governor_position_input.FixValue(context, y)
    return float(safety.safety_level_output.Eval(context)[0])


@pytest.mark.parametrize("make", [lambda: LyapunovEllipsoid.from_roots(default_roots(2), 2),
                                  lambda: VandermondeSimplex(default_roots(2), 2)])
def test_sigma_equals_set_clearance_of_motion_range(make):
    prediction = make()
    world = World([SQUARE], 0.2, workspace=([-5, -5], [5, 5]))
    safety, context = _system(prediction, world)
    rng = np.random.default_rng(0)
    for _ in range(50):
        y = rng.uniform(-4, 4, 2)
        state = np.r_[y + rng.normal(size=2) * 0.3, rng.normal(size=2) * 0.3]
        expected = max(0.0, world.set_clearance(prediction.motion_range(state, y)))
        assert _sigma(safety, context, state, y) == pytest.approx(expected, abs=1e-12)


def test_sigma_is_zero_when_robot_in_collision():
    world = World([SQUARE], 0.2)
    for prediction in (LyapunovEllipsoid.from_roots([-1, -2], 2), VandermondeSimplex([-1, -2], 2)):
        safety, context = _system(prediction, world)
        # x0 inside the inflated square, y far away and free
        assert _sigma(safety, context, [1.1, 0.5, 0, 0], [3.0, 0.5]) == 0.0
        assert _sigma(safety, context, [0.5, 0.5, 0, 0], [3.0, 0.5]) == 0.0


def test_sigma_is_zero_when_motion_range_touches_inflated_obstacle():
    world = World([SQUARE], 0.2)
    prediction = VandermondeSimplex([-1, -2], 2)
    safety, context = _system(prediction, world)
    # x0 and y free, but the velocity vertex x0 + x1/2 reaches into the inflated square
    state = np.array([2.0, 0.5, -1.6, 0.0])
    assert world.clearance(state[:2]) > 0 and world.clearance([2.0, 0.5]) > 0
    assert prediction.vertices(state, [2.0, 0.5])[-1][0] == pytest.approx(1.2)
    assert _sigma(safety, context, state, [2.0, 0.5]) == pytest.approx(0.0, abs=1e-12)
    state[2] = -1.5  # the tip now 0.05 from the inflated boundary
    assert _sigma(safety, context, state, [2.0, 0.5]) == pytest.approx(0.05, abs=1e-12)


def test_solver_failure_gives_zero_and_warns_once(caplog, monkeypatch):
    """NNLS gives up (its iteration limit), the QP fallback fails too: sigma = 0, one warning."""
    from pydrake.solvers import ClarabelSolver

    from drake_gov.geometry import narrow_3d

    def nnls_gives_up(*args, **kwargs):
        return float("nan")  # what the compiled solve returns at its iteration limit

    class FailingClarabel:
        """A solver whose every solve stops after one iteration (non-optimal)."""

        def __init__(self):
            self._solver = ClarabelSolver()

        def solver_id(self):
            return self._solver.solver_id()

        def Solve(self, prog, guess, options):  # noqa: N802
            options.SetOption(ClarabelSolver.id(), "max_iter", 1)
            return self._solver.Solve(prog, guess, options)

    box = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], float)
    world = World([box], 0.2, solver=FailingClarabel())
    safety, context = _system(VandermondeSimplex([-1, -2, -3], 3), world)
    state = np.r_[1.5, 0.5, 0.5, 0.5, 0.0, 0.0, 0.1, 0.2, 0.0]
    with caplog.at_level(logging.WARNING, logger="drake_gov"), monkeypatch.context() as patch:
        patch.setattr(narrow_3d, "solve", nnls_gives_up)
        for k in range(5):
            assert _sigma(safety, context, state + 1e-3 * k, [2.5, 0.5, 0.5]) == 0.0
    failures = [r for r in caplog.records if "distance computation failed" in r.getMessage()]
    assert len(failures) == 1
    # The same query with a working solver is safe and positive.
    good, good_context = _system(VandermondeSimplex([-1, -2, -3], 3), World([box], 0.2))
    assert _sigma(good, good_context, state, [2.5, 0.5, 0.5]) > 0.0


def test_nonfinite_input_gives_zero_and_warns_once(caplog):
    safety, context = _system(VandermondeSimplex([-1, -2], 2), World([SQUARE], 0.2))
    with caplog.at_level(logging.WARNING, logger="drake_gov"):
        assert _sigma(safety, context, [np.nan, 0, 0, 0], [3.0, 0.5]) == 0.0
        assert _sigma(safety, context, [np.inf, 0, 0, 0], [3.0, 0.5]) == 0.0
    assert sum("non-finite" in r.getMessage() for r in caplog.records) == 1


@pytest.mark.parametrize("name", ["lyapunov", "vandermonde"])
def test_sigma_is_lipschitz_in_governor_position(name):
    rng = np.random.default_rng(1)
    world = World([SQUARE, SQUARE + [2.5, 1.0]], 0.2, workspace=([-3, -3], [6, 6]))
    order = 3
    prediction = (LyapunovEllipsoid.from_roots(default_roots(order), 2) if name == "lyapunov"
                  else VandermondeSimplex(default_roots(order), 2))
    safety, _ = _system(prediction, world)
    # sigma moves with y through the set's centre (constant 1) and, for the
    # Lyapunov ball, its radius (constant sqrt(S00) ||P^(1/2)|| <= eta).
    constant = 1.0 + prediction.eta
    lines = 0
    while lines < 5:
        start = rng.uniform(-2, 5, 2)
        if world.clearance(start) < 1.0:
            continue
        lines += 1
        direction = rng.normal(size=2)
        direction /= np.linalg.norm(direction)
        state = np.r_[start, rng.normal(size=4) * 0.05]
        h = 1e-3
        values = np.array([safety.safety_level(state, start + s * direction) for s in np.arange(0, 1, h)])
        slopes = np.abs(np.diff(values)) / h
        assert slopes.max() <= constant + 1e-6
        assert values.max() > 0.1  # the line is not all unsafe: the check has teeth


def test_cached_once_per_context():
    calls = []

    class Counting(VandermondeSimplex):
        def set_clearance(self, world, state, y):
            calls.append(1)
            return super().set_clearance(world, state, y)

    safety, context = _system(Counting([-1, -2], 2), World([SQUARE], 0.2))
    safety.robot_state_input.FixValue(context, [3.0, 0.5, 0, 0])
    safety.governor_position_input.FixValue(context, [3.0, 0.6])
    first = safety.safety_level_output.Eval(context)[0]
    second = safety.safety_level_output.Eval(context)[0]
    assert first == second and len(calls) == 1
    safety.governor_position_input.FixValue(context, [3.0, 0.7])
    safety.safety_level_output.Eval(context)
    assert len(calls) == 2


def test_ports_and_bad_arguments():
    world = World([SQUARE], 0.2)
    safety = SafetyAssessment(world, VandermondeSimplex([-1, -2, -3], 2))
    assert safety.GetInputPort("robot_state").size() == 6
    assert safety.GetInputPort("governor_position").size() == 2
    assert safety.GetOutputPort("safety_level").size() == 1
    with pytest.raises(ValueError, match="world"):
        SafetyAssessment("world", VandermondeSimplex([-1.0]))
    with pytest.raises(ValueError, match="dimension"):
        SafetyAssessment(world, LyapunovEllipsoid([1.0], 3))
    with pytest.raises(ValueError, match="state must have length 6"):
        safety.safety_level(np.zeros(4), np.zeros(2))
