"""Sensing: the visible region against brute-force ray casting, K_t inside the free space,
sigma_K <= sigma for every prediction, closed-loop runs in unknown worlds, bad input."""

import math

import numpy as np
import pytest
import shapely
from helpers import hull_violation

from drake_gov import LyapunovEllipsoid, Scenario, VandermondeSimplex, World, default_roots, scenarios, simulate
from drake_gov.sensing import SensorParams
from drake_gov.sensing import known as known_space
from drake_gov.sensing.scan import ARC_STEP, cast_rays, sensor_edges, visible_polygon
from drake_gov.sensing.sensor import RangeSensorModel


def _random_world(seed: int) -> World:
    """Random convex polygons, thin walls (1 cm) and pairs of touching squares in [0, 10]^2."""
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(8):
        centre = rng.uniform(1, 9, 2)
        angles = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(3, 7)))
        obstacles.append(centre + rng.uniform(0.2, 0.8) * np.column_stack([np.cos(angles), np.sin(angles)]))
    for _ in range(3):
        x, y = rng.uniform(1, 8, 2)
        obstacles.append(np.array([[x, y], [x + 1.5, y], [x + 1.5, y + 0.01], [x, y + 0.01]]))
    x, y = rng.uniform(1, 8, 2)
    for dx in (0.0, 0.5):  # two squares sharing a side, and a third touching at a corner
        obstacles.append(np.array([[x + dx, y], [x + dx + 0.5, y], [x + dx + 0.5, y + 0.5], [x + dx, y + 0.5]]))
    obstacles.append(np.array([[x + 1.0, y + 0.5], [x + 1.4, y + 0.5], [x + 1.4, y + 0.9], [x + 1.0, y + 0.9]]))
    return World(obstacles, 0.1, ([0.0, 0.0], [10.0, 10.0]))


def _free_point(world, rng):
    while True:
        p = rng.uniform(0.3, 9.7, 2)
        if world.clearance(p) > -world.robot_radius + 1e-3:  # outside every obstacle (not inflated)
            return p


def _brute_hits(p, angles, starts, vectors):
    """(N,) nearest hit of each ray against every edge, by numpy over all edges at once."""
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    wx, wy = starts[None, :, 0] - p[0], starts[None, :, 1] - p[1]
    vx, vy = vectors[None, :, 0], vectors[None, :, 1]
    den = c * vy - s * vx
    with np.errstate(divide="ignore", invalid="ignore"):
        u = (wx * vy - wy * vx) / den
        t = (wx * s - wy * c) / den
    u = np.where((den != 0) & (u >= 0) & (t >= 0) & (t <= 1), u, np.inf)
    return u.min(axis=1)


def _free_lengths(p, angles, polygon):
    """(N,) distance from p along each ray to the polygon's boundary (p inside it)."""
    starts = polygon
    return _brute_hits(p, angles, starts, np.roll(polygon, -1, axis=0) - polygon)


@pytest.mark.parametrize("seed", range(6))
def test_visible_region_matches_brute_force_ray_casting(seed):
    world = _random_world(seed)
    starts, vectors, owners = sensor_edges(world)
    rng = np.random.default_rng(100 + seed)
    radius = 4.0
    angles = rng.uniform(0, 2 * np.pi, 3000)
    for _ in range(3):
        p = _free_point(world, rng)
        polygon = visible_polygon(p[0], p[1], radius, 0.0, 2 * np.pi, starts, vectors, owners, ARC_STEP)[0]
        hits = _brute_hits(p, angles, starts, vectors)
        lengths = _free_lengths(p, angles, polygon)
        near = hits < radius - 1e-9
        assert near.any() and (~near).any()
        assert np.abs(lengths[near] - hits[near]).max() <= 1e-9
        # Out of range: the chords, inside the circle by at most R (1 - cos(ARC_STEP / 2)).
        far = lengths[~near]
        assert far.max() <= radius + 1e-9 and far.min() >= radius * math.cos(0.5 * ARC_STEP) - 1e-9
        np.testing.assert_allclose(cast_rays(p[0], p[1], radius, angles, starts, vectors, owners),
                                   np.minimum(hits, radius), rtol=0, atol=1e-9)
        region = shapely.Polygon(polygon)
        assert region.is_valid
        for o in world.obstacles:  # never past an obstacle
            assert region.intersection(shapely.Polygon(o)).area <= 1e-12


@pytest.mark.parametrize("seed", range(4))
def test_every_obstacle_point_a_scan_sees_is_in_its_seen_hull(seed):
    """Each obstacle's scan points (the polygon's vertices on it and the junctions credited to
    it) span all of it that is seen: every brute-force ray hit on an obstacle, within range,
    lies in the convex hull of that obstacle's points (touching and overlapping obstacles
    included, where the boundary passes from one to the next at a shared vertex)."""
    world = _random_world(seed)
    starts, vectors, owners = sensor_edges(world)
    model = RangeSensorModel(world, SensorParams(range=4.0))
    rng = np.random.default_rng(200 + seed)
    angles = rng.uniform(0, 2 * np.pi, 4000)
    c, s = np.cos(angles)[:, None], np.sin(angles)[:, None]
    checked = 0
    for _ in range(4):
        p = _free_point(world, rng)
        scan = model.scan(p)
        points = np.vstack([scan.visible, scan.junctions])
        point_owners = np.concatenate([scan.owners, scan.junction_owners])
        wx, wy = starts[None, :, 0] - p[0], starts[None, :, 1] - p[1]
        den = c * vectors[None, :, 1] - s * vectors[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (wx * vectors[None, :, 1] - wy * vectors[None, :, 0]) / den
            t = (wx * s - wy * c) / den
        u = np.where((den != 0) & (u >= 0) & (t >= 0) & (t <= 1), u, np.inf)
        nearest, hit = u.argmin(axis=1), u.min(axis=1)
        for index in np.unique(owners[nearest[hit < 4.0 - 1e-9]]):
            if index < 0:
                continue
            rays = (hit < 4.0 - 1e-9) & (owners[nearest] == index)
            hits = p + hit[rays, None] * np.column_stack([np.cos(angles[rays]), np.sin(angles[rays])])
            mine = points[point_owners == index]
            assert len(mine), index
            assert hull_violation(hits, mine).max() <= 1e-9, index
            checked += 1
    assert checked >= 10


def _known_map(world, stops, memory: bool = True):
    """The KnownMaps of scans taken at each of the stops (k, 2) (every one kept)."""
    model = RangeSensorModel(world, SensorParams(range=3.0))
    maps, previous = [], None
    for p in stops:
        scan = model.scan(p)
        previous = known_space.update(previous, scan, world.robot_radius, memory)
        maps.append(previous)
    return maps


def test_known_free_space_lies_in_the_free_space_and_grows_with_memory():
    for world_seed in range(3):
        world = _random_world(world_seed)
        rng = np.random.default_rng(world_seed)
        stops = []  # scan positions where the robot's disk is free, as the closed loop keeps it
        while len(stops) < 12:
            p = _free_point(world, rng)
            if world.clearance(p) > 0.0:
                stops.append(p)
        maps = _known_map(world, np.array(stops))
        slack = maps[-1].drift  # what the unions and simplifications may have moved K by, at most
        for before, after in zip(maps[:-1], maps[1:], strict=True):
            assert before.region.difference(after.region.buffer(slack)).area <= 1e-12
        samples = rng.uniform(-0.5, 10.5, (60000, 2))
        inside = samples[known_space.is_inside(maps[-1], samples)][:10000]
        assert len(inside) > 1000
        distance = np.array([world.clearance(p) for p in inside]) + world.robot_radius
        # No point of K is inside an obstacle or outside the walls, beyond that bound, which
        # sigma_K adds to rho.
        assert distance.min() >= -slack and 0.0 < slack < 1e-7


def test_known_space_stays_within_its_drift_bound_of_the_exact_union_over_a_run(monkeypatch):
    """Over the cluttered room's 313 scans, K's farthest point outside the exact union of every
    scan's region and footprint is within KnownMap.drift (the bound sigma_K adds to rho: the
    unions' rounding and the simplifications, summed over the run), and that is far below a
    micrometre."""
    pieces, update = [], known_space.update

    def recording(previous, scan, robot_radius, *args):
        pieces.extend([shapely.make_valid(shapely.Polygon(scan.visible)),
                       known_space.footprint(scan.position, robot_radius)])
        return update(previous, scan, robot_radius, *args)

    monkeypatch.setattr(known_space, "update", recording)
    result = simulate(scenarios.cluttered(), sensor=SensorParams(range=4.0))
    known = result.known_map
    exact = shapely.union_all(pieces)
    corners = shapely.points(shapely.get_coordinates(known.region))
    assert len(pieces) > 600 and shapely.distance(exact, corners).max() <= known.drift < 1e-6
    assert known.world.robot_radius == scenarios.cluttered().world.robot_radius + known_space.ROUNDING_MARGIN \
        + known.drift


def _unicycle_predictions():
    from drake_gov.robots.unicycle import Unicycle as UnicycleRobot

    found = []
    for name in ("ball", "bounded_cone", "icecream", "truncated_icecream"):
        found.append(UnicycleRobot("forward", name).prediction)
    for name in ("headway_circular", "headway_triangular"):
        found.append(UnicycleRobot("headway", name).prediction)
    return found


def test_the_sensed_safety_level_never_exceeds_the_true_one():
    scenario = scenarios.cluttered()
    world = scenario.world
    path = scenario.path  # scans along its first two segments (free: the robot's disk fits)
    stops = [a + t * (b - a) for a, b in zip(path[:2], path[1:3], strict=True) for t in np.linspace(0, 1, 5)]
    known = _known_map(world, stops)[-1]
    rng = np.random.default_rng(3)
    chains = [(VandermondeSimplex(default_roots(n), 2), LyapunovEllipsoid.from_roots(default_roots(n), 2))
              for n in (1, 2, 3, 4)]
    predictions = [(p, n) for n, pair in zip((1, 2, 3, 4), chains, strict=True) for p in pair]
    predictions += [(p, None) for p in _unicycle_predictions()]
    positive = 0
    low, high = np.array(known.region.bounds[:2]), np.array(known.region.bounds[2:])
    candidates = rng.uniform(low, high, (20000, 2))
    inside = candidates[known_space.is_inside(known, candidates)]
    outside = candidates[~known_space.is_inside(known, candidates)]
    for prediction, order in predictions:
        for k in range(150):  # robot positions in K mostly, a few outside it (sigma_K must be 0)
            x = inside[rng.integers(len(inside))] if k % 10 else outside[rng.integers(len(outside))]
            y = x + rng.uniform(-0.5, 0.5, 2)
            state = (np.r_[x, rng.uniform(-0.5, 0.5, 2 * (order - 1))] if order is not None
                     else np.r_[x, rng.uniform(-np.pi, np.pi)])
            sensed = known.safety_level(prediction, state, y, x)
            true = max(0.0, prediction.set_clearance(world, state, y))
            assert sensed <= true + 1e-12
            positive += sensed > 0
    assert positive > 0.15 * 150 * len(predictions)  # the comparison is not vacuous (about 20%)


def test_a_known_space_in_pieces_keeps_every_piece_boundary():
    """K of two scans that do not overlap is a MultiPolygon; sigma_K measures against both
    pieces' boundaries (shapely's get_rings of a MultiPolygon is empty: without its parts K
    had no boundary and sigma_K was unbounded). An obstacle-free room, range 2 m: at the
    first scan's centre a robot at rest has sigma_K = 2 m less rho (the chords' depth)."""
    world = World([np.array([[14.0, 14.0], [15.0, 14.0], [15.0, 15.0]])], 0.2, workspace=([0, 0], [30, 30]))
    model = RangeSensorModel(world, SensorParams(range=2.0))
    previous = None
    for p in (np.array([5.0, 5.0]), np.array([20.0, 20.0])):
        scan = model.scan(p)
        previous = known_space.update(previous, scan, world.robot_radius)
    assert previous.region.geom_type == "MultiPolygon"
    prediction = VandermondeSimplex(default_roots(2), 2)
    at_rest = np.array([5.0, 5.0, 0.0, 0.0])
    sigma = previous.safety_level(prediction, at_rest, at_rest[:2], at_rest[:2])
    chord_depth = 2.0 * (1 - math.cos(0.5 * ARC_STEP))
    assert 2.0 - chord_depth - 0.2 - 1e-4 <= sigma <= 2.0 - 0.2


@pytest.mark.parametrize("name,range_", [("cluttered", 4.0), ("office", 3.0), ("corridor", 2.0)])
def test_closed_loop_in_an_unknown_world(name, range_):
    """Reached without a collision, and not much faster than with the world known (the known
    run follows the scenario's own path, the sensed one paths replanned on what it saw: in the
    office those are a slightly quicker route, 19.4 s against 20.2 s)."""
    scenario = scenarios.get_scenario(name)
    known = simulate(scenario)
    sensed = simulate(scenario, sensor=SensorParams(range=range_))
    assert sensed.reached and not sensed.collision and sensed.min_clearance > 0.0
    assert sensed.travel_time >= 0.9 * known.travel_time
    assert sensed.sensing["explored_area"] > 0.0 and not sensed.sensing["no_path"]
    # The robot never left what it knew, and the last path ends at the goal.
    assert known_space.is_inside(sensed.known_map, sensed.positions).all()
    np.testing.assert_allclose(sensed.planned_path[-1], scenario.goal)


def test_an_enclosed_goal_ends_with_no_path():
    """The goal inside a closed box of walls (unknown to the robot): the run ends, says no path."""
    walls = [np.array([[a, b], [c, b], [c, d], [a, d]], float) for a, b, c, d in
             ((5.5, 5.5, 8.5, 5.7), (5.5, 8.3, 8.5, 8.5), (5.5, 5.7, 5.7, 8.3), (8.3, 5.7, 8.5, 8.3))]
    # With a sensor the path is a prior through a world the robot does not know: only its ends are checked.
    scenario = Scenario(World(walls, 0.2, ([0.0, 0.0], [10.0, 10.0])), [[1.0, 1.0], [7.0, 7.0]], "enclosed",
                        t_final=120.0, sensor=SensorParams(range=4.0))
    result = simulate(scenario)
    assert result.sensing["no_path"] and not result.reached and not result.collision
    assert result.sim_time < 120.0


@pytest.mark.parametrize("params,message", [
    (dict(range=0.0), "sensor range must be a number > 0"),
    (dict(fov=0.0), "sensor fov must be in (0, 360]"),
    (dict(fov=400.0), "sensor fov must be in (0, 360]"),
    (dict(beams=0), "sensor beams must be an integer >= 1"),
    (dict(period=-1.0), "sensor period must be a number > 0")])
def test_bad_sensor_parameters(params, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace("]", r"\]")):
        simulate(scenarios.cluttered(), sensor=SensorParams(**params), t_final=1.0)


def test_a_sensor_needs_a_2d_world():
    with pytest.raises(ValueError, match="needs a 2-D"):
        simulate(scenarios.forest3d(), sensor=SensorParams(), t_final=1.0)


def test_a_unicycle_with_a_180_degree_view_looks_around_first():
    """It turns in place at the start (its position fixed, the governor held at it), then
    reaches the goal safely; a chain cannot turn, and without memory it could not move."""
    from drake_gov.robots.kinds import UnicycleConfig

    scenario = scenarios.office()
    result = simulate(scenario, sensor=SensorParams(range=3.0, fov=180.0))
    assert result.reached and not result.collision
    turning = result.times < 0.9 * math.pi  # half a turn at 1 rad/s
    assert np.abs(result.positions[turning] - scenario.start).max() <= 1e-12
    assert np.abs(result.governor[turning] - scenario.start).max() <= 1e-12
    assert result.headings[turning][-1] - result.headings[0] > 2.5
    with pytest.raises(ValueError, match=r"needs a robot .*\(a unicycle\)"):
        simulate(scenarios.cluttered(), sensor=SensorParams(fov=180.0), t_final=1.0)
    with pytest.raises(ValueError, match="needs memory"):
        simulate(scenario, UnicycleConfig(), sensor=SensorParams(fov=180.0, memory=False), t_final=1.0)


def test_a_unicycle_held_for_lack_of_view_looks_around_again(monkeypatch):
    """With a 90-degree view the office's unicycle is held mid-run where it cannot see; it turns
    one full circle in place (position and governor fixed to the last bit, heading + 2 pi to
    rounding) and goes on to the goal; without that look it never arrives."""
    from drake_gov.robots.kinds import UnicycleConfig
    from drake_gov.sensing import look_around

    scenario, sensor = scenarios.office(), SensorParams(range=2.0, fov=90.0)
    result = simulate(scenario, UnicycleConfig(), sensor=sensor)
    assert result.reached and not result.collision and result.sensing["looks"] == 1
    still = np.linalg.norm(np.diff(result.positions, axis=0), axis=1) == 0.0
    turning = np.flatnonzero(still & (np.abs(np.diff(result.headings)) > 1e-9))
    looks = np.split(turning, np.flatnonzero(np.diff(turning) > 1) + 1)
    assert len(looks) == 2 and looks[0][0] == 0  # the first turn, then one look mid-run
    a, b = looks[1][0], looks[1][-1] + 1
    assert result.headings[b] - result.headings[a] == pytest.approx(2 * math.pi, abs=1e-12)
    assert np.array_equal(result.positions[a:b + 1], np.repeat(result.positions[a:a + 1], b + 1 - a, axis=0))
    assert np.array_equal(result.governor[a:b + 1], np.repeat(result.governor[a:a + 1], b + 1 - a, axis=0))
    assert result.times[a] >= look_around.STALL_TIME
    monkeypatch.setattr(look_around, "STALL_TIME", math.inf)
    assert not simulate(scenario, UnicycleConfig(), sensor=sensor, t_final=60.0).reached


def _is(thing, kind) -> bool:
    try:
        return isinstance(thing, kind)
    except ReferenceError:  # a weakref proxy whose object is gone (another test's, in this process)
        return False


def test_replans_leave_no_planner_behind():
    """Each replan's path pursuit is a plain object, freed with its plan: a LeafSystem made
    outside a diagram is never freed (pybind keeps it alive through its ports), which leaked
    a planning World per replan. After a run with several replans at most the last plan's
    pursuit is alive (held by the diagram, which drake 1.51 itself keeps)."""
    import gc

    from drake_gov.planners.path_pursuit import PathPursuit

    def alive():
        gc.collect()
        return sum(_is(o, PathPursuit) for o in gc.get_objects())

    before = alive()
    result = simulate(scenarios.cluttered(), sensor=SensorParams(range=4.0), t_final=12.0)
    replans = result.sensing["replans"]
    del result
    assert replans >= 5 and alive() - before <= 1, (replans, alive() - before)


def test_without_memory_the_chain_still_reaches_the_goal():
    result = simulate(scenarios.cluttered(), sensor=SensorParams(range=4.0, memory=False))
    assert result.reached and not result.collision


def test_sensors_are_an_axis_of_campaigns():
    """A campaign's sensors multiply its runs; each row says its range and field of view, and a
    run without a sensor keeps the id it always had."""
    from drake_gov.campaign import expand
    from drake_gov.campaign.run import run_campaign
    from drake_gov.campaign.spec import CampaignSpec, RobotEntry

    base = CampaignSpec(scenarios=["cluttered"], robots=[RobotEntry(orders=[2])])
    sensed = CampaignSpec(scenarios=["cluttered"], robots=[RobotEntry(orders=[2])],
                          sensors=[SensorParams(range=4.0), SensorParams(range=3.0, memory=False)])
    assert len(expand(sensed)) == 2 and "sensor" not in expand(base)[0]
    rows = run_campaign(sensed, serial=True)
    assert sorted(rows["sensor_range"]) == [3.0, 4.0] and rows["reached"].all()
    assert (rows["min_clearance"] > 0).all() and (rows["replans"] >= 0).all()
    with pytest.raises(ValueError, match=r"sensors\[0\]: sensor range must be a number > 0"):
        expand(CampaignSpec(scenarios=["cluttered"], robots=[RobotEntry()], sensors=[SensorParams(range=-1.0)]))


def test_sensor_entries_in_scenario_and_campaign_files(tmp_path):
    """sensor: in a scenario file makes the run sensed (a bad field is a one-line error naming
    its line); sensors: in a campaign file is read with the same schema."""
    from drake_gov import load_scenario
    from drake_gov.campaign import expand, load_campaign

    text = ("name: sensed_room\nrobot_radius: 0.2\nworkspace: {lower: [0, 0], upper: [10, 10]}\n"
            "obstacles:\n  - !Box {lower: [4, 3], upper: [6, 7]}\npath: [[1, 5], [3, 8], [7, 8], [9, 5]]\n"
            "sensor: {range: 3.0, fov: 360}\n")
    path = tmp_path / "room.yaml"
    path.write_text(text)
    scenario = load_scenario(path)
    assert scenario.sensor.range == 3.0
    result = simulate(scenario, t_final=3.0)
    assert result.sensing is not None and result.sensing["explored_area"] > 0.0
    path.write_text(text.replace("fov: 360", "fov: 400"))
    with pytest.raises(ValueError, match=r"sensor \(line 7\): sensor fov must be in"):
        load_scenario(path)
    campaign = tmp_path / "c.yaml"
    campaign.write_text("scenarios: [cluttered]\nrobots: [{orders: [2]}]\nsensors: [{range: 4.0}, {range: 2.0}]\n")
    assert sorted(run["sensor"]["range"] for run in expand(load_campaign(campaign))) == [2.0, 4.0]



@pytest.mark.parametrize("part", [0, pytest.param(1, marks=pytest.mark.slow), pytest.param(2, marks=pytest.mark.slow)])
def test_thirty_random_unknown_worlds(part):
    """30 random worlds, 10 per part (the first part always runs, the others with --slow):
    10-20 obstacles, robot radius 0.15-0.3 m, each seen by a 2-5 m sensor
    (12 more with the sampled-data governor: tests/test_sensing_sampled.py):
    even seeds a second-order chain seeing 360 degrees, odd ones a unicycle seeing 180. Every run
    reaches the goal without touching an obstacle. Not knowing the world costs time: the median
    sensed / known travel time is above 1. It is not a bound run by run: the known run follows
    the shortest path among all obstacles, which hugs them (the governor is slow there), and a
    sensed run's replanned paths can happen to pass wider (some are up to 15% quicker)."""
    from drake_gov.robots.kinds import UnicycleConfig
    from drake_gov.scenarios.random import random_world

    ratios = []
    for seed in range(10 * part, 10 * part + 10):
        rng = np.random.default_rng(1000 + seed)
        scenario = random_world(seed, obstacles=int(rng.integers(10, 21)), robot_radius=float(rng.uniform(0.15, 0.3)))
        robot = None if seed % 2 == 0 else UnicycleConfig()
        sensor = SensorParams(range=2.0 + seed % 4, fov=360.0 if seed % 2 == 0 else 180.0)
        known = simulate(scenario, robot, sensor=False)
        sensed = simulate(scenario, robot, sensor=sensor)
        assert sensed.reached and known.reached, (seed, sensed.sensing)
        assert not sensed.collision and sensed.min_clearance > 0.0, seed
        ratios.append(sensed.travel_time / known.travel_time)
    assert min(ratios) > 0.8 and np.median(ratios) > 1.05, np.round(ratios, 2)
