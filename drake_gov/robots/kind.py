"""A robot kind's registration record (see drake_gov.robots.registry). No Drake import."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from drake_gov._validation import InputError

#: The overrides the command line and campaign files can give a robot.
OVERRIDES = ("order", "prediction", "roots")


def yaml_tag(tag: str):
    """A class decorator giving a schema its YAML tag ``!tag``. pydrake's ``yaml_load_typed`` and
    ``yaml_dump_typed`` take a Union member's tag from its class's ``__name__``, so the tag is set
    there; ``__qualname__`` (the Python name: reprs, pickling, Dask) stays the class's own. So
    ``UnicycleConfig`` is written ``!Unicycle`` in files, one name per type in Python."""
    if not isinstance(tag, str) or not tag.isidentifier():
        raise InputError(f"a YAML tag must be an identifier, got {tag!r}")

    def mark(cls):
        cls.__name__ = tag
        return cls
    return mark


@dataclass(frozen=True)
class RobotKind:
    """A robot kind's registration.

    Attributes:
        name: the kind's name ("integrator_chain"), for ``--robot``, tables and files.
        schema: the configuration dataclass (plain data; its ``__name__`` is the YAML tag:
            the class name, or the one ``yaml_tag`` gives; its fields the tag's entries;
            every field needs a default).
        predictions: the prediction names this kind accepts.
        default_prediction: the prediction used when a configuration names none.
        build: ``build(config, dim) -> Robot``; raises ValueError for a bad
            configuration or dimension (the message becomes the file's error).
        takes: which OVERRIDES apply (always "prediction" when there are predictions).
        apply: ``apply(config, overrides) -> config`` with overrides a dict of
            some of ``takes``; None for ``dataclasses.replace`` of those fields.
        label: ``label(config) -> {"order": ..., "prediction": ...}`` for tables;
            None for the configuration's own ``order`` and ``prediction`` fields.
        table_scenarios: the built-in scenarios ``drake-gov table --robot NAME``
            runs by default.
        baselines: the comparison methods (drake_gov.baselines: "cbf_qp", "constant_speed")
            that can drive this kind; a kind with none is refused by ``compare``.
    """

    name: str
    schema: type
    predictions: tuple = ()
    default_prediction: str | None = None
    build: Callable[[Any, int], Any] = None
    takes: tuple = ("prediction",)
    apply: Callable[[Any, dict], Any] | None = None
    label: Callable[[Any], dict] | None = None
    table_scenarios: tuple = ("corridor", "cluttered")
    baselines: tuple = ()

    def configure(self, config, overrides: dict):
        """``config`` with ``overrides`` applied (checked against ``takes``)."""
        given = {k: v for k, v in overrides.items() if v is not None}
        extra = sorted(set(given) - set(self.takes))
        if extra:
            raise InputError(f"{extra[0]} does not apply to the {self.name} robot "
                             f"(it takes {', '.join(self.takes) or 'no overrides'})")
        if "prediction" in given and isinstance(given["prediction"], str) and \
                given["prediction"] not in self.predictions:
            raise InputError(f"prediction {given['prediction']!r} is not one of the {self.name} robot's: "
                             f"{', '.join(self.predictions)}")
        if not given:
            return config
        if self.apply is not None:
            return self.apply(config, given)
        return dataclasses.replace(config, **given)

    def labels(self, config) -> dict:
        """{"order": ... or None, "prediction": name} of a configuration, for tables."""
        if self.label is not None:
            return self.label(config)
        prediction = getattr(config, "prediction", None)
        return {"order": getattr(config, "order", None),
                "prediction": prediction if isinstance(prediction, str) else self.default_prediction}


