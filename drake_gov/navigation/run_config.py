"""NavigationConfig: how a scenario is run, everything but its geometry, in one place.

A run is a Scenario (world, path, name, plan) and a NavigationConfig (robot, governor gain and
period, path gain, sensor, simulator settings, t_final), the non-geometric part of a scenario
file. Each default is written here once and each value is checked once, when the config is
made; overrides are applied at the edge (a CLI flag, a campaign's expansion, a keyword of
``simulate``) with ``dataclasses.replace``, which checks the new values the same way.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from drake_gov._validation import InputError
from drake_gov.governor import DEFAULT_GOVERNOR_GAIN

#: The paper's path gain k_P [1/s] (its governor gain: governor.DEFAULT_GOVERNOR_GAIN).
DEFAULT_PATH_GAIN = 1.0
#: Simulated seconds at most, unless the scenario or the caller says otherwise.
DEFAULT_T_FINAL = 300.0
#: The robot has arrived when ||x - x*|| <= this [m] (navigation.run_loop.ARRIVAL_TOLERANCE).
DEFAULT_GOAL_TOLERANCE = 0.01
#: Seconds a reference is certified ahead against moving obstacles (sliced_safety): the paper's
#: robots (PhD roots in [-2, -1]) come within a few percent of rest in about 3 s.
DEFAULT_HORIZON = 3.0
#: Slices of that horizon: 0.3 s each, a person at 1.5 m/s covers 0.45 m in one.
DEFAULT_SLICES = 10


def _positive(value, name: str, unit: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0.0 < value < math.inf):
        raise InputError(f"{name} must be a finite number > 0 [{unit}], got {value!r}")
    return float(value)


@dataclass(frozen=True)
class NavigationConfig:
    """How a scenario is run (immutable; ``dataclasses.replace`` makes a changed copy).

    Attributes:
        robot: a robot configuration (``drake_gov.config.IntegratorChainConfig``, ``Unicycle``,
            ``Quadrotor`` or a registered kind's), a Robot, or None for the default (a
            second-order integrator chain, Vandermonde).
        governor_gain: k_g > 0 [1/s].
        governor_period: None for the paper's continuous-time governor, or the period T > 0
            [s] of a sampled-data governor.
        path_gain: k_P > 0 [1/s] of the path-pursuit planner.
        sensor: None (the world is known) or a ``sensing.SensorParams``: the world is
            navigated unknown, seen through that sensor (2-D).
        simulator: a Drake ``SimulatorConfig`` used as it is, or None for the library's
            default (fixed-step RK2 at the robot's step).
        t_final: simulated seconds at most.
        exact_steps: with a sampled-data governor, step a robot whose held closed loop is
            linear (an integrator chain) exactly at the period, one discrete LinearSystem with
            no integrator (robots.exact_chain); False integrates its plant with the simulator
            as in continuous-time runs (to compare the two).
        horizon: T [s] over which a reference is certified against moving obstacles
            (sliced_safety; a run without them ignores it).
        slices: K, the horizon's slices.
        evasion: among moving obstacles, try evasion references when the held one has no
            certificate (sliced_safety.MovingSafetyAssessment.evasions); False only holds.
        goal_tolerance: the run has arrived when the robot is this close to the goal [m]
            (a benchmark's own: DynaBARN's 1 m); the travel time is the first such time.
        robust: None (the robot model is exact) or a ``robust.RobustBounds``: bounds on an input
            disturbance and the state estimate's error that every certificate keeps a margin
            for (robust.margins), and how the simulation realises them (robust.systems).
    """

    robot: Any = None
    governor_gain: float = DEFAULT_GOVERNOR_GAIN
    governor_period: float | None = None
    path_gain: float = DEFAULT_PATH_GAIN
    sensor: Any = None
    simulator: Any = None
    t_final: float = DEFAULT_T_FINAL
    exact_steps: bool = True
    horizon: float = DEFAULT_HORIZON
    slices: int = DEFAULT_SLICES
    evasion: bool = True
    goal_tolerance: float = DEFAULT_GOAL_TOLERANCE
    robust: Any = None

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: the checked values replace the given ones once
        set_(self, "governor_gain", _positive(self.governor_gain, "governor_gain", "1/s"))
        set_(self, "path_gain", _positive(self.path_gain, "path_gain", "1/s"))
        set_(self, "t_final", _positive(self.t_final, "t_final", "s"))
        set_(self, "horizon", _positive(self.horizon, "horizon", "s"))
        set_(self, "goal_tolerance", _positive(self.goal_tolerance, "goal_tolerance", "m"))
        if isinstance(self.slices, bool) or not isinstance(self.slices, int) or self.slices < 1:
            raise InputError(f"slices must be an integer >= 1, got {self.slices!r}")
        if not isinstance(self.evasion, bool):
            raise InputError(f"evasion must be true or false, got {self.evasion!r}")
        if not isinstance(self.exact_steps, bool):
            raise InputError(f"exact_steps must be true or false, got {self.exact_steps!r}")
        if self.governor_period is not None:
            set_(self, "governor_period", _positive(self.governor_period, "governor_period", "s"))
        if self.sensor is not None:
            if not callable(getattr(self.sensor, "check", None)):
                raise InputError(f"sensor must be a drake_gov.sensing.SensorParams or None, "
                                 f"got {type(self.sensor).__name__}")
            set_(self, "sensor", self.sensor.check())
        if self.robust is not None:
            if not callable(getattr(self.robust, "check", None)) or not hasattr(self.robust, "disturbance"):
                raise InputError(f"robust must be a drake_gov.robust.RobustBounds or None, "
                                 f"got {type(self.robust).__name__}")
            set_(self, "robust", self.robust.check())
        if self.simulator is not None:
            from drake_gov.navigation.simulator_config import check_simulator_config  # Drake's schema

            set_(self, "simulator", check_simulator_config(self.simulator, "simulator"))

    def replace(self, **changes) -> NavigationConfig:
        """A copy with ``changes`` (checked as a new config is); None values are left out, so
        that an option not given keeps the config's value."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})


def with_overrides(config: NavigationConfig, *, robot=None, governor_gain=None, governor_period=None,
                   path_gain=None, sensor=None, simulator=None, t_final=None,
                   exact_steps=None) -> NavigationConfig:
    """``config`` with the options that were given (None: not given), the one place where
    keyword overrides of ``simulate`` and ``add_navigation`` meet the config. ``sensor=False``:
    the world known, whatever the config says."""
    changed = config.replace(robot=robot, governor_gain=governor_gain, governor_period=governor_period,
                             path_gain=path_gain, simulator=simulator, t_final=t_final, exact_steps=exact_steps,
                             sensor=None if sensor is False else sensor)
    return dataclasses.replace(changed, sensor=None) if sensor is False else changed
