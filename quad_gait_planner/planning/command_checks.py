"""Step commands checked before any solve: each field a positive finite number, the stride and
the swing height within the planner's limits and the legs' reach, the step's duration within its
bounds; a rejection (``CommandError``) names the field and the limit.
"""

from __future__ import annotations

import math
import numbers
from typing import TYPE_CHECKING, Any

import numpy as np

from ..gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from ..model.kinematics import LegGeometry, leg_reach_residuals
from ..model.robot_model import RobotModel

if TYPE_CHECKING:
    from .planner import PlannerConfig


class CommandError(ValueError):
    """A step command rejected before any solve; the message names the field and the limit."""


def _finite_positive(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise CommandError(f"{name}: must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise CommandError(f"{name}: must be finite, got {value}")
    if value <= 0.0:
        raise CommandError(f"{name}: must be positive, got {value}")
    return float(value)


def largest(feasible, upper: float, iterations: int = 30) -> float:
    """Largest value in (0, upper] for which feasible(value) holds (bisection, monotone)."""
    low, high = 0.0, upper
    for _ in range(iterations):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if feasible(middle) else (low, middle)
    return low


class CommandChecks:
    """The checks of one planner's commands: its robot's legs and its configuration's limits
    (sequence, min_length, min_height, max_height_fraction, min_step_duration and
    max_step_duration); max_length [m]: the longest stride within the legs' reach from standing.
    """

    def __init__(
        self, robot: RobotModel, geometries: tuple[LegGeometry, ...], config: PlannerConfig
    ):
        self.robot, self.geometries, self.config = robot, geometries, config
        standing = GaitState.standing(robot)
        self.max_length = largest(
            lambda v: self.reachable(StepCommand(v, 0.01, 0.1), standing), 1.0
        )

    def reachable(self, command: StepCommand, state: GaitState) -> bool:
        """Every foot within reach over a cycle with the body on the mid-line (yh = 0).

        Geometry only: the timing does not move the key points' paths, so a 1 s step is used.
        """
        geometric = StepCommand(command.length, command.height, command.length / 4.0)
        sampled = sample_cycle(
            cycle_segments(geometric, state, self.config.sequence, 0.5, 0.0), 0.0, 20.0
        )
        relative = sampled.foot_position - sampled.body_position[:, None, :]
        for leg, geometry in enumerate(self.geometries):
            residuals = leg_reach_residuals(geometry, relative[:, leg, :].T)
            if min(np.min(r) for r in residuals) < 0.0:
                return False
        return True

    def validate(self, command: StepCommand, state: GaitState) -> StepCommand:
        """Check a command before any solve; raise CommandError naming the field and the limit."""
        length = _finite_positive("length", command.length)
        height = _finite_positive("height", command.height)
        speed = _finite_positive("speed", command.speed)
        config = self.config
        if length < config.min_length:
            raise CommandError(
                f"length: {length} m is below the smallest stride {config.min_length} m"
            )
        if length > self.max_length:
            raise CommandError(
                f"length: {length} m is beyond the legs' reach; the largest stride "
                f"is {self.max_length:.3f} m"
            )
        max_height = config.max_height_fraction * float(self.robot.q_standing[2])
        if height < config.min_height:
            raise CommandError(
                f"height: {height} m is below the smallest swing height {config.min_height} m"
            )
        if height > max_height:
            raise CommandError(
                f"height: {height} m is too high; the largest swing height is {max_height:.3f} m "
                f"({config.max_height_fraction} x the standing base height)"
            )
        command = StepCommand(length, height, speed)
        low, high = config.min_step_duration, config.max_step_duration
        if not low <= command.step_duration <= high:
            raise CommandError(
                f"speed: {speed} m/s gives a step of {command.step_duration:.4g} s at length "
                f"{length} m; the step must last {low}-{high} s, so speed must be within "
                f"{length / (4 * high):.4f}-{length / (4 * low):.4f} m/s"
            )
        if not self.reachable(command, state):
            max_height = largest(
                lambda h: self.reachable(StepCommand(length, h, speed), state), 1.0
            )
            raise CommandError(
                f"height: {height} m is beyond the legs' reach at length {length} m; "
                f"the largest swing height is {max_height:.3f} m"
            )
        return command
