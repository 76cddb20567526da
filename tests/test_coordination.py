"""Many robots certified together (drake_gov.coordination): the pairwise level against brute
force, the ranges against the exact motion, a lone robot against the single-robot governor, and
random teams that never touch, checked from the exact positions alone."""

import dataclasses

import numpy as np
import pytest
from scipy.optimize import minimize
from shapely.geometry import MultiPoint

from drake_gov import World, config, default_roots, scenarios, simulate
from drake_gov.coordination import Agent, Team, motion_range, pair_level, simulate_team
from drake_gov.coordination.pairwise import box_reaches
from drake_gov.coordination.swaps import swap_team
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.robots import IntegratorChain
from drake_gov.robots.exact_chain import exact_chain_loop
from drake_gov.robots.predictions import LyapunovEllipsoid, VandermondeSimplex
from drake_gov.robots.unicycle_predictions import Ball


def _brute_distance(a, b) -> float:
    """dist(conv(a.points) + B(a.radius), conv(b.points) + B(b.radius)), independently: shapely's
    polygon distance in 2-D, SLSQP over both sets' convex weights in 3-D."""
    if a.points.shape[1] == 2:
        hull = float(MultiPoint(a.points).convex_hull.distance(MultiPoint(b.points).convex_hull))
    else:
        p, q = len(a.points), len(b.points)

        def gap(w):
            return float(np.sum((w[:p] @ a.points - w[p:] @ b.points) ** 2))

        constraints = [{"type": "eq", "fun": lambda w: np.sum(w[:p]) - 1.0},
                       {"type": "eq", "fun": lambda w: np.sum(w[p:]) - 1.0}]
        best = np.inf
        for start in (np.r_[np.full(p, 1 / p), np.full(q, 1 / q)],):
            found = minimize(gap, start, bounds=[(0, 1)] * (p + q), constraints=constraints, method="SLSQP",
                             options={"ftol": 1e-16, "maxiter": 500})
            best = min(best, float(np.sqrt(max(found.fun, 0.0))))
        hull = best
    return max(0.0, hull - a.radius - b.radius)


#: The unicycle predictions a team takes, with their controllers.
UNICYCLE_KINDS = {"ball": "forward", "icecream": "forward", "truncated_icecream": "forward",
                  "bounded_cone": "forward", "headway_circular": "headway", "headway_triangular": "headway"}


def _prediction(kind: str, order: int, dim: int):
    if kind == "vandermonde":
        return VandermondeSimplex(default_roots(order), dim)
    if kind == "lyapunov":
        return LyapunovEllipsoid.from_roots(default_roots(order), dim)
    if kind in UNICYCLE_KINDS:
        from drake_gov.robots.unicycle import Unicycle as UnicycleRobot

        return UnicycleRobot(UNICYCLE_KINDS[kind], kind).prediction
    return Ball()


@pytest.mark.parametrize("dim", [2, 3])
def test_pair_level_matches_brute_force(dim):
    """Random pairs of every kind pairing (simplex, Lyapunov ball, unicycle ball in 2-D): the
    pairwise level equals the brute-force distance minus the separation (1e-6 m), and the boxes'
    gap is at most that distance."""
    rng = np.random.default_rng(dim)
    kinds = ["vandermonde", "lyapunov"] + (list(UNICYCLE_KINDS) if dim == 2 else [])
    worst = 0.0
    for trial in range(60):
        ranges = []
        for _ in range(2):
            kind = kinds[int(rng.integers(len(kinds)))]
            order = int(rng.integers(1, 5))
            y = rng.uniform(-3, 3, dim)
            if kind in UNICYCLE_KINDS:
                state = np.r_[y + rng.normal(size=2), rng.uniform(-np.pi, np.pi)]
            else:
                state = np.r_[y + rng.normal(size=dim), rng.normal(size=(order - 1) * dim)]
            ranges.append(motion_range(_prediction(kind, order, dim), state, y))
        separation = float(rng.uniform(0.1, 0.6))
        got = pair_level(ranges[0], ranges[1], separation)
        distance = _brute_distance(*ranges)
        expected = distance - separation
        worst = max(worst, abs(got - expected))
        assert got == pytest.approx(expected, abs=1e-6), (trial, got, expected)
        box_gap = box_reaches(*ranges[0].box, ranges[1].box[None], np.zeros(1), np.zeros(1, dtype=bool))[0]
        assert box_gap <= distance + 1e-9  # the broad phase's lower bound
    print(f"\n{dim}-D pairwise level: worst error {worst:.1e} over 60 pairs")


@pytest.mark.parametrize("kind, order", [("vandermonde", 1), ("vandermonde", 3), ("lyapunov", 2), ("lyapunov", 4)])
def test_the_range_holds_the_exact_motion(kind, order):
    """Every exact position of the closed loop towards a held y (at 400 times over 20 s) lies in
    the Range (conv(points) + B(radius)) taken from the start state."""
    rng = np.random.default_rng(order)
    prediction = _prediction(kind, order, 2)
    loop = exact_chain_loop(tuple(IntegratorChain(order=order, dim=2).gains), 2, 0.05)
    for _ in range(10):
        y = rng.uniform(-2, 2, 2)
        state = np.r_[y + rng.normal(size=2), rng.normal(size=(order - 1) * 2)]
        region = motion_range(prediction, state, y)
        positions = loop.states_between(state[None], y[None], np.linspace(0, 20, 400))[0, :, :2]
        for x in positions:
            gap = float(MultiPoint(region.points).convex_hull.distance(MultiPoint([x]))) - region.radius
            assert gap <= 1e-9, (kind, order, gap)


@pytest.mark.parametrize("kind", list(UNICYCLE_KINDS))
def test_the_unicycle_range_holds_the_closed_loop(kind):
    """Every position of the unicycle's closed loop towards a held y (the control laws written
    here again, RK4 at 2 ms for 15 s, 40 starts at once) lies in the Range taken from the start:
    the capsule, triangle or ball."""
    import shapely

    from drake_gov.robots.unicycle import Unicycle as UnicycleRobot

    robot = UnicycleRobot(UNICYCLE_KINDS[kind], kind)
    gains = robot.gains
    rng = np.random.default_rng(len(kind))
    goals = rng.uniform(-2, 2, (40, 2))
    starts = np.column_stack([goals + rng.normal(scale=1.5, size=(40, 2)), rng.uniform(-np.pi, np.pi, 40)])
    regions = [motion_range(robot.prediction, x, y) for x, y in zip(starts, goals, strict=True)]
    hulls = [MultiPoint(r.points).convex_hull for r in regions]

    def f(x):  # forward: v = k_v max(0, d cos phi), omega = k_omega phi; headway: the module's laws
        rel = goals - x[:, :2]
        c, s_ = np.cos(x[:, 2]), np.sin(x[:, 2])
        d = np.hypot(rel[:, 0], rel[:, 1])
        phi = np.arctan2(-s_ * rel[:, 0] + c * rel[:, 1], c * rel[:, 0] + s_ * rel[:, 1])
        if robot.controller == "forward":
            v, omega = gains["k_v"] * np.maximum(0.0, d * np.cos(phi)), gains["k_omega"] * phi
        else:
            e = gains["epsilon"]
            v = gains["k_r"] * d * (np.cos(phi) - e) / (1.0 - e * np.cos(phi))
            omega = gains["k_r"] / e * np.sin(phi)
        return np.column_stack([v * c, v * s_, omega])

    x, h, worst = starts.copy(), 2e-3, -np.inf
    for step in range(7500):
        if step % 10 == 0:
            gaps = shapely.distance(hulls, shapely.points(x[:, :2])) - np.array([r.radius for r in regions])
            worst = max(worst, float(gaps.max()))
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    shapes = sorted({len(r.points) for r in regions})
    print(f"\n{kind}: worst gap {worst:.1e} m (<= 0 inside), range shapes (points) {shapes}")
    assert worst <= 1e-6, (kind, worst)


def test_a_lone_robot_runs_as_the_single_robot_governor():
    """One robot in a team with the level rule: the same positions at every update (1e-9 m) and
    travel time (1e-9 s) as simulate with the sampled-data governor, on cluttered and forest3d."""
    for name, order in (("cluttered", 2), ("forest3d", 3)):
        scenario = scenarios.get_scenario(name)
        robot = config.IntegratorChainConfig(order=order)
        single = simulate(scenario, robot, governor_period=0.05)
        team = Team(scenario.world, [Agent("solo", scenario.path)], name,
                    NavigationConfig(robot=robot, governor_period=0.05, t_final=single.sim_time), step_rule="level",
                    patience=None)
        alone = simulate_team(team)
        updates = alone.positions[::50, 0][:len(single.times)]
        np.testing.assert_allclose(updates, single.positions[:len(updates)], atol=1e-9)
        assert alone.travel_times[0] == pytest.approx(single.travel_time, abs=1e-9)


def _random_team(seed: int, dim: int) -> Team:
    """2-6 robots between random free points of a random world: chains of orders 1-3 (both
    predictions) and in 2-D also unicycles (the ball prediction)."""
    from drake_gov.planners import plan_path
    from drake_gov.scenarios.random import random_world

    rng = np.random.default_rng(seed)
    world = random_world(seed, dim, obstacles=int(rng.integers(2, 6)), robot_radius=0.2).world
    lower, upper = np.asarray(world.workspace[0]), np.asarray(world.workspace[1])
    count = int(rng.integers(2, 7))
    points = []
    while len(points) < 2 * count:
        p = rng.uniform(lower + 0.5, upper - 0.5)
        if world.clearance(p) > 0.1 and all(np.linalg.norm(p - q) > 0.9 for q in points):
            points.append(p)
    agents = []
    for i in range(count):
        robot = config.IntegratorChainConfig(order=int(rng.integers(1, 4)),
                                       prediction=("vandermonde", "lyapunov")[int(rng.integers(2))])
        if dim == 2 and rng.uniform() < 0.3:
            robot = config.UnicycleConfig(prediction="ball")
        agents.append(Agent(f"r{i}", plan_path(world, points[2 * i], points[2 * i + 1]), robot))
    return Team(world, agents, f"random{seed}", NavigationConfig(governor_period=0.05, t_final=40.0))


@pytest.mark.parametrize("dim", [2, 3])
def test_random_teams_never_touch(dim):
    """5 random teams in 2-D (unicycles among them), 2 in 3-D: no two robots closer than their two
    radii and no robot in an inflated obstacle at any sample (50 exact positions per period, 10
    logged ones with a unicycle; computed here from the positions alone); every robot arrives or
    is still moving at t_final (a slow prediction), or the run names it stuck (no cm in the last
    10 s) with who refused it."""
    for seed in range(5 if dim == 2 else 2):
        team = _random_team(seed + 10 * dim, dim)
        result = simulate_team(team)
        positions = result.positions
        for i in range(positions.shape[1]):
            assert np.min(team.world.point_clearances(positions[:, i])) >= -1e-9, (seed, i)
            for j in range(i):
                distance = np.min(np.linalg.norm(positions[:, i] - positions[:, j], axis=1))
                assert distance >= 2 * team.world.robot_radius - 1e-9, (seed, i, j, distance)
        assert not result.collision
        back = np.searchsorted(result.times, result.times[-1] - 10.0)
        for i, name in enumerate(result.names):
            if result.reached[i]:
                continue
            moved = np.linalg.norm(positions[-1, i] - positions[back, i])
            assert (name in result.stuck) == (moved < 0.01), (seed, name, moved, result.stuck)
            if name in result.stuck:
                assert result.blocked_by[i], (seed, name)  # who refused it is said
        assert result.stop_reason != "deadlock" or set(result.stuck) == set(np.array(result.names)[~result.reached])


def test_mixed_unicycle_swaps_never_touch():
    """Swaps of 4 and 5 unicycles with every prediction mixed (ranges that nest, and capsules and
    switching shapes held by the range they were accepted with) and a chain: no two robots closer
    than their two radii at any logged sample, computed from the positions alone."""
    kinds = list(UNICYCLE_KINDS.items())
    for seed, count in ((0, 4), (1, 5), (2, 5)):
        team = swap_team(count, perturbation=0.2, seed=seed)
        rng = np.random.default_rng(seed)
        agents = []
        for k, agent in enumerate(team.agents):
            prediction, controller = kinds[int(rng.integers(len(kinds)))]
            robot = config.IntegratorChainConfig(order=2) if k == 0 else \
                config.UnicycleConfig(controller=controller, prediction=prediction)
            agents.append(Agent(agent.name, agent.path, robot))
        result = simulate_team(team.replace(agents=agents, config=team.config.replace(t_final=30.0)))
        positions = result.positions
        for i in range(count):
            for j in range(i):
                distance = np.min(np.linalg.norm(positions[:, i] - positions[:, j], axis=1))
                assert distance >= 2 * team.world.robot_radius - 1e-9, (seed, i, j, distance)
        assert not result.collision and result.reached.sum() >= 1, (seed, result.summary())


def test_swaps_arrive_without_contact():
    """The antipodal swap of 8 robots (second-order chains, starts perturbed) through the
    roundabout: everyone arrives, nobody touches (3-D: the random teams); 16 on a crowded 4 m circle arrive
    only because held robots back off (without it: a deadlock, said, without contact); straight paths meet at the
    centre and deadlock even so (still without contact)."""
    result = simulate_team(swap_team(8, perturbation=0.2, seed=1))
    assert result.reached.all() and not result.collision, result.summary()
    team = swap_team(16, 4.0, perturbation=0.2, seed=0)  # crowded: a 4 m circle
    backed = simulate_team(team)
    assert backed.reached.all() and not backed.collision
    assert sum(c["backed_off"] for c in backed.counts) > 0
    stubborn = simulate_team(team.replace(patience=None))
    assert stubborn.deadlock and not stubborn.collision and stubborn.stuck
    straight = simulate_team(swap_team(4, roundabout=False))
    assert straight.deadlock and not straight.collision and not straight.reached.any()


def test_bad_teams_are_one_line_errors():
    world = World([], 0.2, ([-5, -5], [5, 5]))
    path = np.array([[0.0, 0.0], [3.0, 0.0]])
    period = NavigationConfig(governor_period=0.05)
    with pytest.raises(ValueError, match="their starts are less than their two radii"):
        Team(world, [Agent("a", path), Agent("b", path + [0.3, 0.0])], config=period)
    with pytest.raises(ValueError, match="their goals are less than their two radii"):
        Team(world, [Agent("a", path), Agent("b", np.array([[0.0, 2.0], [3.0, 0.1]]))], config=period)
    with pytest.raises(ValueError, match=r"agents\[1\] \(b\): its path is 3-D but the world is 2-D"):
        Team(world, [Agent("a", path), Agent("b", np.zeros((2, 3)))], config=period)
    with pytest.raises(ValueError, match="sampled-data governor"):
        Team(world, [Agent("a", path)], config=NavigationConfig())
    with pytest.raises(ValueError, match="unique"):
        Team(world, [Agent("a", path), Agent("a", path + [0.0, 2.0])], config=period)
    with pytest.raises(ValueError, match="step_rule must be one of"):
        Team(world, [Agent("a", path)], config=period, step_rule="fast")
    with pytest.raises(ValueError, match="patience must be an integer >= 1 or None"):
        Team(world, [Agent("a", path)], config=period, patience=0)
    with pytest.raises(ValueError, match="Team.replace takes no 'speed'"):
        Team(world, [Agent("a", path)], config=period).replace(speed=2.0)
    from drake_gov.coordination.pairwise import check_prediction

    class Mine:  # a prediction the pairwise level has no superset for
        name = "mine"

        def motion_range(self, state, y): ...

        def set_clearance(self, world, state, y): ...

    with pytest.raises(ValueError, match="agent a: many robots need a vandermonde or lyapunov chain prediction or a "
                                         "unicycle prediction"):
        check_prediction(Mine(), "agent a")


def test_a_team_from_the_command_line(tmp_path):
    """``drake-gov run swap8``: a row per robot, the team's line, the JSON rows, the npz's
    (T, N, d) positions and the playback; single-robot options are refused in one line."""
    import json

    from cli_run import cli

    out, npz, page = tmp_path / "swap8.json", tmp_path / "swap8.npz", tmp_path / "swap8.html"
    done = cli("run", "swap8", "--json", out, "--save", npz, "--html", page)
    assert done.returncode == 0, done.stderr
    from helpers import meshcat_commands

    html = page.read_text()  # every robot drawn and animated, with the team's readout
    commands = meshcat_commands(html)
    assert all(f"/drake_gov/team/r{i}/robot".encode() in commands for i in range(8)) and "least gap" in html
    assert all(f"/drake_gov/team/r{i}/range/15".encode() in commands for i in range(8))  # its motion range
    assert "swap8: 8/8 arrived" in done.stdout and "no contact" in done.stdout
    summary = json.loads(out.read_text())
    assert summary["robots"] == 8 and not summary["collision"] and len(summary["agents"]) == 8
    saved = np.load(npz)
    assert saved["positions"].shape[1:] == (8, 2) and len(saved["times"]) == len(saved["positions"])
    refused = cli("run", "swap8", "--sensor-range", "3")
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "--sensor-range does not apply to a team of robots" in refused.stderr
    assert "swap8" in cli("list").stdout


TEAM_FILE = """name: crossing_team
robot_radius: 0.2
workspace: {lower: [0, 0], upper: [10, 10]}
obstacles: [!Box {lower: [3, 3], upper: [4, 4]}, !Box {lower: [6, 6], upper: [7, 7]}]
agents:
  - {name: a, start: [1, 1], goal: [9, 9]}
  - {name: b, start: [9, 1], goal: [1, 9]}
  - {name: c, path: [[1, 5], [9, 5]], robot: !Unicycle {prediction: ball}, robot_radius: 0.3}
governor: {period: 0.05}
t_final: 60
"""


def test_a_team_from_a_scenario_file(tmp_path):
    """A file with ``agents``: a Team whose paths are planned around the obstacles (clear of
    them) or given, each agent's robot the file's unless its own; it runs from the command line;
    its mistakes are one line naming the entry."""
    from cli_run import cli
    from helpers import file_error_message

    from drake_gov.config import ScenarioFileError, load_scenario
    from drake_gov.robots.kinds import UnicycleConfig

    path = tmp_path / "team.yaml"
    path.write_text(TEAM_FILE)
    team = scenarios.get_scenario(str(path))
    assert isinstance(team, Team) and [a.name for a in team.agents] == ["a", "b", "c"]
    assert isinstance(team.agents[2].robot, UnicycleConfig) and team.agents[0].robot == team.agents[1].robot
    assert [a.robot_radius for a in team.agents] == [0.2, 0.2, 0.3] and team.worlds[2].robot_radius == 0.3
    for agent in team.agents[:2]:  # planned: clear of the inflated obstacles along every segment
        points = np.vstack([np.linspace(p, q, 50) for p, q in zip(agent.path[:-1], agent.path[1:], strict=True)])
        assert np.min(team.world.point_clearances(points)) >= 0.0
    done = cli("run", path)
    assert done.returncode == 0 and "crossing_team: 3/3 arrived" in done.stdout, done.stdout + done.stderr
    base = TEAM_FILE.split("agents:")[0]
    cases = [(base + "agents: [{name: a, start: [1, 1]}]\ngovernor: {period: 0.05}\n",
              "agents[0] (line 5): expected a path, or a start and a goal"),
             (base + "agents: [{name: a, path: [[1, 1], [5, 1]]}, {name: b, path: [[1.2, 1], [1.2, 8]]}]\n"
                     "governor: {period: 0.05}\n", "their starts are less than their two radii"),
             (base + "agents: [{name: a, path: [[1, 1], [5, 1]]}]\n", "a team needs the sampled-data governor"),
             (base + "path: [[1, 1], [2, 2]]\nagents: [{name: a, path: [[1, 1], [5, 1]]}]\ngovernor: {period: 0.1}\n",
              "a team's paths are its agents'")]
    for text, expected in cases:
        assert expected in file_error_message(tmp_path, text, load_scenario, ScenarioFileError)


def test_the_built_in_teams():
    """Every name drake-gov offers builds its team: swap8 and swap3d (8 robots, 2-D / 3-D), aisles
    (12 robots of chains n = 1-3 and unicycles in lanes), swarm3d (16 quadrotors); 15 s of aisles
    touch nothing, nor does a swap of 4 quadrotors (actuator limits in their static checks, their
    true body positions checked at 10 samples per period) that arrives; with exact_steps off the
    chains of swap8 are integrated between updates and arrive as the exact ones (0.5 s)."""
    from drake_gov.coordination.builtin import builtin_team
    from drake_gov.names import TEAMS

    teams = {name: builtin_team(name) for name in TEAMS}
    assert teams["swap8"].dim == 2 and teams["swap3d"].dim == 3 and len(teams["swap3d"].agents) == 8
    assert len(teams["swarm3d"].agents) == 16 and teams["swarm3d"].dim == 3
    kinds = {(type(a.robot).__name__, getattr(a.robot, "order", None)) for a in teams["aisles"].agents}
    assert len(teams["aisles"].agents) == 12 and len(kinds) == 4, kinds
    aisles = teams["aisles"]
    short = simulate_team(aisles.replace(config=aisles.config.replace(t_final=15.0)))
    assert not short.collision and short.sim_time == pytest.approx(15.0)
    from drake_gov.robots.kinds import QuadrotorConfig

    drones = simulate_team(swap_team(4, dim=3, perturbation=0.2, seed=0, robot=QuadrotorConfig()))
    assert drones.reached.all() and not drones.collision and np.min(drones.min_gap) >= 0.0
    with pytest.raises(ValueError, match="team must be one of"):
        builtin_team("swap9")
    # exact_steps off: the chains integrated between updates (as a single run's), the same swap
    swap = teams["swap8"]
    integrated = simulate_team(swap.replace(config=swap.config.replace(exact_steps=False)))
    assert integrated.reached.all() and not integrated.collision
    assert integrated.makespan == pytest.approx(simulate_team(swap).makespan, abs=0.5)


def test_the_decentralised_form_never_touches():
    """Each robot hearing only the robots within R (and keeping its ranges within the leash
    (R - 2 rho) / 3): with R beyond the whole team it is the central round exactly; with R = 2 m
    on a random team (20 s) and a swap of 8, no contact (checked from the positions alone) although pairs
    were beyond R at updates (their checks skipped), and every robot of the swap arrives."""
    base = swap_team(8, perturbation=0.2, seed=1)
    central = simulate_team(base)
    everyone = simulate_team(base.replace(communication_radius=1e6))
    np.testing.assert_array_equal(everyone.positions, central.positions)
    teams = [base.replace(name="near", communication_radius=2.0)]
    team = _random_team(21, 2)
    teams.append(team.replace(config=team.config.replace(t_final=20.0), communication_radius=2.0))
    results = [simulate_team(team) for team in teams]
    for team, result in zip(teams, results, strict=True):
        positions, skipped = result.positions, 0
        for i in range(positions.shape[1]):
            for j in range(i):
                distances = np.linalg.norm(positions[:, i] - positions[:, j], axis=1)
                assert np.min(distances) >= 2 * team.world.robot_radius - 1e-9, (team.name, i, j)
                skipped += int(np.any(distances[::50] > 2.0))
        assert skipped > 0, team.name  # some checks were skipped: the test exercises the claim
        assert not result.collision
        # The proof's premise, from the logs: a governor (a point of its range) is never more than
        # 2 L from its robot at an update (L when it was just accepted, 2 L while held).
        leash = (2.0 - 2 * max(a.robot_radius for a in team.agents)) / 3.0
        updates = slice(0, None, 50) if result.times[1] - result.times[0] < 0.002 else slice(0, None, 10)
        reach = np.linalg.norm(result.governor[updates] - result.positions[updates], axis=2)
        assert np.max(reach) <= 2 * leash + 1e-9, (team.name, float(np.max(reach)), leash)
    assert results[0].reached.all()
    with pytest.raises(ValueError, match="communication_radius must be a number above two robot diameters"):
        base.replace(communication_radius=0.5)


def test_compare_a_team_with_orca(tmp_path):
    """``drake-gov compare swap8``: a row for the coordinated governors (no pair touched) and one
    for ORCA driving the same robots (its JSON row has the same keys); a method that does not run a
    team is one line."""
    import json

    from cli_run import cli

    pytest.importorskip("pyrvo")
    out = tmp_path / "rows.json"
    done = cli("compare", "swap8", "--t-final", "4", "--json", out)
    assert done.returncode == 0, done.stderr
    rows = {row["method"]: row for row in json.loads(out.read_text())}
    assert set(rows) == {"governor", "orca", "orca_governor"} and rows["governor"]["touching_pairs"] == 0
    assert rows["governor"]["min_gap"] >= 0.0 and set(rows["orca"]) == set(rows["governor"])
    assert rows["orca_governor"]["touching_pairs"] == 0 and rows["orca_governor"]["min_gap"] >= 0.0
    refused = cli("compare", "swap8", "--methods", "governor,cbf_qp")
    assert refused.returncode == 2 and "'cbf_qp' does not run a team" in refused.stderr
    refused = cli("compare", "swap8", "--cbf-speed", "2")  # a single-robot comparison's option
    assert refused.returncode == 2 and "--cbf-speed does not apply to a team of robots" in refused.stderr


def test_orca_proposing_a_teams_references_is_certified():
    """planner="orca": ORCA proposes every governor's reference at once (baselines.orca_team), the
    coordinator certifies: perturbed swaps of 6 robots with no roundabout, no two closer than their
    two radii at any exact sample (computed here), all arrive; the reference is ORCA's velocity over
    the gain at the governors; 3-D and an unknown planner are one line."""
    pytest.importorskip("pyrvo")
    from drake_gov.baselines.orca_team import orca_step
    from drake_gov.coordination.swaps import swap_team

    for seed in (0, 1):
        team = swap_team(6, perturbation=0.1, seed=seed, roundabout=False).replace(planner="orca")
        result = simulate_team(team)
        positions, rho = result.positions, team.world.robot_radius
        gaps = [np.min(np.linalg.norm(positions[:, i] - positions[:, j], axis=1))
                for i in range(6) for j in range(i)]
        assert min(gaps) >= 2 * rho - 1e-9 and result.reached.all() and result.touching_pairs == 0, seed
    from pydrake.systems.framework import DiagramBuilder

    from drake_gov.coordination.team import add_team

    builder = DiagramBuilder()
    handles = add_team(builder, team)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    planner = diagram.GetSubsystemByName("orca_planner")
    local = planner.GetMyContextFromRoot(context)
    starts = np.array([a.path[0] for a in team.agents])
    expected = orca_step(starts, np.zeros((6, 2)), [a.path[-1] for a in team.agents], [rho] * 6,
                         team.config.governor_period, 2.0) / team.config.governor_gain
    got = np.array([planner.reference_outputs[i].Eval(local) for i in range(6)])
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert handles.planners[0] is planner
    with pytest.raises(ValueError, match="planner 'orca' \\(RVO2\\) runs in 2-D"):
        swap_team(4, dim=3).replace(planner="orca")
    with pytest.raises(ValueError, match="planner must be one of path, orca, got 'rrt'"):
        team.replace(planner="rrt")


def test_robots_of_different_radii():
    """Agents with their own radii (0.15 m and 0.45 m) crossing among obstacles: each is checked
    in the world inflated by its own radius (its clearance there, computed here from the exact
    positions, never negative) and the pair never comes closer than 0.6 m; starts closer than
    the two radii are refused; a file's agent takes robot_radius."""
    from drake_gov.geometry.obstacles import box_vertices

    obstacles = [box_vertices([3.0, 3.0], [4.0, 4.0]), box_vertices([6.0, 5.0], [7.0, 6.5])]
    world = World(obstacles, 0.2, ([0.0, 0.0], [10.0, 10.0]))
    from drake_gov.planners import plan_path

    def planned(start, goal, radius):  # around the obstacles inflated by this robot's radius
        return plan_path(World(obstacles, radius, ([0.0, 0.0], [10.0, 10.0])), start, goal)

    agents = [Agent("small", planned((1.0, 1.0), (9.0, 9.0), 0.15), robot_radius=0.15),
              Agent("large", planned((9.0, 1.0), (1.0, 9.0), 0.45), robot_radius=0.45)]
    team = Team(world, agents, "radii", NavigationConfig(governor_period=0.05, t_final=60.0))
    result = simulate_team(team)
    assert result.reached.all() and not result.collision
    for i, radius in enumerate((0.15, 0.45)):
        own = World(obstacles, radius, ([0.0, 0.0], [10.0, 10.0]))
        assert np.min(own.point_clearances(result.positions[:, i])) >= -1e-9
    distance = np.min(np.linalg.norm(result.positions[:, 0] - result.positions[:, 1], axis=1))
    assert distance >= 0.6 - 1e-9 and result.min_gap[0, 1] == pytest.approx(distance - 0.6, abs=1e-12)
    with pytest.raises(ValueError, match="their starts are less than their two radii"):
        Team(world, [Agent("a", np.array([[1.0, 1.0], [2.0, 1.0]]), robot_radius=0.4),
                     Agent("b", np.array([[1.5, 1.0], [1.5, 8.0]]))], config=NavigationConfig(governor_period=0.05))


def test_the_swaps_benchmark(tmp_path):
    """``drake-gov benchmark swaps``: one row per case, each equal to running its swap directly
    (makespan, least gap; vs alone = makespan / the slowest robot run alone), the product of the
    axes, and one-line refusals."""
    import pandas as pd
    from cli_run import cli

    from drake_gov.campaign import team_bench

    runs = team_bench.swap_runs([2, 3], 2, [("integrator_chain", 2), ("integrator_chain", 1)],
                                ["greedy", "level"], [20, None])
    assert len(runs) == 2 * 2 * 2 * 2 * 2 and len({tuple(sorted(r.items())) for r in runs}) == len(runs)
    out = tmp_path / "swaps.parquet"
    result = cli("benchmark", "swaps", "--counts", "2", "3", "--cases", "1", "--first-case", "4", "--workers", "1",
                 "--out", out)
    assert result.returncode == 0, result.stderr
    rows = pd.read_parquet(out)
    assert len(rows) == 2 and (rows["error"] == "").all() and rows["all_arrived"].all() and not rows["collision"].any()
    for row in rows.to_dict("records"):
        team = swap_team(row["n"], robot=config.IntegratorChainConfig(order=2), perturbation=team_bench.PERTURBATION,
                         seed=4)
        direct = simulate_team(team)
        alone = max(simulate_team(team.replace(agents=[a])).travel_times[0] for a in team.agents)
        assert row["makespan"] == direct.makespan and row["alone_makespan"] == alone
        assert row["vs_alone"] == pytest.approx(direct.makespan / alone, rel=1e-12)
        assert row["min_gap"] == float(np.min(direct.min_gap)) > 0.0
    for bad, message in ((["--robots", "chainx"], "--robots takes chainN"), (["--patience", "0"], "--patience takes"),
                         (["--robots", "unicycle", "--methods", "orca"], "ORCA's rows drive robots stepped exactly")):
        result = cli("benchmark", "swaps", "--counts", "2", "--cases", "1", "--workers", "1", *bad)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1 and message in lines[0], result.stderr


def test_the_drawn_ranges_hold_the_robots():
    """TeamResult.ranges (the playback's dots): at every sample each robot lies in the hull of its
    drawn range: exactly for the chains' simplices (their vertices are drawn), within the drawing's
    inscribed polygon of a unicycle's round range (RANGE_POINTS on its boundary: 2% of its radius)."""
    import shapely

    team = swap_team(4, perturbation=0.2, seed=3)
    robots = [config.IntegratorChainConfig(order=2), config.UnicycleConfig(prediction="icecream"),
              config.IntegratorChainConfig(order=3), config.UnicycleConfig(controller="headway",
                                                                           prediction="headway_triangular")]
    team = team.replace(agents=[Agent(a.name, a.path, r) for a, r in zip(team.agents, robots, strict=True)])
    result = simulate_team(team)
    drawn = result.ranges()
    assert drawn.shape == (len(result.times), 4, 16, 2)
    for i, slack in ((0, 1e-9), (1, 0.05), (2, 1e-9), (3, 0.05)):
        hulls = [shapely.MultiPoint(points).convex_hull for points in drawn[::5, i]]
        gaps = shapely.distance(hulls, shapely.points(result.positions[::5, i]))
        assert np.max(gaps) <= slack, (i, float(np.max(gaps)))


def test_touching_is_not_a_collision():
    """The level rule closes pairs onto a pairwise level of 0: in this swap two robots end exactly
    touching (their measured gap rounding-size, -7e-16 m), which is not closer than their two radii:
    not a collision; a gap beyond CONTACT_TOLERANCE would be."""
    from drake_gov.coordination.result import CONTACT_TOLERANCE

    team = swap_team(8, perturbation=0.2, seed=8, robot=config.IntegratorChainConfig(order=2))
    result = simulate_team(team.replace(step_rule="level", config=team.config.replace(t_final=40.0)))
    least = float(np.min(result.min_gap))
    assert -CONTACT_TOLERANCE <= least < 1e-9 and not result.collision, least
    pairs = np.linalg.norm(result.positions[:, :, None] - result.positions[:, None, :], axis=3)
    assert np.min(pairs + np.eye(8) * 1e9) >= 2 * team.world.robot_radius - CONTACT_TOLERANCE
    shifted = dataclasses.replace(result, min_gap=result.min_gap - 2 * CONTACT_TOLERANCE)
    assert shifted.collision
