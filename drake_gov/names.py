"""Name tables that the library checks and the command line offers, in one import-light module
(no Drake: ``drake-gov --help`` answers at once), so that the two cannot drift apart."""

#: Path planners (drake_gov.planners.plan_path's ``method``).
PLANNER_METHODS = ("visibility", "gcs")
#: The methods a comparison runs (drake_gov.baselines).
COMPARISON_METHODS = ("governor", "cbf_qp", "constant_speed")
#: What the CBF filter's nominal input steers to: a carrot moving along the path, or the goal.
NOMINALS = ("path", "goal")
#: The paper's figures ``drake-gov figure`` re-makes (drake_gov.visualization.plots.make_figure).
FIGURES = ("prediction-demo", "corridor", "cluttered", "office")
#: The methods a team compares (drake-gov compare TEAM, drake-gov benchmark swaps): the coordinated governors,
#: ORCA driving the robots' references, and ORCA proposing them with the governors certifying
#: (drake_gov.baselines.orca_team; the crowd extra).
TEAM_METHODS = ("governor", "orca", "orca_governor")
#: The robots the moving-obstacle benchmarks run (scenarios.dynabarn / crowdnav.robot_config): the first-order
#: chain, or the Jackal-like unicycle (scenarios.barn.jackal).
MOVING_ROBOTS = ("chain", "unicycle")
#: A team coordinator's proposal rules (drake_gov.coordination.governors.CoordinatedGovernors' step_rule).
STEP_RULES = ("greedy", "level")
#: The built-in teams of many robots (drake_gov.coordination.builtin.builtin_team): name -> what it is.
TEAMS = {
    "swap8": "8 robots (second-order chains) on a 4 m circle swap to the antipodes through a roundabout",
    "swap3d": "8 robots (second-order chains) on a 4 m sphere swap to the antipodes (3-D)",
    "aisles": "12 robots of mixed kinds (chains n = 1-3, unicycles) cross a warehouse's aisles head on",
    "swarm3d": "16 quadrotors (Drake's QuadrotorPlant, actuator limits) swap through a 5 m sphere",
}
