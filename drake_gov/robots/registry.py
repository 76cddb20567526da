"""One place to add a robot: each robot kind registers once, and everything else reads it.

A registration (``RobotKind``) names the kind, gives its configuration
dataclass (the YAML schema of ``robot: !Tag {...}`` in scenario files, whose
class name is the tag), its prediction names and default, how to build the
Robot in a world of a dimension, and how the overrides of the command line and
of campaign files (order, prediction, roots) apply to a configuration. The
scenario schema, the CLI's ``--robot`` and ``--prediction`` choices, campaign
files, reports and plots all read the registry.

A robot of your own (tests/test_registry.py does exactly this)::

    @dataclass
    class Crawler:                  # the YAML tag is the class name: robot: !Crawler {...}
        speed: float = 1.0

    register_robot(RobotKind(
        name="crawler", schema=Crawler, predictions=("ball",), default_prediction="ball",
        build=lambda cfg, dim: CrawlerRobot(cfg.speed, dim)))

This module imports no Drake: ``drake-gov --help`` reads it before Drake loads.
"""

from __future__ import annotations

import dataclasses
from typing import Union

from drake_gov._validation import InputError
from drake_gov.plugins import load_plugins
from drake_gov.robots.base import check_robot
from drake_gov.robots.kind import OVERRIDES, RobotKind
from drake_gov.robots.kinds import BUILTIN_KINDS

__all__ = ["RobotKind", "OVERRIDES", "register_robot", "unregister_robot", "robot_kinds", "robot_kind",
           "kind_of", "prediction_names", "schema_union", "with_registered_robots", "make_robot", "configure",
           "registry_version"]

_KINDS: dict[str, RobotKind] = {}
#: Bumped at every registration, so that schemas built from the registry are rebuilt.
_VERSION = [0]


def register_robot(kind: RobotKind) -> RobotKind:
    """Registers a robot kind (public API: your own robots register the same way).

    Raises:
        ValueError: a name or schema class name already registered, a schema
            that is not a dataclass with defaults, or a default prediction not
            in ``predictions``.
    """
    if not isinstance(kind, RobotKind):
        raise InputError(f"register_robot takes a RobotKind, got {type(kind).__name__}")
    if not dataclasses.is_dataclass(kind.schema) or not isinstance(kind.schema, type):
        raise InputError(f"robot kind {kind.name!r}: schema must be a dataclass type, got {kind.schema!r}")
    try:
        kind.schema()
    except TypeError as error:
        raise InputError(f"robot kind {kind.name!r}: every field of {kind.schema.__qualname__} needs a "
                         f"default ({error})") from None
    if not callable(kind.build):
        raise InputError(f"robot kind {kind.name!r}: build must be callable (config, dim) -> Robot")
    for other in _KINDS.values():
        if other.name == kind.name:
            raise InputError(f"a robot kind named {kind.name!r} is already registered")
        if other.schema.__name__ == kind.schema.__name__:
            raise InputError(f"robot kind {kind.name!r}: the tag !{kind.schema.__name__} is already "
                             f"the {other.name} robot's")
    if kind.default_prediction is not None and kind.default_prediction not in kind.predictions:
        raise InputError(f"robot kind {kind.name!r}: default_prediction {kind.default_prediction!r} "
                         f"is not among its predictions {kind.predictions}")
    unknown = sorted(set(kind.takes) - set(OVERRIDES))
    if unknown:
        raise InputError(f"robot kind {kind.name!r}: takes {unknown[0]!r}, expected some of {OVERRIDES}")
    _KINDS[kind.name] = kind
    _VERSION[0] += 1
    return kind


def unregister_robot(name: str) -> None:
    """Removes a registered kind (for tests that register their own)."""
    if name not in _KINDS:
        raise InputError(f"no robot kind named {name!r} is registered")
    del _KINDS[name]
    _VERSION[0] += 1


def registry_version() -> int:
    """A number that changes whenever the registry does."""
    return _VERSION[0]


def robot_kinds() -> list[RobotKind]:
    """Every registered kind, in registration order (the built-ins first; other installed
    packages' kinds, drake_gov.plugins, loaded on first use)."""
    load_plugins("drake_gov.robots")
    return list(_KINDS.values())


def robot_kind(name: str) -> RobotKind:
    """The kind registered under ``name``."""
    load_plugins("drake_gov.robots")
    if name not in _KINDS:
        raise InputError(f"robot must be one of {', '.join(_KINDS)}, got {name!r}")
    return _KINDS[name]


def kind_of(config) -> RobotKind:
    """The kind whose schema ``config`` is an instance of."""
    for kind in _KINDS.values():
        if isinstance(config, kind.schema):
            return kind
    raise InputError(f"{type(config).__qualname__} is not a registered robot configuration "
                     f"(registered: {', '.join(k.schema.__qualname__ for k in _KINDS.values())})")


def prediction_names() -> tuple:
    """Every registered kind's prediction names, each once, in registration order."""
    return tuple(dict.fromkeys(p for kind in _KINDS.values() for p in kind.predictions))


def schema_union():
    """``Union`` of every registered schema (the first needs no YAML tag)."""
    schemas = tuple(kind.schema for kind in _KINDS.values())
    # typing.Union, not X | Y: pydrake's yaml_load_typed reads typing's unions.
    return Union[schemas] if len(schemas) > 1 else schemas[0]  # noqa: UP007


#: Schemas widened to the registered kinds, by (base schema, field, registry version).
_WIDENED: dict = {}


def with_registered_robots(base: type, field_name: str = "robot") -> type:
    """``base`` (a dataclass whose ``field_name`` holds a robot configuration) with that
    field taking every registered kind's tag: ``base`` itself while its declared type is
    already the registry's union, else a subclass, made once per registry version."""
    union = schema_union()
    if union == base.__dataclass_fields__[field_name].type:
        return base
    key = (base, field_name, _VERSION[0])
    if key not in _WIDENED:
        _WIDENED[key] = dataclasses.make_dataclass(
            base.__name__, [(field_name, union, dataclasses.field(default_factory=robot_kinds()[0].schema))],
            bases=(base,))
    return _WIDENED[key]


def _choose_kind(base: RobotKind, overrides: dict) -> RobotKind:
    """The one rule: the scenario's kind when it takes every override given, else
    the only registered kind that does."""
    def fits(kind: RobotKind) -> bool:
        if any(k not in kind.takes for k in overrides):
            return False
        prediction = overrides.get("prediction")
        return not isinstance(prediction, str) or prediction in kind.predictions

    if fits(base):
        return base
    fitting = [kind for kind in _KINDS.values() if fits(kind)]
    if len(fitting) == 1:
        return fitting[0]
    wanted = ", ".join(f"{k} {v!r}" for k, v in overrides.items())
    if not fitting:
        prediction = overrides.get("prediction")
        if isinstance(prediction, str) and prediction not in prediction_names():
            raise InputError(f"prediction must be one of {', '.join(prediction_names())} or a prediction "
                             f"object, got {prediction!r}")
        raise InputError(f"no registered robot takes {wanted}")
    raise InputError(f"{wanted} fits the robots {', '.join(k.name for k in fitting)}: say which "
                     "(robot= in Python, --robot on the command line)")


def make_robot(config=None, dim: int = 2, *, robot=None, kind: str | None = None, order=None,
               prediction=None, roots=None):
    """The Robot of a run, resolved once.

    Args:
        config: the scenario's robot configuration (a registered schema instance),
            or None for the first registered kind's defaults (a second-order
            integrator chain with the Vandermonde prediction).
        dim: the world's dimension.
        robot: a Robot (used as it is) or a configuration (instead of ``config``).
        kind: a registered kind's name, to run that kind whatever ``config`` is.
        order, prediction, roots: overrides. Without ``kind`` they pick the
            kind by one rule: the configuration's own kind when it takes them
            all, else the only registered kind that does (an order asks for an
            integrator chain, a unicycle prediction for a unicycle).

    Returns:
        A Robot (checked against the Robot protocol and ``dim``).
    """

    overrides = {k: v for k, v in (("order", order), ("prediction", prediction), ("roots", roots))
                 if v is not None}
    if robot is not None:
        if overrides or kind is not None:
            raise InputError("give either robot= or kind/order/prediction/roots, not both")
        if hasattr(robot, "add_to_builder"):
            return check_robot(robot, dim)
        config = robot
    if config is None:
        config = robot_kinds()[0].schema()
    base = kind_of(config)
    chosen = robot_kind(kind) if kind is not None else _choose_kind(base, overrides)
    if chosen is not base:
        config = chosen.schema()
    # A prediction object rides in the configuration to the robot's constructor.
    configured = chosen.configure(config, overrides)
    try:
        built = chosen.build(configured, dim)
    except InputError:
        raise
    except ValueError as error:  # by the RobotKind contract, a bad configuration: the user's input
        raise InputError(str(error)) from error
    return check_robot(built, dim)


def configure(config, *, kind: str | None = None, **overrides):
    """The configuration a run would use (like make_robot, without building it)."""
    given = {k: v for k, v in overrides.items() if v is not None}
    base = kind_of(config) if config is not None else robot_kinds()[0]
    config = config if config is not None else base.schema()
    chosen = robot_kind(kind) if kind is not None else _choose_kind(base, given)
    if chosen is not base:
        config = chosen.schema()
    return chosen.configure(config, given)


for _kind in BUILTIN_KINDS:
    register_robot(_kind)
