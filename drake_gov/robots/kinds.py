"""The built-in robot kinds: their scenario-file schemas and their registration records.

``robot: {order: 3, prediction: lyapunov}`` (the first kind needs no tag) or
``robot: !Unicycle {controller: forward, prediction: icecream}``: a schema is named for what
it configures (``UnicycleConfig`` builds a ``drake_gov.Unicycle``), its tag is the robot's
name (``yaml_tag``). Each schema is
plain data; building, overrides and defaults are in the registration. No Drake
import here: the robots' modules load when a robot is built. (No
``from __future__ import annotations``: yaml_load_typed reads the field types.)
"""


import dataclasses
from dataclasses import dataclass
from typing import Optional

from drake_gov.robots.kind import RobotKind, yaml_tag
from drake_gov.robots.names import (  # noqa: F401
    BASELINES,
    CHAIN_PREDICTIONS,
    FORWARD_PREDICTIONS,
    HEADWAY_PREDICTIONS,
    UNICYCLE_PREDICTIONS,
    controller_of,
)


@yaml_tag("IntegratorChain")
@dataclass
class IntegratorChainConfig:
    """An n-th order integrator chain under PhD control (drake_gov.robots.IntegratorChain).

    roots: None for the paper's n roots evenly spaced over [-2, -1].
    max_speed, max_acceleration: |x'| [m/s], |x''| [m/s^2] kept along the predicted motion
        (drake_gov.robots.limits); None for none.
    """

    order: int = 2
    prediction: str = "vandermonde"
    roots: Optional[list[float]] = None
    max_speed: Optional[float] = None
    max_acceleration: Optional[float] = None


@yaml_tag("Unicycle")
@dataclass
class UnicycleConfig:
    """A differential-drive robot (drake_gov.robots.Unicycle): forward or headway control.

    prediction: None for the controller's default (icecream / headway_circular).
    heading: the initial heading [rad].
    max_speed, max_turn_rate: limits [m/s], [rad/s] (None for none), kept by scaling
        (v, omega) by one common factor: the same path, slower.
    """

    controller: str = "forward"
    prediction: Optional[str] = None
    k_v: float = 1.0
    k_omega: float = 1.5
    k_r: float = 1.0
    epsilon: float = 0.5
    heading: float = 0.0
    max_speed: Optional[float] = None
    max_turn_rate: Optional[float] = None


@yaml_tag("Quadrotor")
@dataclass
class QuadrotorConfig:
    """Drake's QuadrotorPlant by dynamic feedback linearization (drake_gov.robots.quadrotor.Quadrotor):
    a fourth-order chain in 3-D. roots: None for the paper's four over [-2, -1]; its thrust,
    thrust rate and tilt limits are kept by a margin in the safety level."""

    prediction: str = "vandermonde"
    roots: Optional[list[float]] = None
    thrust_to_weight: float = 2.0
    max_tilt_deg: float = 35.0
    min_thrust_ratio: float = 0.2


def _build_chain(config: IntegratorChainConfig, dim: int):
    from drake_gov.robots.integrator_chain import IntegratorChain as Robot  # Drake, when built

    return Robot(config.order, dim, roots=config.roots, prediction=config.prediction, max_speed=config.max_speed,
                 max_acceleration=config.max_acceleration)


def _apply_chain(config: IntegratorChainConfig, overrides: dict) -> IntegratorChainConfig:
    # The file's roots belong to the file's order: a new order takes the default roots.
    if "order" in overrides and "roots" not in overrides:
        overrides = {**overrides, "roots": None}
    return dataclasses.replace(config, **overrides)


def _build_unicycle(config: UnicycleConfig, dim: int):
    from drake_gov.robots.unicycle import Unicycle as Robot  # Drake, when built

    return Robot(config.controller, config.prediction, k_v=config.k_v, k_omega=config.k_omega,
                 k_r=config.k_r, epsilon=config.epsilon, heading=config.heading, max_speed=config.max_speed,
                 max_turn_rate=config.max_turn_rate, dim=dim)


def _build_quadrotor(config: QuadrotorConfig, dim: int):
    from drake_gov.robots.quadrotor import Quadrotor as Robot  # Drake, when built

    return Robot(config.roots, config.prediction, thrust_to_weight=config.thrust_to_weight,
                 max_tilt_deg=config.max_tilt_deg, min_thrust_ratio=config.min_thrust_ratio, dim=dim)


def _label_quadrotor(config: QuadrotorConfig) -> dict:
    return {"order": 4, "prediction": config.prediction}


def _apply_unicycle(config: UnicycleConfig, overrides: dict) -> UnicycleConfig:
    prediction = overrides["prediction"]
    if isinstance(prediction, str):  # the prediction names its controller
        return dataclasses.replace(config, prediction=prediction, controller=controller_of(prediction))
    return dataclasses.replace(config, prediction=prediction)


def _label_unicycle(config: UnicycleConfig) -> dict:
    default = "icecream" if config.controller == "forward" else "headway_circular"
    prediction = config.prediction if isinstance(config.prediction, str) else default
    return {"order": None, "prediction": prediction}


#: Registered by drake_gov.robots.registry when it loads, the integrator chain first
#: (the kind a scenario without ``robot:`` runs, and the untagged member of the schema).
BUILTIN_KINDS = (
    RobotKind(name="integrator_chain", schema=IntegratorChainConfig, predictions=CHAIN_PREDICTIONS,
              default_prediction="vandermonde", build=_build_chain, takes=("order", "prediction", "roots"),
              apply=_apply_chain, baselines=BASELINES),
    RobotKind(name="unicycle", schema=UnicycleConfig, predictions=UNICYCLE_PREDICTIONS, default_prediction="icecream",
              build=_build_unicycle, takes=("prediction",), apply=_apply_unicycle, label=_label_unicycle,
              table_scenarios=("office", "cluttered"), baselines=BASELINES),
    RobotKind(name="quadrotor", schema=QuadrotorConfig, predictions=CHAIN_PREDICTIONS, default_prediction="vandermonde",
              build=_build_quadrotor, takes=("prediction", "roots"), label=_label_quadrotor,
              table_scenarios=("forest3d", "drone_warehouse")),
)
