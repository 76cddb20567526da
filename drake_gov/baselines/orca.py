"""ORCA beside the governor on CrowdNav's crossings (issue 35): the robot driven by ORCA alone,
and ORCA proposing the governor's reference with the governor certifying it.

**ORCA alone** (``orca_run``) is CrowdNav's ORCA policy for the robot: at each 0.25 s step a
fresh RVO2 simulator holds the robot (radius + 0.01 m, at most its speed, preferred velocity
towards the goal at full speed, or the remaining vector within 1 m) and every human at its
position and velocity with preferred velocity 0 (their goals unknown); one step, and the robot
moves at the velocity ORCA gave it. The humans do not see the robot (their paths are the
scenario's). With a first-order robot, "ORCA's velocity as the reference of its controller"
is this robot exactly (x' = v). Contacts are found exactly: over each step both move linearly,
so the least distance between the centres has a closed form (as CrowdNav computes it).

**ORCA + governor** (``OrcaPlanner``): a reference planner whose reference at the governor
position y and time t is ORCA's velocity for an agent at y among the humans there and then
(their true positions and path velocities), divided by the governor gain so that the governor
moves y no faster than ORCA's velocity (its step is period x gain x min(sigma, |reference|)).
The governor certifies each update as always (sliced_safety): ORCA proposes, the certificate
decides.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov.planners.hooks import PlannerDefaults
from drake_gov.scenarios import crowdnav

#: The methods of a CrowdNav comparison.
METHODS = ("governor", "orca", "orca_governor")


def orca_velocity(position, velocity, goal, others, other_velocities, radius: float, speed: float,
                  time_step: float = crowdnav.TIME_STEP) -> np.ndarray:
    """CrowdNav's ORCA policy: the velocity (2,) [m/s] for an agent at ``position`` moving at
    ``velocity`` towards ``goal`` among ``others`` (h, 2) moving at ``other_velocities`` (h, 2),
    all humans of CrowdNav's radius."""
    import pyrvo  # the crowd extra: loaded where used

    params = crowdnav.ORCA_PARAMS
    sim = pyrvo.RVOSimulator(time_step, *params, radius + crowdnav.ORCA_RADIUS_PAD, speed)
    robot = sim.add_agent(_pair(position), *params, radius + crowdnav.ORCA_RADIUS_PAD, speed, _pair(velocity))
    for at, moving in zip(others, other_velocities, strict=True):
        agent = sim.add_agent(_pair(at), *params, crowdnav.HUMAN_RADIUS + crowdnav.ORCA_RADIUS_PAD,
                              crowdnav.HUMAN_SPEED, _pair(moving))
        sim.set_agent_pref_velocity(agent, (0.0, 0.0))
    preferred = crowdnav.preferred_velocity(np.asarray(goal, float) - np.asarray(position, float), speed)
    sim.set_agent_pref_velocity(robot, _pair(preferred))
    sim.do_step()
    found = sim.get_agent_velocity(robot)
    return np.array([found.x, found.y])


def _pair(vector) -> tuple:
    return float(vector[0]), float(vector[1])


def humans_at(scenario, t: float) -> tuple[np.ndarray, np.ndarray]:
    """The humans' true centres (h, 2) at time t and their velocities (h, 2): the slope of the
    path segment t lies on (a path is piecewise linear between its steps)."""
    centres = np.array([o.path.position(t) for o in scenario.moving])
    ahead = np.array([o.path.position(t + 1e-6) for o in scenario.moving])
    return centres, (ahead - centres) / 1e-6


def orca_run(scenario, time_step: float = crowdnav.TIME_STEP) -> dict:
    """The robot driven by ORCA alone (the module docstring) through a CrowdNav scenario:
    {"reached", "collision", "travel_time" (s or NaN), "discomfort" (fraction of steps with a
    human within DISCOMFORT_DISTANCE), "min_gap" (m, the least distance between the disks)}."""
    goal, radius, speed = scenario.goal, crowdnav.ROBOT_RADIUS, crowdnav.ROBOT_SPEED
    x, v = np.asarray(scenario.start, float).copy(), np.zeros(2)
    steps = int(round(crowdnav.TIME_LIMIT / time_step))
    touch = radius + crowdnav.HUMAN_RADIUS
    uncomfortable, least = 0, math.inf
    for k in range(steps):
        t = k * time_step
        others, moving = humans_at(scenario, t)
        v = orca_velocity(x, v, goal, others, moving, radius, speed, time_step)
        after = np.array([o.path.position(t + time_step) for o in scenario.moving])
        gap = float(np.min(_least_distances(x - others, (v * time_step) - (after - others)))) - touch
        least = min(least, gap)
        x = x + v * time_step
        if gap < 0.0:
            return {"reached": False, "collision": True, "travel_time": math.nan,
                    "discomfort": uncomfortable / (k + 1), "min_gap": least}
        uncomfortable += gap < crowdnav.DISCOMFORT_DISTANCE
        if float(np.linalg.norm(x - goal)) < radius:  # CrowdNav's arrival: within the robot's radius
            return {"reached": True, "collision": False, "travel_time": t + time_step,
                    "discomfort": uncomfortable / (k + 1), "min_gap": least}
    return {"reached": False, "collision": False, "travel_time": math.nan, "discomfort": uncomfortable / steps,
            "min_gap": least}


def _least_distances(start: np.ndarray, change: np.ndarray) -> np.ndarray:
    """min over s in [0, 1] of |start + s change| per row ((h, 2) each): the closed form of the
    least distance between two points moving linearly over one step."""
    square = np.einsum("ij,ij->i", change, change)
    s = np.where(square > 0.0, np.clip(-np.einsum("ij,ij->i", start, change) / np.where(square > 0, square, 1.0),
                                       0.0, 1.0), 0.0)
    return np.linalg.norm(start + s[:, None] * change, axis=1)


class OrcaPlanner(LeafSystem, PlannerDefaults):
    """A reference planner: ORCA's velocity at the governor position (the module docstring).

    Ports: ``governor_position`` (2,) in, ``reference`` (2,) out [m/s per governor gain].

    Args:
        scenario: a CrowdNav Scenario (its humans' true paths, its goal).
        governor_gain: k_g [1/s] of the governor the reference drives.
    """

    def __init__(self, scenario, governor_gain: float):
        LeafSystem.__init__(self)
        self._scenario, self._gain = scenario, float(governor_gain)
        self.governor_position_input = self.DeclareVectorInputPort("governor_position", 2)
        self.DeclareVectorOutputPort("reference", 2, self._reference)

    def _reference(self, context, output: BasicVector) -> None:
        y = self.governor_position_input.Eval(context)
        others, moving = humans_at(self._scenario, context.get_time())
        velocity = orca_velocity(y, np.zeros(2), self._scenario.goal, others, moving, crowdnav.ROBOT_RADIUS,
                                 crowdnav.ROBOT_SPEED)
        output.SetFromVector(velocity / self._gain)
