"""drake_gov: safe navigation of high-order robots with a reference governor, on Drake.

A first-order reference planner is extended to an n-th order, fully actuated
robot x^(n) = u by a reference governor that moves along the plan only as fast
as the predicted motion range of the PhD-controlled robot stays clear of
obstacles. Every block is a Drake ``LeafSystem``.
"""

from drake_gov.control import (PhDController, companion_matrix, default_roots,
                               is_non_overshooting, phd_gains)
from drake_gov.governor import ReferenceGovernor
from drake_gov.navigation import (NavigationResult, Scenario, build_navigation_diagram,
                                  simulate)
from drake_gov.planner import PathPursuitPlanner
from drake_gov.plant import IntegratorChainPlant
from drake_gov.prediction import LyapunovEllipsoid, VandermondeSimplex, make_prediction
from drake_gov.safety import SafetyAssessment
from drake_gov.world import SolverFailure, World
from drake_gov import scenarios

__all__ = [
    "IntegratorChainPlant", "PhDController", "phd_gains", "companion_matrix",
    "is_non_overshooting", "default_roots", "LyapunovEllipsoid", "VandermondeSimplex",
    "make_prediction", "World", "SolverFailure", "SafetyAssessment", "ReferenceGovernor",
    "PathPursuitPlanner", "Scenario", "build_navigation_diagram", "simulate",
    "NavigationResult", "scenarios",
]
__version__ = "0.1.0"
