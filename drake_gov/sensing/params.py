"""The range sensor's parameters (light: no Drake, no numba; the scenario file's ``sensor:``).

(No ``from __future__ import annotations``: yaml_load_typed reads the field types.)
"""

import math
from dataclasses import dataclass

from drake_gov._validation import InputError


@dataclass
class SensorParams:
    """A planar range sensor (the scenario file's ``sensor:`` entry).

    Attributes:
        range: R > 0 [m].
        fov: field of view in (0, 360] [deg], centred on the heading (a unicycle's; an
            integrator chain has none and needs 360).
        beams: N >= 1 beams of the lidar's ``ranges`` output (the visible region is exact
            whatever N is).
        period: the scan period T > 0 [s].
        memory: True to keep everything seen (K_t grows), False to trust only the last scan.
    """

    range: float = 4.0
    fov: float = 360.0
    beams: int = 360
    period: float = 0.1
    memory: bool = True

    def check(self) -> "SensorParams":
        """Returns self after checking every field (a one-line ValueError naming it)."""
        for name in ("range", "period"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0 < value < math.inf):
                raise InputError(f"sensor {name} must be a number > 0, got {value!r}")
        if isinstance(self.fov, bool) or not isinstance(self.fov, (int, float)) or not 0 < self.fov <= 360:
            raise InputError(f"sensor fov must be in (0, 360] degrees, got {self.fov!r}")
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or self.beams < 1:
            raise InputError(f"sensor beams must be an integer >= 1, got {self.beams!r}")
        if not isinstance(self.memory, bool):
            raise InputError(f"sensor memory must be true or false, got {self.memory!r}")
        return self
