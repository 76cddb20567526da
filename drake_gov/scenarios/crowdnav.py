"""CrowdNav's crossing scenarios (Chen, Liu, Kreiss, Alahi, "Crowd-Robot Interaction", ICRA
2019; vita-epfl/CrowdNav, its ``env.config``), with the humans walking under ORCA.

Circle crossing: ``humans`` people (radius 0.3 m, preferred speed 1 m/s) start on a circle of
radius 4 m (each coordinate jittered by up to +-0.5 m) and walk to the antipode; square crossing:
they start on one half of a 10 m square and walk to a random point of the other. Starts and goals
are drawn as CrowdNav draws them (each at least two radii plus the discomfort distance from the
robot's and the other humans'). The robot (radius 0.3 m, at most 1 m/s) goes from (0, -4) to
(0, 4) within 25 s (arrived within its radius of the goal, CrowdNav's test); it is invisible
to the humans (they do not yield), as in CrowdNav's benchmark. Metrics: success, collision,
time to goal, discomfort (a human within 0.2 m).

The humans are ORCA agents (RVO2 through ``pyrvo``, the ``crowd`` extra) stepped at 0.25 s with
CrowdNav's ORCA parameters (neighbour distance 10 m, 10 neighbours, time horizons 5 s, radius
0.3 m + 0.01 m, maximum speed 1 m/s) and preferred velocity: towards the goal at 1 m/s, or the
remaining vector when closer than 1 m. RVO2 moves each agent by velocity x time step, so each
human's path is exactly piecewise linear through its positions at the steps: a KnownPath, held at
its last position after the episode. As the humans do not see the robot, their motion does not
depend on it, so it is computed before the run (the same positions a Drake system stepping ORCA
in the loop would produce). ORCA bounds each agent's speed by its maximum: the ``speed`` model's
bound (HUMAN_SPEED) is true of every segment (checked: MovingObstacle refuses a false bound).
"""

from __future__ import annotations

import math

import numpy as np

from drake_gov._validation import InputError
from drake_gov.names import MOVING_ROBOTS
from drake_gov.robots.kinds import IntegratorChainConfig

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).

CIRCLE_RADIUS = 4.0
SQUARE_WIDTH = 10.0
HUMAN_RADIUS = 0.3
HUMAN_SPEED = 1.0
ROBOT_RADIUS = 0.3
ROBOT_SPEED = 1.0
DISCOMFORT_DISTANCE = 0.2
TIME_STEP = 0.25
TIME_LIMIT = 25.0
START = (0.0, -CIRCLE_RADIUS)
GOAL = (0.0, CIRCLE_RADIUS)
#: CrowdNav's ORCA: neighbour distance [m], neighbours, time horizons [s]; the RVO radius is
#: the human's plus this [m] (its policy's 0.01 m and safety space 0).
ORCA_NEIGHBOR_DIST, ORCA_MAX_NEIGHBORS, ORCA_TIME_HORIZON, ORCA_TIME_HORIZON_OBST = 10.0, 10, 5.0, 5.0
#: The four in the order RVO2's simulator and agents take them (after the time step / position).
ORCA_PARAMS = (ORCA_NEIGHBOR_DIST, ORCA_MAX_NEIGHBORS, ORCA_TIME_HORIZON, ORCA_TIME_HORIZON_OBST)
ORCA_RADIUS_PAD = 0.01
#: Within this distance of its goal [m] CrowdNav's ORCA policy prefers the remaining vector, not full speed.
ORCA_SLOW_DOWN = 1.0
#: The crossing layouts, and how the robot knows the humans (geometry.moving: their ORCA paths,
#: or their positions at each governor update and the speed bound).
KINDS = ("circle", "square")
MODELS = ("speed", "known")
#: The default governor period [s] (the humans' own step is 0.25 s) and gain [1/s], and the
#: horizon [s] per model: a speed bound's covers grow 1 m a second (a longer horizon walls the
#: robot in), known paths' do not (a longer one sees people coming sooner).
PERIOD, GOVERNOR_GAIN = 0.1, 40.0
HORIZONS = {"speed": 1.0, "known": 3.0}
#: The default robot: velocity controlled (CrowdNav's holonomic robot), x' = -k (x - y), at most
#: ROBOT_SPEED (an exact limit for a first-order chain: robots.limits), its rate k [1/s] per
#: model: the limit keeps |x - y| <= ROBOT_SPEED / k (a softer robot steps farther aside), the
#: rest speed by the horizon's end needs k |x - y| e^(-k T) <= 0.05 m/s (a short horizon, a
#: stiffer robot).
ROBOT_RATES = {"speed": 4.0, "known": 2.0}
#: The Jackal-like unicycle's gains and horizon [s] per model (``robot_config(model, "unicycle")``),
#: chosen on cases 0-19 as the chain's were: its bound of the speed after the horizon decays at
#: k_v cos^2 of the heading error (futures.UnicycleFuture), so it needs a longer horizon.
UNICYCLE_GAINS = {"speed": {"k_v": 4.0, "k_omega": 6.0}, "known": {"k_v": 2.0, "k_omega": 3.0}}
UNICYCLE_HORIZONS = {"speed": 1.0, "known": 5.0}


def draw_humans(seed: int, humans: int = 5, kind: str = "circle") -> tuple[np.ndarray, np.ndarray]:
    """(starts (h, 2), goals (h, 2)) drawn as CrowdNav draws them, reproducible from ``seed``."""
    if kind not in KINDS:
        raise InputError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if isinstance(humans, bool) or not isinstance(humans, int) or not 1 <= humans <= 50:
        raise InputError(f"humans must be an integer in [1, 50], got {humans!r}")
    rng = np.random.default_rng([int(seed), 2019])
    starts, goals = [np.array(START)], [np.array(GOAL)]  # the robot's, kept clear
    apart = 2.0 * HUMAN_RADIUS + DISCOMFORT_DISTANCE  # both radii are 0.3 m

    def clear(point, others):
        return all(np.linalg.norm(point - other) >= apart for other in others)

    for _ in range(humans):
        if kind == "circle":
            while True:
                angle = rng.uniform(0.0, 2.0 * math.pi)
                noise = (rng.uniform(size=2) - 0.5) * HUMAN_SPEED
                start = CIRCLE_RADIUS * np.array([math.cos(angle), math.sin(angle)]) + noise
                if clear(start, starts + goals) and clear(-start, starts + goals):
                    break
            goal = -start
        else:
            sign = 1.0 if rng.uniform() < 0.5 else -1.0
            while True:
                start = np.array([rng.uniform() * SQUARE_WIDTH * 0.5 * sign, (rng.uniform() - 0.5) * SQUARE_WIDTH])
                if clear(start, starts):
                    break
            while True:
                goal = np.array([rng.uniform() * SQUARE_WIDTH * 0.5 * -sign, (rng.uniform() - 0.5) * SQUARE_WIDTH])
                if clear(goal, goals):
                    break
        starts.append(start)
        goals.append(goal)
    return np.array(starts[1:]), np.array(goals[1:])


def preferred_velocity(towards: np.ndarray, speed: float) -> np.ndarray:
    """CrowdNav's ORCA policy's preferred velocity (2,) [m/s] for an agent ``towards`` (2,) [m]
    from its goal: full ``speed`` straight at it, or the remaining vector within ORCA_SLOW_DOWN."""
    distance = float(np.linalg.norm(towards))
    return towards / distance * speed if distance > ORCA_SLOW_DOWN else towards


def orca_paths(starts: np.ndarray, goals: np.ndarray, duration: float = TIME_LIMIT,
               time_step: float = TIME_STEP) -> tuple[np.ndarray, np.ndarray]:
    """(times (m,), positions (m, h, 2)): the humans walked by ORCA (pyrvo) from ``starts`` to
    ``goals`` at CrowdNav's parameters, every ``time_step`` s up to ``duration``."""
    try:
        import pyrvo
    except ImportError:
        raise InputError("the CrowdNav humans need ORCA's bindings: pip install 'drake_gov[crowd]' (pyrvo)") from None
    simulator = pyrvo.RVOSimulator(time_step, *ORCA_PARAMS, HUMAN_RADIUS + ORCA_RADIUS_PAD, HUMAN_SPEED)
    agents = [simulator.add_agent(tuple(map(float, s))) for s in starts]
    steps = int(math.ceil(duration / time_step - 1e-9))
    positions = np.empty((steps + 1, len(agents), 2))
    positions[0] = starts
    for k in range(1, steps + 1):
        for agent, goal in zip(agents, goals, strict=True):
            at = simulator.get_agent_position(agent)
            preferred = preferred_velocity(np.asarray(goal, float) - np.array([at.x, at.y]), HUMAN_SPEED)
            simulator.set_agent_pref_velocity(agent, (float(preferred[0]), float(preferred[1])))
        simulator.do_step()
        for j, agent in enumerate(agents):
            at = simulator.get_agent_position(agent)
            positions[k, j] = (at.x, at.y)
    return np.arange(steps + 1) * time_step, positions


def crowdnav_scenario(seed: int, humans: int = 5, kind: str = "circle", model: str = "speed", *, robot=None,
                      period: float = PERIOD, horizon: float | None = None):
    """The Scenario of one CrowdNav case (``seed``): the robot from START to GOAL among the ORCA
    humans, each a moving disk (its circumscribed polygon: scenarios.moving.person).

    Args:
        model: "speed" (each human seen at every governor update, its speed at most
            HUMAN_SPEED) or "known" (the humans' ORCA paths known in advance).
        robot: a robot configuration; None for ``robot_config(model)``.
        period, horizon: the sampled-data governor's period and certificate horizon [s]
            (None: the model's, HORIZONS).
    """
    from drake_gov.geometry import World
    from drake_gov.geometry.moving import KnownPath, MovingObstacle
    from drake_gov.navigation.run_config import NavigationConfig
    from drake_gov.navigation.scenario import Scenario
    from drake_gov.scenarios.moving import person

    if model not in MODELS:
        raise InputError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    starts, goals = draw_humans(seed, humans, kind)
    times, positions = orca_paths(starts, goals)
    paths = [KnownPath(person(HUMAN_RADIUS), times, positions[:, j]) for j in range(len(starts))]
    # ORCA clamps speeds to HUMAN_SPEED; RVO2 computes in single precision and passes it by up
    # to about 1e-6 m/s, so the bound is the larger of the two (a bound below a segment's speed
    # is refused: it would be false).
    bound = max([HUMAN_SPEED] + [p.max_speed() for p in paths])
    movers = [MovingObstacle(p, known=model == "known", max_speed=None if model == "known" else bound,
                             name=f"human {j + 1}") for j, p in enumerate(paths)]
    reach = max(CIRCLE_RADIUS, 0.5 * SQUARE_WIDTH) + 2.0  # the workspace: beyond every start and goal
    world = World([], ROBOT_RADIUS, workspace=(np.full(2, -reach), np.full(2, reach)))
    config = NavigationConfig(robot=robot_config(model) if robot is None else robot, governor_gain=GOVERNOR_GAIN,
                              governor_period=period, t_final=TIME_LIMIT,
                              horizon=HORIZONS[model] if horizon is None else horizon, goal_tolerance=ROBOT_RADIUS)
    return Scenario(world, np.array([START, GOAL]), f"crowdnav-{kind}-{seed}", moving=movers, config=config)


def robot_config(model: str = "speed", robot: str = "chain"):
    """The robot's configuration for a model: ``chain``, the default first-order chain
    (config.IntegratorChainConfig), or ``unicycle``, the Jackal-like unicycle (scenarios.barn.jackal)
    at CrowdNav's ROBOT_SPEED, facing the goal, with UNICYCLE_GAINS (its horizon: UNICYCLE_HORIZONS)."""
    if robot == "unicycle":
        from drake_gov.scenarios.barn import jackal  # barn's module loads Drake (its World): only for this robot

        return jackal(heading=math.pi / 2, max_speed=ROBOT_SPEED, **UNICYCLE_GAINS[model])
    if robot != "chain":
        raise InputError(f"robot must be one of {', '.join(MOVING_ROBOTS)}, got {robot!r}")
    return IntegratorChainConfig(order=1, roots=[-ROBOT_RATES[model]], max_speed=ROBOT_SPEED)


def discomfort(result, scenario) -> float:
    """The fraction of the run's logged samples with a human within DISCOMFORT_DISTANCE of the
    robot's disk (CrowdNav's discomfort frequency), from the true positions."""
    if not scenario.moving:
        return 0.0
    centres = np.array([[o.path.position(t) for o in scenario.moving] for t in result.times])  # (N, h, 2)
    gaps = np.linalg.norm(centres - result.positions[:, None, :], axis=2) - HUMAN_RADIUS - ROBOT_RADIUS
    return float(np.mean(np.any(gaps < DISCOMFORT_DISTANCE, axis=1)))
