"""Robots the reference governor can steer, and their motion range predictions.

- ``base``: the Robot and Prediction protocols and RobotSystems.
- ``registry``: one registration per robot kind (``register_robot``, ``make_robot``);
  ``kind`` its record, ``kinds`` the built-in kinds' schemas, ``names`` their prediction names.
- ``integrator_chain``: IntegratorChainPlant and the IntegratorChain robot.
- ``phd``: PhD control (gains, non-overshooting checks, PhDController).
- ``predictions``: LyapunovEllipsoid and VandermondeSimplex.
- ``unicycle``: UnicyclePlant, UnicycleController (forward, adaptive headway), Unicycle.
- ``unicycle_predictions``: ball, bounded cone, ice-cream, truncated ice-cream, headway.

Names load on first use (PEP 562): the registry is read without importing Drake.
"""

from importlib import import_module

_EXPORTS = {
    "Prediction": "base", "Robot": "base", "RobotSystems": "base", "check_prediction": "base",
    "check_robot": "base",
    "IntegratorChain": "integrator_chain", "IntegratorChainPlant": "integrator_chain",
    "default_step": "integrator_chain",
    "PhDController": "phd", "companion_matrix": "phd", "default_roots": "phd", "is_non_overshooting": "phd",
    "phd_gains": "phd",
    "Unicycle": "unicycle", "UnicycleController": "unicycle", "UnicyclePlant": "unicycle",
    "Quadrotor": "quadrotor",
    "UNICYCLE_PREDICTIONS": "names", "PREDICTIONS": "predictions",
    "LyapunovEllipsoid": "predictions", "VandermondeSimplex": "predictions", "make_prediction": "predictions",
    "RobotKind": "registry", "register_robot": "registry", "make_robot": "registry",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'drake_gov.robots' has no attribute {name!r}")
    value = getattr(import_module(f"drake_gov.robots.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
