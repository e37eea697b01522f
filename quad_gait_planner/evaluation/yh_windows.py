"""The feasible yh window at one per (paper fig. 10-13, section 5-2) and the NLP's choice
checked against it.

At each per the window is [min yh, max yh] for a ZMP margin [m]: max yh from the lateral peak
(eq. 21 with the per's own fig. 8 line, and with the eq. 20 fit), min yh from the swinging leg
(the smallest yh keeping the ZMP the margin inside the support triangles of phases 2-3, by scan
and bisection), and the kinematic limit (reach and joint limits) on top (``analyze_per``).
``nlp_check`` solves ``Planner.plan`` for the same command from standing and tests its
(per, yh) against the window at its per.

Units: yh, margins and limits in metres, per dimensionless, solve times in seconds; world frame
(REP 103, y to the left).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from ..gait.crawl import GaitState
from .lateral_peak import PeakFit, PeakLine, peak_line
from .periodic_cycles import CycleCache

PAPER_WINDOWS = {0.2: (0.076, 0.02), 0.4: (0.0825, math.nan), 0.8: (0.111, 0.15)}
"""The paper's quoted (min yh, max yh) [m] (section 5-2, read as cm); at per 0.4 the text only
gives 8.252 / 8.3 (the yh it picks), stored as the minimum."""


# --- (c)-(e) limits on yh and the feasible window ----------------------------------------------
def _bisect(
    predicate: Callable[[float], bool], good: float, bad: float, tolerance: float
) -> float:
    """The boundary between ``good`` (predicate true) and ``bad`` (false), to ``tolerance``;
    returns the last good value."""
    while abs(bad - good) > tolerance:
        middle = 0.5 * (good + bad)
        good, bad = (middle, bad) if predicate(middle) else (good, middle)
    return good


def kinematic_limit(
    cycles: CycleCache, per: float, upper: float, tolerance: float = 1e-4
) -> float:
    """Largest yh [m] in [0, upper] with every foot reachable and every joint within its limits
    over the cycle (assumes one boundary; 0 if even yh = 0 fails)."""
    feasible = lambda yh: cycles.evaluate(per, yh).kinematic_ok  # noqa: E731
    if feasible(upper):
        return float(upper)
    if not feasible(0.0):
        return 0.0
    return _bisect(feasible, 0.0, upper, tolerance)


@dataclass(frozen=True)
class SwingLimits:
    """Where the ZMP stays at least ``margin`` [m] inside the support triangles of phases 2-3.

    min_yh [m]: the smallest such yh (NaN when none up to the kinematic limit; 0 when yh = 0
    already satisfies it); upper_yh [m]: the largest such yh found below the kinematic limit
    (the ZMP can leave the triangle on the far side when the body leans too much); best_margin
    [m]: the best swing-phase margin seen, and best_yh [m] where.
    """

    per: float
    margin: float
    min_yh: float
    upper_yh: float
    best_margin: float
    best_yh: float


def swing_limits(
    cycles: CycleCache,
    per: float,
    margins: Sequence[float],
    upper: float,
    scan_points: int = 21,
    tolerance: float = 1e-4,
) -> tuple[SwingLimits, ...]:
    """Smallest (and largest) yh [m] in [0, upper] keeping the swing-phase margin >= each margin.

    A scan of ``scan_points`` yh brackets the boundaries, then bisection on the evaluated margin
    restricted to phases 2-3 refines them to ``tolerance`` [m] (fig. 10-13).
    """
    grid = np.linspace(0.0, upper, scan_points)
    scan = [cycles.evaluate(per, yh) for yh in grid]
    swing = np.array([e.min_swing_margin if e.reachable else -math.inf for e in scan])
    best = int(np.argmax(swing))
    results = []
    for margin in margins:
        ok = swing >= margin
        predicate = (
            lambda yh, m=margin: cycles.evaluate(per, yh).min_swing_margin >= m
        )  # noqa: E731
        if not ok.any():
            low = high = math.nan
        else:
            first, last = int(np.argmax(ok)), len(ok) - 1 - int(np.argmax(ok[::-1]))
            low = (
                0.0 if first == 0 else _bisect(predicate, grid[first], grid[first - 1], tolerance)
            )
            high = (
                grid[last]
                if last == len(grid) - 1
                else _bisect(predicate, grid[last], grid[last + 1], tolerance)
            )
        results.append(
            SwingLimits(
                per=float(per),
                margin=float(margin),
                min_yh=float(low),
                upper_yh=float(high),
                best_margin=float(swing[best]),
                best_yh=float(grid[best]),
            )
        )
    return tuple(results)


@dataclass(frozen=True)
class FeasibleWindow:
    """The paper's window [min yh, max yh] at one per and one ZMP margin [m].

    limit [m]: lateral limit minus the margin; max_yh [m]: eq. 21 with this per's own line,
    limit / slope (the exact peak reaches the limit there); max_yh_fit [m]: eq. 21 with the fitted
    f(per); min_yh [m]: from the swing phases (NaN: none); swing_upper_yh [m]: the swing phases'
    own upper end; kinematic_yh [m]: reach and joint limits.  ``feasible`` is the paper's test
    (min <= max); ``upper`` and ``feasible_all`` also respect the swing and kinematic limits.
    """

    per: float
    margin: float
    limit: float
    max_yh: float
    max_yh_fit: float
    min_yh: float
    swing_upper_yh: float
    kinematic_yh: float

    @property
    def feasible(self) -> bool:
        """min yh <= max yh (the paper's window; the lateral peak and the swing leg only)."""
        return math.isfinite(self.min_yh) and self.min_yh <= self.max_yh

    @property
    def upper(self) -> float:
        """The largest yh [m] allowed by every limit (lateral, swing, kinematic)."""
        return float(min(self.max_yh, self.swing_upper_yh, self.kinematic_yh))

    @property
    def feasible_all(self) -> bool:
        """min yh <= every upper limit."""
        return math.isfinite(self.min_yh) and self.min_yh <= self.upper

    def contains(self, yh: float, tolerance: float = 1e-4) -> bool:
        """yh [m] inside [min_yh, upper] within ``tolerance`` [m]."""
        return self.feasible_all and self.min_yh - tolerance <= yh <= self.upper + tolerance


@dataclass(frozen=True)
class PerAnalysis:
    """Everything at one per: its fig. 8 line and its window for each margin."""

    line: PeakLine
    windows: tuple[FeasibleWindow, ...]
    swing: tuple[SwingLimits, ...]
    kinematic_yh: float


def analyze_per(
    cycles: CycleCache,
    per: float,
    yhs: Sequence[float],
    margins: Sequence[float],
    fit: Optional[PeakFit] = None,
    scan_points: int = 21,
    tolerance: float = 1e-4,
) -> PerAnalysis:
    """(a), (c), (d) and (e) at one per; the fitted max yh is NaN without ``fit``."""
    line = peak_line(cycles, per, yhs)
    kinematic = kinematic_limit(cycles, per, cycles.limit, tolerance)
    swing = swing_limits(cycles, per, margins, kinematic, scan_points, tolerance)
    windows = tuple(
        FeasibleWindow(
            per=float(per),
            margin=float(m),
            limit=cycles.limit - m,
            max_yh=(cycles.limit - m) / line.slope,
            max_yh_fit=float(fit.max_yh(cycles.limit - m, per)) if fit else math.nan,
            min_yh=s.min_yh,
            swing_upper_yh=s.upper_yh,
            kinematic_yh=kinematic,
        )
        for m, s in zip(margins, swing)
    )
    return PerAnalysis(line=line, windows=windows, swing=swing, kinematic_yh=kinematic)


# --- the NLP's choice ---------------------------------------------------------------------------
@dataclass(frozen=True)
class NlpCheck:
    """Planner.plan for the same command from standing, against the window at its per.

    success, reason: the plan's; per [-], yh [m]: its solution; recheck_margin [m];
    windows: the window at the plan's per for each margin (empty when the plan failed);
    inside: per margin, whether the plan's yh lies in that window; solve_time [s].
    """

    success: bool
    reason: str
    per: float
    yh: float
    recheck_margin: float
    solve_time: float
    windows: tuple[FeasibleWindow, ...] = ()
    inside: tuple[bool, ...] = ()


def nlp_check(
    cycles: CycleCache,
    yhs: Sequence[float],
    margins: Sequence[float],
    fit: PeakFit,
    scan_points: int = 21,
    tolerance: float = 1e-4,
) -> NlpCheck:
    """Plan the command and test the solution's (per, yh) against our window at that per."""
    planner = cycles.planner
    started = time.perf_counter()
    plan = planner.plan(cycles.command, GaitState.standing(planner.robot))
    elapsed = time.perf_counter() - started
    if not plan.success:
        return NlpCheck(
            success=False,
            reason=plan.reason,
            per=plan.per,
            yh=plan.yh,
            recheck_margin=plan.recheck_margin,
            solve_time=elapsed,
        )
    at = analyze_per(cycles, plan.per, yhs, margins, fit, scan_points, tolerance)
    return NlpCheck(
        success=True,
        reason=plan.reason,
        per=plan.per,
        yh=plan.yh,
        recheck_margin=plan.recheck_margin,
        solve_time=elapsed,
        windows=at.windows,
        inside=tuple(w.contains(plan.yh) for w in at.windows),
    )
