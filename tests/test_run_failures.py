"""Runs that fail say so: a collision is reported as one, a non-finite state or a collapsing
step ends the run with one clear error, a large path gain still settles."""

import pytest


@pytest.mark.timeout(300)
def test_collision_is_reported_as_one(tmp_path, monkeypatch):
    """A run that collides (forced here by removing the step limit, in process) says
    COLLISION with the time and place, JSON collision: true, and exits 3."""
    import importlib
    import json

    from drake_gov import cli

    module = importlib.import_module("drake_gov.navigation.simulate")
    monkeypatch.setattr(module, "_limit_step", lambda config, *args: config)
    room = tmp_path / "gain80.yaml"
    room.write_text(open("examples/my_room.yaml").read().replace("governor_gain: 4.0", "governor_gain: 80"))
    out = tmp_path / "run.json"
    code = cli.main(["run", str(room), "--json", str(out)])
    summary = json.loads(out.read_text())
    assert code == cli.EXIT_COLLISION == 3
    assert summary["collision"] is True and summary["min_clearance"] < 0.0
    assert len(summary["collision_position"]) == 2 and summary["collision_time"] > 0.0


@pytest.mark.timeout(120)
def test_non_finite_state_ends_the_run_with_a_clear_error():
    import numpy as np

    from drake_gov import SimulationError, scenarios, simulate
    from drake_gov.robots import IntegratorChain

    class Exploding(IntegratorChain):
        """A chain whose start state is NaN: the run must stop, not hang or go on."""

        def add_to_builder(self, builder, start, name=""):
            return super().add_to_builder(builder, np.array([np.nan, start[1]]), name)

    with pytest.raises((SimulationError, ValueError), match="non-finite|finite"):
        simulate(scenarios.cluttered(), robot=Exploding(2, 2), t_final=5.0)


@pytest.mark.timeout(120)
def test_collapsing_step_ends_the_run():
    from pydrake.systems.analysis import SimulatorConfig

    from drake_gov import SimulationError, scenarios, simulate

    config = SimulatorConfig(integration_scheme="runge_kutta3", accuracy=1e-300, max_step_size=0.05,
                             use_error_control=True)
    with pytest.raises(SimulationError, match="step fell below"):
        simulate(scenarios.cluttered(), 2, "vandermonde", simulator_config=config, t_final=5.0)


@pytest.mark.timeout(600)
def test_a_large_path_gain_settles_at_the_goal():
    """k_P = 1000 doubled the travel time (the governor chattered about the goal with 0.05 s
    steps); the step limit h k_g / tau <= 1/2 with tau = 1/k_P lets it settle. k_P = 250 chatters
    as well without the limit (h k_g k_P = 50 >> 1/2) and takes a quarter of the steps."""
    from drake_gov import scenarios, simulate

    room = scenarios.get_scenario("examples/my_room.yaml")
    base = simulate(room, path_gain=1.0, governor_period=0.05)
    for period in (None, 0.05):
        fast = simulate(room, path_gain=250.0, governor_period=period)
        assert fast.reached and not fast.collision
        assert fast.travel_time <= 1.05 * base.travel_time, (period, fast.travel_time, base.travel_time)
