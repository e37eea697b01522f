"""The stopping motion: from the end of a cycle (four feet down, the body moving) to rest over the
feet, with its exact multibody ZMP kept inside the support polygon.

The feet stay where they are; the level body follows one quintic per axis from the start state
(position, velocity, acceleration, and its yaw's) to its standing place over the feet (the
standing pattern's body offset from the feet's centroid, in the heading frame) at rest, at the
start height and heading.  The shortest duration of
STOP_DURATIONS whose ZMP, re-checked at the planner's recheck_rate, keeps ``zmp_margin`` inside
the four feet's polygon is chosen.  The answer is a ``GaitPlan`` like a cycle's: its samples and
motion at output_rate (all four feet in stance, one phase), its trajectory uniform at that rate.
"""

from __future__ import annotations

import math
import time as clock

import numpy as np

from ..gait.crawl import GaitState, SampledCycle, StepCommand
from ..gait.foot_loads import largest_min_share
from ..gait.motion import WholeBodyMotion, whole_body_motion
from ..gait.quintic import coefficients, evaluate
from ..gait.support_polygon import SupportPolygon
from ..gait.zmp import zmp_trajectory
from ..model.kinematics import UnreachableError
from .heading import heading_state, turned_plan
from .planner import GaitPlan, Planner

STOP_STATUS = "stop"
"""GaitPlan.solver_status of a stopping motion."""
STOP_DURATIONS = (1.0, 1.5, 2.0, 3.0, 4.0)
"""[s] the stopping durations tried, shortest first."""


def resting_place(planner: Planner, feet: np.ndarray) -> np.ndarray:
    """Where the body stands at rest over ``feet`` (x, y) [m]: the standing pattern's offset of
    the body from the feet's centroid."""
    standing = GaitState.standing(planner.robot)
    offset = np.asarray(standing.body_position[:2]) - standing.feet[:, :2].mean(axis=0)
    return np.asarray(feet)[:, :2].mean(axis=0) + offset


def _body(start: GaitState, target: np.ndarray, duration: float, times: np.ndarray):
    """Body position, velocity, acceleration (N x 3) of the quintic stop at ``times``, and the
    body's yaw, yaw rate and yaw acceleration (N x 3; None without a yaw rate to stop)."""
    p0 = np.asarray(start.body_position, dtype=float)
    p1 = np.array([target[0], target[1], p0[2]])
    v0 = np.asarray(start.body_velocity, dtype=float)
    a0 = np.asarray(start.body_acceleration, dtype=float)
    turning = start.yaw_rate != 0.0 or start.yaw_acceleration != 0.0
    if turning:  # the yaw as a fourth axis, back to the heading at rest
        p0, p1 = np.append(p0, start.yaw), np.append(p1, start.yaw)
        v0, a0 = np.append(v0, start.yaw_rate), np.append(a0, start.yaw_acceleration)
    h = np.array([[duration]])
    zeros = np.zeros((1, len(p0)))
    c = coefficients(h, p0[None, :], v0[None, :], a0[None, :], p1[None, :], zeros, zeros)
    s = (times / duration)[:, None]
    position, velocity, acceleration = evaluate(p0[None, :], c, h, s)
    if not turning:
        return position, velocity, acceleration, None
    yaw = np.column_stack([position[:, 3], velocity[:, 3], acceleration[:, 3]])
    return position[:, :3], velocity[:, :3], acceleration[:, :3], yaw


def _motion(planner: Planner, start: GaitState, target, duration: float, rate: float):
    """(times, body p/v/a, WholeBodyMotion) of the stop sampled at ``rate`` [Hz], end included."""
    count = int(math.floor(duration * rate + 1e-9))
    times = (
        np.append(np.arange(count) / rate, duration)
        if count / rate < duration - 1e-9
        else (np.arange(count + 1) / rate)
    )
    position, velocity, acceleration, yaw = _body(start, target, duration, times)
    feet = np.repeat(np.asarray(start.feet, dtype=float)[None], len(times), axis=0)
    zeros = np.zeros_like(feet)
    motion = whole_body_motion(
        planner.robot,
        planner.geometries,
        start.time + times,
        position,
        velocity,
        acceleration,
        feet,
        zeros,
        zeros,
        yaw,
    )
    return times, (position, velocity, acceleration), yaw, motion


def plan_stop(planner: Planner, start: GaitState, command: StepCommand) -> GaitPlan:
    """The stopping motion from ``start`` (a GaitPlan; success false with the reason when no
    duration keeps the margin).  ``command`` is echoed (the walk's last)."""
    if start.yaw != 0.0:  # planned in the heading frame, then turned back
        plan = plan_stop(planner, heading_state(start), command)
        return turned_plan(plan, start.yaw, start=start)
    began = clock.perf_counter()
    config = planner.config
    margin_required = config.nlp.zmp_margin
    polygon = SupportPolygon.from_points(np.asarray(start.feet)[:, :2])
    target = resting_place(planner, start.feet)
    best = -math.inf
    for duration in STOP_DURATIONS:
        try:
            _, _, _, dense = _motion(planner, start, target, duration, config.recheck_rate)
        except UnreachableError as error:
            return GaitPlan(
                command=command,
                success=False,
                reason=f"stop: {error}",
                sequence=config.sequence,
            )
        zmp = zmp_trajectory(planner.robot, dense.q, dense.v, dense.a)
        margin = float(np.min(polygon.signed_distance(zmp)))
        best = max(best, margin)
        if margin >= margin_required:
            break
    else:
        return GaitPlan(
            command=command,
            success=False,
            reason=f"stop: the ZMP keeps at most {best * 1000:.1f} mm of the "
            f"{margin_required * 1000:.1f} mm margin inside the four feet (stopping in up to "
            f"{STOP_DURATIONS[-1]} s)",
            sequence=config.sequence,
        )
    times, body, yaw, motion = _motion(planner, start, target, duration, config.output_rate)
    zmp = zmp_trajectory(planner.robot, motion.q, motion.v, motion.a)
    count = len(times)
    feet = np.repeat(np.asarray(start.feet, dtype=float)[None], count, axis=0)
    samples = SampledCycle(
        start.time + times,
        *body,
        feet,
        np.zeros_like(feet),
        np.zeros_like(feet),
        np.ones((count, 4), dtype=bool),
        np.zeros(count, dtype=int),
        np.ones(count, dtype=int),
        body_yaw=yaw,
    )
    end = GaitState(
        body_position=body[0][-1].copy(),
        body_velocity=np.zeros(3),
        body_acceleration=np.zeros(3),
        feet=np.asarray(start.feet, dtype=float).copy(),
        time=start.time + duration,
        yaw=start.yaw,
    )
    return GaitPlan(
        command=command,
        success=True,
        reason="ok",
        sequence=config.sequence,
        step_duration=duration,
        min_margin=margin,
        recheck_margin=margin,
        solve_time=clock.perf_counter() - began,
        solver_status=STOP_STATUS,
        samples=samples,
        motion=motion,
        trajectory=WholeBodyMotion(motion.time, motion.q, motion.v, motion.a),
        trajectory_stance=np.ones((count, 4), dtype=bool),
        zmp=zmp,
        margin=polygon.signed_distance(zmp),
        min_load_share=float(np.min(largest_min_share(feet[0][:, :2], zmp))),
        start_state=start,
        end_state=end,
    )
