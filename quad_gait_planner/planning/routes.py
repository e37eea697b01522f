"""Step commands that take the robot from where it stands to a goal pose: turn, walk, turn.

ROS-free.  A pose is (x [m], y [m], yaw [rad]; yaw None: any heading, for a path's inner
waypoints) of the body at rest in ``odom`` (REP 105).  A turn
in place keeps the feet's centre where it is and a straight stride moves it along the heading, so
the route is planned for the feet's centre (the body at rest stands at the robot's standing offset
from it, turned with the heading): first a turn in place to face the goal, then straight cycles
of at most the stride, then a turn in place to the goal's yaw, each split into equal cycles of at
most ``max_turn`` and ``stride``.  Arcs (a stride and a turn in one cycle) are not used: a straight
command keeps the level NLP, the fastest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gait.crawl import GaitState, StepCommand


def wrapped(angle: float) -> float:
    """``angle`` [rad] wrapped into (-pi, pi]."""
    return math.pi - (math.pi - angle) % (2.0 * math.pi)


@dataclass(frozen=True)
class RouteLimits:
    """stride [m]: the longest straight cycle; max_turn [rad]: the largest turn per cycle; height
    [m]: the swing height; speed [m/s] of the straight cycles and turn_speed [m/s] of the turns
    (the feet's mean travel per second); tolerance [m]: a goal nearer than this is reached by
    turning alone (a stride shorter than the planner's smallest is not walked); min_turn [rad]:
    a smaller heading error is left (a turn whose feet travel less than the smallest stride is
    not walked)."""

    stride: float
    max_turn: float
    height: float
    speed: float
    turn_speed: float
    tolerance: float = 0.02
    min_turn: float = 0.0


def rest_offset(standing: GaitState) -> np.ndarray:
    """The body's offset (x, y) [m] from the feet's centre when standing, in the body frame."""
    feet = np.asarray(standing.feet, dtype=float)
    return np.asarray(standing.body_position[:2], dtype=float) - feet[:, :2].mean(axis=0)


def _rotate(angle: float, vector: np.ndarray) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]])


def route_commands(
    state: GaitState, goal: tuple, offset: np.ndarray, limits: RouteLimits
) -> list[StepCommand]:
    """The cycles' commands from ``state`` (its feet's centre and yaw, at any cycle's start) to
    ``goal`` (x, y, yaw of the body at rest, with the standing ``offset`` from the feet's
    centre; yaw None: the heading the walk ends with)."""
    feet = np.asarray(state.feet, dtype=float)
    centre = feet[:, :2].mean(axis=0)
    goal_yaw = goal[2]
    goal_centre = np.array(goal[:2], dtype=float)
    if goal_yaw is not None:
        goal_centre = goal_centre - _rotate(goal_yaw, offset)
    travel = goal_centre - centre
    distance = float(np.linalg.norm(travel))
    commands: list[StepCommand] = []
    heading = float(state.yaw)
    if distance > limits.tolerance:
        bearing = math.atan2(travel[1], travel[0])
        commands += _turns(wrapped(bearing - heading), limits)
        cycles = math.ceil(distance / limits.stride - 1e-9)
        commands += [StepCommand(distance / cycles, limits.height, limits.speed)] * cycles
        heading = bearing
    if goal_yaw is not None:
        commands += _turns(wrapped(goal_yaw - heading), limits)
    return commands


def pose_error(state: GaitState, goal: tuple, offset: np.ndarray) -> tuple[float, float]:
    """How far [m] the body at rest over ``state``'s feet is from ``goal``, and its heading
    error [rad] (0 when the goal's yaw is None)."""
    feet = np.asarray(state.feet, dtype=float)
    rest = feet[:, :2].mean(axis=0) + _rotate(float(state.yaw), offset)
    heading = 0.0 if goal[2] is None else wrapped(goal[2] - float(state.yaw))
    return float(np.linalg.norm(np.array(goal[:2], dtype=float) - rest)), heading


def _turns(angle: float, limits: RouteLimits) -> list[StepCommand]:
    if abs(angle) < max(limits.min_turn, 1e-9):
        return []
    cycles = math.ceil(abs(angle) / limits.max_turn - 1e-9)
    return [StepCommand(0.0, limits.height, limits.turn_speed, turn=angle / cycles)] * cycles


MAX_ROUTE_TURN = math.pi / 10
"""[rad] The largest turn per cycle a route asks for (the legs' reach may allow less)."""
TURN_SPEED_FRACTION = 0.4
"""A route's turns start at this fraction of the default command's speed (the feet's mean
travel; a too fast one is walked at SLOWER_FRACTION of its largest feasible speed instead)."""
SLOWER_FRACTION = 0.75
"""A route's command found too fast is walked at this fraction of its largest feasible speed: near
that speed the plan has only the margin parameter's ZMP margin and its hardest accelerations
(the default robot's turn of pi/20 from a straight stride: 34 mm at 95 %, 52 mm at 75 %, and
the lightest foot's planned load 11 N against 25 N in its first 0.3 s)."""


def route_limits(planner) -> RouteLimits:
    """A planner's route limits: its robot's default command for the straight cycles (and the
    turns' height; their speed TURN_SPEED_FRACTION of its speed), turns of at most
    MAX_ROUTE_TURN (or 80 % of the legs' reach), and the smallest stride and turn the planner
    accepts."""
    from .command_checks import foot_travel, largest

    length, height, speed = planner.robot.default_command
    checks, smallest = planner.command_checks, planner.config.min_length
    max_turn = min(MAX_ROUTE_TURN, 0.8 * checks.max_turn)

    def too_short(angle: float) -> bool:
        return foot_travel(checks.standing_feet, StepCommand(0.0, height, speed, turn=angle)) < (
            smallest
        )

    return RouteLimits(
        stride=length,
        max_turn=max_turn,
        height=height,
        speed=speed,
        turn_speed=TURN_SPEED_FRACTION * speed,
        tolerance=smallest,
        min_turn=1.01 * largest(too_short, max_turn),
    )
