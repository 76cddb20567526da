"""drake_gov: safe navigation of robots with a reference governor, on Drake.

A first-order reference planner is made safe for a real robot by a reference
governor that moves along the plan only as fast as the predicted motion range
of the controlled robot stays clear of obstacles. Every block is a Drake
``LeafSystem``; ``add_navigation`` adds them to your ``DiagramBuilder``.

Packages: ``robots`` (the Robot and Prediction protocols, the robot registry,
the integrator chain and the unicycle), ``geometry`` (the World and exact
distances), ``planners``, ``navigation`` (wiring, simulation, results),
``scenarios`` (built-ins as YAML), ``config`` (scenario file schemas),
``campaign`` (Dask), ``visualization``, ``cli``.

The names below load on first use (PEP 562), so that ``import drake_gov`` and
``drake-gov --help`` do not import Drake.
"""

from importlib import import_module

#: Public name -> the module that defines it.
_EXPORTS = {
    "scenarios": "drake_gov.scenarios",
    "SolverFailure": "drake_gov.geometry", "World": "drake_gov.geometry", "WorldLike": "drake_gov.geometry",
    "ReferenceGovernor": "drake_gov.governor", "SampledDataGovernor": "drake_gov.governor",
    "governor_step_limit": "drake_gov.governor",
    "NavigationHandles": "drake_gov.navigation", "NavigationResult": "drake_gov.navigation",
    "Scenario": "drake_gov.navigation", "SimulationError": "drake_gov.navigation",
    "NavigationConfig": "drake_gov.navigation", "InputError": "drake_gov._validation",
    "SensorParams": "drake_gov.sensing", "get_scenario": "drake_gov.scenarios",
    "add_loggers": "drake_gov.navigation", "add_navigation": "drake_gov.navigation",
    "build_navigation_diagram": "drake_gov.navigation", "simulate": "drake_gov.navigation",
    "PathPlan": "drake_gov.planners", "PathPursuitPlanner": "drake_gov.planners", "plan_path": "drake_gov.planners",
    "IntegratorChain": "drake_gov.robots", "IntegratorChainPlant": "drake_gov.robots",
    "LyapunovEllipsoid": "drake_gov.robots", "PhDController": "drake_gov.robots", "Prediction": "drake_gov.robots",
    "Robot": "drake_gov.robots", "RobotSystems": "drake_gov.robots", "Unicycle": "drake_gov.robots",
    "Quadrotor": "drake_gov.robots",
    "VandermondeSimplex": "drake_gov.robots", "companion_matrix": "drake_gov.robots",
    "default_roots": "drake_gov.robots", "is_non_overshooting": "drake_gov.robots",
    "make_prediction": "drake_gov.robots", "phd_gains": "drake_gov.robots",
    "RobotKind": "drake_gov.robots.registry", "register_robot": "drake_gov.robots.registry",
    "SafetyAssessment": "drake_gov.safety",
    "load_scenario": "drake_gov.config",
}
__all__ = sorted(_EXPORTS)
__version__ = "0.3.0"


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'drake_gov' has no attribute {name!r}")
    value = import_module(module) if module.endswith(name) else getattr(import_module(module), name)
    globals()[name] = value  # once loaded, an ordinary attribute
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
