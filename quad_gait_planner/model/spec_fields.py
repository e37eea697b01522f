"""Checks of values read from YAML; each error is a one-line RobotSpecError naming the field.

``where`` is the field's dotted name in the file (e.g. ``legs.lf.mount.xyz``; "" at the top
level).  YAML's own types are what is checked: a number must be an int or float (not a bool,
which Python counts as an int, nor a string), a mapping's keys must be known.
"""

from __future__ import annotations

import difflib
import math
from typing import Any, Iterable, Mapping

import numpy as np


class RobotSpecError(ValueError):
    """A robot description is missing a field or has an invalid value; the message names it."""


def shown(value: Any) -> str:
    """A value for an error message: its repr (cut at 60 characters) and its type."""
    rendered = repr(value)
    rendered = rendered if len(rendered) <= 60 else rendered[:60] + "..."
    return f"{rendered} ({type(value).__name__})"


def mapping(value: Any, where: str, allowed: Iterable[str]) -> Mapping[str, Any]:
    """value as a mapping whose keys are all in allowed; an unknown key is named with a guess."""
    if not isinstance(value, Mapping):
        raise RobotSpecError(f"{where}: expected a mapping, got {shown(value)}")
    allowed = tuple(allowed)
    for key in value:
        if key not in allowed:
            field = f"{where}.{key}" if where else str(key)
            guess = difflib.get_close_matches(str(key), allowed, n=1)
            hint = f"did you mean {guess[0]!r}? " if guess else ""
            raise RobotSpecError(f"{field}: unknown key; {hint}(known: {', '.join(allowed)})")
    return value


def require(fields: Mapping[str, Any], key: str, where: str) -> Any:
    """fields[key], or a "missing field" error."""
    if key not in fields:
        raise RobotSpecError(f"{where}.{key}: missing field" if where else f"{key}: missing field")
    return fields[key]


def number(value: Any, where: str) -> float:
    """value as a finite float; refuses bools and strings."""
    # bool is a subclass of int, and YAML reads yes/no/true/false as bools.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RobotSpecError(f"{where}: expected a number, got {shown(value)}")
    try:
        converted = float(value)
    except OverflowError:  # an int beyond the floats
        raise RobotSpecError(f"{where}: must be finite, got {shown(value)}") from None
    if not math.isfinite(converted):
        raise RobotSpecError(f"{where}: must be finite, got {value}")
    return converted


def vector(value: Any, length: int, where: str) -> np.ndarray:
    """value (a list of exactly length numbers) as an array; an element's error names its index."""
    if not isinstance(value, (list, tuple)) or len(value) != length:
        raise RobotSpecError(f"{where}: expected {length} numbers, got {shown(value)}")
    return np.array([number(item, f"{where}[{i}]") for i, item in enumerate(value)])


def text(value: Any, where: str) -> str:
    """value as a non-empty string."""
    if not isinstance(value, str) or not value:
        raise RobotSpecError(f"{where}: expected a non-empty string, got {shown(value)}")
    return value


def positive(value: float, where: str) -> float:
    """value, refused unless above zero."""
    if value <= 0.0:
        raise RobotSpecError(f"{where}: must be positive, got {value}")
    return value


def within(value: float, low: float, high: float, where: str, unit: str) -> float:
    """value, refused unless low <= value <= high (physical bounds; unit for the message)."""
    if not low <= value <= high:
        raise RobotSpecError(f"{where}: must be within [{low:g}, {high:g}] {unit}, got {value:g}")
    return value


def bounded(values: np.ndarray, limit: float, where: str, unit: str) -> np.ndarray:
    """values, refused unless every |value| <= limit; the first offender is named by index."""
    for i in np.flatnonzero(np.abs(values) > limit)[:1]:
        raise RobotSpecError(
            f"{where}[{i}]: must be within [{-limit:g}, {limit:g}] {unit}, got {values[i]:g}"
        )
    return values
