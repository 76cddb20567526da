"""The built-in teams (drake_gov.names.TEAMS): swaps on a circle and a sphere (chains, and
quadrotors), and a warehouse."""

from __future__ import annotations

import numpy as np

from drake_gov import config as schemas
from drake_gov._validation import InputError
from drake_gov.coordination.swaps import swap_team
from drake_gov.coordination.team import Agent, Team
from drake_gov.geometry.obstacles import box_vertices
from drake_gov.geometry.world import World
from drake_gov.names import TEAMS
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.robots.kinds import QuadrotorConfig

#: The warehouse: its size [m], its shelves' rows (x from, x to) and their y extents, and a
#: robot's radius [m].
AISLES_SIZE = (20.0, 12.0)
AISLES_SHELVES_X = ((4.0, 16.0),)
AISLES_SHELVES_Y = ((2.0, 3.0), (5.0, 6.0), (8.0, 9.0))
AISLES_ROBOT_RADIUS = 0.25
#: The docks' distance from the walls [m], the gap between two robots of one lane [m], and where
#: a lane runs across its row (the fraction of the row from its edge: 1 m apart in a 2 m row).
DOCK, LANE_GAP, LANE_AT = 1.0, 1.5, 0.25


def aisles(config: NavigationConfig | None = None) -> Team:
    """12 robots of mixed kinds cross a warehouse of three shelf rows: six eastbound, six
    westbound, along the four free rows by lanes (keep right: eastbound robots in a row's south
    lane, westbound ones in its north lane), two robots one behind the other in the first two
    rows, so that robots pass others head on in the next lane and follow one in their own."""

    width, height = AISLES_SIZE
    shelves = [box_vertices([x0, y0], [x1, y1]) for x0, x1 in AISLES_SHELVES_X for y0, y1 in AISLES_SHELVES_Y]
    world = World(shelves, AISLES_ROBOT_RADIUS, ([0.0, 0.0], [width, height]))
    edges = [0.0] + [y for row in AISLES_SHELVES_Y for y in row] + [height]
    rows = [(edges[i], edges[i + 1]) for i in range(0, len(edges), 2)]  # the free rows (south, north)
    robots = [schemas.IntegratorChainConfig(order=1), schemas.IntegratorChainConfig(order=2),
              schemas.IntegratorChainConfig(order=3), schemas.UnicycleConfig(prediction="ball"),
              schemas.IntegratorChainConfig(order=1), schemas.IntegratorChainConfig(order=2)]
    agents = []
    for k in range(6):
        south, north = rows[k % len(rows)]
        # The first robot of a lane starts ahead and stops at the far dock; the second follows it.
        start, stop = (DOCK + LANE_GAP, DOCK) if k < len(rows) else (DOCK, DOCK + LANE_GAP)
        east, west = south + LANE_AT * (north - south), north - LANE_AT * (north - south)
        agents.append(Agent(f"e{k}", np.array([[start, east], [width - stop, east]]), robots[k]))
        agents.append(Agent(f"w{k}", np.array([[width - start, west], [stop, west]]), robots[(k + 3) % 6]))
    config = NavigationConfig(governor_period=0.05, t_final=120.0) if config is None else config
    return Team(world, agents, "aisles", config)


def builtin_team(name: str, config: NavigationConfig | None = None) -> Team:
    """The built-in team ``name`` (drake_gov.names.TEAMS), run with ``config`` (None: its own)."""

    if name not in TEAMS:
        raise InputError(f"team must be one of {', '.join(TEAMS)}, got {name!r}")
    if name == "aisles":
        return aisles(config)
    if name == "swarm3d":
        return swap_team(16, dim=3, robot=QuadrotorConfig(), config=config, name=name)
    return swap_team(8, dim=3 if name == "swap3d" else 2, config=config, name=name)
