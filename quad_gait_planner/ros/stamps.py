"""Seconds <-> builtin_interfaces Time and Duration, one value or a whole array at a time.

Times are seconds [s] as floats: since the clock's epoch for a Time, of elapsed time for a
Duration (e.g. time_from_start, from the trajectory's ``header.stamp``); the messages hold them
as whole seconds and nanoseconds in [0, 1e9).
"""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time


def split_seconds(seconds: float) -> tuple[int, int]:
    """(whole seconds, nanoseconds in [0, 1e9)) of ``seconds``."""
    whole = math.floor(seconds)
    nanoseconds = int(round((seconds - whole) * 1e9))
    if nanoseconds >= 1_000_000_000:
        whole, nanoseconds = whole + 1, nanoseconds - 1_000_000_000
    return int(whole), nanoseconds


def duration_msg(seconds: float) -> Duration:
    """A builtin_interfaces/Duration of ``seconds`` >= 0."""
    whole, nanoseconds = split_seconds(seconds)
    return Duration(sec=whole, nanosec=nanoseconds)


def time_msg(seconds: float) -> Time:
    """A builtin_interfaces/Time of ``seconds`` since the clock's epoch."""
    stamp = duration_msg(seconds)
    return Time(sec=stamp.sec, nanosec=stamp.nanosec)


def seconds_of(stamp) -> float:
    """Seconds of a builtin_interfaces Time or Duration."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def split_stamps(seconds: np.ndarray) -> tuple[list[int], list[int]]:
    """``split_seconds`` of every entry of a float array [s]: (whole seconds, nanoseconds)
    lists, each as a Time message's fields would hold it (``time_msg``)."""
    whole = np.floor(seconds)
    nanoseconds = np.rint((seconds - whole) * 1e9)  # rint rounds half to even, as round() does
    carry = nanoseconds >= 1e9
    whole[carry] += 1.0
    nanoseconds[carry] -= 1e9
    return whole.astype(np.int64).tolist(), nanoseconds.astype(np.int64).tolist()
