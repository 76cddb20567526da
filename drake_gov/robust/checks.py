"""What a robust run is checked for before it is built: a run the margin is proved for, and a
start that can be certified with it (navigation.diagram calls these)."""

from __future__ import annotations

import dataclasses

from drake_gov._validation import InputError


def robust_margin(scenario, robot, config) -> tuple[float, float, bool]:
    """(the margin a robust run's certificates keep [m], its disturbance's part wbar gamma [m]: how
    far the disturbance may hold the robot from a held governor, whether the plant is disturbed),
    after checking that the run is one the margin is proved for (robust.margins)."""
    bounds = config.robust
    if bounds is None or not bounds.active:
        return 0.0, 0.0, False
    if config.governor_period is None:
        raise InputError("robust bounds need the sampled-data governor (its commit-or-hold rule is what the "
                         "margin is proved for): set governor: {period: ...} (governor_period=, --governor-period)")
    if bounds.sensing > 0.0:
        if config.sensor is None:
            raise InputError("robust range_noise and pose_error are a sensor's: they need a sensor (sensor: ...)")
        if bounds.pose_error >= scenario.world.robot_radius:
            raise InputError(f"robust pose_error {bounds.pose_error:g} m must be less than the robot radius "
                             f"{scenario.world.robot_radius:g} m (the footprint it shrinks is what is known at first)")
    tau_1, tau_2 = bounds.latency
    if bounds.delay > config.governor_period + 1e-12:
        raise InputError(f"robust latency {tau_1:g} + {tau_2:g} s is more than the governor period "
                         f"{config.governor_period:g} s: the prediction across the delay assumes one held reference")
    if bounds.delay > 0.0:
        if robot.held_state(robot.rest_state(scenario.start), scenario.start, bounds.delay) is None:
            raise InputError("robust latency: the robot has no closed-form held motion to predict across the delay "
                             "(integrator chains do)")
    margin = robot.robust_margin(bounds)
    if margin is None:
        raise InputError(f"robust bounds: no margin is proved for the robot {robot.describe().get('robot', robot)!r} "
                         "(robust.margins covers integrator chains' disturbance and state error; a unicycle's ball "
                         "prediction covers a state error, and under forward control a slip)")
    reach = float(robot.robust_margin(dataclasses.replace(bounds, state_error=0.0))) if bounds.disturbance else 0.0
    disturbed = (bounds.disturbance > 0.0 or bounds.slip > 0.0) and bounds.simulate != "none" and bounds.scale > 0.0
    return float(margin), reach, disturbed


def check_robust_start(safety, robot, start, bounds) -> None:
    """Refuses a robust run whose start cannot be certified: the robot at rest there is not
    ``margin`` clear of every obstacle (it would hold at the start for ever)."""
    clearance = safety.clearance(robot.rest_state(start), start)
    if clearance is not None and clearance < 0.0:
        raise InputError(
            f"robust margin {safety.margin:.3g} m (disturbance {bounds.disturbance:g}, state_error "
            f"{bounds.state_error:g}) is more than the start's clearance {clearance + safety.margin:.3g} m: "
            "no reference can be certified there; lower the bounds or move the start")


#: Extra clearance [m] a replanned path keeps beyond the robust room (rounding of the planner's
#: own clearance check).
ROOM_SLACK = 1e-3


def path_with_room(scenario, room: float) -> tuple:
    """(the path a robust run on a known map follows, a note or None): the scenario's path when it
    clears every obstacle by ``room`` [m] (the margin, and the disturbance's reach from the
    governor), else the path replanned with that room where the scenario's was planned (its
    ``plan``: the same planner), else the scenario's with a note that the governor will hold where
    it passes closer (an explicit path is the user's)."""
    from drake_gov.planners.paths import path_clearance, plan_path  # the planner: only for robust runs

    clearance = path_clearance(scenario.world, scenario.path)
    if clearance >= room:
        return scenario.path, None
    plan = getattr(scenario, "plan", None)
    if plan is None:
        return scenario.path, (f"robust: the path passes {clearance:.3f} m from an obstacle, less than the "
                               f"{room:.3f} m the certificates keep: the governor holds where it does (give the "
                               "path more room)")
    try:
        replanned = plan_path(scenario.world, scenario.start, scenario.goal, margin=room + ROOM_SLACK,
                              method=plan.method, details=True)
    except InputError as error:
        raise InputError(f"robust margin {room:.3f} m: the planned path passes {clearance:.3f} m from an obstacle "
                         f"and no path with that room was found ({error})") from None
    return replanned.waypoints, (f"robust: the planned path passed {clearance:.3f} m from an obstacle, less than the "
                                 f"{room:.3f} m the certificates keep: replanned with that room (length "
                                 f"{plan.length:.2f} -> {replanned.length:.2f} m)")
