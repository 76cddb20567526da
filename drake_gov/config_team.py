"""Scenario files with many robots: the ``agents`` entry and how it becomes a coordination.Team.

    name: two_rooms
    robot_radius: 0.2
    workspace: {lower: [0, 0], upper: [10, 6]}
    obstacles: [!Box {lower: [4.5, 0], upper: [5.5, 2.5]}]
    agents:
      - {name: a, start: [1, 1], goal: [9, 5]}                       # path planned around the world
      - {name: b, path: [[9, 1], [1, 5]], robot: !Unicycle {prediction: ball}, robot_radius: 0.3}
    governor: {period: 0.05}                                         # a team needs one
    robot: {order: 2}                                                # every agent's unless its own

Each agent gives a ``path`` or a ``start`` and a ``goal`` (planned as a single robot's are);
its robot is the file's ``robot`` unless it names its own, its radius the file's
``robot_radius`` unless it gives one. A file with agents has no top-level
path, start or goal, no sensor and no moving obstacles (not yet for teams).

(No ``from __future__ import annotations`` here: pydrake's yaml_load_typed reads the fields'
types as objects, not strings.)
"""

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from drake_gov._validation import InputError
from drake_gov.robots import registry

# Free of Drake at import: the drake_gov modules that load it are imported inside functions (tests/test_imports.py).


@dataclass
class AgentEntry:
    """One robot of a team in a scenario file."""

    name: str = ""
    path: list[list[float]] = field(default_factory=list)
    start: Optional[list[float]] = None
    goal: Optional[list[float]] = None
    robot: Optional[registry.schema_union()] = None
    robot_radius: Optional[float] = None


def team_from_config(cfg, world, navigation, fail):
    """The coordination.Team of a ScenarioConfig with agents (``fail(entry, reason)`` raises the
    file's one-line error)."""
    from drake_gov.coordination.team import Agent, Team
    from drake_gov.geometry.world import World
    from drake_gov.planners.paths import plan_path

    if cfg.path or cfg.start is not None or cfg.goal is not None:
        fail("agents", "a team's paths are its agents' (no top-level path, start or goal)")
    if cfg.sensor is not None or cfg.moving_obstacles:
        fail("agents", "a team runs in a known, static world for now (no sensor, no moving obstacles)")
    if navigation.governor_period is None:
        fail("governor", "a team needs the sampled-data governor: governor: {period: 0.05}")
    agents = []
    for i, entry in enumerate(cfg.agents):
        label = f"agents[{i}]"
        if entry.path and (entry.start is not None or entry.goal is not None):
            fail(label, "give either path or start and goal, not both")
        if entry.path:
            path = np.asarray(entry.path, dtype=float)
        elif entry.start is not None and entry.goal is not None:
            try:  # around the obstacles inflated by this robot's own radius
                own = world if entry.robot_radius is None else \
                    World(world.obstacles, entry.robot_radius, world.workspace, dim=world.dim)
                path = plan_path(own, entry.start, entry.goal)
            except InputError as error:
                fail(label, str(error))
        else:
            fail(label, "expected a path, or a start and a goal")
        robot = cfg.robot if entry.robot is None else entry.robot
        try:
            registry.make_robot(robot, world.dim)
        except InputError as error:
            fail(f"{label}.robot", str(error))
        agents.append(Agent(entry.name or f"agent{i}", path, robot, entry.robot_radius))
    try:
        return Team(world, agents, cfg.name, navigation)
    except InputError as error:
        fail("agents", str(error))
