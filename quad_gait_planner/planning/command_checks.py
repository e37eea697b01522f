"""Step commands checked before any solve: each field a finite number (the swing height and the
speed positive, a straight stride's length too), the stride, the turn and the swing height within
the planner's limits and the legs' reach, the step's duration within its bounds; a rejection
(``CommandError``) names the field and the limit.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import replace
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from ..gait.crawl import (
    GaitState,
    StepCommand,
    cycle_segments,
    cycle_transform,
    moved_foot,
    sample_cycle,
)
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


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise CommandError(f"{name}: must be a number, got {type(value).__name__}")
    if not math.isfinite(value):
        raise CommandError(f"{name}: must be finite, got {value}")
    return float(value)


MAX_TURN = math.pi / 2
"""[rad] The largest turn per cycle considered (a quarter turn); the legs' reach may allow less."""


def foot_travel(robot_feet: np.ndarray, command: StepCommand) -> float:
    """[m] The feet's mean travel in a cycle of ``command`` from standing feet (4 x 3): how far
    the cycle's motion (``cycle_transform``) takes each."""
    state = GaitState(np.zeros(3), np.zeros(3), np.zeros(3), robot_feet)
    transform = cycle_transform(command, state)
    moved = np.array([moved_foot(transform, foot) for foot in robot_feet], dtype=float)
    return float(np.mean(np.linalg.norm((moved - robot_feet)[:, :2], axis=1)))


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
    max_step_duration); max_length [m], max_lateral [m] and max_turn [rad]: the longest stride,
    sideways stride and turn (each alone) within the legs' reach from standing (the last two
    found at the first steering command).
    """

    def __init__(
        self, robot: RobotModel, geometries: tuple[LegGeometry, ...], config: PlannerConfig
    ):
        self.robot, self.geometries, self.config = robot, geometries, config
        standing = GaitState.standing(robot)
        self.standing_feet = np.asarray(standing.feet, dtype=float)
        self.max_length = largest(
            lambda v: self.reachable(StepCommand(v, 0.01, 0.1), standing), 1.0
        )

    @cached_property
    def max_lateral(self) -> float:
        standing = GaitState.standing(self.robot)
        return largest(
            lambda v: self.reachable(StepCommand(0.0, 0.01, 0.1, lateral=v), standing), 1.0
        )

    @cached_property
    def max_turn(self) -> float:
        standing = GaitState.standing(self.robot)
        return largest(
            lambda v: self.reachable(StepCommand(0.0, 0.01, 0.1, turn=v), standing), MAX_TURN
        )

    def reachable(self, command: StepCommand, state: GaitState) -> bool:
        """Every foot within reach over a cycle with the body on the mid-line (yh = 0).

        Geometry only: the timing does not move the key points' paths, so a 1 s step is used.
        """
        if command.steers and command.travel is None:
            command = replace(command, travel=foot_travel(self.standing_feet, command))
        geometric = replace(command, speed=command.foot_travel / 4.0)
        sampled = sample_cycle(
            cycle_segments(geometric, state, self.config.sequence, 0.5, 0.0), 0.0, 20.0
        )
        relative = sampled.foot_position - sampled.body_position[:, None, :]
        yaw = sampled.yaw_columns()[:, 0]
        if np.any(yaw != 0.0):  # into the body frame
            c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
            x, y = relative[:, :, 0].copy(), relative[:, :, 1].copy()
            relative[:, :, 0], relative[:, :, 1] = c * x + s * y, -s * x + c * y
        for leg, geometry in enumerate(self.geometries):
            residuals = leg_reach_residuals(geometry, relative[:, leg, :].T)
            if min(np.min(r) for r in residuals) < 0.0:
                return False
        return True

    def validate(self, command: StepCommand, state: GaitState) -> StepCommand:
        """Check a command before any solve; raise CommandError naming the field and the limit.
        A steering command comes back with its ``travel`` (the feet's mean travel per cycle)."""
        lateral = _finite("lateral", getattr(command, "lateral", 0.0))
        turn = _finite("turn", getattr(command, "turn", 0.0))
        if lateral != 0.0 or turn != 0.0:
            return self._validate_steering(command, state, lateral, turn)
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
        self._check_height(height)
        command = StepCommand(length, height, speed)
        self._check_duration(command)
        if not self.reachable(command, state):
            max_height = largest(
                lambda h: self.reachable(StepCommand(length, h, speed), state), 1.0
            )
            raise CommandError(
                f"height: {height} m is beyond the legs' reach at length {length} m; "
                f"the largest swing height is {max_height:.3f} m"
            )
        return command

    def _check_height(self, height: float) -> None:
        config = self.config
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

    def _check_duration(self, command: StepCommand) -> None:
        config = self.config
        low, high = config.min_step_duration, config.max_step_duration
        if not low <= command.step_duration <= high:
            travel = command.foot_travel
            what = (
                f"length {command.length} m"
                if not command.steers
                else f"the feet's mean travel {travel:.4g} m per cycle"
            )
            raise CommandError(
                f"speed: {command.speed} m/s gives a step of {command.step_duration:.4g} s at "
                f"{what}; the step must last {low}-{high} s, so speed must be within "
                f"{travel / (4 * high):.4f}-{travel / (4 * low):.4f} m/s"
            )

    def _validate_steering(
        self, command: StepCommand, state: GaitState, lateral: float, turn: float
    ) -> StepCommand:
        """A command with a sideways stride or a turn: its length may be 0 (or negative: walking
        backwards), and the feet's mean travel is at least the smallest stride."""
        length = _finite("length", command.length)
        height = _finite_positive("height", command.height)
        speed = _finite_positive("speed", command.speed)
        for name, value, limit, unit in (
            ("length", length, self.max_length, "m"),
            ("lateral", lateral, self.max_lateral, "m"),
            ("turn", turn, self.max_turn, "rad"),
        ):
            if abs(value) > limit:
                raise CommandError(
                    f"{name}: {value} {unit} is beyond the legs' reach; the largest is "
                    f"{limit:.3f} {unit} each way"
                )
        self._check_height(height)
        command = StepCommand(length, height, speed, lateral, turn)
        command = replace(command, travel=foot_travel(self.standing_feet, command))
        if command.travel < self.config.min_length:
            raise CommandError(
                f"length: the feet travel {command.travel:.4f} m per cycle on average, below the "
                f"smallest stride {self.config.min_length} m (lengthen the stride or the turn)"
            )
        self._check_duration(command)
        if not self.reachable(command, state):
            raise CommandError(
                f"turn: length {length} m, lateral {lateral} m and turn {turn} rad together are "
                f"beyond the legs' reach (each alone: {self.max_length:.3f} m, "
                f"{self.max_lateral:.3f} m, {self.max_turn:.3f} rad)"
            )
        return command
