"""Keyframes for a recorded playback: a streaming simplification of each animated quantity.

Meshcat's player interpolates linearly between keyframes, so a sample need only be recorded
where that interpolation would miss what was published by more than KEYFRAME_TOLERANCE.
"""

from __future__ import annotations

import numpy as np

#: A keyframe is recorded only where the player's linear interpolation between
#: keyframes would miss a published position by more than this [m]: smooth
#: motion records few frames, and what is shown is never further off.
KEYFRAME_TOLERANCE = 0.005


class Keyframes:
    """Streaming simplification of one animated quantity (positions (k, d), linear in time).

    ``add`` returns the keyframes to record now: a sample becomes a keyframe
    when the segment from the last keyframe to the newest sample would pass
    farther than the tolerance from a sample in between; ``flush`` records the
    last sample (at the end of the run, or when the quantity stops showing).
    """

    def __init__(self, tolerance: float):
        self.tolerance, self.key = tolerance, None
        # The samples since the last keyframe, as arrays grown by doubling: every new sample is
        # checked against all of them at once (a loop over them made a long rest, thousands of
        # samples on one line, quadratic in Python: 40 s to record a 300 s run).
        self._times, self._values, self._count = np.empty(0), None, 0

    def _push(self, t: float, value: np.ndarray) -> None:
        if self._values is None or self._count == len(self._times):
            size = max(16, 2 * len(self._times))
            times, values = np.empty(size), np.empty((size,) + np.shape(value))
            if self._count:
                times[:self._count], values[:self._count] = self._times[:self._count], self._values[:self._count]
            self._times, self._values = times, values
        self._times[self._count], self._values[self._count] = t, value
        self._count += 1

    def _restart(self, t: float, value: np.ndarray) -> tuple:
        """The newest held sample becomes the keyframe; (t, value) is then the only one held."""
        self.key = (float(self._times[self._count - 1]), self._values[self._count - 1].copy())
        self._count = 0
        self._push(t, value)
        return self.key

    def add(self, t: float, value: np.ndarray) -> list:
        value = np.asarray(value, dtype=float)
        if self.key is None:
            self.key = (t, value)
            return [self.key]
        t0, v0 = self.key
        if self._count:
            ts, vs = self._times[:self._count], self._values[:self._count]
            fraction = ((ts - t0) / (t - t0)).reshape((-1,) + (1,) * (vs.ndim - 1))
            if np.max(np.abs(vs - (v0 + fraction * (value - v0)))) > self.tolerance:
                return [self._restart(t, value)]
        self._push(t, value)
        return []

    def flush(self) -> list:
        if not self._count:
            return []
        self.key = (float(self._times[self._count - 1]), self._values[self._count - 1].copy())
        self._count = 0
        return [self.key]
