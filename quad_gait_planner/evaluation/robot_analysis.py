"""The paper's stability analyses (sections 5-1 and 5-2, fig. 8-16) for one of our robots.

The paper picks its two free parameters, per (the four-feet fraction of a step) and yh (the
body's lateral offset during a swing), from two separate ZMP effects:

- the body's lateral shift (phase 1, all feet down; the body moves from +yh to -yh) puts a peak
  in the lateral ZMP that grows linearly in yh and like 1 / per^2 (fig. 8, eq. 20); keeping it
  inside the lateral support edge gives the largest yh (eq. 21, fig. 9; ``lateral_peak``);
- the swinging leg (phases 2-3, three feet down) pushes the ZMP out of the support triangle
  unless the body leans far enough away from it, which gives the smallest yh (fig. 10-13;
  ``yh_windows``).

``analyze_robot`` runs both over a per grid on periodic cycles (``periodic_cycles``), checks
the NLP's solution against the windows and adds ZMP routes (fig. 14-16); the result is a frozen
``RobotAnalysis`` (``analysis_records`` turns it into plain data).

Units: metres, seconds, radians, Hz; world frame (REP 103, y to the left).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from typing import Callable, Optional, Sequence

import numpy as np

from ..gait.crawl import StepCommand
from ..planning.nlp import NlpOptions
from ..planning.planner import Planner, PlannerConfig
from .lateral_peak import PeakFit, fit_peak_model, peak_line
from .periodic_cycles import CycleCache, ZmpRoute
from .yh_windows import FeasibleWindow, NlpCheck, PerAnalysis, analyze_per, nlp_check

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
"""The step command analysed for the paper's robot and Solo-12 (length [m], height [m], speed
[m/s]); any other robot is analysed at its default command (``RobotModel.default_command``)."""

Progress = Optional[Callable[[str], None]]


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

    command: default ``DEFAULT_COMMANDS[robot]``, else the robot's default command; rate [Hz]
    of the evaluated cycles; yhs [m]: the fig. 8 grid (default ``default_yhs``); margins [m]:
    default (0, the planner's ZMP margin); plan: also solve the NLP and check its (per, yh);
    planner: reuse a built Planner (default: the paper's problem, the ZMP without foot-load rows).
    """
    started = time.perf_counter()
    say = progress or (lambda message: None)
    planner = planner or Planner(
        PlannerConfig(robot=robot, nlp=replace(NlpOptions(), min_foot_load=0.0))
    )
    command = command or DEFAULT_COMMANDS.get(robot)
    command = command or StepCommand(*planner.robot.default_command)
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
