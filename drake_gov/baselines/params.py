"""The baselines' parameters (light: no Drake; campaign files' ``baselines:`` entry).

(No ``from __future__ import annotations``: yaml_load_typed reads the field types.)
"""

import math
from dataclasses import dataclass

from drake_gov._validation import InputError
from drake_gov.names import COMPARISON_METHODS as METHODS
from drake_gov.names import NOMINALS  # noqa: F401 (checked here)


@dataclass
class BaselineParams:
    """How the baselines run (the governor runs as ``drake-gov run`` does).

    Attributes:
        cbf_speed: v > 0 [m/s] of the CBF filter's carrot along the path.
        cbf_period: the filter's control period T > 0 [s] (input held in between).
        cutoff: obstacles and walls nearer than this [m] give the filter a row.
        max_input: |u_k| <= this [m/s^n] for the filter, or None for no bound.
        max_lead: the carrot waits for the robot, stopping at this lead [m]; None: never.
        nominal: "path" (PhD towards the carrot) or "goal" (PhD towards the goal, the
            classic go-to-goal CBF-QP: it can stall in front of a wall).
        constant_speed: v [m/s] of constant-speed tracking, or None for the fastest
            collision-free speed found by bisection (an after-the-fact best case).
        lookahead: a unicycle filter's point ahead of the axle [m].
    """

    cbf_speed: float = 1.0
    cbf_period: float = 0.01
    cutoff: float = 2.0
    max_input: float | None = None
    max_lead: float | None = 1.0
    nominal: str = "path"
    constant_speed: float | None = None
    lookahead: float = 0.1

    def check(self) -> "BaselineParams":
        """Returns self after checking every field (a one-line ValueError naming it)."""
        for name in ("cbf_speed", "cbf_period", "cutoff", "max_input", "max_lead", "constant_speed",
                     "lookahead"):
            value = getattr(self, name)
            if value is None and name in ("max_input", "max_lead", "constant_speed"):
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < math.inf:
                raise InputError(f"baselines.{name} must be a number > 0, got {value!r}")
        if self.nominal not in NOMINALS:
            raise InputError(f"baselines.nominal must be one of {', '.join(NOMINALS)}, got {self.nominal!r}")
        return self


def check_methods(methods) -> tuple:
    """The method names, checked (a one-line ValueError naming an unknown one)."""
    if isinstance(methods, str):
        methods = [m.strip() for m in methods.split(",") if m.strip()]
    methods = tuple(methods)
    if not methods:
        raise InputError(f"methods: expected some of {', '.join(METHODS)}, got none")
    for method in methods:
        if method not in METHODS:
            raise InputError(f"methods: {method!r} is not one of {', '.join(METHODS)}")
    if len(set(methods)) != len(methods):
        raise InputError(f"methods: each method once, got {', '.join(methods)}")
    return methods
