"""Quintic Hermite interpolation on numpy arrays: per interval, the quintic through both ends'
positions, velocities and accelerations (what ros2_control's joint trajectory controller
does between points that carry all three).

In s = (t - t0) / h on an interval of length h, the quintic is p0 + c1 s + ... + c5 s^5.
"""

from __future__ import annotations

import numpy as np


def coefficients(
    h: np.ndarray,
    p0: np.ndarray,
    v0: np.ndarray,
    a0: np.ndarray,
    p1: np.ndarray,
    v1: np.ndarray,
    a1: np.ndarray,
) -> tuple[np.ndarray, ...]:
    """(c1, ..., c5) of each interval's quintic (rows: intervals, h a column): c1 and c2 come
    from its start, c3..c5 from what is left to reach at its end, in position, in rate times h
    and in curvature times h^2."""
    c1, c2 = h * v0, 0.5 * h * h * a0
    rest_p = p1 - p0 - c1 - c2
    rest_v = h * v1 - c1 - 2.0 * c2
    rest_a = h * h * a1 - 2.0 * c2
    return (
        c1,
        c2,
        10.0 * rest_p - 4.0 * rest_v + 0.5 * rest_a,
        -15.0 * rest_p + 7.0 * rest_v - rest_a,
        6.0 * rest_p - 3.0 * rest_v + 0.5 * rest_a,
    )


def evaluate(
    p0: np.ndarray, c: tuple[np.ndarray, ...], h: np.ndarray, s: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position, velocity and acceleration at fractions s (a column) of the quintics with start
    positions p0, coefficients c and lengths h (a column), row by row."""
    c1, c2, c3, c4, c5 = c
    position = p0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
    rate = c1 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5)))
    curvature = 2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))
    return position, rate / h, curvature / (h * h)


# c1..c5 (rows) of the quintic through each unit end condition (columns: p0, h v0, h^2 a0, p1,
# h v1, h^2 a1) on an interval of length 1.
_UNIT_COEFFICIENTS = np.array(coefficients(1.0, *np.eye(6)))


def basis(s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The quintic's value, first and second derivative in s at fractions s (any shape), each
    as weights (shape + (6,)) on its end conditions (p0, h v0, h^2 a0, p1, h v1, h^2 a1): the
    value is weights @ conditions, the velocity the first's result / h, the acceleration the
    second's / h^2."""
    s = np.asarray(s, dtype=float)[..., None]
    k = np.arange(1, 6)
    value = (s**k) @ _UNIT_COEFFICIENTS
    value[..., 0] += 1.0  # p0 itself, outside c1..c5
    first = (k * s ** (k - 1)) @ _UNIT_COEFFICIENTS
    second = (k * (k - 1) * s ** np.maximum(k - 2, 0)) @ _UNIT_COEFFICIENTS
    return value, first, second
