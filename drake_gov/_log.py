"""Logging that says a thing once per object, not at every integrator stage."""

from __future__ import annotations

import logging

logger = logging.getLogger("drake_gov")


class WarnOnce:
    """Remembers which warnings an object has already logged."""

    def __init__(self, owner: str):
        self._owner = owner
        self._seen: set[str] = set()
        #: Every distinct warning this object logged, in order.
        self.warnings: list[str] = []

    def __call__(self, key: str, message: str) -> None:
        if key in self._seen:
            return
        self._seen.add(key)
        text = f"{self._owner}: {message}"
        self.warnings.append(text)
        logger.warning(text)


def counted(count: int, noun: str) -> str:
    """"1 run", "3 runs": a count and its noun, for messages and tables."""
    return f"{count} {noun}" if count == 1 else f"{count} {noun}s"
