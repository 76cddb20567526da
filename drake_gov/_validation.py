"""Argument checks shared by every block: clear ValueErrors, nothing clipped."""

from __future__ import annotations

import numpy as np


class InputError(ValueError):
    """Bad input from a user (an argument, a file entry): the CLI prints it as one line.

    Any other exception is a bug and shows its traceback.
    """


class EntryError(InputError):
    """Bad input that names its argument or file entry (``entry``: "governor_gain",
    "obstacles[3]", "path[1]"); scenario files map the entry to its line.

    Args:
        entry: the argument or entry name.
        reason: what is wrong, starting as a continuation of the name
            ("must be a finite number > 0, got -1").
    """

    def __init__(self, entry: str, reason: str):
        super().__init__(f"{entry} {reason}")
        self.entry, self.reason = entry, reason


def as_finite_vector(value, name: str, size: int | None = None) -> np.ndarray:
    """Returns ``value`` as a 1-D float array, refusing NaN/inf and wrong sizes.

    Args:
        value: Anything numpy can turn into a 1-D float array.
        name: The argument's name, used in the error message.
        size: The required length, or None for any length.
    """
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise EntryError(name, f"must be a real vector, got {value!r}") from error
    if array.ndim != 1:
        array = array.reshape(-1) if array.ndim == 2 and 1 in array.shape else array
    if array.ndim != 1:
        raise EntryError(name, f"must be a 1-D vector, got shape {array.shape}")
    if size is not None and array.shape[0] != size:
        raise EntryError(name, f"must have length {size}, got length {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise EntryError(name, f"must have finite entries (no NaN or inf), got {array}")
    return array


def as_finite_matrix(value, name: str, columns: int | None = None) -> np.ndarray:
    """Returns ``value`` as a finite 2-D float array (rows x columns)."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise EntryError(name, f"must be a real 2-D array, got {value!r}") from error
    if array.ndim != 2:
        raise EntryError(name, f"must be a 2-D array, got shape {array.shape}")
    if columns is not None and array.shape[1] != columns:
        raise EntryError(name, f"must have {columns} columns, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise EntryError(name, "must have finite entries (no NaN or inf)")
    return array


def check_positive_int(value, name: str, minimum: int = 1) -> int:
    """Returns ``value`` as an int >= ``minimum`` or raises a ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise EntryError(name, f"must be an integer >= {minimum}, got {value!r}")
    if value < minimum:
        raise EntryError(name, f"must be an integer >= {minimum}, got {value}")
    return int(value)


def check_positive_float(value, name: str) -> float:
    """Returns ``value`` as a finite float > 0 or raises a ValueError."""
    try:
        number = float(value)
    except (TypeError, ValueError) as error:
        raise EntryError(name, f"must be a finite number > 0, got {value!r}") from error
    if not np.isfinite(number) or number <= 0.0:
        raise EntryError(name, f"must be a finite number > 0, got {value!r}")
    return number
