"""How long numba spent compiling kernels, so that a run's wall time can leave it out.

Every compiled kernel is ``@njit(cache=True)``: the first run on a machine compiles them (10-15
s) and writes them to the package's ``__pycache__``; later runs load them in milliseconds. A
first run's real-time factor would otherwise count the compile (3x instead of 44x). numba
announces each compile that misses its cache as a ``numba:compile`` event
(``numba.core.event``); one listener, registered on first use, sums their outermost spans.
``announce(callback)`` is called once, at the first such compile (the CLI prints
"compiling kernels (first run only)").
"""

from __future__ import annotations

import time

from numba.core import event

_state = {"depth": 0, "began": 0.0, "total": 0.0, "announce": None, "registered": False}


class _Listener(event.Listener):
    """Sums the outermost compile spans (a kernel's compile compiles the kernels it calls)."""

    def on_start(self, _event) -> None:
        if _state["depth"] == 0:
            _state["began"] = time.perf_counter()
            callback, _state["announce"] = _state["announce"], None
            if callback is not None:
                callback()
        _state["depth"] += 1

    def on_end(self, _event) -> None:
        _state["depth"] -= 1
        if _state["depth"] == 0:
            _state["total"] += time.perf_counter() - _state["began"]


def _register() -> None:
    if not _state["registered"]:
        event.register("numba:compile", _Listener())
        _state["registered"] = True


def compile_seconds() -> float:
    """Seconds spent compiling kernels in this process so far (cache misses only)."""
    _register()
    return float(_state["total"])


def announce(callback) -> None:
    """Calls ``callback()`` once, when a kernel next misses the cache and compiles."""
    _register()
    _state["announce"] = callback
