"""Step commands that take the robot from where it stands to a goal pose: turn, walk, turn.

ROS-free.  A pose is (x [m], y [m], yaw [rad]) of the body at rest in ``odom`` (REP 105).  A turn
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
    turning alone."""

    stride: float
    max_turn: float
    height: float
    speed: float
    turn_speed: float
    tolerance: float = 0.01


def rest_offset(standing: GaitState) -> np.ndarray:
    """The body's offset (x, y) [m] from the feet's centre when standing, in the body frame."""
    feet = np.asarray(standing.feet, dtype=float)
    return np.asarray(standing.body_position[:2], dtype=float) - feet[:, :2].mean(axis=0)


def _rotate(angle: float, vector: np.ndarray) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * vector[0] - s * vector[1], s * vector[0] + c * vector[1]])


def route_commands(
    state: GaitState, goal: tuple[float, float, float], offset: np.ndarray, limits: RouteLimits
) -> list[StepCommand]:
    """The cycles' commands from ``state`` (standing: its feet's centre and yaw) to ``goal``
    (x, y, yaw of the body at rest, with the standing ``offset`` from the feet's centre)."""
    feet = np.asarray(state.feet, dtype=float)
    centre = feet[:, :2].mean(axis=0)
    goal_centre = np.array(goal[:2], dtype=float) - _rotate(goal[2], offset)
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
    commands += _turns(wrapped(goal[2] - heading), limits)
    return commands


def _turns(angle: float, limits: RouteLimits) -> list[StepCommand]:
    if abs(angle) < 1e-9:
        return []
    cycles = math.ceil(abs(angle) / limits.max_turn - 1e-9)
    return [StepCommand(0.0, limits.height, limits.turn_speed, turn=angle / cycles)] * cycles
