"""A robot defined only in this file registers once and runs everywhere: simulate,
a scenario file, the command line and a campaign, without editing drake_gov."""

import json
from dataclasses import dataclass

import numpy as np
import pytest
from pydrake.geometry.optimization import Hyperellipsoid
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov import scenarios, simulate
from drake_gov.robots import RobotSystems
from drake_gov.robots.registry import (
    RobotKind,
    make_robot,
    prediction_names,
    register_robot,
    robot_kinds,
    unregister_robot,
)


@dataclass
class Crawler:
    """The YAML schema: robot: !Crawler {gain: 2.0}."""

    gain: float = 1.0
    prediction: str = "straight_ball"


class _Plant(LeafSystem):
    """x' = u, a velocity-controlled point (2-D)."""

    def __init__(self, start):
        super().__init__()
        self.u_input = self.DeclareVectorInputPort("u", 2)
        index = self.DeclareContinuousState(BasicVector(np.asarray(start, float)))
        self.state_output = self.DeclareStateOutputPort("robot_state", index)

    def DoCalcTimeDerivatives(self, context, derivatives):
        derivatives.get_mutable_vector().SetFromVector(self.u_input.Eval(context))


class _Controller(LeafSystem):
    """u = k (y - x): the point runs straight to y."""

    def __init__(self, gain):
        super().__init__()
        self.gain = gain
        self.state_input = self.DeclareVectorInputPort("robot_state", 2)
        self.goal_input = self.DeclareVectorInputPort("governor_position", 2)
        self.DeclareVectorOutputPort("u", 2, self._calc)

    def _calc(self, context, output):
        output.SetFromVector(self.gain * (self.goal_input.Eval(context) - self.state_input.Eval(context)))


class StraightBall:
    """B(y, |x - y|): holds the straight run from x to y. Moving y by delta moves the
    centre by |delta| and the radius by at most |delta|."""

    name = "straight_ball"
    governor_lipschitz = 2.0

    def motion_range(self, state, y):
        return Hyperellipsoid.MakeHypersphere(max(float(np.linalg.norm(state - y)), 1e-12), y)

    def set_clearance(self, world, state, y):
        return world.ball_clearance(np.asarray(y, float), float(np.linalg.norm(state - y)))


class CrawlerRobot:
    dim, state_size, max_step_size = 2, 2, 0.05

    def __init__(self, gain):
        self.gain, self.prediction = gain, StraightBall()

    def add_to_builder(self, builder, start, name=""):
        prefix = f"{name}/" if name else ""
        plant = builder.AddNamedSystem(prefix + "plant", _Plant(start))
        controller = builder.AddNamedSystem(prefix + "controller", _Controller(self.gain))
        builder.Connect(plant.state_output, controller.state_input)
        builder.Connect(controller.get_output_port(), plant.u_input)
        return RobotSystems(plant=plant, controller=controller, governor_position=controller.goal_input,
                            robot_state=plant.state_output, robot_position=plant.state_output)

    def rest_state(self, position):
        return np.asarray(position, float)

    def speeds(self, states, governor):
        return self.gain * np.linalg.norm(governor - states, axis=1)

    def describe(self):
        return {"robot": "crawler", "prediction": self.prediction.name}


def _build(config, dim):
    if dim != 2:
        raise ValueError(f"a crawler crawls in 2-D, got {dim}-D")
    if not config.gain > 0:
        raise ValueError(f"gain must be > 0, got {config.gain}")
    return CrawlerRobot(config.gain)


@pytest.fixture
def crawler():
    kind = register_robot(RobotKind(name="crawler", schema=Crawler, predictions=("straight_ball",),
                                    default_prediction="straight_ball", build=_build))
    yield kind
    unregister_robot("crawler")


def test_registered_robot_runs_through_simulate(crawler):
    result = simulate(scenarios.cluttered(), Crawler(gain=2.0))
    assert result.reached and not result.collision and result.min_clearance > 0.0
    assert result.robot == "crawler" and result.prediction == "straight_ball"
    # The governor never outruns the ball's clearance: sigma >= 0 at every sample.
    assert np.all(result.safety_level >= 0.0)


def test_registered_robot_in_a_scenario_file_and_on_the_command_line(crawler, tmp_path):
    from drake_gov import cli, load_scenario

    text = scenarios.scenario_text("cluttered").split("robot:")[0] + "robot: !Crawler {gain: 1.5}\n"
    path = tmp_path / "crawl.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert isinstance(scenario.robot, Crawler) and scenario.robot.gain == 1.5
    assert simulate(scenario).reached
    out = tmp_path / "run.json"
    assert cli.main(["run", str(path), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["robot"] == "crawler"
    assert cli.main(["run", "cluttered", "--robot", "crawler", "--t-final", "60"]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("gain: 1.5", "gain: -1"))
    with pytest.raises(ValueError, match=r"robot \(line \d+\): gain must be > 0"):
        load_scenario(bad)


def test_registered_robot_in_a_campaign(crawler, tmp_path):
    from drake_gov.campaign import load_campaign
    from drake_gov.campaign.run import run_campaign

    path = tmp_path / "campaign.yaml"
    path.write_text("name: crawl\nscenarios: [cluttered, corridor]\nrobots:\n  - {robot: !Crawler {gain: 2.0}}\n"
                    "t_final: 120\n")
    rows = run_campaign(load_campaign(path), serial=True)
    assert len(rows) == 2 and (rows["robot"] == "crawler").all() and rows["reached"].all()
    assert (rows["error"] == "").all() and (rows["min_clearance"] > 0).all()
    path.write_text("name: crawl\nscenarios: [forest3d]\nrobots:\n  - {robot: !Crawler {}}\n")
    with pytest.raises(ValueError, match="crawls in 2-D"):  # refused before any run
        load_campaign(path)


def test_the_kind_rule_with_a_third_robot(crawler):
    """A prediction names its kind; an order asks for the only kind that takes one."""
    assert "straight_ball" in prediction_names() and [k.name for k in robot_kinds()][-1] == "crawler"
    chain = scenarios.cluttered().robot
    assert isinstance(make_robot(chain, 2, prediction="straight_ball"), CrawlerRobot)
    assert make_robot(Crawler(), 2, order=3).order == 3  # the integrator chain
    assert make_robot(Crawler(), 2, prediction="icecream").prediction.name == "icecream"


def test_bad_registrations(crawler):
    with pytest.raises(ValueError, match="already registered"):
        register_robot(RobotKind(name="crawler", schema=Crawler, build=_build))

    @dataclass
    class Unicycle:  # the tag !Unicycle is taken
        speed: float = 1.0

    with pytest.raises(ValueError, match="tag !Unicycle is already"):
        register_robot(RobotKind(name="other", schema=Unicycle, build=_build))

    @dataclass
    class NoDefault:
        speed: float

    with pytest.raises(ValueError, match="needs a default"):
        register_robot(RobotKind(name="nodefault", schema=NoDefault, build=_build))
    @dataclass
    class Fresh:
        speed: float = 1.0

    with pytest.raises(ValueError, match="default_prediction"):
        register_robot(RobotKind(name="x", schema=Fresh, predictions=("a",), default_prediction="b", build=_build))
    assert [k.name for k in robot_kinds()] == ["integrator_chain", "unicycle", "quadrotor", "crawler"]
