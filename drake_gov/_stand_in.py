"""StandIn: an object's own members first, a defaults class's for the rest (no Drake)."""

from __future__ import annotations


class StandIn:
    """Wraps an object that lacks some optional members: derive from this and from the class
    that declares those members with their defaults (``class _X(StandIn, Defaults)``). Every
    member the wrapped object has wins over the default; ``isinstance(stand_in, TheirClass)``
    holds as for the object itself (``type()`` is the stand-in's class, so isinstance of the
    defaults class holds too)."""

    def __init__(self, wrapped):
        object.__setattr__(self, "_wrapped", wrapped)

    def __getattribute__(self, name):
        if name.startswith("__"):
            return object.__getattribute__(self, name)
        try:  # the object's own member wins over the default
            return getattr(object.__getattribute__(self, "_wrapped"), name)
        except AttributeError:
            return object.__getattribute__(self, name)

    def __repr__(self) -> str:
        return repr(object.__getattribute__(self, "_wrapped"))

    __class__ = property(lambda self: type(object.__getattribute__(self, "_wrapped")))
