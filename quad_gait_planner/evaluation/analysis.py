"""The paper's stability analyses (sections 5-1 and 5-2, fig. 8-16) for our robots and gait.

The paper picks its two free parameters, per (the four-feet fraction of a step) and yh (the
body's lateral offset during a swing), from two separate ZMP effects:

- the body's lateral shift (phase 1, all feet down; the body moves from +yh to -yh) puts a peak
  in the lateral ZMP that grows linearly in yh and like 1 / per^2 (fig. 8, eq. 20); keeping it
  inside the lateral support edge gives the largest yh (eq. 21, fig. 9);
- the swinging leg (phases 2-3, three feet down) pushes the ZMP out of the support triangle
  unless the body leans far enough away from it, which gives the smallest yh (fig. 10-13).

Here every number comes from the exact multibody ZMP of ``Planner.evaluate`` on a *periodic*
cycle (``periodic_state``: the body starts at +yh from the feet's mid-line and moves at the mean
speed, so steps 1 and 3 both shift by 2 yh, like the paper's "from yh1 to -yh1").  The
cart-table ZMP of the same motion is kept beside it.  Data in, data out: every function takes a
``CycleCache`` (planner, command, rate and a memo of evaluated cycles) and returns frozen values.

Units: metres, seconds, radians; world frame (REP 103, y to the left).  Leg names as LEG_NAMES;
the paper's leg numbers are not used.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from ..gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from ..model.kinematics import leg_reach_residuals
from ..planning.planner import Planner, PlannerConfig
from ..model.robot_model import RobotModel
from ..gait.support_polygon import SupportPolygon
from ..gait.zmp import zmp_trajectory

PAPER_A = 0.701005
"""The paper's eq. 20 constant term [-] (its robot, its step duration)."""
PAPER_B = 0.319713
"""The paper's eq. 20 coefficient of 1 / per^2 [-]."""
PAPER_LIMIT = 0.25
"""The paper's lateral limit "y = 25" read as centimetres, i.e. 0.25 m [m] (its support edge)."""
PAPER_WINDOWS = {0.2: (0.076, 0.02), 0.4: (0.0825, math.nan), 0.8: (0.111, 0.15)}
"""The paper's quoted (min yh, max yh) [m] (section 5-2, read as cm); at per 0.4 the text only
gives 8.252 / 8.3 (the yh it picks), stored as the minimum."""

FIGURE_PERS = (0.2, 0.4, 0.6, 0.8)
"""The per values of the paper's fig. 8 and of the window table."""
CURVE_PERS = tuple(round(0.15 + 0.05 * k, 2) for k in range(16))
"""The per grid [-] of the max-yh and min-yh curves (fig. 9 and 13): 0.15 to 0.90."""

DEFAULT_COMMANDS = {
    "default": StepCommand(length=0.2, height=0.05, speed=0.05),
    # Half the stride of the default robot at a step of 0.625 s: the suggested 0.05 m/s is
    # infeasible for the NLP (it reports 0.042 m/s as the fastest at this length and height).
    "solo12": StepCommand(length=0.1, height=0.04, speed=0.04),
}
"""The step command analysed for each robot (length [m], height [m], speed [m/s])."""

Progress = Optional[Callable[[str], None]]


# --- one cycle ---------------------------------------------------------------------------------
def periodic_state(robot: RobotModel, command: StepCommand, yh: float) -> GaitState:
    """The start of a steady-state cycle: the standing feet, the body at +yh [m] from the feet's
    mid-line (where the previous cycle's last step left it), moving forward at the mean speed
    length / (4 T) with no acceleration.  With sequence B the cycle's steps 1 and 3 (lh and rh)
    then each shift the body by 2 yh."""
    standing = GaitState.standing(robot)
    mid_line = float(np.mean(standing.feet[:, 1]))
    position = standing.body_position.copy()
    position[1] = mid_line + yh
    velocity = np.array([command.length / (4.0 * command.step_duration), 0.0, 0.0])
    return GaitState(
        body_position=position,
        body_velocity=velocity,
        body_acceleration=np.zeros(3),
        feet=standing.feet.copy(),
    )


def lateral_limit(state: GaitState) -> float:
    """Distance [m] from the feet's mid-line to the nearer lateral support edge (the line of the
    left or right feet): the paper's "y = 25" for its robot, 0.25 m for our default robot."""
    y = np.asarray(state.feet, dtype=float)[:, 1]
    mid_line = float(np.mean(y))
    return float(min(np.max(y) - mid_line, mid_line - np.min(y)))


@dataclass(frozen=True)
class CycleEvaluation:
    """One periodic cycle at (per [-], yh [m]).

    reachable: every foot within reach at every sample (if not, the numbers below are NaN);
    joint_excess [rad]: largest joint-limit violation (<= 0 when within limits);
    peak_lateral, peak_lateral_cart [m]: max |ZMP_y - mid-line| during phase 1 of the shifting
    steps, exact and cart-table; min_shift_margin [m]: smallest support-polygon margin there;
    min_swing_margin [m]: smallest margin during the swing phases 2-3 of all four steps;
    min_margin [m]: over the whole cycle.
    """

    per: float
    yh: float
    reachable: bool
    joint_excess: float = math.nan
    peak_lateral: float = math.nan
    peak_lateral_cart: float = math.nan
    min_shift_margin: float = math.nan
    min_swing_margin: float = math.nan
    min_margin: float = math.nan

    @property
    def kinematic_ok(self) -> bool:
        """Reachable and within the joint limits."""
        return self.reachable and self.joint_excess <= 1e-9


@dataclass(frozen=True)
class ZmpRoute:
    """A cycle's ZMP route with its support polygons (fig. 14-16).

    per [-], yh [m]; time [s] (N); zmp, zmp_cart (N x 2) [m]; body (N x 2) [m]: body x, y;
    margin (N) [m]; step (N, 0-based), phase (N, 1-3); mid_line [m]; limit [m];
    polygons: one (step, phase, vertices (k x 2) [m]) per phase, counter-clockwise.
    """

    per: float
    yh: float
    time: np.ndarray
    zmp: np.ndarray
    zmp_cart: np.ndarray
    body: np.ndarray
    margin: np.ndarray
    step: np.ndarray
    phase: np.ndarray
    mid_line: float
    limit: float
    polygons: tuple[tuple[int, int, np.ndarray], ...]


class CycleCache:
    """Evaluates periodic cycles of one planner, command and sample rate [Hz], memoised by
    (per, yh) (the memo only saves time: an entry never changes)."""

    def __init__(self, planner: Planner, command: StepCommand, rate: float):
        if not rate > 0.0:
            raise ValueError(f"rate: must be positive [Hz], got {rate}")
        self.planner = planner
        self.command = command
        self.rate = float(rate)
        self.limit = lateral_limit(periodic_state(planner.robot, command, 0.0))
        self._memo: dict[tuple[float, float], CycleEvaluation] = {}

    @property
    def evaluations(self) -> int:
        """How many distinct cycles have been evaluated."""
        return len(self._memo)

    def _sample(self, per: float, yh: float):
        state = periodic_state(self.planner.robot, self.command, yh)
        sampled = sample_cycle(
            cycle_segments(self.command, state, self.planner.config.sequence, per, yh),
            state.time,
            self.rate,
        )
        return state, sampled

    def _reachable(self, sampled) -> bool:
        relative = sampled.foot_position - sampled.body_position[:, None, :]
        for leg, geometry in enumerate(self.planner.geometries):
            residuals = leg_reach_residuals(geometry, relative[:, leg, :].T)
            if min(float(np.min(r)) for r in residuals) < 0.0:
                return False
        return True

    def _full(self, per: float, yh: float):
        """(state, sampled, motion, exact ZMP, margin) or None when a foot is out of reach."""
        state, sampled = self._sample(per, yh)
        # Checked first: beyond reach the compiled IK gives NaN and evaluate fails on the polygon.
        if not self._reachable(sampled):
            return None
        sampled, motion, zmp, margin = self.planner.evaluate(
            self.command, state, per, yh, self.rate
        )
        return state, sampled, motion, zmp, margin

    def evaluate(self, per: float, yh: float) -> CycleEvaluation:
        """The scalar summary of the periodic cycle at (per, yh [m])."""
        key = (round(float(per), 12), round(float(yh), 12))
        if key in self._memo:
            return self._memo[key]
        full = self._full(per, yh)
        if full is None:
            result = CycleEvaluation(per=per, yh=yh, reachable=False)
        else:
            state, sampled, motion, zmp, margin = full
            robot = self.planner.robot
            mid_line = float(np.mean(np.asarray(state.feet)[:, 1]))
            joints = motion.q[:, robot.joint_q_indices()]
            excess = float(
                np.max(np.maximum(robot.lower_limit - joints, joints - robot.upper_limit))
            )
            shifting = _shifting_mask(sampled)
            swing = sampled.phase >= 2
            cart = zmp_trajectory(
                robot,
                motion.q[shifting],
                motion.v[shifting],
                motion.a[shifting],
                method="cart_table",
            )
            result = CycleEvaluation(
                per=per,
                yh=yh,
                reachable=True,
                joint_excess=excess,
                peak_lateral=float(np.max(np.abs(zmp[shifting, 1] - mid_line))),
                peak_lateral_cart=float(np.max(np.abs(cart[:, 1] - mid_line))),
                min_shift_margin=float(np.min(margin[shifting])),
                min_swing_margin=float(np.min(margin[swing])),
                min_margin=float(np.min(margin)),
            )
        self._memo[key] = result
        return result

    def route(self, per: float, yh: float) -> ZmpRoute:
        """The full ZMP route of the periodic cycle at (per, yh [m]); ValueError if unreachable."""
        full = self._full(per, yh)
        if full is None:
            raise ValueError(f"yh: {yh:.4f} m at per {per:.2f} puts a foot out of reach")
        state, sampled, motion, zmp, margin = full
        cart = zmp_trajectory(
            self.planner.robot, motion.q, motion.v, motion.a, method="cart_table"
        )
        polygons = []
        for step, phase in sorted(set(zip(sampled.step.tolist(), sampled.phase.tolist()))):
            first = int(np.flatnonzero((sampled.step == step) & (sampled.phase == phase))[0])
            points = sampled.foot_position[first][sampled.stance[first]][:, :2]
            polygons.append((step, phase, SupportPolygon.from_points(points).vertices.copy()))
        return ZmpRoute(
            per=per,
            yh=yh,
            time=sampled.time,
            zmp=zmp,
            zmp_cart=cart,
            body=sampled.body_position[:, :2].copy(),
            margin=margin,
            step=sampled.step,
            phase=sampled.phase,
            mid_line=float(np.mean(np.asarray(state.feet)[:, 1])),
            limit=self.limit,
            polygons=tuple(polygons),
        )


def _shifting_mask(sampled) -> np.ndarray:
    """Samples of phase 1 in the steps whose phase 1 moves the body sideways."""
    mask = np.zeros(len(sampled.time), dtype=bool)
    for step in np.unique(sampled.step):
        chosen = (sampled.step == step) & (sampled.phase == 1)
        y = sampled.body_position[chosen, 1]
        if len(y) and float(np.max(y) - np.min(y)) > 1e-9:
            mask |= chosen
    if not mask.any():  # yh = 0: no shift, so the "shift" phases are all phase-1 samples
        mask = sampled.phase == 1
    return mask


# --- (a) peak lateral ZMP against yh ----------------------------------------------------------
def _line_through_origin(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(slope, R^2) of y = slope x by least squares; R^2 = 1 - SS_res / SS_tot about the mean
    (the stricter, centred form)."""
    slope = float(x @ y / (x @ x))
    residual = y - slope * x
    total = float(np.sum((y - np.mean(y)) ** 2))
    r2 = 1.0 - float(residual @ residual) / total if total > 0.0 else math.nan
    return slope, r2


@dataclass(frozen=True)
class PeakLine:
    """Peak lateral ZMP against yh at one per (a line of fig. 8).

    per [-]; yh [m]; peak, peak_cart [m] (exact and cart-table, NaN where unreachable);
    slope, slope_cart [-]: the line through the origin, f(per) of eq. 21; r2, r2_cart: its R^2.
    """

    per: float
    yh: tuple[float, ...]
    peak: tuple[float, ...]
    peak_cart: tuple[float, ...]
    slope: float
    r2: float
    slope_cart: float
    r2_cart: float


def peak_line(cycles: CycleCache, per: float, yhs: Sequence[float]) -> PeakLine:
    """Sweep yh [m] (> 0) at fixed per and fit peak = f(per) yh."""
    evaluations = [cycles.evaluate(per, yh) for yh in yhs]
    peak = np.array([e.peak_lateral for e in evaluations])
    cart = np.array([e.peak_lateral_cart for e in evaluations])
    ok = np.isfinite(peak)
    x = np.asarray(yhs, dtype=float)
    if ok.sum() < 2:
        raise ValueError(f"yhs: fewer than two reachable yh at per {per}")
    slope, r2 = _line_through_origin(x[ok], peak[ok])
    slope_cart, r2_cart = _line_through_origin(x[ok], cart[ok])
    return PeakLine(
        per=float(per),
        yh=tuple(map(float, x)),
        peak=tuple(map(float, peak)),
        peak_cart=tuple(map(float, cart)),
        slope=slope,
        r2=r2,
        slope_cart=slope_cart,
        r2_cart=r2_cart,
    )


# --- (b) the fit of eq. 20 --------------------------------------------------------------------
@dataclass(frozen=True)
class PeakFit:
    """ZMP_max = (a + b / per^2) yh, least squares over every (per, yh) point (eq. 20).

    a [-]: the static part (the COM's offset at the peak, as a fraction of yh); b [-]: the
    inertial part, which scales like z_com / (g T^2); r2: centred R^2 over all points;
    max_relative_error [-]: worst |fit - peak| / peak; points: how many were fitted;
    source: "exact" or "cart_table".
    """

    a: float
    b: float
    r2: float
    max_relative_error: float
    points: int
    source: str = "exact"

    def factor(self, per: float | np.ndarray) -> float | np.ndarray:
        """f(per) = a + b / per^2 [-]."""
        return self.a + self.b / np.asarray(per, dtype=float) ** 2

    def max_yh(self, limit: float, per: float | np.ndarray) -> float | np.ndarray:
        """Eq. 21: Max(yh) = limit / f(per) [m], for a lateral limit [m]."""
        return limit / self.factor(per)


PAPER_FIT = PeakFit(
    a=PAPER_A, b=PAPER_B, r2=math.nan, max_relative_error=math.nan, points=0, source="paper"
)


def fit_peak_model(lines: Sequence[PeakLine], source: str = "exact") -> PeakFit:
    """Fit eq. 20 to the exact (source="exact") or cart-table ("cart_table") peaks of ``lines``."""
    rows, values = [], []
    for line in lines:
        peaks = line.peak if source == "exact" else line.peak_cart
        for yh, peak in zip(line.yh, peaks):
            if math.isfinite(peak):
                rows.append((yh, yh / line.per**2))
                values.append(peak)
    if len(values) < 3:
        raise ValueError("lines: fewer than three reachable points to fit")
    matrix, target = np.array(rows), np.array(values)
    (a, b), *_ = np.linalg.lstsq(matrix, target, rcond=None)
    fitted = matrix @ np.array([a, b])
    r2 = 1.0 - float(np.sum((target - fitted) ** 2)) / float(np.sum((target - target.mean()) ** 2))
    return PeakFit(
        a=float(a),
        b=float(b),
        r2=r2,
        max_relative_error=float(np.max(np.abs(fitted - target) / target)),
        points=len(values),
        source=source,
    )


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


# --- everything for one robot -----------------------------------------------------------------
def route_choices(
    windows: Sequence[FeasibleWindow], limit: float
) -> tuple[tuple[float, float], ...]:
    """The (per, yh) of the route plots, like fig. 14-16: per 0.2 at 0.08 and 0.2 of the lateral
    limit (0.02 and 0.05 m on the default robot), per 0.4 in the middle of its window, per 0.8 at
    a third and two thirds of its window.  ``windows``: the windows to use at per 0.4 and 0.8
    (``analyze_robot`` passes the largest margin's window that is feasible, else margin 0's)."""
    by_per = {round(w.per, 6): w for w in windows}
    choices = [(0.2, round(0.08 * limit, 4)), (0.2, round(0.2 * limit, 4))]
    for per, fractions in ((0.4, (0.5,)), (0.8, (1 / 3, 2 / 3))):
        window = by_per.get(per)
        if window is None:
            continue
        if window.feasible_all:
            low, high = window.min_yh, window.upper
        else:  # no window: show where it would be, between the two limits
            low = window.min_yh if math.isfinite(window.min_yh) else 0.0
            high = min(window.max_yh, window.kinematic_yh)
        choices.extend((per, round(low + f * (high - low), 4)) for f in fractions)
    return tuple(choices)


@dataclass(frozen=True)
class RobotAnalysis:
    """The whole analysis of one robot and command.

    robot, command; rate [Hz]; limit [m] (lateral support edge from the mid-line); margins [m];
    pers: the per analyses (figure pers and curve pers, sorted); fit, fit_cart: eq. 20 over the
    figure pers' lines (exact and cart-table); nlp: the planner's solution checked (or None);
    routes: ZMP routes (fig. 14-16); evaluations: cycles evaluated; runtime [s].
    """

    robot: str
    command: StepCommand
    rate: float
    limit: float
    margins: tuple[float, ...]
    pers: tuple[PerAnalysis, ...]
    fit: PeakFit
    fit_cart: PeakFit
    nlp: Optional[NlpCheck]
    routes: tuple[ZmpRoute, ...]
    evaluations: int
    runtime: float
    figure_pers: tuple[float, ...] = FIGURE_PERS

    def at(self, per: float) -> PerAnalysis:
        """The analysis at ``per`` (KeyError if it was not analysed)."""
        for item in self.pers:
            if abs(item.line.per - per) < 1e-9:
                return item
        raise KeyError(f"per {per} was not analysed")

    def window(self, per: float, margin: float) -> FeasibleWindow:
        """The window at ``per`` for ``margin`` [m]."""
        for window in self.at(per).windows:
            if abs(window.margin - margin) < 1e-12:
                return window
        raise KeyError(f"margin {margin} was not analysed")


def default_yhs(limit: float, count: int = 8) -> tuple[float, ...]:
    """The fig. 8 yh grid [m]: 4 % to 32 % of the lateral limit (0.01-0.08 m on the default
    robot), i.e. up to past every per's max yh except the largest pers'."""
    return tuple(round(limit * 0.04 * (k + 1), 6) for k in range(count))


def analyze_robot(
    robot: str = "default",
    command: Optional[StepCommand] = None,
    rate: float = 200.0,
    figure_pers: Sequence[float] = FIGURE_PERS,
    curve_pers: Sequence[float] = CURVE_PERS,
    yhs: Optional[Sequence[float]] = None,
    margins: Optional[Sequence[float]] = None,
    plan: bool = True,
    routes: bool = True,
    scan_points: int = 21,
    tolerance: float = 1e-4,
    planner: Optional[Planner] = None,
    progress: Progress = None,
) -> RobotAnalysis:
    """Run (a)-(f) for one robot.

    command: default ``DEFAULT_COMMANDS[robot]``; rate [Hz] of the evaluated cycles; yhs [m]: the
    fig. 8 grid (default ``default_yhs``); margins [m]: default (0, the planner's ZMP margin);
    plan: also solve the NLP and check its (per, yh); planner: reuse a built Planner.
    """
    started = time.perf_counter()
    say = progress or (lambda message: None)
    planner = planner or Planner(PlannerConfig(robot=robot))
    command = command or DEFAULT_COMMANDS[robot]
    margins = tuple(margins) if margins is not None else (0.0, planner.config.nlp.zmp_margin)
    cycles = CycleCache(planner, command, rate)
    yhs = tuple(yhs) if yhs is not None else default_yhs(cycles.limit)
    say(
        f"{robot}: command length {command.length} m, height {command.height} m, speed "
        f"{command.speed} m/s (T = {command.step_duration:.3f} s), "
        f"lateral limit {cycles.limit:.4f} m"
    )

    lines = []
    for per in figure_pers:
        lines.append(peak_line(cycles, per, yhs))
        say(f"  (a) per {per:.2f}: peak = {lines[-1].slope:.4f} yh (R^2 {lines[-1].r2:.6f})")
    fit = fit_peak_model(lines, "exact")
    fit_cart = fit_peak_model(lines, "cart_table")
    say(
        f"  (b) fit: a = {fit.a:.4f}, b = {fit.b:.4f}, R^2 = {fit.r2:.6f} "
        f"(cart-table a = {fit_cart.a:.4f}, b = {fit_cart.b:.4f})"
    )

    all_pers = sorted({round(float(p), 6) for p in (*figure_pers, *curve_pers)})
    analyses = []
    for index, per in enumerate(all_pers):
        analyses.append(analyze_per(cycles, per, yhs, margins, fit, scan_points, tolerance))
        windows = ", ".join(
            f"m={w.margin:.2f}: [{w.min_yh:.4f}, {w.max_yh:.4f}]{'' if w.feasible else ' empty'}"
            for w in analyses[-1].windows
        )
        say(
            f"  (c-e) per {per:.2f} ({index + 1}/{len(all_pers)}): {windows}; "
            f"kinematic {analyses[-1].kinematic_yh:.4f} m; {cycles.evaluations} cycles so far"
        )

    nlp = None
    if plan:
        say("  (e) solving the NLP (the first solve of a step-duration class may compile C code)")
        nlp = nlp_check(cycles, yhs, margins, fit, scan_points, tolerance)
        say(
            f"      plan: success {nlp.success}, per {nlp.per:.4f}, yh {nlp.yh:.4f} m, "
            f"inside {nlp.inside} ({nlp.solve_time:.1f} s)"
            f"{'' if nlp.success else ': ' + nlp.reason}"
        )

    route_list = []
    if routes:
        picked = []
        for per in (0.4, 0.8):
            if any(abs(a.line.per - per) < 1e-9 for a in analyses):
                item = next(a for a in analyses if abs(a.line.per - per) < 1e-9)
                feasible = [w for w in item.windows if w.feasible_all]
                picked.append(feasible[-1] if feasible else item.windows[0])
        for per, yh in route_choices(picked, cycles.limit):
            route_list.append(cycles.route(per, yh))
            say(
                f"  (f) route per {per:.2f}, yh {yh:.4f} m: smallest margin "
                f"{float(np.min(route_list[-1].margin)):+.4f} m"
            )

    return RobotAnalysis(
        robot=robot,
        command=command,
        rate=rate,
        limit=cycles.limit,
        margins=margins,
        pers=tuple(analyses),
        fit=fit,
        fit_cart=fit_cart,
        nlp=nlp,
        routes=tuple(route_list),
        evaluations=cycles.evaluations,
        runtime=time.perf_counter() - started,
        figure_pers=tuple(float(p) for p in figure_pers),
    )


# --- plain data for JSON / CSV ------------------------------------------------------------------
def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def window_record(window: FeasibleWindow) -> dict:
    """A window as a flat dict (NaN -> None), with its derived fields."""
    return {
        "per": window.per,
        "margin": window.margin,
        "limit": window.limit,
        "min_yh": _number(window.min_yh),
        "max_yh": _number(window.max_yh),
        "max_yh_fit": _number(window.max_yh_fit),
        "swing_upper_yh": _number(window.swing_upper_yh),
        "kinematic_yh": _number(window.kinematic_yh),
        "upper": _number(window.upper),
        "feasible": window.feasible,
        "feasible_all": window.feasible_all,
    }


def analysis_record(analysis: RobotAnalysis) -> dict:
    """Every number of a RobotAnalysis as JSON-ready plain data (units: m, s, Hz; NaN -> None)."""

    def fit_record(fit: PeakFit) -> dict:
        return {
            "a": fit.a,
            "b": fit.b,
            "r2": _number(fit.r2),
            "max_relative_error": _number(fit.max_relative_error),
            "points": fit.points,
            "source": fit.source,
        }

    nlp = None
    if analysis.nlp is not None:
        n = analysis.nlp
        nlp = {
            "success": n.success,
            "reason": n.reason,
            "per": _number(n.per),
            "yh": _number(n.yh),
            "recheck_margin": _number(n.recheck_margin),
            "solve_time": n.solve_time,
            "windows": [window_record(w) for w in n.windows],
            "inside": list(n.inside),
        }
    return {
        "robot": analysis.robot,
        "command": {
            "length": analysis.command.length,
            "height": analysis.command.height,
            "speed": analysis.command.speed,
            "step_duration": analysis.command.step_duration,
        },
        "rate": analysis.rate,
        "lateral_limit": analysis.limit,
        "margins": list(analysis.margins),
        "fit": fit_record(analysis.fit),
        "fit_cart_table": fit_record(analysis.fit_cart),
        "paper_fit": {"a": PAPER_A, "b": PAPER_B, "limit": PAPER_LIMIT},
        "lines": [
            {
                "per": p.line.per,
                "yh": list(p.line.yh),
                "peak": [_number(v) for v in p.line.peak],
                "peak_cart_table": [_number(v) for v in p.line.peak_cart],
                "slope": p.line.slope,
                "r2": _number(p.line.r2),
                "slope_cart_table": p.line.slope_cart,
                "r2_cart_table": _number(p.line.r2_cart),
            }
            for p in analysis.pers
        ],
        "swing": [
            {
                "per": s.per,
                "margin": s.margin,
                "min_yh": _number(s.min_yh),
                "upper_yh": _number(s.upper_yh),
                "best_margin": _number(s.best_margin),
                "best_yh": s.best_yh,
            }
            for p in analysis.pers
            for s in p.swing
        ],
        "windows": [window_record(w) for p in analysis.pers for w in p.windows],
        "nlp": nlp,
        "routes": [
            {
                "per": r.per,
                "yh": r.yh,
                "min_margin": float(np.min(r.margin)),
                "min_swing_margin": float(np.min(r.margin[r.phase >= 2])),
                "peak_lateral": float(np.max(np.abs(r.zmp[:, 1] - r.mid_line))),
            }
            for r in analysis.routes
        ],
        "evaluations": analysis.evaluations,
        "runtime": analysis.runtime,
    }
