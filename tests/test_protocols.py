"""A robot, a prediction and a planner defined here (not library classes) run
through simulate, add_navigation and the meshcat visualizer."""

import numpy as np
import pytest
import scipy.linalg
from helpers import meshcat_commands
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.geometry.optimization import Hyperellipsoid, VPolytope
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov import RobotSystems, Scenario, SolverFailure, World, scenarios, simulate
from drake_gov.robots import IntegratorChain, Prediction, Robot
from drake_gov.visualization.outlines import motion_range_outline


class LyapunovBallHere:
    """The Lyapunov ball of PhD control, computed here from scratch (D = I).

    For dX/dt = (K kron I)(X - Y): P_n solves K^T P + P K + I = 0 and the robot
    stays in B(y, sqrt((P_n^-1)_00) ||X - Y||_P).
    """

    name = "ball_here"

    def __init__(self, gains, dim):
        n = len(gains)
        companion = np.zeros((n, n))
        companion[:-1, 1:] = np.eye(n - 1)
        companion[-1] = -np.asarray(gains)
        p = scipy.linalg.solve_continuous_lyapunov(companion.T, -np.eye(n))
        self.big = np.kron(p, np.eye(dim))
        self.scale = np.sqrt(np.linalg.inv(p)[0, 0])
        self.dim = dim

    def radius(self, state, y):
        error = np.array(state, float)
        error[:self.dim] -= y
        return self.scale * np.sqrt(error @ self.big @ error)

    def motion_range(self, state, y):
        return Hyperellipsoid.MakeHypersphere(max(self.radius(state, y), 1e-12), np.asarray(y, float))

    def set_clearance(self, world, state, y):
        return world.set_clearance(self.motion_range(state, y))


class PointPlant(LeafSystem):
    """x' = u, state x (d,)."""

    def __init__(self, dim, start):
        super().__init__()
        index = self.DeclareContinuousState(BasicVector(np.asarray(start, float)))
        self.u = self.DeclareVectorInputPort("u", dim)
        self.state = self.DeclareStateOutputPort("robot_state", index)
        self.position = self.DeclareStateOutputPort("robot_position", index)

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self.u.Eval(context))


class PointController(LeafSystem):
    """u = k (y - x)."""

    def __init__(self, dim, gain):
        super().__init__()
        self.gain = gain
        self.x = self.DeclareVectorInputPort("robot_state", dim)
        self.y = self.DeclareVectorInputPort("governor_position", dim)
        self.DeclareVectorOutputPort("u", dim, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self.gain * self.y.Eval(context) - self.gain * self.x.Eval(context))


class SegmentPrediction:
    """x' = k (y - x) moves straight from x to y: M = conv(x, y)."""

    name = "segment"

    def motion_range(self, state, y):
        return VPolytope(np.column_stack([y, state]))

    def set_clearance(self, world, state, y):
        return world.set_clearance(self.motion_range(state, y))


class PointRobot:
    """A velocity-controlled point written against the Robot protocol only."""

    def __init__(self, dim, gain=1.0):
        self.dim, self.gain, self.state_size = dim, gain, dim
        self.prediction = SegmentPrediction()
        self.max_step_size = 0.05

    def add_to_builder(self, builder, start, name=""):
        prefix = f"{name}/" if name else ""
        plant = builder.AddNamedSystem(prefix + "plant", PointPlant(self.dim, start))
        controller = builder.AddNamedSystem(prefix + "controller", PointController(self.dim, self.gain))
        builder.Connect(plant.state, controller.GetInputPort("robot_state"))
        builder.Connect(controller.get_output_port(), plant.u)
        return RobotSystems(plant, controller, controller.GetInputPort("governor_position"),
                            plant.state, plant.position)

    def rest_state(self, position):
        return np.asarray(position, float).copy()

    def speeds(self, states, governor):
        return self.gain * np.linalg.norm(governor - states, axis=1)

    def describe(self):
        return {"robot": "point_here", "prediction": self.prediction.name}


def test_test_classes_satisfy_the_protocols():
    assert isinstance(PointRobot(2), Robot)
    assert isinstance(SegmentPrediction(), Prediction)
    assert isinstance(LyapunovBallHere([2.0, 3.0], 2), Prediction)


def test_prediction_defined_here_matches_the_library_lyapunov_run():
    scenario = scenarios.cluttered()
    chain = IntegratorChain(2, 2)
    mine = simulate(scenario, robot=IntegratorChain(2, 2, prediction=LyapunovBallHere(chain.gains, 2)))
    library = simulate(scenario, 2, "lyapunov")
    assert mine.reached and mine.min_clearance > 0.0
    assert mine.prediction == "ball_here"
    # An independent implementation of the same ball: the same run up to rounding.
    assert mine.travel_time == pytest.approx(library.travel_time, abs=1e-6)


def test_robot_defined_here_runs_like_a_first_order_chain():
    scenario = scenarios.cluttered()
    mine = simulate(scenario, robot=PointRobot(2, gain=1.0))
    chain = simulate(scenario, 1, "vandermonde", roots=[-1.0])  # the same dynamics and set
    assert mine.reached and mine.min_clearance > 0.0
    assert mine.robot == "point_here" and mine.order is None
    assert mine.travel_time == pytest.approx(chain.travel_time, abs=1e-6)
    np.testing.assert_allclose(mine.positions, mine.states)
    np.testing.assert_allclose(mine.speeds, chain.speeds, atol=1e-6)


def test_robot_and_prediction_defined_here_with_meshcat():
    scenario = scenarios.cluttered()
    meshcat = Meshcat(MeshcatParams(port=0))
    shown = simulate(scenario, robot=PointRobot(2), meshcat=meshcat, t_final=20.0)
    hidden = simulate(scenario, robot=PointRobot(2), t_final=20.0)
    np.testing.assert_array_equal(shown.positions, hidden.positions)
    assert meshcat.HasPath("/drake_gov/range/0") and meshcat.HasPath("/drake_gov/robot")
    commands = meshcat_commands(meshcat.StaticHtml())
    animation = commands[commands.index(b"set_animation"):]
    assert b"/drake_gov/range/0" in animation and b"/drake_gov/robot" in animation
    # The outline of a segment prediction lies on the segment.
    state, y = np.array([1.0, 1.0]), np.array([3.0, 2.0])
    dots = motion_range_outline(SegmentPrediction(), state, y, 48)
    t = (dots - state) @ (y - state) / np.dot(y - state, y - state)
    np.testing.assert_allclose(state + t[:, None] * (y - state), dots, atol=1e-12)
    assert t.min() >= -1e-12 and t.max() <= 1 + 1e-12


class StraightLinePlanner(LeafSystem):
    """r(y) = -k (y - goal): the straight line, safe in an empty room."""

    def __init__(self, goal, gain=1.0):
        super().__init__()
        self.goal, self.gain = np.asarray(goal, float), gain
        y = self.DeclareVectorInputPort("governor_position", self.goal.size)
        self.DeclareVectorOutputPort("reference", self.goal.size,
                                     lambda c, o: o.SetFromVector(-self.gain * (y.Eval(c) - self.goal)),
                                     prerequisites_of_calc={y.ticket()})


def test_planner_defined_here():
    world = World([], 0.3, workspace=([0.0, 0.0], [6.0, 4.0]))
    scenario = Scenario(world, [[1.0, 1.0], [5.0, 3.0]], name="room")
    result = simulate(scenario, 2, "vandermonde", planner=StraightLinePlanner([5.0, 3.0]))
    assert result.reached and result.min_clearance > 0.0
    # The governor moved along the straight line.
    g = result.governor - [1.0, 1.0]
    np.testing.assert_allclose(g[:, 0] * 2.0 - g[:, 1] * 4.0, 0.0, atol=1e-9)


def test_planner_without_the_ports_is_refused():
    class NoPorts(LeafSystem):
        pass

    scenario = scenarios.cluttered()
    with pytest.raises(ValueError, match="input port named 'governor_position'"):
        simulate(scenario, 2, "vandermonde", planner=NoPorts())


def test_a_bug_in_a_prediction_raises_and_a_solver_failure_fails_safe():
    class Buggy(SegmentPrediction):
        def set_clearance(self, world, state, y):
            raise ValueError("a bug in my prediction")

    class Failing(SegmentPrediction):
        def set_clearance(self, world, state, y):
            raise SolverFailure("solver gave up")

    scenario = scenarios.cluttered()
    robot = PointRobot(2)
    robot.prediction = Buggy()
    with pytest.raises(ValueError, match="a bug in my prediction"):
        simulate(scenario, robot=robot, t_final=1.0)
    robot.prediction = Failing()
    result = simulate(scenario, robot=robot, t_final=1.0)
    assert not result.reached and np.all(result.safety_level == 0.0)
    assert np.allclose(result.governor, scenario.start)  # the governor never moved
    assert any("solver gave up" in w for w in result.warnings)


def test_robot_missing_a_member_is_refused():
    robot = PointRobot(2)
    del robot.max_step_size
    with pytest.raises(ValueError, match="has no max_step_size"):
        simulate(scenarios.cluttered(), robot=robot)
    with pytest.raises(ValueError, match="dimension 3 but the world has dimension 2"):
        simulate(scenarios.cluttered(), robot=PointRobot(3))
    with pytest.raises(ValueError, match="either robot= or order"):
        simulate(scenarios.cluttered(), PointRobot(2), order=2)


def test_empty_unbounded_world_drives_to_the_goal():
    scenario = Scenario(World([], 0.2, dim=2), [[0.0, 0.0], [3.0, 4.0]], name="empty")
    for order, prediction in ((1, "vandermonde"), (2, "lyapunov"), (3, "vandermonde")):
        result = simulate(scenario, order, prediction, t_final=60.0)
        assert result.reached, (order, prediction)
        assert not result.warnings
        assert np.all(result.safety_level == np.inf)


class SignedDistanceWorld:
    """A WorldLike stand-in, not a World: a signed-distance field of the obstacles and their
    convex pieces (for a sensor and the drawing), measuring sets by World's own set_clearance."""

    def __init__(self, world):
        self.dim, self.robot_radius, self.workspace = world.dim, world.robot_radius, world.workspace
        self.convex_obstacles = world.convex_obstacles
        self._world = world

    def point_clearance(self, p):
        return self._world.point_clearance(p)

    def set_clearance(self, convex_set):
        return self._world.set_clearance(convex_set)


def test_a_worldlike_stand_in_runs_with_every_built_in_prediction_a_sensor_and_meshcat():
    """Each built-in chain and unicycle prediction, a sensed run and a meshcat recording on a
    world that has only WorldLike's four members (and, for the sensor, its convex obstacles):
    the same arrival as on the World itself, the defaults (through set_clearance) only slower
    or more cautious (arc hulls are measured by their circumscribed polygons)."""
    from pydrake.geometry import Meshcat, MeshcatParams

    from drake_gov import Scenario, config, scenarios, simulate
    from drake_gov.robots.names import FORWARD_PREDICTIONS, HEADWAY_PREDICTIONS
    from drake_gov.sensing import SensorParams

    base = scenarios.cluttered()
    stand_in = Scenario(SignedDistanceWorld(base.world), base.path, "stand-in")
    robots = [config.IntegratorChainConfig(order=n, prediction=p)
              for n in (1, 2, 3) for p in ("lyapunov", "vandermonde")]
    robots += [config.UnicycleConfig(prediction=p) for p in FORWARD_PREDICTIONS]
    robots += [config.UnicycleConfig(controller="headway", prediction=p) for p in HEADWAY_PREDICTIONS]
    for robot in robots:
        on_world, on_stand_in = simulate(base, robot, t_final=40.0), simulate(stand_in, robot, t_final=40.0)
        assert not on_stand_in.collision and on_stand_in.reached == on_world.reached, robot
        if on_world.reached:  # the defaults are as exact (arc hulls: more cautious), never faster
            assert on_stand_in.travel_time >= on_world.travel_time - 1e-6, robot
    sensed = simulate(stand_in, sensor=SensorParams(range=4.0), t_final=60.0,
                      meshcat=Meshcat(MeshcatParams(port=0)))
    assert sensed.reached and not sensed.collision and sensed.sensing["explored_area"] > 10.0
