"""The bounds a robust run assumes, and how its simulation realises them (the file's ``robust:``).

(Light: no Drake. No ``from __future__ import annotations``: yaml_load_typed reads the field types.)
"""

import math
from dataclasses import dataclass, field, replace

from drake_gov._validation import InputError

#: How the simulated world realises the bounds (robust.systems): "adversarial" pushes at the
#: bound towards the nearest obstacle and errs the estimate away from it (the worst case for a
#: governor), "random" is a band-limited random process within the bound, "none" simulates the
#: exact model (only the margins are kept: what a run on hardware does).
SIMULATE = ("adversarial", "random", "none")


@dataclass
class RobustBounds:
    """Bounds on what the robot model leaves out (the scenario file's ``robust:`` entry).

    All bounds 0 (the default) is today's exact-model run, unchanged.

    Attributes:
        disturbance: wbar >= 0, ||w(t)|| <= wbar for an input disturbance x^(n) = u + w
            [m/s^n for a chain of order n].
        state_error: delta >= 0, ||Xhat - X|| <= delta [the state's units: m, m/s, ...]
            between the state the governor sees (the estimate) and the true one.
        simulate: how the simulation realises them, one of SIMULATE.
        scale: the simulated disturbance and error as a multiple of their bounds (> 1 breaks
            the assumption on purpose: the run says so with the ratio).
        seed: the random process's seed.
        latency: [tau_1, tau_2] [s]: the state reaches the governor tau_1 late, the reference
            reaches the controller tau_2 late (tau_1 + tau_2 at most the governor period).
        range_noise: delta_r >= 0 [m]: a sensor's range along every ray within delta_r of the truth.
        pose_error: delta_p >= 0 [m]: how far a scan's placement in the map moves any point it saw
            (a position error, plus R times a heading error for a sensor of range R).
        slip: in [0, 1): a wheeled robot's slip, its true forward speed and turn rate the commanded
            ones times factors within [1 - slip, 1 + slip] (a forward-controlled unicycle's ball
            prediction keeps its certificate for any slip below 1 with no margin: robust.margins).
    """

    disturbance: float = 0.0
    state_error: float = 0.0
    simulate: str = "adversarial"
    scale: float = 1.0
    seed: int = 0
    latency: list[float] = field(default_factory=lambda: [0.0, 0.0])
    range_noise: float = 0.0
    pose_error: float = 0.0
    slip: float = 0.0

    def check(self) -> "RobustBounds":
        """Returns self after checking every field (a one-line ValueError naming it)."""
        for name in ("disturbance", "state_error", "range_noise", "pose_error"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value < math.inf:
                raise InputError(f"robust {name} must be a finite number >= 0, got {value!r}")
        slip = self.slip
        if isinstance(slip, bool) or not isinstance(slip, (int, float)) or not 0.0 <= slip < 1.0:
            raise InputError(f"robust slip must be a number in [0, 1) (a slip of 1 can stop the wheels), got {slip!r}")
        if self.simulate not in SIMULATE:
            raise InputError(f"robust simulate must be one of {', '.join(SIMULATE)}, got {self.simulate!r}")
        scale = self.scale
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0.0 <= scale < math.inf:
            raise InputError(f"robust scale must be a finite number >= 0, got {scale!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"robust seed must be an integer >= 0, got {self.seed!r}")
        latency = self.latency
        if not isinstance(latency, (list, tuple)) or len(latency) != 2 or any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v < math.inf for v in latency):
            raise InputError(f"robust latency must be [tau_1, tau_2], two finite numbers >= 0 [s], got {latency!r}")
        return replace(self, disturbance=float(self.disturbance), state_error=float(self.state_error),
                       scale=float(scale), latency=[float(v) for v in latency], range_noise=float(self.range_noise),
                       pose_error=float(self.pose_error), slip=float(slip))

    @property
    def active(self) -> bool:
        """True when any bound is above 0 (else the run is the exact model's)."""
        return (self.disturbance > 0.0 or self.state_error > 0.0 or self.delay > 0.0 or self.sensing > 0.0
                or self.slip > 0.0)

    @property
    def sensing(self) -> float:
        """delta_r + delta_p [m]: how far each scan is eroded before it joins the known space."""
        return float(self.range_noise) + float(self.pose_error)

    @property
    def delay(self) -> float:
        """tau_1 + tau_2 [s]: how far ahead of the state it sees the governor must predict."""
        return float(self.latency[0]) + float(self.latency[1])
