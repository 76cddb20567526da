"""Scenarios with moving obstacles (sliced_safety), built in Python (their file schema is to come)."""

from __future__ import annotations

import math

import numpy as np

from drake_gov.geometry import World
from drake_gov.geometry.moving import KnownPath, MovingObstacle
from drake_gov.navigation.run_config import NavigationConfig
from drake_gov.navigation.scenario import Scenario
from drake_gov.scenarios.random import random_world

#: Sides of a person's circumscribed polygon (a disk's inscribed polygon would be on the unsafe side).
PERSON_SIDES = 8


def person(radius: float) -> np.ndarray:
    """(PERSON_SIDES, 2) a polygon holding the disk of ``radius`` about 0 (its corners at
    radius / cos(pi / sides))."""
    angles = 2.0 * math.pi * (np.arange(PERSON_SIDES) + 0.5) / PERSON_SIDES
    return (radius / math.cos(math.pi / PERSON_SIDES)) * np.column_stack([np.cos(angles), np.sin(angles)])


def crossing(speeds=(1.0, 1.25, 1.5), known: bool = True, period: float = 0.1, wait: float = 4.0) -> Scenario:
    """A 16 x 4 m hallway crossed by people at x = 4, 8, 12 at ``speeds`` [m/s]: each walks from
    1 m below the hallway to 1 m above it, waits ``wait`` s there and starts again from below
    (a loop; its jump happens outside the hallway; with ``known`` False they walk back instead,
    as a speed bound cannot hold across a jump), their phases spread. The robot (radius
    0.3 m) goes from (1, 2) to (15, 2). ``known``: the robot knows their paths (else only their
    speed bounds); ``period``: the sampled-data governor's."""
    world = World([], 0.3, workspace=(np.zeros(2), np.array([16.0, 4.0])))
    people = []
    for k, (x, speed) in enumerate(zip((4.0, 8.0, 12.0), speeds, strict=False)):
        walk = 6.0 / speed
        if known:  # up, wait, and a jump back below (outside the hallway)
            times, points = np.array([0.0, walk, walk + wait]), np.array([[x, -1.0], [x, 5.0], [x, 5.0]])
        else:  # a speed bound cannot hold across a jump: up, wait, back down, wait
            times = np.array([0.0, walk, walk + wait, 2.0 * walk + wait, 2.0 * (walk + wait)])
            points = np.array([[x, -1.0], [x, 5.0], [x, 5.0], [x, -1.0], [x, -1.0]])
        times = times - (k / 3.0) * times[-1]  # phases spread over the loop
        people.append(MovingObstacle(KnownPath(person(0.3), times, points, loop=True), known=known,
                                     name=f"person {k + 1}"))
    return Scenario(world, np.array([[1.0, 2.0], [15.0, 2.0]]), "crossing", moving=people,
                    config=NavigationConfig(governor_period=period, t_final=120.0))


def random_moving_world(seed: int, obstacles: int = 8, movers: int = 3, speed=(0.5, 1.5), known: bool = True,
                        period: float = 0.1, dim: int = 2) -> Scenario:
    """A random world (scenarios.random.random_world) with ``movers`` people (in 3-D: flying 0.5 m
    cubes, drones) crossing its planned path and back, pausing 2-6 s at each end (looping, phases
    random), at speeds drawn in ``speed`` [m/s]; reproducible from ``seed``. ``known``: the robot
    knows their paths (else only their speed bounds)."""

    base = random_world(seed, dim, obstacles=obstacles)
    rng = np.random.default_rng([seed, 104729])
    cube = 0.25 * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])  # a drone's box
    shape = person(0.25) if dim == 2 else cube
    people = []
    for k in range(movers):
        where = base.path[0] + rng.uniform(0.3, 0.7) * (base.path[-1] - base.path[0])
        across = rng.normal(size=dim)
        across *= float(rng.uniform(1.5, 3.0)) / np.linalg.norm(across)
        walk, pause = 2.0 * float(np.linalg.norm(across)) / float(rng.uniform(*speed)), float(rng.uniform(2.0, 6.0))
        times = np.cumsum([0.0, walk, pause, walk, pause]) - rng.uniform(0.0, 2.0 * (walk + pause))
        points = [where - across, where + across, where + across, where - across, where - across]
        people.append(MovingObstacle(KnownPath(shape, times, points, loop=True), known=known,
                                     name=f"{'person' if dim == 2 else 'drone'} {k + 1}"))
    return base.replace(name=f"random_moving{'_3d' if dim == 3 else ''}-{seed}", moving=people,
                        config=NavigationConfig(governor_period=period, t_final=90.0))
