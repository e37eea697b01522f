"""Plan one crawl-gait cycle for a step command: validate it (``command_checks``), solve the NLP
(``nlp``), re-check the solution at 1 kHz (``recheck``) and give its output.

ROS-free: the planner node and the command line both call ``Planner.plan``.  Data in, data out:
a plan starts from an explicit ``GaitState`` and returns the state where it ends (and the
solver's warm start); the only thing a Planner keeps is its cache of built NLPs.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import math
import numbers
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Any, Optional

import numpy as np

from ..gait.crawl import (
    SEQUENCES,
    GaitState,
    SampledCycle,
    StepCommand,
    cycle_segments,
    end_state,
    steers,
)
from .command_checks import CommandChecks, CommandError
from .constraints import FOOT_LOAD, RecheckOnly, check_families
from .heading import heading_state, turned_plan
from ..model.kinematics import UnreachableError, leg_geometries
from ..gait.motion import WholeBodyMotion
from .nlp import GaitNlp, NlpOptions, NlpResult
from ..model.robot_model import RobotModel, load_robot
from ..model.robot_file import LEG_NAMES, MAX_MIN_FOOT_LOAD
from .recheck import DenseRecheck
from ..gait.trajectory_points import quintic_points

DURATION_CLASS_BASE = 0.25
DURATION_CLASS_RATIO = 1.5
NLP_CACHE_SIZE = 3
"""Built NLPs a Planner keeps, keyed by (mode, step-duration class): beyond this the least
recently used one is dropped.  Each holds 25-30 MB once solved; a stream of many classes would
otherwise keep one per class and mode (a planner node grew past 600 MB), and rebuilding a dropped
one gives the same answers, ~0.7 s later.  3: a normal stream's class, its speed search and one
more; the node then stays under 300 MB (bench/bench_hostile_memory.py)."""

RECHECK_TOLERANCE = 1e-4
"""[m] How far the 1 kHz re-check may find the ZMP short of the margin, or of where every stance
foot carries min_foot_load (a share about 1e-4 of the weight), before the NLP is tightened and
solved again: the 100 Hz rows leave peaks this small between their samples."""
TURN_BISECTIONS = 6
"""Solves that find the largest feasible turn of an infeasible turning command (to 1/64)."""
TRAJECTORY_POINTS = ("adaptive", "uniform")
"""PlannerConfig.trajectory_points: how the joint trajectory's points are chosen."""


@dataclass(frozen=True)
class PlannerConfig:
    """robot: "default", "solo12" or a DH robot file; sequence: "A", "B" or "C";
    output_rate [Hz] of a plan's samples, motion and ZMP (the GaitPlan's series); recheck_rate
    [Hz] of the dense verification (a multiple of output_rate); trajectory_points: the joint
    trajectory's points, "adaptive" (``quintic_points``: the re-check's samples that keep the
    quintic through them within trajectory_tolerance (angle [rad], rate [rad/s], acceleration
    [rad/s^2]) of the planned motion at every re-check sample, at most trajectory_spacing [s]
    apart) or "uniform" (the output_rate samples); min_step_duration and max_step_duration
    [s]: the allowed T = length / (4 speed); min_length [m] and min_height [m]: the smallest
    stride and swing height worth planning; max_height_fraction: the largest swing height as a
    fraction of the standing base height; max_retries: re-solves with a tightened margin when
    the dense re-check finds a ZMP peak between constraint samples.  The constraint families
    (what the NLP and the re-check bound, and how a failure names them) are nlp.families."""

    robot: str = "default"
    sequence: str = "B"
    nlp: NlpOptions = field(default_factory=NlpOptions)
    output_rate: float = 100.0
    recheck_rate: float = 1000.0
    trajectory_points: str = "adaptive"
    # What evenly spaced 100 Hz points achieve through the quintic on the default robot's cycle.
    trajectory_tolerance: tuple[float, float, float] = (2.5e-5, 1e-2, 10.0)
    trajectory_spacing: float = 0.1
    min_step_duration: float = 0.25
    max_step_duration: float = 10.0
    min_length: float = 0.02
    min_height: float = 0.01
    max_height_fraction: float = 0.5
    max_retries: int = 2


@dataclass(frozen=True)
class GaitPlan:
    """The result of one command (see the README's JSON schema for every field's unit)."""

    command: StepCommand
    success: bool
    reason: str
    sequence: str
    per: float = math.nan
    yh: float = math.nan
    step_duration: float = math.nan
    min_margin: float = math.nan  # smallest ZMP margin at the NLP's samples [m]
    recheck_margin: float = math.nan  # smallest ZMP margin at recheck_rate [m]
    min_load_share: float = math.nan  # smallest share every stance foot can carry, recheck [-]
    solve_time: float = 0.0
    iterations: int = 0
    solver_status: str = ""
    max_feasible_speed: Optional[float] = None
    samples: Optional[SampledCycle] = None
    motion: Optional[WholeBodyMotion] = None
    trajectory: Optional[WholeBodyMotion] = None  # the joint trajectory's points (PlannerConfig)
    trajectory_stance: Optional[np.ndarray] = None  # feet in stance at those points (N x 4)
    zmp: Optional[np.ndarray] = None
    margin: Optional[np.ndarray] = None
    start_state: Optional[GaitState] = None
    end_state: Optional[GaitState] = None
    warm_start: Any = None


class Planner:
    """Plans gait cycles for one robot and sequence."""

    def __init__(self, config: PlannerConfig = PlannerConfig(), robot: RobotModel | None = None):
        if config.sequence not in SEQUENCES:
            raise ValueError(
                f"sequence: unknown sequence {config.sequence!r}; "
                f"expected one of {list(SEQUENCES)}"
            )
        for name in (
            "output_rate",
            "recheck_rate",
            "min_step_duration",
            "max_step_duration",
            "min_length",
            "min_height",
            "max_height_fraction",
            "trajectory_spacing",
        ):
            value = getattr(config, name)
            if not (isinstance(value, numbers.Real) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: must be a positive finite number, got {value!r}")
        if config.trajectory_points not in TRAJECTORY_POINTS:
            raise ValueError(
                f"trajectory_points: expected one of {TRAJECTORY_POINTS}, "
                f"got {config.trajectory_points!r}"
            )
        tolerance = config.trajectory_tolerance
        if not (
            len(tolerance) == 3
            and all(
                isinstance(value, numbers.Real) and math.isfinite(value) and value > 0
                for value in tolerance
            )
        ):
            raise ValueError(
                "trajectory_tolerance: expected 3 positive finite numbers (rad, rad/s, "
                f"rad/s^2), got {tolerance!r}"
            )
        ratio = config.recheck_rate / config.output_rate
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise ValueError(
                "recheck_rate: must be a positive multiple of output_rate, got "
                f"{config.recheck_rate} and {config.output_rate}"
            )
        if config.min_step_duration >= config.max_step_duration:
            raise ValueError(
                f"min_step_duration: {config.min_step_duration} s must be below "
                f"max_step_duration {config.max_step_duration} s"
            )
        check_families(config.nlp.families)
        self.robot = robot if robot is not None else load_robot(config.robot)
        config = replace(config, nlp=config.nlp.for_robot(self.robot))
        share = config.nlp.min_foot_load
        if not (isinstance(share, numbers.Real) and 0.0 <= share <= MAX_MIN_FOOT_LOAD):
            raise ValueError(
                f"min_foot_load: must be a share of the weight in [0, {MAX_MIN_FOOT_LOAD:g}], "
                f"got {share!r}"
            )
        self.config = config
        self.geometries = leg_geometries(self.robot)
        self._nlps: OrderedDict[tuple, GaitNlp] = OrderedDict()  # least recently used first
        self.families = {family.name: family for family in config.nlp.families}
        self.families[FOOT_LOAD.name] = FOOT_LOAD
        self._zmp_family = config.nlp.families[0]
        self.recheck = DenseRecheck(self.robot, self.geometries, config.sequence, config.nlp)
        self.command_checks = CommandChecks(self.robot, self.geometries, config)

    # --- solving -----------------------------------------------------------------------------
    def nlp(self, step_duration: float, mode: str = "plan", steering: bool = False) -> GaitNlp:
        """The built NLP whose sampling covers ``step_duration`` [s] (``steering``: the one for
        commands with a lateral stride or a turn, whose key points carry the body's yaw).

        NLPs are cached by step-duration class (upper bounds 0.25 s x 1.5^k): a class's NLP
        samples its longest step at the configured rate, so every shorter step is sampled more
        densely, and commands of similar duration share one compiled NLP.  The cache keeps the
        NLP_CACHE_SIZE most recently used (mode, class) NLPs (the least recently used is dropped),
        so that its memory is bounded whatever the stream of commands.
        """
        bound = DURATION_CLASS_BASE
        while bound < step_duration * (1 - 1e-12):
            bound *= DURATION_CLASS_RATIO
        key = (mode, round(bound, 9)) + (("steering",) if steering else ())
        if key in self._nlps:
            self._nlps.move_to_end(key)
            return self._nlps[key]
        if len(self._nlps) >= NLP_CACHE_SIZE:
            self._nlps.popitem(last=False)
            _release_freed_memory()
        nlp = GaitNlp(
            self.robot,
            self.geometries,
            self.config.sequence,
            bound,
            self.config.nlp,
            mode,
            steering,
        )
        self._nlps[key] = nlp
        return nlp

    def evaluate(
        self, command: StepCommand, state: GaitState, per: float, yh: float, rate: float
    ) -> tuple[SampledCycle, WholeBodyMotion, np.ndarray, np.ndarray]:
        """The numeric cycle at ``rate`` [Hz]: samples, joint motion, exact ZMP (N x 2) and its
        margin [m] to the support polygon (positive inside).  Raises UnreachableError when a foot
        is out of reach somewhere in the cycle."""
        dense = self.recheck.cycle(command, state, per, yh, rate)
        return dense.samples, dense.motion(self.robot), dense.zmp, dense.margin

    def _describe(
        self,
        nlp: GaitNlp,
        result: NlpResult,
        margin: float,
        command: StepCommand,
        state: GaitState,
    ) -> str:
        worst = nlp.worst_violation(result, margin)
        if worst is None:
            return f"solver status {result.status}"
        segment = cycle_segments(
            command, state, self.config.sequence, result.per, result.yh, result.step_duration
        )[worst.segment]
        when = state.time + float(segment.start) + worst.u * float(segment.duration)
        swing = (
            f", {LEG_NAMES[segment.swing_leg]} swinging"
            if segment.swing_leg is not None
            else ", four feet down"
        )
        what = self.families[worst.family].describe(
            self.robot, worst.row, worst.amount, margin=margin, share=self.config.nlp.min_foot_load
        )
        return (
            f"{what} at t = {when:.3f} s (step {segment.step + 1}, "
            f"phase {segment.phase}{swing}); solver status {result.status}"
        )

    def _violation_units(self, nlp: GaitNlp, result: NlpResult, margin: float) -> float:
        """How far a result is from feasible, in its worst family's unit (0: feasible)."""
        worst = nlp.worst_violation(result, margin)
        if worst is None:
            return 0.0
        return worst.amount / self.families[worst.family].violation_unit

    def _max_feasible_speed(
        self, command: StepCommand, state: GaitState, margin: float
    ) -> tuple[Optional[float], Optional[NlpResult]]:
        """Largest speed (same length and height) whose gait satisfies every sampled constraint,
        by minimising the step duration over [T, 3 T]; (None, None) if even 3 T fails."""
        upper = min(3.0 * command.step_duration, self.config.max_step_duration)
        if upper <= command.step_duration:
            return None, None
        nlp = self.nlp(upper, mode="speed", steering=steers(command, state))
        result = nlp.solve(
            command, state, margin, step_duration_bounds=(command.step_duration, upper)
        )
        if nlp.worst_violation(result, margin) is not None:
            return None, None
        return command.foot_travel / (4.0 * result.step_duration), result

    def _max_feasible_turn(
        self, command: StepCommand, state: GaitState, margin: float
    ) -> Optional[float]:
        """The largest turn per cycle [rad] (same sign, length, lateral stride, height and speed)
        whose gait meets every sampled constraint, to 1/2^TURN_BISECTIONS of the command's turn
        (bisection); None if none is found."""
        low, high, sign = 0.0, abs(command.turn), math.copysign(1.0, command.turn)
        for _ in range(TURN_BISECTIONS):
            middle = 0.5 * (low + high)
            try:
                trial = self.command_checks.validate(
                    replace(command, turn=sign * middle, travel=None), state
                )
            except CommandError:
                feasible = False
            else:
                nlp = self.nlp(trial.step_duration, steering=True)
                feasible = nlp.worst_violation(nlp.solve(trial, state, margin), margin) is None
            low, high = (middle, high) if feasible else (low, middle)
        return sign * low if low > 0.0 else None

    def plan(
        self,
        command: StepCommand,
        state: GaitState,
        warm_start: Any = None,
        previous: GaitPlan | None = None,
    ) -> GaitPlan:
        """Plan one cycle from ``state``.  A rejected or infeasible command gives success=False
        with the reason; nothing is raised for bad input.

        previous: a plan this planner made.  Where it is this very problem (the same command
        from a start state that differs only by where on the ground the robot stands: a robot
        walking on with one command), the answer is that plan moved on, without a solve or a
        re-check: the NLP, the re-check and the joint motion are all invariant under it.
        """
        unkept = self.recheck.unkept_buffers()
        try:
            yaw = float(getattr(state, "yaw", 0.0))
            if yaw == 0.0 or not math.isfinite(yaw):
                return self._plan(command, state, warm_start, previous)
            # Planned in the heading frame (``heading``), then turned back.
            local = heading_state(state)
            plan = self._plan(command, local, warm_start, turned_plan(previous, -yaw))
            return turned_plan(plan, yaw, start=state)
        finally:
            if self.recheck.unkept_buffers() != unkept:  # a long cycle's, now freed
                _release_freed_memory(collect=False)

    def _plan(
        self, command: StepCommand, state: GaitState, warm_start: Any, previous: GaitPlan | None
    ) -> GaitPlan:
        sequence = self.config.sequence
        try:
            command = self.command_checks.validate(command, state)
        except CommandError as error:
            return GaitPlan(command=command, success=False, reason=str(error), sequence=sequence)
        if (
            previous is not None
            and previous.success
            and previous.command == command
            and relative_start(previous.start_state) == relative_start(state)
        ):
            return _moved_on(previous, state)
        margin = self.config.nlp.zmp_margin
        extra: dict[str, float] = {}
        nlp = self.nlp(command.step_duration, steering=steers(command, state))
        total_time, total_iterations = 0.0, 0
        for attempt in range(self.config.max_retries + 1):
            result = nlp.solve(command, state, margin, warm_start, extra_margins=extra)
            total_time += result.solve_time
            total_iterations += result.iterations
            # The solver may stop short (iteration limit, a stalled line search) at a point that
            # meets every sampled constraint; the dense re-check below then decides, as for
            # any solve.
            if nlp.worst_violation(result, margin) is not None:
                speed, fastest = self._max_feasible_speed(command, state, margin)
                feasible = speed is not None and speed >= command.speed * (1 - 1e-6)
                if fastest is not None and attempt == 0 and (feasible or not result.success):
                    # The solve stalled (the commanded speed is feasible) or stopped short (at
                    # its iteration limit it can end anywhere, far from the binding constraint):
                    # solve again from the feasible point the search found, keep the less violated.
                    again = nlp.solve(
                        command,
                        state,
                        margin,
                        None,
                        extra_margins=extra,
                        initial_guess=fastest.warm_start[0],
                    )
                    total_time += again.solve_time
                    total_iterations += again.iterations
                    if self._violation_units(nlp, again, margin) <= self._violation_units(
                        nlp, result, margin
                    ):
                        result = again
                if nlp.worst_violation(result, margin) is not None:
                    reason = self._describe(nlp, result, margin, command, state)
                    suffix = (
                        f"; the largest feasible speed at this length and height is "
                        f"{speed:.4f} m/s"
                        if speed is not None
                        else "; no speed down to a third of this one is feasible"
                    )
                    if command.turn != 0.0:
                        turn = self._max_feasible_turn(command, state, margin)
                        suffix += (
                            f"; the largest feasible turn at this speed is {turn:.4f} rad"
                            if turn is not None
                            else "; no smaller turn is feasible at this speed"
                        )
                    return GaitPlan(
                        command=command,
                        success=False,
                        reason="infeasible: " + reason + suffix,
                        sequence=sequence,
                        per=result.per,
                        yh=result.yh,
                        step_duration=command.step_duration,
                        solve_time=total_time,
                        iterations=total_iterations,
                        solver_status=result.status,
                        max_feasible_speed=speed,
                        start_state=state,
                    )
            # The dense re-check: a peak between constraint samples tightens that family's
            # constraint by the amount found, and the NLP is solved again from this solution.
            try:
                dense = self.recheck.cycle(
                    command, state, result.per, result.yh, self.config.recheck_rate
                )
            except UnreachableError as error:
                return GaitPlan(
                    command=command,
                    success=False,
                    sequence=sequence,
                    start_state=state,
                    reason=f"reach: at the {self.config.recheck_rate:.0f} Hz re-check, {error}",
                )
            recheck = float(dense.margin.min())
            violation = self.recheck.violation(dense)
            # How far the ZMP falls short of where every stance foot carries min_foot_load.
            unloaded = -float(dense.load_slack.min()) if self.config.nlp.min_foot_load else 0.0
            zmp_holds = recheck >= self.config.nlp.zmp_margin - RECHECK_TOLERANCE
            if violation is None and zmp_holds and unloaded <= RECHECK_TOLERANCE:
                break
            if violation is None and zmp_holds:
                extra[FOOT_LOAD.name] = extra.get(FOOT_LOAD.name, 0.0) + unloaded + 1e-4
                what = FOOT_LOAD.describe(
                    self.robot, 0, unloaded, share=self.config.nlp.min_foot_load
                )
                at = dense.samples.time[int(np.argmin(dense.load_slack))]
                description = f"{what} at t = {at:.3f} s"
            elif violation is not None:
                family, amount, description = violation
                if isinstance(family.aggregation, RecheckOnly):
                    # No NLP row to tighten: the gait's variables do not move this family's rows.
                    return GaitPlan(
                        command=command,
                        success=False,
                        sequence=sequence,
                        start_state=state,
                        reason=f"infeasible at the {self.config.recheck_rate:.0f} Hz re-check: "
                        f"{description}",
                    )
                extra[family.name] = extra.get(family.name, 0.0) + amount + 1e-4
            else:
                shortfall = self.config.nlp.zmp_margin - recheck
                what = self._zmp_family.describe(
                    self.robot, 0, shortfall, margin=self.config.nlp.zmp_margin
                )
                description = (
                    f"{what} at t = {dense.samples.time[int(np.argmin(dense.margin))]:.3f} s"
                )
                margin += shortfall + 1e-4
            warm_start = result.warm_start
        else:
            return GaitPlan(
                command=command,
                success=False,
                sequence=sequence,
                start_state=state,
                reason=f"infeasible at the {self.config.recheck_rate:.0f} Hz re-check after "
                f"{self.config.max_retries} re-solves: {description}",
            )
        step = int(round(self.config.recheck_rate / self.config.output_rate))
        last = len(dense.samples.time) - 1
        keep = np.append(np.arange(0, last, step), last)  # the cycle's end always included
        motion = trajectory = dense.motion(self.robot, keep)
        points = keep
        if self.config.trajectory_points == "adaptive":
            points = quintic_points(
                dense.samples.time,
                dense.joints,
                dense.rates,
                dense.accelerations,
                self.config.trajectory_tolerance,
                self.config.trajectory_spacing,
            )
            trajectory = dense.motion(self.robot, points)
        return GaitPlan(
            command=command,
            success=True,
            reason="ok",
            sequence=sequence,
            per=result.per,
            yh=result.yh,
            step_duration=command.step_duration,
            min_margin=result.min_margin,
            recheck_margin=recheck,
            min_load_share=float(dense.load_share.min()),
            solve_time=total_time,
            iterations=total_iterations,
            solver_status=result.status,
            samples=_subsample(dense.samples, keep),
            motion=motion,
            trajectory=trajectory,
            trajectory_stance=dense.samples.stance[points],
            zmp=dense.zmp[keep],
            margin=dense.margin[keep],
            start_state=state,
            end_state=end_state(command, state, sequence, result.per, result.yh),
            warm_start=result.warm_start,
        )


def _release_freed_memory(collect: bool = True) -> None:
    """Collect a dropped NLP's reference cycles (``collect``) and hand glibc's freed heap back to
    the system (malloc_trim; without it the process keeps the freed pages: a planner node over a
    hostile stream 375 MB instead of 314 MB); no-op without glibc."""
    if collect:
        gc.collect()
    name = ctypes.util.find_library("c")
    if name is None:
        return
    try:
        ctypes.CDLL(name).malloc_trim(0)
    except (OSError, AttributeError):
        pass


def relative_start(state: GaitState) -> tuple:
    """What of a start state a plan depends on: all of it but the robot's place on the ground
    (margins to the support polygons and the legs' kinematics are relative), rounded to 1e-9 m
    (floating-point sums of strides differ in the last digits)."""
    body = np.asarray(state.body_position, dtype=float)
    feet = np.asarray(state.feet, dtype=float) - [body[0], body[1], 0.0]
    numbers = np.concatenate(
        [
            [body[2]],
            state.body_velocity,
            state.body_acceleration,
            feet.ravel(),
            [state.yaw, state.yaw_rate, state.yaw_acceleration],
        ]
    )
    return tuple(np.round(numbers, 9).tolist())


def _moved_on(plan: GaitPlan, state: GaitState) -> GaitPlan:
    """``plan`` started from ``state`` instead of its own start state: every position moved by the
    difference of the two body positions on the ground, every time by that of the two starts."""
    shift = np.asarray(state.body_position[:2], dtype=float) - np.asarray(
        plan.start_state.body_position[:2]
    )
    delay = state.time - plan.start_state.time
    on_ground = np.append(shift, 0.0)

    def moved(points: np.ndarray) -> np.ndarray:
        return points + on_ground

    def moved_motion(motion: WholeBodyMotion) -> WholeBodyMotion:
        q = motion.q.copy()
        q[:, :2] += shift  # the free flyer's x and y
        return WholeBodyMotion(motion.time + delay, q, motion.v, motion.a)

    samples = replace(
        plan.samples,
        time=plan.samples.time + delay,
        body_position=moved(plan.samples.body_position),
        foot_position=moved(plan.samples.foot_position),
    )
    end = plan.end_state
    return replace(
        plan,
        solve_time=0.0,
        iterations=0,
        samples=samples,
        motion=moved_motion(plan.motion),
        trajectory=moved_motion(plan.trajectory),
        zmp=plan.zmp + shift,
        start_state=state,
        end_state=replace(
            end,
            body_position=moved(end.body_position),
            feet=moved(end.feet),
            time=end.time + delay,
        ),
    )


def _subsample(sampled: SampledCycle, keep: np.ndarray) -> SampledCycle:
    return SampledCycle(
        **{
            name: None if getattr(sampled, name) is None else getattr(sampled, name)[keep]
            for name in SampledCycle.__dataclass_fields__
        }
    )
