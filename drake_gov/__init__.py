"""drake_gov: safe navigation of robots with a reference governor, on Drake.

A first-order reference planner is made safe for a real robot by a reference
governor that moves along the plan only as fast as the predicted motion range
of the controlled robot stays clear of obstacles. Every block is a Drake
``LeafSystem``; ``add_navigation`` adds them to your ``DiagramBuilder``.

Packages: ``robots`` (the Robot and Prediction protocols, the integrator
chain), ``geometry`` (the World and exact distances), ``planners``,
``navigation`` (wiring, simulation, results), ``scenarios`` (built-ins as YAML),
``config`` (scenario file schemas), ``visualization``.
"""

from drake_gov import scenarios
from drake_gov.geometry import SolverFailure, World, WorldLike
from drake_gov.governor import ReferenceGovernor, SampledDataGovernor, governor_step_limit
from drake_gov.navigation import (NavigationHandles, NavigationResult, Scenario, SimulationError,
                                  add_loggers, add_navigation, build_navigation_diagram, simulate)
from drake_gov.planners import PathPlan, PathPursuitPlanner, plan_path
from drake_gov.robots import (IntegratorChain, IntegratorChainPlant, LyapunovEllipsoid,
                              PhDController, Prediction, Robot, RobotSystems, Unicycle,
                              VandermondeSimplex,
                              companion_matrix, default_roots, is_non_overshooting,
                              make_prediction, phd_gains)
from drake_gov.safety import SafetyAssessment

__all__ = [
    "Robot", "Prediction", "RobotSystems", "IntegratorChain", "Unicycle", "IntegratorChainPlant",
    "PhDController", "phd_gains", "companion_matrix", "is_non_overshooting", "default_roots",
    "LyapunovEllipsoid", "VandermondeSimplex", "make_prediction", "World", "WorldLike",
    "SolverFailure", "SafetyAssessment", "ReferenceGovernor", "SampledDataGovernor",
    "governor_step_limit", "SimulationError", "PathPursuitPlanner", "plan_path", "PathPlan", "Scenario",
    "add_navigation", "add_loggers", "NavigationHandles", "build_navigation_diagram", "simulate",
    "NavigationResult", "scenarios", "load_scenario",
]
__version__ = "0.2.0"


def load_scenario(path):
    """The Scenario in a YAML scenario file (see drake_gov.config)."""
    from drake_gov.config import load_scenario as load

    return load(path)
