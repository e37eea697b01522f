"""What the plant reports besides its state: the events of a step (tip, slip, fall, liftoff,
touchdown) and the status of a step or run ("ok", "fell", "diverged", "stopped").

Times [s] are simulation times; legs are indices into ``LEG_NAMES`` (lf, rf, lh, rh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Optional

from ..model.robot_file import LEG_NAMES

STATUS_OK = "ok"
STATUS_FELL = "fell"
STATUS_DIVERGED = "diverged"
STATUS_STOPPED = "stopped"  # a run cut short by its ``cancel`` hook (the node is stopping)


class EventKind(str, Enum):
    """What happened.  A str enum, so ``event.kind == "tip"`` works."""

    TIP = "tip"  # a foot left the ground while the plan has it in stance
    SLIP = "slip"  # a contact's tangential force left the friction cone (onset)
    FALL = "fall"  # base height or tilt past the limit; ends a run
    LIFTOFF = "liftoff"  # a contact was released (its normal force would pull)
    TOUCHDOWN = "touchdown"  # a free foot reached the ground and became a contact


@dataclass(frozen=True)
class PlantEvent:
    """One event: its kind, time [s] (the end of the step in which it happened), the leg
    (index into LEG_NAMES; None for whole-robot events such as a fall), a readable detail and
    the number that triggered it: for liftoff and tip the normal force [N] the foot would
    have had (negative), for slip the friction ratio |f_t| / f_n [-], for touchdown the
    foot's vertical speed [m/s] (negative), for a fall the base height above the ground [m]
    or its tilt [rad] (the detail says which)."""

    kind: EventKind
    time: float
    leg: Optional[int]
    detail: str
    value: float = math.nan

    @property
    def leg_name(self) -> Optional[str]:
        """The leg's name (lf, rf, lh, rh), or None."""
        return None if self.leg is None else LEG_NAMES[self.leg]
