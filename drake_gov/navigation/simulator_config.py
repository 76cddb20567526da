"""The checks of a Drake ``SimulatorConfig`` (the schema of a scenario file's ``simulator:``
entry and of NavigationConfig.simulator), beside no Drake system: only the schema's names."""

from __future__ import annotations

import math

from pydrake.systems.analysis import GetIntegrationSchemes

from drake_gov._validation import InputError


def check_simulator_config(config, entry: str = "simulator"):
    """Returns a Drake ``SimulatorConfig`` after checking the fields a run uses.

    Raises:
        ValueError: "ENTRY.FIELD: expected ..., got ..." ("FIELD: ..." for an
            empty ``entry``) for an unknown
            integration scheme, accuracy <= 0 or max_step_size <= 0 (or not finite).
    """

    prefix = f"{entry}." if entry else ""
    schemes = GetIntegrationSchemes()
    if config.integration_scheme not in schemes:
        raise InputError(f"{prefix}integration_scheme: expected one of {', '.join(schemes)}, "
                         f"got {config.integration_scheme!r}")
    for name in ("accuracy", "max_step_size"):
        value = getattr(config, name)
        if not (isinstance(value, (int, float)) and 0.0 < value < math.inf):
            raise InputError(f"{prefix}{name}: expected a finite number > 0, got {value!r}")
    return config
