"""Checks of the plant's numeric inputs: finite, read-only float arrays of a given shape, and
strictly increasing sample times.  Each raises ValueError naming the offending field.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np


def float_array(value: Any, name: str, shape: tuple[Optional[int], ...]) -> np.ndarray:
    """``value`` as a finite, read-only float array of the given shape (None: any length)."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: must be numeric ({error})") from None
    if array.ndim != len(shape) or any(
        want is not None and got != want for got, want in zip(array.shape, shape)
    ):
        expected = " x ".join("N" if s is None else str(s) for s in shape)
        raise ValueError(f"{name}: expected shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: must contain only finite values")
    array.flags.writeable = False
    return array


def sample_times(value: Any, name: str) -> np.ndarray:
    """``value`` as sample times [s]: a read-only float array of at least 2 finite, strictly
    increasing values."""
    times = float_array(value, name, (None,))
    if times.shape[0] < 2:
        raise ValueError(f"{name}: need at least 2 samples, got {times.shape[0]}")
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        first = int(np.argmax(steps <= 0.0))
        raise ValueError(
            f"{name}: must be strictly increasing; sample {first + 1} "
            f"({times[first + 1]}) follows {times[first]}"
        )
    return times
