"""The published joint trajectory's points: as few of the dense re-check's samples as keep the
quintic through them (``quintic``, as the plant and ros2_control's joint trajectory controller
interpolate) within a tolerance of the planned motion at every sample.

A crawl is smooth for most of its cycle and fast only around each swing: about 80 points follow
a 4 s cycle as closely as 401 evenly spaced ones at 100 Hz, and the message's cost (building,
serializing, delivering and taking it: most of the time from a plan to its receipt) shrinks
with its points.
"""

from __future__ import annotations

import math

import numpy as np

from . import quintic


def quintic_points(
    time: np.ndarray,
    positions: np.ndarray,
    velocities: np.ndarray,
    accelerations: np.ndarray,
    tolerance: tuple[float, float, float],
    max_spacing: float,
) -> np.ndarray:
    """Indices of the samples to keep, increasing, the first and the last included.

    time (N, increasing, evenly spaced but for any shorter last step) [s]; positions,
    velocities, accelerations (N x J); tolerance: the largest miss (angle [rad], rate [rad/s],
    acceleration [rad/s^2]) of the quintic through the kept samples at any sample;
    max_spacing [s]: kept samples start this far apart or closer (to the nearest sample).

    Bisection: an interval whose quintic misses a sample inside it is split at its middle
    sample, until every interval passes (one between neighbouring samples has none inside).
    """
    count = len(time)
    pieces = max(1, math.ceil((time[-1] - time[0]) / max_spacing - 1e-9))
    kept = np.zeros(count, dtype=bool)
    kept[np.linspace(0, count - 1, pieces + 1).round().astype(int)] = True
    # Both ends of an uneven step (a cycle's end off the sample grid) are kept, so that every
    # interval is evenly sampled: all intervals of one length share the fractions of their samples.
    steps = np.diff(time)
    uneven = np.flatnonzero(np.abs(steps - steps[0]) > 1e-9 * max(abs(steps[0]), 1.0))
    kept[uneven] = kept[uneven + 1] = True
    rows = np.flatnonzero(kept)
    start, end = rows[:-1], rows[1:]
    while len(start):
        bad = _misses(time, (positions, velocities, accelerations), tolerance, start, end)
        middle = (start[bad] + end[bad]) // 2
        kept[middle] = True
        start, end = np.concatenate([start[bad], middle]), np.concatenate([middle, end[bad]])
    return np.flatnonzero(kept)


def _misses(
    time: np.ndarray,
    motion: tuple[np.ndarray, ...],
    tolerance: tuple[float, float, float],
    start: np.ndarray,
    end: np.ndarray,
) -> np.ndarray:
    """Per evenly sampled interval (start, end): whether the quintic between its ends misses one
    of the samples strictly inside it by more than the tolerance.  Intervals of one length are
    evaluated together: the weights of their samples' fractions (``quintic.basis``) times each
    interval's end conditions."""
    positions, velocities, accelerations = motion
    miss = np.zeros(len(start), dtype=bool)
    lengths = end - start
    for length in np.unique(lengths[lengths >= 2]).tolist():
        group = np.flatnonzero(lengths == length)
        first, last = start[group], end[group]
        inside = first[:, None] + np.arange(1, length)  # intervals x samples
        h = (time[last] - time[first])[:, None, None]  # intervals x 1 x 1
        conditions = np.stack(
            [
                positions[first],
                h[:, 0] * velocities[first],
                h[:, 0] ** 2 * accelerations[first],
                positions[last],
                h[:, 0] * velocities[last],
                h[:, 0] ** 2 * accelerations[last],
            ],
            axis=1,
        )  # intervals x 6 x J
        weights = quintic.basis(np.arange(1, length) / length)
        for weight, scale, exact, limit in zip(weights, (1.0, h, h * h), motion, tolerance):
            error = np.abs(weight @ (conditions / scale) - exact[inside]).max(axis=(1, 2))
            miss[group] |= error > limit
    return miss
