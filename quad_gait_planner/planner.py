"""Plan one crawl-gait cycle for a step command: validate, solve the NLP, re-check at 1 kHz.

ROS-free: the planner node and the command line both call ``Planner.plan``.  Data in, data out:
a plan starts from an explicit ``GaitState`` and returns the state where it ends (and the
solver's warm start); the only thing a Planner keeps is its cache of built NLPs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

from .gait import (SEQUENCES, GaitState, SampledCycle, StepCommand, cycle_segments, end_state,
                   sample_cycle)
from .kinematics import UnreachableError, leg_geometries, leg_reach_residuals
from .motion import WholeBodyMotion, whole_body_motion
from .nlp import GaitNlp, NlpOptions, NlpResult
from .robot_model import RobotModel, load_robot
from .robot_spec import LEG_NAMES
from .support_polygon import SupportPolygon
from .zmp import zmp_trajectory


class CommandError(ValueError):
    """A step command rejected before any solve; the message names the field and the limit."""


@dataclass(frozen=True)
class PlannerConfig:
    """robot: "default", "solo12" or a DH robot file; sequence: "A", "B" or "C";
    output_rate [Hz] of the published trajectory; recheck_rate [Hz] of the dense verification
    (a multiple of output_rate); min_step_duration and max_step_duration [s]: the allowed
    T = length / (4 speed); max_retries: re-solves with a tightened margin when the dense
    re-check finds a ZMP peak between constraint samples."""

    robot: str = "default"
    sequence: str = "B"
    nlp: NlpOptions = field(default_factory=NlpOptions)
    output_rate: float = 100.0
    recheck_rate: float = 1000.0
    min_step_duration: float = 0.25
    max_step_duration: float = 10.0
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
    min_margin: float = math.nan          # smallest ZMP margin at the NLP's samples [m]
    recheck_margin: float = math.nan      # smallest ZMP margin at recheck_rate [m]
    solve_time: float = 0.0
    iterations: int = 0
    solver_status: str = ""
    max_feasible_speed: Optional[float] = None
    samples: Optional[SampledCycle] = None
    motion: Optional[WholeBodyMotion] = None
    zmp: Optional[np.ndarray] = None
    margin: Optional[np.ndarray] = None
    start_state: Optional[GaitState] = None
    end_state: Optional[GaitState] = None
    warm_start: Any = None


def _finite_positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CommandError(f"{name}: must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise CommandError(f"{name}: must be finite, got {value}")
    if value <= 0.0:
        raise CommandError(f"{name}: must be positive, got {value}")
    return float(value)


class Planner:
    """Plans gait cycles for one robot and sequence."""

    def __init__(self, config: PlannerConfig = PlannerConfig(), robot: RobotModel | None = None):
        if config.sequence not in SEQUENCES:
            raise ValueError(f"sequence: unknown sequence {config.sequence!r}; expected one of {list(SEQUENCES)}")
        ratio = config.recheck_rate / config.output_rate
        if config.output_rate <= 0 or abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise ValueError("recheck_rate: must be a positive multiple of output_rate, got "
                             f"{config.recheck_rate} and {config.output_rate}")
        self.config = config
        self.robot = robot if robot is not None else load_robot(config.robot)
        self.geometries = leg_geometries(self.robot)
        self._nlps: dict[tuple, GaitNlp] = {}
        standing = GaitState.standing(self.robot)
        self.max_length = self._largest(lambda v: self._reachable(StepCommand(v, 0.01, 0.1), standing), 1.0)

    # --- validation --------------------------------------------------------------------------
    def _reachable(self, command: StepCommand, state: GaitState) -> bool:
        """Every foot within reach over a cycle with the body on the mid-line (yh = 0)."""
        sampled = sample_cycle(cycle_segments(command, state, self.config.sequence, 0.5, 0.0),
                               0.0, 20.0 / command.step_duration)
        relative = sampled.foot_position - sampled.body_position[:, None, :]
        for leg, geometry in enumerate(self.geometries):
            residuals = leg_reach_residuals(geometry, relative[:, leg, :].T)
            if min(np.min(r) for r in residuals) < 0.0:
                return False
        return True

    @staticmethod
    def _largest(feasible, upper: float, iterations: int = 30) -> float:
        """Largest value in (0, upper] for which feasible(value) holds (bisection, monotone)."""
        low, high = 0.0, upper
        for _ in range(iterations):
            middle = 0.5 * (low + high)
            low, high = (middle, high) if feasible(middle) else (low, middle)
        return low

    def validate(self, command: StepCommand, state: GaitState) -> StepCommand:
        """Check a command before any solve; raise CommandError naming the field and the limit."""
        length = _finite_positive("length", command.length)
        height = _finite_positive("height", command.height)
        speed = _finite_positive("speed", command.speed)
        if length > self.max_length:
            raise CommandError(f"length: {length} m is beyond the legs' reach; the largest stride "
                               f"is {self.max_length:.3f} m")
        command = StepCommand(length, height, speed)
        if not self._reachable(command, state):
            max_height = self._largest(lambda h: self._reachable(StepCommand(length, h, speed), state), 1.0)
            raise CommandError(f"height: {height} m is beyond the legs' reach at length {length} m; "
                               f"the largest swing height is {max_height:.3f} m")
        low, high = self.config.min_step_duration, self.config.max_step_duration
        if not low <= command.step_duration <= high:
            raise CommandError(
                f"speed: {speed} m/s gives a step of {command.step_duration:.3f} s at length {length} m; "
                f"the step must last {low}-{high} s, so speed must be within "
                f"{length / (4 * high):.4f}-{length / (4 * low):.4f} m/s")
        return command

    # --- solving -----------------------------------------------------------------------------
    def nlp(self, step_duration: float, mode: str = "plan") -> GaitNlp:
        """The built NLP for a step duration bound (cached by its sample counts)."""
        options = self.config.nlp
        key = (mode, int(np.ceil(options.per_bounds[1] * step_duration * options.sample_rate)),
               int(np.ceil((1 - options.per_bounds[0]) * step_duration / 2 * options.sample_rate)))
        if key not in self._nlps:
            self._nlps[key] = GaitNlp(self.robot, self.geometries, self.config.sequence,
                                      step_duration, options, mode)
        return self._nlps[key]

    def evaluate(self, command: StepCommand, state: GaitState, per: float, yh: float,
                 rate: float) -> tuple[SampledCycle, WholeBodyMotion, np.ndarray, np.ndarray]:
        """The numeric cycle at ``rate`` [Hz]: samples, joint motion, exact ZMP and its margin [m]."""
        sampled = sample_cycle(cycle_segments(command, state, self.config.sequence, per, yh),
                               state.time, rate)
        motion = whole_body_motion(self.robot, self.geometries, sampled.time,
                                   sampled.body_position, sampled.body_velocity,
                                   sampled.body_acceleration, sampled.foot_position,
                                   sampled.foot_velocity, sampled.foot_acceleration)
        zmp = zmp_trajectory(self.robot, motion.q, motion.v, motion.a)
        margin = np.array([SupportPolygon.from_points(sampled.foot_position[k][sampled.stance[k]][:, :2])
                           .signed_distance(zmp[k]) for k in range(len(zmp))])
        return sampled, motion, zmp, margin

    def _describe(self, nlp: GaitNlp, result: NlpResult, margin: float, command: StepCommand,
                  state: GaitState) -> str:
        worst = nlp.worst_violation(result, margin)
        if worst is None:
            return f"solver status {result.status}"
        family, index, u, amount = worst
        segment = cycle_segments(command, state, self.config.sequence, result.per, result.yh,
                                 result.step_duration)[index]
        when = state.time + float(segment.start) + u * float(segment.duration)
        swing = (f", {LEG_NAMES[segment.swing_leg]} swinging" if segment.swing_leg is not None
                 else ", four feet down")
        what = {"zmp": f"the ZMP is {amount:.4f} m short of the {margin:.3f} m margin",
                "joint_limits": f"a joint exceeds its limit by {amount:.4f} rad",
                "reach": f"a foot is out of reach (residual {amount:.4g})",
                "knee_clearance": f"a knee is {amount:.4f} m too low"}[family]
        return (f"{family}: {what} at t = {when:.3f} s (step {segment.step + 1}, "
                f"phase {segment.phase}{swing}); solver status {result.status}")

    def _max_feasible_speed(self, command: StepCommand, state: GaitState, margin: float) -> Optional[float]:
        """Largest speed (same length and height) whose gait satisfies every constraint, by
        minimising the step duration over [T, 4 T] (None if even 4 T fails)."""
        upper = min(4.0 * command.step_duration, self.config.max_step_duration)
        if upper <= command.step_duration:
            return None
        nlp = self.nlp(upper, mode="speed")
        result = nlp.solve(command, state, margin, step_duration_bounds=(command.step_duration, upper))
        if not result.success or nlp.worst_violation(result, margin) is not None:
            return None
        return command.length / (4.0 * result.step_duration)

    def plan(self, command: StepCommand, state: GaitState, warm_start: Any = None) -> GaitPlan:
        """Plan one cycle from ``state``.  A rejected or infeasible command gives success=False
        with the reason; nothing is raised for bad input."""
        sequence = self.config.sequence
        try:
            command = self.validate(command, state)
        except CommandError as error:
            return GaitPlan(command=command, success=False, reason=str(error), sequence=sequence)
        margin = self.config.nlp.zmp_margin
        nlp = self.nlp(command.step_duration)
        total_time, total_iterations = 0.0, 0
        for attempt in range(self.config.max_retries + 1):
            result = nlp.solve(command, state, margin, warm_start)
            total_time += result.solve_time
            total_iterations += result.iterations
            if not result.success or nlp.worst_violation(result, margin) is not None:
                reason = self._describe(nlp, result, margin, command, state)
                speed = self._max_feasible_speed(command, state, margin)
                suffix = (f"; the largest feasible speed at this length and height is {speed:.4f} m/s"
                          if speed is not None else "; no speed down to a quarter of this one is feasible")
                return GaitPlan(command=command, success=False, reason="infeasible: " + reason + suffix,
                                sequence=sequence, per=result.per, yh=result.yh,
                                step_duration=command.step_duration, solve_time=total_time,
                                iterations=total_iterations, solver_status=result.status,
                                max_feasible_speed=speed, start_state=state)
            try:
                sampled, motion, zmp, dense_margin = self.evaluate(
                    command, state, result.per, result.yh, self.config.recheck_rate)
            except UnreachableError as error:
                return GaitPlan(command=command, success=False, reason=f"reach: {error}",
                                sequence=sequence, start_state=state)
            recheck = float(dense_margin.min())
            # Accept when the dense re-check agrees with the sampled margin (to 0.1 mm).
            if recheck >= self.config.nlp.zmp_margin - 1e-4:
                break
            margin += self.config.nlp.zmp_margin - recheck + 1e-4
            warm_start = result.warm_start
        else:
            return GaitPlan(command=command, success=False, sequence=sequence,
                            reason=f"zmp: the {self.config.recheck_rate:.0f} Hz re-check finds a margin "
                                   f"of {recheck:.4f} m after {self.config.max_retries} re-solves",
                            start_state=state)
        step = int(round(self.config.recheck_rate / self.config.output_rate))
        keep = np.arange(0, len(sampled.time), step)
        return GaitPlan(
            command=command, success=True, reason="ok", sequence=sequence, per=result.per,
            yh=result.yh, step_duration=command.step_duration, min_margin=result.min_margin,
            recheck_margin=recheck, solve_time=total_time, iterations=total_iterations,
            solver_status=result.status, samples=_subsample(sampled, keep),
            motion=WholeBodyMotion(motion.time[keep], motion.q[keep], motion.v[keep], motion.a[keep]),
            zmp=zmp[keep], margin=dense_margin[keep], start_state=state,
            end_state=end_state(command, state, sequence, result.per, result.yh),
            warm_start=result.warm_start)


def _subsample(sampled: SampledCycle, keep: np.ndarray) -> SampledCycle:
    return SampledCycle(**{name: getattr(sampled, name)[keep] for name in SampledCycle.__dataclass_fields__})
