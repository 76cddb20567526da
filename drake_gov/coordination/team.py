"""Many robots in one world: a Team, its Drake diagram and its run.

``Team(world, agents, config)`` holds the robots (``Agent``: a name, a path through the static
world and a robot configuration) and one NavigationConfig for what they share (governor gain and
period, path gain, t_final, goal tolerance). ``add_team`` adds every robot (plant, safety
assessment, path-pursuit planner, named ``{agent}/...``) and one ``coordinator``
(coordination.governors.CoordinatedGovernors) to a builder; ``simulate_team`` runs it and
returns a TeamResult whose figures are measured independently of the certificates.

Each robot has its own radius (the world's unless it gives one: the obstacles are inflated by it
in that robot's own World, Team.worlds). Chains
are stepped exactly at the period; other robots (unicycles, with the ball prediction) are
integrated between updates with fixed RK2 steps.
"""

from __future__ import annotations

import importlib.util
import time
from dataclasses import dataclass, field

import numpy as np

from drake_gov._validation import InputError, as_finite_matrix, check_positive_float
from drake_gov.coordination.governors import DEFAULT_PATIENCE, STEP_RULES, CoordinatedGovernors
from drake_gov.coordination.pairwise import check_prediction
from drake_gov.coordination.result import CONTINUOUS_SAMPLES, DEADLOCK_DISTANCE, DEADLOCK_TIME, team_result
from drake_gov.geometry.world import World
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.navigation.scenario import check_path
from drake_gov.planners.hooks import planner_hooks
from drake_gov.planners.path_pursuit import PathPursuitPlanner
from drake_gov.robots.base import system_name
from drake_gov.robots.limits import sampled_data_prediction
from drake_gov.robots.registry import make_robot
from drake_gov.safety import SafetyAssessment

#: What proposes a team's references (Team's ``planner``): path pursuit per robot, or ORCA for all.
TEAM_PLANNERS = ("path", "orca")

#: Seconds simulated between the run's checks for arrival and deadlock.
CHECK_EVERY = 1.0



@dataclass(frozen=True)
class Agent:
    """One robot of a team.

    Attributes:
        name: unique in the team (its systems are named ``{name}/plant`` etc.).
        path: (m, d) waypoints [m], start first, goal last, clear of the inflated obstacles.
        robot: a robot configuration (drake_gov.config) or Robot; None for the team config's.
        robot_radius: rho_i [m], or None for the world's (its obstacles are inflated by each
            robot's own radius: Team.worlds).
    """

    name: str
    path: np.ndarray
    robot: object = None
    robot_radius: float | None = None


class Team:
    """Robots sharing one static world, run together (immutable).

    Args:
        world: the World.
        agents: the Agents (at least one).
        name: a label.
        config: the shared NavigationConfig; it must have a governor_period (a sampled-data
            governor: coordination.governors says why).
        step_rule: how each robot sizes its proposal, "greedy" or "level" (coordination.governors).
        patience: rounds a robot is held in a row before it backs off (None: never;
            coordination.governors.DEFAULT_PATIENCE).
        communication_radius: R [m] of the decentralised form (coordination.governors), or None
            (every robot checks every other).
        planner: what proposes each robot's reference: "path" (path pursuit along its own path) or
            "orca" (ORCA's velocities for every governor at once, baselines.orca_team.OrcaTeamPlanner:
            2-D, the crowd extra); the coordinator certifies either.
    """

    def __init__(self, world, agents, name: str = "", config: NavigationConfig | None = None,
                 step_rule: str = "greedy", patience: int | None = DEFAULT_PATIENCE,
                 communication_radius: float | None = None, planner: str = "path"):
        config = NavigationConfig(governor_period=0.05) if config is None else config
        if not isinstance(config, NavigationConfig):
            raise InputError(f"config must be a drake_gov.NavigationConfig, got {type(config).__name__}")
        if config.governor_period is None:
            raise InputError("many robots need the sampled-data governor: set governor_period")
        if config.sensor is not None or config.robust is not None:
            raise InputError("many robots run in a known world with an exact model for now (no sensor, no robust)")
        agents = list(agents)
        if not agents:
            raise InputError("a team needs at least one agent")
        names = [str(a.name) for a in agents]
        if len(set(names)) != len(names) or any(not n or "/" in n or "." in n for n in names):
            raise InputError(f"agent names must be unique, non-empty and without '/' or '.', got {names}")
        checked, worlds, by_radius = [], [], {world.robot_radius: world}
        for index, agent in enumerate(agents):
            path = as_finite_matrix(agent.path, f"agents[{index}].path")
            if path.shape[1] != world.dim:
                raise InputError(f"agents[{index}] ({agent.name}): its path is {path.shape[1]}-D but the world "
                                 f"is {world.dim}-D")
            radius = world.robot_radius if agent.robot_radius is None else \
                check_positive_float(agent.robot_radius, f"agents[{index}].robot_radius")
            if radius not in by_radius:  # the same obstacles, inflated by this robot's radius
                by_radius[radius] = World(world.obstacles, radius, world.workspace, dim=world.dim)
            worlds.append(by_radius[radius])
            try:
                path = check_path(path, worlds[-1])
            except InputError as error:
                raise InputError(f"agents[{index}] ({agent.name}): {error}") from None
            checked.append(Agent(names[index], path, agent.robot, radius))
        # Starts that overlap cannot be certified; goals that overlap cannot both be reached (a goal
        # at another's start is what a swap is: that robot leaves it).
        for i, a in enumerate(checked):
            for b in checked[i + 1:]:
                separation = a.robot_radius + b.robot_radius
                for where, k in (("start", 0), ("goal", -1)):
                    if np.linalg.norm(a.path[k] - b.path[k]) < separation:
                        raise InputError(f"agents {a.name} and {b.name}: their {where}s are less than their two "
                                         f"radii ({separation:g} m) apart")
        if step_rule not in STEP_RULES:
            raise InputError(f"step_rule must be one of {', '.join(STEP_RULES)}, got {step_rule!r}")
        if patience is not None and (isinstance(patience, bool) or not isinstance(patience, int) or patience < 1):
            raise InputError(f"patience must be an integer >= 1 or None, got {patience!r}")
        self.world, self.agents, self.name, self.config = world, tuple(checked), str(name), config
        #: Each agent's World: the obstacles inflated by its own radius.
        self.worlds = tuple(worlds)
        widest = max(a.robot_radius for a in checked)
        if communication_radius is not None and not (isinstance(communication_radius, (int, float))
                                                     and communication_radius > 4.0 * widest):
            raise InputError(f"communication_radius must be a number above two robot diameters "
                             f"({4 * widest:g} m) or None, got {communication_radius!r}")
        self.step_rule, self.patience, self.communication_radius = step_rule, patience, communication_radius
        if planner not in TEAM_PLANNERS:
            raise InputError(f"planner must be one of {', '.join(TEAM_PLANNERS)}, got {planner!r}")
        if planner == "orca" and world.dim != 2:
            raise InputError("planner 'orca' (RVO2) runs in 2-D")
        self.planner = planner

    def replace(self, **changes) -> Team:
        """A changed copy (checked again): any of world, agents, name, config, step_rule, patience,
        communication_radius, planner."""
        fields = {"world": self.world, "agents": self.agents, "name": self.name, "config": self.config,
                  "step_rule": self.step_rule, "patience": self.patience,
                  "communication_radius": self.communication_radius, "planner": self.planner}
        unknown = sorted(set(changes) - set(fields))
        if unknown:
            raise InputError(f"Team.replace takes no {unknown[0]!r} (one of {', '.join(fields)})")
        return Team(**{**fields, **changes})

    @property
    def dim(self) -> int:
        return self.world.dim


@dataclass
class TeamHandles:
    """What add_team added: the coordinator, and per robot its Robot, RobotSystems, safety
    assessment, planner and exact loop (None for a continuous plant)."""

    coordinator: object
    robots: list
    parts: list
    safeties: list
    planners: list
    exact_loops: list
    loggers: dict = field(default_factory=dict)


def add_team(builder, team: Team) -> TeamHandles:
    """Adds every robot of ``team`` and the coordinator to ``builder`` (named ``{agent}/plant``,
    ``{agent}/safety``, ``{agent}/planner`` and ``coordinator``), with loggers of each robot's
    state and governor position at the governor period. Robots start at rest at their paths' starts."""
    from pydrake.systems.primitives import LogVectorOutput

    config, period = team.config, team.config.governor_period
    handles = TeamHandles(None, [], [], [], [], [])
    orca = None
    if team.planner == "orca":
        from drake_gov.baselines.orca_team import OrcaTeamPlanner  # pyrvo: the crowd extra, only for this planner

        if importlib.util.find_spec("pyrvo") is None:
            raise InputError("planner 'orca' needs RVO2's bindings: pip install \"drake-gov[crowd]\" (pyrvo)")

        orca = builder.AddNamedSystem("orca_planner", OrcaTeamPlanner(
            [a.path[-1] for a in team.agents], [a.robot_radius for a in team.agents], config.governor_gain, period,
            [a.path[0] for a in team.agents]))
    for agent, world in zip(team.agents, team.worlds, strict=True):
        robot = make_robot(robot=config.robot if agent.robot is None else agent.robot, dim=team.dim)
        prediction = sampled_data_prediction(robot.prediction)
        check_prediction(prediction, f"agent {agent.name}")
        # None: a plant integrated between updates (a unicycle, a quadrotor; a chain with exact_steps off)
        exact = robot.exact_loop(period) if config.exact_steps else None
        parts = (robot.add_to_builder(builder, agent.path[0], agent.name) if exact is None
                 else exact.add_to_builder(builder, agent.path[0], agent.name))
        safety = builder.AddNamedSystem(system_name(agent.name, "safety"),
                                        SafetyAssessment(world, prediction, robot.state_size))
        planner = orca if orca is not None else builder.AddNamedSystem(
            system_name(agent.name, "planner"), PathPursuitPlanner(agent.path, world, config.path_gain))
        for store, value in ((handles.robots, robot), (handles.parts, parts), (handles.safeties, safety),
                             (handles.planners, planner), (handles.exact_loops, exact)):
            store.append(value)
    names = [agent.name for agent in team.agents]
    coordinator = builder.AddNamedSystem("coordinator", CoordinatedGovernors(
        names, handles.safeties, [a.robot_radius for a in team.agents], [a.path[0] for a in team.agents],
        config.governor_gain, period, [planner_hooks(p).reference_horizon for p in handles.planners],
        team.step_rule, team.patience, team.communication_radius))
    handles.coordinator = coordinator
    for i, name in enumerate(names):
        parts, safety, planner = handles.parts[i], handles.safeties[i], handles.planners[i]
        y = coordinator.governor_position_outputs[i]
        suffix = f"_{i}" if orca is not None else ""  # the team's ORCA planner has a port pair per robot
        for port in (parts.governor_position, safety.governor_position_input,
                     planner.GetInputPort(f"governor_position{suffix}")):
            builder.Connect(y, port)
        builder.Connect(parts.robot_state, safety.robot_state_input)
        builder.Connect(parts.robot_state, coordinator.robot_state_inputs[i])
        builder.Connect(planner.GetOutputPort(f"reference{suffix}"), coordinator.reference_inputs[i])
        if handles.exact_loops[i] is not None:
            # At the updates: an exact robot's state changes only there (coordination.result fills in between).
            handles.loggers[name] = (LogVectorOutput(parts.robot_state, builder, period),
                                     LogVectorOutput(y, builder, period))
        else:  # integrated: its positions at CONTINUOUS_SAMPLES per period (and its states, for drawing)
            handles.loggers[name] = (LogVectorOutput(parts.robot_position, builder, period / CONTINUOUS_SAMPLES),
                                     LogVectorOutput(y, builder, period / CONTINUOUS_SAMPLES),
                                     LogVectorOutput(parts.robot_state, builder, period / CONTINUOUS_SAMPLES))
    return handles


def simulate_team(team: Team):
    """Runs the team until every robot has arrived (and settled), a deadlock (no robot moved
    DEADLOCK_DISTANCE in DEADLOCK_TIME while some have not arrived) or t_final.

    Returns:
        A coordination.result.TeamResult.
    """
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    handles = add_team(builder, team)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    integrated = [robot for robot, loop in zip(handles.robots, handles.exact_loops, strict=True) if loop is None]
    if integrated:  # fixed RK2 steps, as a single run's default, that land on every logged sample
        from pydrake.systems.analysis import ApplySimulatorConfig, SimulatorConfig

        step = min([robot.max_step_size for robot in integrated] + [team.config.governor_period / CONTINUOUS_SAMPLES])
        ApplySimulatorConfig(SimulatorConfig(integration_scheme="runge_kutta2", max_step_size=step,
                                             use_error_control=False), simulator)
    context = simulator.get_mutable_context()
    goals = np.array([a.path[-1] for a in team.agents])
    tolerance = team.config.goal_tolerance
    ports = [parts.robot_position for parts in handles.parts]
    history, stop_reason = [], "t_final"
    started = time.perf_counter()
    simulator.Initialize()
    t = 0.0
    while t < team.config.t_final - 1e-12:
        t = min(t + CHECK_EVERY, team.config.t_final)
        simulator.AdvanceTo(t)
        positions = np.array([port.Eval(diagram.GetSubsystemContext(port.get_system(), context)) for port in ports])
        history.append((t, positions))
        arrived = np.linalg.norm(positions - goals, axis=1) <= tolerance
        if arrived.all():
            stop_reason = "arrived"
            break
        back = [p for s, p in history if s <= t - DEADLOCK_TIME + 1e-9]
        if back and np.max(np.linalg.norm(positions - back[-1], axis=1)) < DEADLOCK_DISTANCE:
            stop_reason = "deadlock"
            break
    wall = time.perf_counter() - started
    return team_result(team, handles, context, stop_reason, wall)
