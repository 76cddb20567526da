"""Robot kinds and world sources from other installed packages, by entry point.

A package registers its kinds in the entry-point groups ``drake_gov.robots`` and
``drake_gov.worlds`` (pyproject.toml)::

    [project.entry-points."drake_gov.robots"]
    crawler = "my_package.crawler"          # a module that calls register_robot(...) when imported

Each entry point is loaded (its module imported) once per process, the first time a registry
is read, so the CLI and every Dask worker see the same kinds as the process that made a run's
configuration. A plug-in that fails to load is one clear error naming it.
"""

from __future__ import annotations

from importlib.metadata import entry_points

from drake_gov._validation import InputError

GROUPS = ("drake_gov.robots", "drake_gov.worlds")
_loaded: set = set()


def load_plugins(group: str) -> None:
    """Imports every entry point of ``group`` not imported yet in this process."""
    if group in _loaded:
        return
    _loaded.add(group)  # first: a plug-in that reads the registry while it loads does not loop
    for point in entry_points(group=group):
        try:
            point.load()
        except Exception as error:  # noqa: BLE001 (any failure of a plug-in's import is its own)
            raise InputError(f"the {group} plug-in {point.name!r} ({point.value}) failed to load: "
                             f"{type(error).__name__}: {error}") from None
