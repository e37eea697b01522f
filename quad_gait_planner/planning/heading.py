"""Plans in the robot's heading frame: a start state turned by its yaw about the world's z axis.

A gait cycle's constraints (margins inside support polygons, the legs' kinematics, the loads and
the friction on flat ground) do not change when the whole problem turns about a vertical axis, so
the planner plans every cycle from a start state whose body faces x (``heading_state``) and turns
the plan back (``turned_plan``): one NLP serves every heading, and a straight command keeps its
level formulation after any turn.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

import numpy as np

from ..gait.crawl import GaitState, SampledCycle
from ..gait.motion import WholeBodyMotion


def _matrix(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def turned_state(state: GaitState, angle: float) -> GaitState:
    """``state`` turned by ``angle`` [rad] about the world's z axis through the origin."""
    rotation = _matrix(angle)
    return replace(
        state,
        body_position=rotation @ np.asarray(state.body_position, dtype=float),
        body_velocity=rotation @ np.asarray(state.body_velocity, dtype=float),
        body_acceleration=rotation @ np.asarray(state.body_acceleration, dtype=float),
        feet=np.asarray(state.feet, dtype=float) @ rotation.T,
        yaw=float(state.yaw) + angle,
    )


def heading_state(state: GaitState) -> GaitState:
    """The start state in its heading frame: turned so that the body faces x (yaw 0)."""
    local = turned_state(state, -float(state.yaw))
    return replace(local, yaw=0.0)


def _turned_samples(samples: SampledCycle, angle: float) -> SampledCycle:
    rotation = _matrix(angle)
    yaw = samples.yaw_columns().copy()
    yaw[:, 0] += angle
    return replace(
        samples,
        body_position=samples.body_position @ rotation.T,
        body_velocity=samples.body_velocity @ rotation.T,
        body_acceleration=samples.body_acceleration @ rotation.T,
        foot_position=samples.foot_position @ rotation.T,
        foot_velocity=samples.foot_velocity @ rotation.T,
        foot_acceleration=samples.foot_acceleration @ rotation.T,
        body_yaw=yaw,
    )


def _turned_motion(motion: WholeBodyMotion, angle: float) -> WholeBodyMotion:
    """The free flyer turned: its position and orientation (the velocities are in its own
    frame, and the joints relative: they do not change)."""
    q = motion.q.copy()
    q[:, :3] = q[:, :3] @ _matrix(angle).T
    half_sin, half_cos = math.sin(angle / 2), math.cos(angle / 2)
    x, y, z, w = (motion.q[:, k] for k in range(3, 7))
    # The quaternion product (0, 0, sin, cos) * (x, y, z, w).
    q[:, 3] = half_cos * x - half_sin * y
    q[:, 4] = half_cos * y + half_sin * x
    q[:, 5] = half_cos * z + half_sin * w
    q[:, 6] = half_cos * w - half_sin * z
    return WholeBodyMotion(motion.time, q, motion.v, motion.a)


def turned_plan(plan, angle: float, start: Optional[GaitState] = None):
    """A GaitPlan (or None) turned by ``angle`` [rad] about the world's z axis; ``start``: the
    start state it is to carry (the one it was planned from, before it was turned)."""
    if plan is None:
        return None

    def turned(value, function):
        return None if value is None else function(value, angle)

    return replace(
        plan,
        samples=turned(plan.samples, _turned_samples),
        motion=turned(plan.motion, _turned_motion),
        trajectory=turned(plan.trajectory, _turned_motion),
        zmp=None if plan.zmp is None else plan.zmp @ _matrix(angle)[:2, :2].T,
        start_state=start if start is not None else turned(plan.start_state, turned_state),
        end_state=turned(plan.end_state, turned_state),
    )
