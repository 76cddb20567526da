"""ORCA beside the coordinated governors on a team (issue 37): ORCA driving the robots' references
(``orca_team_run``), and ORCA proposing them with the coordinated governors certifying every step
(``OrcaTeamPlanner``).

What a multi-robot user picks instead: RVO2's ORCA (pyrvo, the ``crowd`` extra) with one agent per
robot, every agent seeing every other (reciprocal), each preferring its full speed straight to
its goal (within 1 m: the remaining vector, as CrowdNav's ORCA policy). ORCA is collision-free
for single integrators that move at the velocity it gives; here each ORCA agent's position after
each step (one governor period) is the reference its robot's PhD controller tracks, held over the
period (``orca_team_run``). A first-order robot then lags its agent; a second-order one lags and
overshoots: ORCA's velocity is a wish, not a guarantee. Contacts are counted from the robots'
exact positions, SAMPLES_PER_PERIOD per period (the closed loop in closed form between steps),
as the team's own runs count them.

**ORCA + coordinated governors** (``OrcaTeamPlanner``, a Team's ``planner="orca"``): one reference
planner for the whole team. At each governor position y_i it gives ORCA's velocity for an agent
there (every robot's governor an agent, moving at its last step over the period, preferring full
speed towards its goal or the remaining vector within 1 m), divided by the governor gain, so that a
governor moves no faster than ORCA's velocity. The coordinator certifies each proposal as always
(coordination.governors: the pairwise and static levels): ORCA proposes, the certificate decides,
so safety is the coordinator's whatever ORCA does.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_gov._validation import InputError
from drake_gov.coordination.result import CONTACT_TOLERANCE
from drake_gov.navigation.exact_samples import SAMPLES_PER_PERIOD
from drake_gov.planners.hooks import PlannerDefaults
from drake_gov.robots.registry import make_robot
from drake_gov.scenarios.crowdnav import (  # CrowdNav's ORCA settings, as the crowd comparison's
    ORCA_PARAMS,
    ORCA_RADIUS_PAD,
    ORCA_SLOW_DOWN,
    preferred_velocity,
)

#: ORCA's preferred speed [m/s] when it proposes a team's references (OrcaTeamPlanner): above what
#: the governors reach on the swaps, so that ORCA's speed limit is not what sets the makespan.
TEAM_SPEED = 2.0


def orca_team_run(team, speed: float = 1.0) -> dict:
    """Runs ``team`` (2-D, robots stepped exactly) with ORCA driving every robot's reference.

    Args:
        team: a coordination.Team.
        speed: ORCA's maximum agent speed [m/s].

    Returns:
        {"reached": every robot within the goal tolerance, "collision": any two robots closer than
        their two radii, "touching_pairs": how many pairs ever touched, "min_gap" [m] (the robots'),
        "agents_min_gap" [m] (ORCA's own agents', at the steps),
        "makespan" [s] or NaN, "sim_time" [s]}.
    """
    import pyrvo  # the crowd extra: loaded where used

    if team.dim != 2:
        raise InputError("ORCA (RVO2) runs in 2-D")
    period, radii = team.config.governor_period, [agent.robot_radius for agent in team.agents]
    loops, states = [], []
    for agent in team.agents:
        robot = make_robot(robot=team.config.robot if agent.robot is None else agent.robot, dim=2)
        loop = robot.exact_loop(period)
        if loop is None:
            raise InputError(f"agent {agent.name}: ORCA's side of the comparison needs robots stepped exactly")
        loops.append(loop)
        states.append(np.asarray(robot.rest_state(agent.path[0]), float))
    params = ORCA_PARAMS
    sim = pyrvo.RVOSimulator(period, *params, max(radii) + ORCA_RADIUS_PAD, speed)
    goals = np.array([agent.path[-1] for agent in team.agents])
    ids = [sim.add_agent((float(a.path[0][0]), float(a.path[0][1])), *params, a.robot_radius + ORCA_RADIUS_PAD, speed)
           for a in team.agents]
    offsets = np.arange(1, SAMPLES_PER_PERIOD + 1) * (period / SAMPLES_PER_PERIOD)
    count, least, touching, agents_least = len(ids), math.inf, set(), math.inf
    sums = np.add.outer(radii, radii)  # rho_i + rho_j
    arrival = np.full(count, np.nan)
    steps = int(math.ceil(team.config.t_final / period))
    for k in range(steps):
        for i, agent in enumerate(ids):
            at = sim.get_agent_position(agent)
            preferred = preferred_velocity(goals[i] - np.array([at.x, at.y]), speed)
            sim.set_agent_pref_velocity(agent, (float(preferred[0]), float(preferred[1])))
        sim.do_step()
        references = [np.array([sim.get_agent_position(a).x, sim.get_agent_position(a).y]) for a in ids]
        where = np.array(references)
        spread = np.linalg.norm(where[:, None] - where[None], axis=2)
        agents_least = min(agents_least, float(np.min(spread - sums + np.diag(np.full(count, np.inf)))))
        inside = np.stack([loop.states_between(state[None], y[None], offsets)[0, :, :2]
                           for loop, state, y in zip(loops, states, references, strict=True)], axis=1)  # (m, N, 2)
        states = [loop.state_at(state, y, period) for loop, state, y in zip(loops, states, references, strict=True)]
        for i in range(count):
            for j in range(i):
                gap = float(np.min(np.linalg.norm(inside[:, i] - inside[:, j], axis=1))) - sums[i, j]
                least = min(least, gap)
                if gap < -CONTACT_TOLERANCE:  # touching is not a contact (coordination.result)
                    touching.add((j, i))
        near = np.linalg.norm(inside[-1] - goals, axis=1) <= team.config.goal_tolerance
        arrival = np.where(np.isnan(arrival) & near, (k + 1) * period, arrival)
        if np.isfinite(arrival).all():
            break
    reached = bool(np.isfinite(arrival).all())
    return {"reached": reached, "collision": bool(touching), "touching_pairs": len(touching), "min_gap": least,
            "agents_min_gap": agents_least,
            "makespan": float(np.max(arrival)) if reached else math.nan, "sim_time": (k + 1) * period}


class OrcaTeamPlanner(LeafSystem, PlannerDefaults):
    """The team's reference planner: ORCA's velocities at the governor positions (the module docstring).

    Input ports: ``governor_position_{i}`` (2,) for each agent i.
    Output ports: ``reference_{i}`` (2,) [m/s per governor gain]; ``velocities`` (N, 2) [m/s]
    (abstract: ORCA's, computed once per update for every agent).

    Args:
        goals: (N, 2) the agents' goals [m].
        radii: (N,) their radii [m].
        governor_gain: k_g [1/s] of the coordinator.
        period: the governor period [s] (ORCA's step, and the interval its velocities are measured over).
        initial_positions: (N, 2) the governors' starts [m].
        speed: ORCA's maximum agent speed [m/s] (its preferred speed; within ORCA_SLOW_DOWN of the
            goal it slows in proportion to the distance).
    """

    def __init__(self, goals, radii, governor_gain: float, period: float, initial_positions,
                 speed: float = TEAM_SPEED):
        LeafSystem.__init__(self)
        self.goals, self.radii = np.asarray(goals, float), np.asarray(radii, float)
        count = len(self.goals)
        self._gain, self._period, self._speed = float(governor_gain), float(period), float(speed)
        self.governor_position_inputs = [self.DeclareVectorInputPort(f"governor_position_{i}", 2)
                                         for i in range(count)]
        # The governors' positions at the last two updates (after each coordinator update): their
        # difference over the period is each agent's velocity as ORCA reads it.
        start = np.asarray(initial_positions, float).reshape(-1)
        self._positions = self.DeclareDiscreteState(BasicVector(np.r_[start, start]))
        self.DeclarePeriodicDiscreteUpdateEvent(self._period, 0.0, self._remember)
        tickets = {port.ticket() for port in self.governor_position_inputs} | {
            self.discrete_state_ticket(self._positions)}
        self.velocities_output = self.DeclareAbstractOutputPort(
            "velocities", lambda: Value[object](np.zeros((count, 2))), self._velocities, prerequisites_of_calc=tickets)
        self.reference_outputs = [self.DeclareVectorOutputPort(
            f"reference_{i}", 2, lambda context, output, i=i: self._reference(context, output, i),
            prerequisites_of_calc={self.velocities_output.cache_entry().ticket()}) for i in range(count)]

    def _current(self, context) -> np.ndarray:
        return np.array([port.Eval(context) for port in self.governor_position_inputs])

    def _remember(self, context, discrete) -> None:
        count = len(self.goals)
        last = context.get_discrete_state(self._positions).value()[:2 * count]
        discrete.get_mutable_vector(self._positions).SetFromVector(np.r_[self._current(context).reshape(-1), last])

    def _velocities(self, context, output) -> None:
        output.set_value(orca_step(self._current(context), self._measured(context), self.goals, self.radii,
                                   self._period, self._speed))

    def _measured(self, context) -> np.ndarray:
        """(N, 2) each governor's last step over the period [m/s]."""
        count = len(self.goals)
        stored = context.get_discrete_state(self._positions).value()
        return (stored[:2 * count] - stored[2 * count:]).reshape(count, 2) / self._period

    def _reference(self, context, output, i: int) -> None:
        output.SetFromVector(self.velocities_output.Eval(context)[i] / self._gain)


def orca_step(positions, velocities, goals, radii, period: float, speed: float) -> np.ndarray:
    """(N, 2) ORCA's new velocities [m/s] for agents at ``positions`` (N, 2) moving at ``velocities``
    (N, 2), each preferring ``speed`` towards its goal (in proportion within ORCA_SLOW_DOWN), every
    agent seeing every other (RVO2, CrowdNav's settings; one step of ``period`` [s])."""
    import pyrvo  # the crowd extra: loaded where used

    params = ORCA_PARAMS
    sim = pyrvo.RVOSimulator(period, *params, float(max(radii)) + ORCA_RADIUS_PAD, speed)
    ids = []
    for at, moving, goal, radius in zip(positions, velocities, goals, radii, strict=True):
        agent = sim.add_agent((float(at[0]), float(at[1])), *params, float(radius) + ORCA_RADIUS_PAD, speed,
                              (float(moving[0]), float(moving[1])))
        towards = np.asarray(goal, float) - np.asarray(at, float)
        # Full speed, or within ORCA_SLOW_DOWN in proportion to the distance (continuous at it):
        # CrowdNav's remaining vector would close the last metre at 1/s whatever the speed.
        distance = float(np.linalg.norm(towards))
        preferred = towards * (speed / max(distance, ORCA_SLOW_DOWN))
        sim.set_agent_pref_velocity(agent, (float(preferred[0]), float(preferred[1])))
        ids.append(agent)
    sim.do_step()
    return np.array([[sim.get_agent_velocity(a).x, sim.get_agent_velocity(a).y] for a in ids])
