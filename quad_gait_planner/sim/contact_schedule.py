"""The plan's contact schedule as the plant reads it: which feet the plan has in stance at a
given time (for the online feed-forward's load and for telling a tip from a planned liftoff).

Units: time [s]; legs in ``LEG_NAMES`` order (lf, rf, lh, rh).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .validation import sample_times


@dataclass(frozen=True, eq=False)
class ContactSchedule:
    """The planned stance of each foot: time [s] (N, strictly increasing) and stance (N x 4
    bool, LEG_NAMES order), e.g. a plan's ``samples.time`` and ``samples.stance``.

    Between samples a foot counts as planned stance only when both neighbouring samples say
    so: a transition interval counts as swing, so a foot released anywhere inside the
    interval of a planned liftoff (whose exact time the samples do not hold) is not a tip.
    Before the first sample the first row holds, after the last the last row.
    """

    time: np.ndarray
    stance: np.ndarray

    def __post_init__(self) -> None:
        times = sample_times(self.time, "time")
        stance = np.array(self.stance)
        if stance.shape != (times.shape[0], 4):
            raise ValueError(f"stance: expected shape {times.shape[0]} x 4, got {stance.shape}")
        if stance.dtype != bool:
            if not np.all(np.isin(stance, (0, 1))):
                raise ValueError("stance: must be booleans (or 0/1)")
            stance = stance.astype(bool)
        stance.flags.writeable = False
        object.__setattr__(self, "time", times)
        object.__setattr__(self, "stance", stance)

    @classmethod
    def from_samples(cls, samples: Any) -> "ContactSchedule":
        """From a ``gait.SampledCycle`` (or anything with .time and .stance)."""
        return cls(np.asarray(samples.time), np.asarray(samples.stance))

    def stance_at(self, times: np.ndarray) -> np.ndarray:
        """Planned stance (M x 4 bool) at ``times`` [s] (M)."""
        t = np.asarray(times, dtype=float)
        last = len(self.time) - 1
        after = np.clip(np.searchsorted(self.time, t, side="left"), 0, last)
        before = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, last)
        return self.stance[before] & self.stance[after]
