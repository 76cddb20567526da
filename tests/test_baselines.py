"""The baselines (CBF-QP filter, constant-speed tracking) and the comparison, against independent answers."""

import itertools
import json

import numpy as np
import pytest
from cli_run import cli

from drake_gov import Scenario, World, scenarios
from drake_gov.baselines.cbf_qp import CbfQpFilter, UnicycleCbfFilter, row_violation
from drake_gov.baselines.compare import comparison_row, outcome
from drake_gov.baselines.params import BaselineParams, check_methods
from drake_gov.baselines.run import deadlock_time, fastest_safe_speed, run_baseline, run_methods
from drake_gov.config import IntegratorChainConfig, UnicycleConfig
from drake_gov.robots.integrator_chain import IntegratorChain as IntegratorChainRobot
from drake_gov.robots.kinds import QuadrotorConfig
from drake_gov.robots.phd import default_roots, phd_gains


def brute_projection(u_nominal, normals, bounds, box=None):
    """argmin ||u - u_nom|| over {n_j . u >= b_j} (and |u_k| <= box) in 2-D, by enumeration:
    the optimum is u_nom, a projection onto one row's line, or a vertex of two rows."""
    rows = [(n, b) for n, b in zip(normals, bounds, strict=True)]
    if box is not None:
        rows += [(np.array(e), -box) for e in ((1, 0), (-1, 0), (0, 1), (0, -1))]
    a = np.array([n for n, _ in rows])
    b = np.array([v for _, v in rows])

    def feasible(u):
        return np.all(a @ u >= b - 1e-9)

    candidates = [u_nominal]
    for n, v in rows:
        candidates.append(u_nominal + (v - n @ u_nominal) * n / (n @ n))
    for (n1, v1), (n2, v2) in itertools.combinations(rows, 2):
        m = np.array([n1, n2])
        if abs(np.linalg.det(m)) > 1e-12:
            candidates.append(np.linalg.solve(m, [v1, v2]))
    good = [u for u in candidates if feasible(u)]
    if not good:
        return None
    return min(good, key=lambda u: np.linalg.norm(u - u_nominal))


def random_states(world, order, count, rng):
    states = []
    while len(states) < count:
        p = rng.uniform(-0.5, 10.5, 2)
        if world.clearance(p) > 0.02:
            states.append(np.concatenate([p, rng.normal(scale=1.0, size=2 * (order - 1))]))
    return states


@pytest.mark.parametrize("order", [2, 3])
def test_filter_satisfies_every_row_and_is_the_projection(order):
    world = scenarios.get_scenario("cluttered").world
    roots = default_roots(order)
    cbf = CbfQpFilter(world, roots, cutoff=2.0)
    rng = np.random.default_rng(order)
    solved = 0
    for state in random_states(world, order, 150, rng):
        u_nominal = rng.normal(scale=4.0, size=2)
        step = cbf.solve(state, u_nominal)
        expected = brute_projection(u_nominal, step.normals, step.bounds)
        if expected is None:
            assert not step.feasible
            continue
        assert step.feasible
        assert row_violation(step) <= 1e-5
        np.testing.assert_allclose(step.u, expected, atol=1e-4)
        solved += step.solved
    assert solved >= 30  # the projection was exercised, not only the nominal shortcut


def test_every_step_of_a_run_keeps_its_rows(monkeypatch):
    """Along a whole closed-loop run (cluttered, order 3, the carrot at 2 m/s so that the filter
    acts), every feasible step satisfies each of its ECBF rows to OSQP's tolerance."""
    steps = []
    solve = CbfQpFilter.solve

    def recording(self, state, u_nominal, initial_guess=None):
        steps.append(solve(self, state, u_nominal, initial_guess))
        return steps[-1]

    monkeypatch.setattr(CbfQpFilter, "solve", recording)
    scenario = scenarios.get_scenario("cluttered")
    run = run_baseline(scenario, IntegratorChainConfig(order=3), "cbf_qp", BaselineParams(cbf_speed=2.0))
    assert len(steps) == run.filter_log.steps > 1000
    feasible = [step for step in steps if step.feasible]
    assert sum(step.solved for step in feasible) >= 100
    assert max(row_violation(step) for step in feasible) <= 1e-5


def test_unicycle_filter_is_the_projection_of_its_point_ahead():
    """For the unicycle the filter projects the velocity of its point ahead of the axle,
    p' = J (v, omega): J u equals the exact projection of J u_nom onto the rows in p'-space, the
    rows keep a disk of rho + l about that point, and an infeasible step stops the robot."""
    world = scenarios.get_scenario("office").world
    cbf = UnicycleCbfFilter(world, 1.5, lookahead=0.2)
    rng = np.random.default_rng(5)
    solved = 0
    lower, upper = world.workspace
    for _ in range(200):
        state = np.r_[rng.uniform(lower, upper), rng.uniform(-np.pi, np.pi)]
        if world.clearance(cbf.point(state)) < 0.25:
            continue
        c, s = np.cos(state[2]), np.sin(state[2])
        jacobian = np.array([[c, -0.2 * s], [s, 0.2 * c]])
        u_nominal = rng.normal(scale=[2.0, 3.0])
        step = cbf.solve(state, u_nominal)
        normals = step.normals @ np.linalg.inv(jacobian)  # the rows in p'-space: unit normals
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-9)
        expected = brute_projection(jacobian @ u_nominal, normals, step.bounds)
        if expected is None:
            assert not step.feasible and np.array_equal(step.u, np.zeros(2))
            continue
        assert row_violation(step) <= 1e-5
        np.testing.assert_allclose(jacobian @ step.u, expected, atol=1e-4)
        solved += step.solved
    assert solved >= 20
    # A wall 1 m right of the point ahead: h = 1 - rho - l, the row's bound -c h.
    wall = World([np.array([[2.0, -5], [3, -5], [3, 5], [2, 5]])], robot_radius=0.3)
    step = UnicycleCbfFilter(wall, 1.5, lookahead=0.2, cutoff=5.0).solve(np.array([0.8, 0.0, 0.0]), np.zeros(2))
    np.testing.assert_allclose(step.bounds, [-1.5 * (1.0 - 0.3 - 0.2)], atol=1e-12)


def test_unicycle_comparison_runs_and_stays_clear():
    scenario = scenarios.get_scenario("office")
    runs = run_methods(scenario, UnicycleConfig(), ["governor", "cbf_qp"])
    assert [outcome(r, scenario.goal) for r in runs] == ["reached", "reached"]
    cbf = runs[1].result
    assert min(scenario.world.clearance(p) for p in cbf.positions) > 0.0
    np.testing.assert_allclose(cbf.speeds, np.abs(runs[1].inputs[:, 0]))


def test_rows_are_the_ecbf_condition_of_the_nearest_half_space():
    # One square; the point left of it: n = (-1, 0), h = dist - rho, h' = n . v, h'' = n . a.
    world = World([np.array([[2.0, -1], [3, -1], [3, 1], [2, 1]])], robot_radius=0.2)
    roots = [-1.0, -1.5, -2.0]
    c = phd_gains(roots)
    cbf = CbfQpFilter(world, roots, cutoff=5.0)
    x, v, a = np.array([0.5, 0.3]), np.array([0.7, -0.1]), np.array([0.2, 0.4])
    step = cbf.solve(np.concatenate([x, v, a]), np.zeros(2))
    assert step.normals.shape == (1, 2)
    np.testing.assert_allclose(step.normals[0], [-1.0, 0.0], atol=1e-12)
    h = 2.0 - 0.5 - 0.2
    np.testing.assert_allclose(step.bounds[0], -(c[0] * h + c[1] * (-0.7) + c[2] * (-0.2)), atol=1e-12)


def test_no_obstacle_within_the_cutoff_returns_the_nominal_exactly():
    world = World([np.array([[20.0, 20], [21, 20], [21, 21], [20, 21]])], robot_radius=0.2)
    cbf = CbfQpFilter(world, default_roots(2), cutoff=1.0)
    u_nominal = np.array([123.456, -7.0])
    step = cbf.solve(np.array([0.0, 0.0, 5.0, 5.0]), u_nominal)
    assert step.normals.shape[0] == 0 and not step.solved
    assert np.array_equal(step.u, u_nominal)


def test_infeasible_qp_brakes_and_is_counted():
    # Between two walls 0.6 m apart, rushing at one of them with |u| <= 0.1: no input keeps both rows.
    world = World([np.array([[-5.0, 0.3], [5, 0.3], [5, 1], [-5, 1]]),
                   np.array([[-5.0, -1], [5, -1], [5, -0.3], [-5, -0.3]])], robot_radius=0.05)
    cbf = CbfQpFilter(world, default_roots(2), max_input=0.1)
    state = np.array([0.0, 0.2, 0.0, 3.0])
    step = cbf.solve(state, np.zeros(2))
    assert not step.feasible
    gains = phd_gains(default_roots(2))
    np.testing.assert_allclose(step.u, np.clip(-gains[1] * state[2:], -0.1, 0.1))


def test_deadlock_time_from_samples():
    times = np.arange(0.0, 30.0, 0.05)
    speeds = np.where(times < 5.0, 1.0, 0.001)
    positions = np.zeros((times.size, 2))
    assert deadlock_time(times, speeds, positions, np.array([9.0, 0.0])) == pytest.approx(5.0)
    assert deadlock_time(times, speeds, positions, np.array([0.0, 0.0])) is None  # at the goal: arrived, not stuck
    assert deadlock_time(times[:250], speeds[:250], positions[:250], np.array([9.0, 0.0])) is None  # 7.5 s only


def wall_scenario():
    wall = np.array([[4.0, -3], [5, -3], [5, 3], [4, 3]])
    world = World([wall], robot_radius=0.2, workspace=([-1.0, -5.0], [11.0, 5.0]))
    return Scenario(world, [[0.0, 0.0], [3.5, 3.6], [5.5, 3.6], [10.0, 0.0]], name="wall", t_final=60.0)


def test_cbf_with_a_goal_nominal_stalls_in_front_of_a_wide_wall():
    scenario = wall_scenario()
    # The cut-off holds the wall from the start: the ECBF's cascade starts positive and holds.
    run = run_baseline(scenario, IntegratorChainConfig(order=2), "cbf_qp", BaselineParams(nominal="goal", cutoff=20.0))
    assert outcome(run, scenario.goal) == "deadlock"
    stop = run.result.positions[-1]
    assert stop[0] == pytest.approx(4.0 - 0.2, abs=0.05) and abs(stop[1]) < 1e-6
    assert run.result.sim_time < 40.0  # ended by the deadlock monitor, not at t_final
    # The governor on the same robot and path goes round it.
    governor = run_methods(scenario, IntegratorChainConfig(order=2), ["governor"])[0]
    assert outcome(governor, scenario.goal) == "reached"


def test_fast_constant_speed_collides_and_the_bisection_finds_a_safe_speed():
    scenario = scenarios.get_scenario("cluttered")
    robot = IntegratorChainConfig(order=2)
    fast = run_baseline(scenario, robot, "constant_speed", speed=4.0)
    assert outcome(fast, scenario.goal) == "collision"
    # Independently of the run's own figure: a logged position inside an inflated obstacle.
    world = scenario.world
    assert min(world.clearance(p) for p in fast.result.positions) < 0.0
    speed, runs = fastest_safe_speed(scenario, robot, tolerance=0.05)
    assert runs >= 3
    safe = run_baseline(scenario, robot, "constant_speed", speed=speed)
    assert outcome(safe, scenario.goal) == "reached"
    assert min(world.clearance(p) for p in safe.result.positions) >= 0.0
    # The carrot moves at v: the tracked run cannot arrive before the path is done at that speed.
    from drake_gov.planners.free_space import path_length

    assert safe.result.travel_time >= path_length(scenario.path) / speed - 1e-9


def test_governor_rows_equal_drake_gov_run(tmp_path):
    summary = tmp_path / "run.json"
    out = cli("run", "cluttered", "--order", "3", "--json", summary)  # in this process (tests/cli_run.py)
    assert out.returncode == 0, out.stderr
    rows = tmp_path / "compare.json"
    out = cli("compare", "cluttered", "--orders", "3", "--methods", "governor,cbf_qp", "--json", rows)
    assert out.returncode == 0, out.stderr
    run = json.loads(summary.read_text())
    table = {r["method"]: r for r in json.loads(rows.read_text())}
    assert table["governor"]["travel_time"] == pytest.approx(run["travel_time"], abs=1e-9)
    assert table["governor"]["min_clearance"] == pytest.approx(run["min_clearance"], abs=1e-12)
    assert table["cbf_qp"]["outcome"] in ("reached", "collision", "deadlock", "timeout")
    assert table["cbf_qp"]["qp_infeasible"] >= 0 and table["cbf_qp"]["step_median_us"] > 0
    assert "governor" in out.stdout and "cbf_qp" in out.stdout


def test_comparison_row_figures_from_the_log():
    scenario = scenarios.get_scenario("cluttered")
    run = run_baseline(scenario, IntegratorChainConfig(order=2), "cbf_qp", BaselineParams(cbf_speed=1.0))
    row = comparison_row(run, scenario)
    u = run.inputs
    assert row["max_input"] == pytest.approx(np.linalg.norm(u, axis=1).max())
    dt = np.diff(run.result.times)
    assert row["input_energy"] == pytest.approx(np.sum(dt * (np.sum(u[1:] ** 2, 1) + np.sum(u[:-1] ** 2, 1)) / 2))
    assert row["switches"] == run.filter_log.switches and row["qp_infeasible"] == run.filter_log.infeasible


def test_bad_input():
    with pytest.raises(ValueError, match="methods: 'mpc' is not one of"):
        check_methods("governor,mpc")
    with pytest.raises(ValueError, match="baselines.cbf_speed must be a number > 0"):
        BaselineParams(cbf_speed=-1.0).check()
    with pytest.raises(ValueError, match="baselines.nominal must be one of"):
        BaselineParams(nominal="wall").check()
    with pytest.raises(ValueError, match="2-D"):
        run_methods(scenarios.get_scenario("forest3d"), IntegratorChainConfig(order=2), ["cbf_qp"])
    out = cli("compare", "cluttered", "--methods", "mpc")
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert out.stderr.strip().splitlines()[-1].startswith("drake-gov: error: methods: 'mpc'")


def test_methods_are_a_campaign_axis():
    pytest.importorskip("pandas")
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import RobotEntry, expand, spec_from_dict

    spec = spec_from_dict({"name": "m", "scenarios": ["cluttered"], "robots": [RobotEntry(orders=[2])],
                           "methods": ["governor", "cbf_qp", "constant_speed"],
                           "baselines": BaselineParams(constant_speed=0.8)})
    runs = expand(spec)
    assert [r["method"] for r in runs] == ["governor", "cbf_qp", "constant_speed"]
    frame = run_campaign(spec, serial=True)
    rows = {r["method"]: r for r in frame.to_dict("records")}
    assert not any(r["error"] for r in rows.values())
    direct = run_methods(scenarios.get_scenario("cluttered"), IntegratorChainConfig(order=2), ["governor", "cbf_qp"])
    assert rows["governor"]["travel_time"] == pytest.approx(direct[0].result.travel_time, abs=1e-9)
    assert rows["cbf_qp"]["travel_time"] == pytest.approx(direct[1].result.travel_time, abs=1e-9)
    assert rows["constant_speed"]["carrot_speed"] == 0.8
    from drake_gov.campaign.report import markdown

    report = markdown(frame)
    assert "Comparison" in report and all(f"| {m} | 2 | 1 |" in report for m in rows)
    from drake_gov.baselines.compare import summarize

    paired = {s["method"]: s["time_vs_governor"] for s in summarize(list(rows.values()))}
    assert paired["governor"] == 1.0
    assert paired["cbf_qp"] == pytest.approx(rows["cbf_qp"]["travel_time"] / rows["governor"]["travel_time"])
    flying = spec_from_dict({"name": "u", "scenarios": ["forest3d"], "robots": [RobotEntry(orders=[2])],
                             "methods": ["cbf_qp"]})
    from drake_gov.campaign.spec import check_runs

    with pytest.raises(ValueError, match="runs in 2-D worlds; forest3d is 3-D"):
        check_runs(expand(flying))
    drone = spec_from_dict({"name": "u", "scenarios": ["cluttered"], "robots": [RobotEntry(robot=QuadrotorConfig())],
                            "methods": ["cbf_qp"]})
    with pytest.raises(ValueError, match="quadrotor robot declares no cbf_qp baseline"):
        check_runs(expand(drone))


class _PointRobot:
    """A velocity-controlled point x' = u under u = k (g - x), written here from Drake's
    Integrator and a Python controller, with the comparison hooks (not a drake_gov robot class):
    the baselines must drive it through the Robot interface alone."""

    baselines = ("cbf_qp", "constant_speed")
    headings = None

    def __init__(self, k: float):
        from drake_gov.robots.predictions import make_prediction

        self.k, self.dim, self.state_size = k, 2, 2
        self.prediction = make_prediction("vandermonde", 1, 2, np.array([-k]))
        self.max_step_size = IntegratorChainRobot(1, 2, roots=[-k]).max_step_size

    def add_open_loop(self, builder, start, name=""):
        from pydrake.systems.framework import LeafSystem
        from pydrake.systems.primitives import Integrator

        from drake_gov.robots.base import OpenLoopSystems, RobotSystems

        k = self.k

        class Controller(LeafSystem):
            def __init__(self):
                super().__init__()
                self.goal = self.DeclareVectorInputPort("governor_position", 2)
                self.state = self.DeclareVectorInputPort("robot_state", 2)
                self.DeclareVectorOutputPort("u", 2, self._u, prerequisites_of_calc={self.all_input_ports_ticket()})

            def _u(self, context, out):
                out.SetFromVector(k * (self.goal.Eval(context) - self.state.Eval(context)))

        plant = builder.AddSystem(Integrator(np.asarray(start, float)))
        controller = builder.AddSystem(Controller())
        builder.Connect(plant.get_output_port(), controller.state)
        systems = RobotSystems(plant=plant, controller=controller, governor_position=controller.goal,
                               robot_state=plant.get_output_port(), robot_position=plant.get_output_port())
        return OpenLoopSystems(systems, controller.get_output_port(), plant.get_input_port(), 0.0)

    def control_inputs(self, states, goals):
        return self.k * (np.asarray(goals) - np.asarray(states))

    def input_speeds(self, states, inputs):
        return np.linalg.norm(inputs, axis=1)

    def filter_dynamics(self):
        from drake_gov.robots.base import ChainDynamics

        return ChainDynamics(np.array([-self.k]))

    def add_to_builder(self, builder, start, name=""):
        loop = self.add_open_loop(builder, start, name)
        builder.Connect(loop.u_nominal, loop.u)
        return loop.systems

    def rest_state(self, position):
        return np.asarray(position, float)

    def speeds(self, states, governor):
        return np.linalg.norm(self.control_inputs(states, governor), axis=1)

    def describe(self):
        return {"robot": "point", "order": 1, "prediction": "vandermonde"}


def test_a_robot_defined_here_runs_every_method_through_the_robot_interface():
    """The baselines use only the Robot hooks: a point written here (Drake's Integrator, its own
    controller) runs the CBF-QP filter and constant-speed tracking exactly as the library's
    first-order chain with the same root, to 1e-9 s and 1e-9 m."""
    scenario = scenarios.get_scenario("cluttered")
    params = BaselineParams(constant_speed=0.8)
    for method in ("cbf_qp", "constant_speed"):
        mine = run_baseline(scenario, _PointRobot(1.5), method, params, t_final=40.0).result
        chain = run_baseline(scenario, IntegratorChainRobot(1, 2, roots=[-1.5]), method, params, t_final=40.0).result
        assert mine.travel_time == pytest.approx(chain.travel_time, abs=1e-9), method
        assert mine.min_clearance == pytest.approx(chain.min_clearance, abs=1e-9), method
        assert np.allclose(mine.positions, chain.positions, atol=1e-9, rtol=0.0), method
        assert mine.robot == "point" and chain.robot == "integrator_chain"


def test_a_robot_without_the_hooks_is_refused_by_name():
    """A robot that declares a method but not the one asked, or none: one line naming it."""
    scenario = scenarios.get_scenario("cluttered")
    robot = _PointRobot(1.5)
    robot.baselines = ("constant_speed",)
    with pytest.raises(ValueError, match=r"cbf_qp cannot drive the point robot \(it declares constant_speed\)"):
        run_baseline(scenario, robot, "cbf_qp", BaselineParams(), t_final=5.0)
    robot.baselines = ()
    with pytest.raises(ValueError, match="no comparison method can drive the point robot: it declares no baselines"):
        run_baseline(scenario, robot, "constant_speed", BaselineParams(constant_speed=1.0), t_final=5.0)


def test_each_kind_declares_the_baselines_its_robots_declare():
    """compare refuses by the registration (before building); a run by the robot: they agree."""
    from drake_gov.robots import registry

    for kind in registry.robot_kinds():
        dim = 3 if kind.name == "quadrotor" else 2
        assert tuple(kind.build(kind.schema(), dim).baselines) == tuple(kind.baselines), kind.name
