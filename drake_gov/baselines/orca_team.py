"""ORCA beside the coordinated governors on a team (issue 37): ORCA driving the robots' references.

What a multi-robot user picks instead: RVO2's ORCA (pyrvo, the ``crowd`` extra) with one agent per
robot, every agent seeing every other (reciprocal), each preferring its full speed straight to
its goal (within 1 m: the remaining vector, as CrowdNav's ORCA policy). ORCA is collision-free
for single integrators that move at the velocity it gives; here each ORCA agent's position after
each step (one governor period) is the reference its robot's PhD controller tracks, held over the
period (``orca_team_run``). A first-order robot then lags its agent; a second-order one lags and
overshoots: ORCA's velocity is a wish, not a guarantee. Contacts are counted from the robots'
exact positions, SAMPLES_PER_PERIOD per period (the closed loop in closed form between steps),
as the team's own runs count them.
"""

from __future__ import annotations

import math

import numpy as np

from drake_gov._validation import InputError
from drake_gov.coordination.result import CONTACT_TOLERANCE
from drake_gov.navigation.exact_samples import SAMPLES_PER_PERIOD
from drake_gov.robots.registry import make_robot
from drake_gov.scenarios.crowdnav import (  # CrowdNav's ORCA settings, as the crowd comparison's
    ORCA_MAX_NEIGHBORS,
    ORCA_NEIGHBOR_DIST,
    ORCA_RADIUS_PAD,
    ORCA_TIME_HORIZON,
    ORCA_TIME_HORIZON_OBST,
    preferred_velocity,
)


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
    params = (ORCA_NEIGHBOR_DIST, ORCA_MAX_NEIGHBORS, ORCA_TIME_HORIZON, ORCA_TIME_HORIZON_OBST)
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
