"""Antipodal swaps: N robots on a circle (or a sphere) each crossing to the opposite point.

The field's standard multi-robot test (ORCA's and the multi-robot CBF papers' circle swap).
Straight paths all meet at the centre, where robots that only wait for each other stay put
for ever (a deadlock the run reports). ``roundabout=True`` (the default) routes every robot
through a ring about the centre in the same turning sense, as traffic does: robots then follow
one another instead of meeting head on. In 3-D the ring is about the z axis at each robot's
own height (a robot's path is its 2-D roundabout path scaled to its height's circle).
"""

from __future__ import annotations

import math

import numpy as np

from drake_gov._validation import InputError, check_positive_float, check_positive_int
from drake_gov.coordination.team import Agent, Team
from drake_gov.geometry.world import World
from drake_gov.navigation.run_config import NavigationConfig

#: The circle's radius [m] of a swap of up to 12 robots of 0.2 m (the field's usual 4 m).
DEFAULT_RADIUS = 4.0
#: Room [m] between the circle and the workspace's walls (more than a robot's diameter).
WALL_ROOM = 1.0
#: The ring's radius as a fraction of the circle's, and the least room per robot along it
#: [robot radii]: a ring of 8 robots on a 4 m circle has radius 2 m.
RING_FRACTION = 0.5
RING_ROOM = 5.0
#: The angle [rad] between a robot's start direction and where it joins the ring (and leaves it).
RING_ENTRY = 0.5
#: Segments of a robot's half-turn along the ring (a path is a polyline).
RING_SEGMENTS = 16


def _sphere_points(count: int) -> np.ndarray:
    """(count, 3) near-uniform unit vectors (the Fibonacci sphere), none at the poles."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    angle = math.pi * (3.0 - math.sqrt(5.0)) * k
    r = np.sqrt(1.0 - z * z)
    return np.column_stack([r * np.cos(angle), r * np.sin(angle), z])


def swap_team(count: int, radius: float | None = None, *, dim: int = 2, robot_radius: float = 0.2, robot=None,
              perturbation: float = 0.0, seed: int = 0, roundabout: bool = True,
              config: NavigationConfig | None = None, name: str | None = None) -> Team:
    """A Team of ``count`` robots swapping to the antipodes of their starts.

    Args:
        count: N >= 1.
        radius: the circle's (or sphere's) radius [m]; None: 4 m, or twice the ring's radius where
            more robots need a larger ring (RING_ROOM robot radii each along it).
        dim: 2 (a circle) or 3 (a sphere).
        robot_radius: rho [m] (every robot's).
        robot: the robot configuration (drake_gov.config), None for the default chain.
        perturbation: each start moved by up to this much [m] in each coordinate (uniform,
            from ``seed``); the goal is the perturbed start's antipode.
        seed: the perturbation's seed.
        roundabout: route every robot through the ring (the module docstring), else straight.
        config: the shared NavigationConfig (None: a 20 Hz sampled-data governor, 120 s).
        name: the team's name (None: "swap{N}").
    """

    count = check_positive_int(count, "count")
    robot_radius = check_positive_float(robot_radius, "robot_radius")
    radius = max(DEFAULT_RADIUS, count * RING_ROOM * robot_radius / math.pi) if radius is None else \
        check_positive_float(radius, "radius")
    if dim not in (2, 3):
        raise InputError(f"dim must be 2 or 3, got {dim!r}")
    if not (isinstance(perturbation, (int, float)) and 0.0 <= perturbation < radius / 4):
        raise InputError(f"perturbation must be a number in [0, radius/4), got {perturbation!r}")
    directions = _sphere_points(count) if dim == 3 else np.column_stack(
        [np.cos(2 * np.pi * np.arange(count) / count), np.sin(2 * np.pi * np.arange(count) / count)])
    starts = radius * directions + np.random.default_rng(seed).uniform(-perturbation, perturbation, (count, dim))
    half = radius + perturbation + WALL_ROOM
    world = World([], robot_radius, (-half * np.ones(dim), half * np.ones(dim)))
    ring = max(RING_FRACTION * radius, count * RING_ROOM * robot_radius / (2 * math.pi))
    agents = []
    for i, start in enumerate(starts):
        goal = -start
        if roundabout:
            planar = float(np.linalg.norm(start[:2]))
            height = start[2] if dim == 3 else None
            scale = min(ring, 0.9 * planar) / planar if planar > 0 else 0.0
            angle = math.atan2(start[1], start[0])
            turn = angle + np.linspace(RING_ENTRY, math.pi - RING_ENTRY, RING_SEGMENTS + 1)
            arc = planar * scale * np.column_stack([np.cos(turn), np.sin(turn)])
            if dim == 3:  # the height goes linearly from the start's to the goal's along the ring
                arc = np.column_stack([arc, np.linspace(height, -height, len(turn))])
            path = np.vstack([start, arc, goal])
        else:
            path = np.vstack([start, goal])
        agents.append(Agent(f"r{i}", path, robot))
    config = NavigationConfig(governor_period=0.05, t_final=120.0) if config is None else config
    return Team(world, agents, f"swap{count}" if name is None else name, config)
