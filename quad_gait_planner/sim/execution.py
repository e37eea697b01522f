"""Executing one trajectory in the plant, ROS-free: matching its gait plan, the inverse-dynamics
feed-forward along the plan, and the running account (CoP margins, tips, slips, falls, distance,
peak torque).  The ``plant`` node feeds it messages and publishes what it returns; the benchmarks
use it as it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, NamedTuple, Optional

import numpy as np

from .config import PlantConfig
from .contact_schedule import ContactSchedule
from .events import EventKind
from .targets import JointTrajectoryTarget
from ..model.robot_model import RobotModel
from ..gait.support_polygon import SupportPolygon

_LEG_WEIGHTS = np.array([1, 2, 4, 8])


@dataclass(frozen=True)
class PlanSchedule:
    """What a GaitPlan gives the plant: time [s] from its execution_start (N), base
    configuration (N x 7: position [m], quaternion x y z w), planned stance (N x 4 bool) and
    planned normal force of each foot (N x 4 [N], or None)."""

    time: np.ndarray
    base: np.ndarray
    stance: np.ndarray
    normal_force: Optional[np.ndarray] = None


@dataclass(frozen=True, eq=False)
class QueuedTrajectory:
    """A validated trajectory: target (robot joint order, time [s] from header.stamp), its
    header.stamp [s] (0: as soon as possible) and message, and when it arrived (monotonic [s])."""

    target: JointTrajectoryTarget
    stamp: float
    stamp_msg: Any
    received: float


class Samples(NamedTuple):
    """Consecutive simulation steps (K rows; PlantReport's per-step fields) and their events.
    A ``PlantReport`` has these fields too, so it serves wherever Samples are read."""

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    torque: np.ndarray
    contact_force: np.ndarray
    contact: np.ndarray
    foot_position: np.ndarray
    cop: np.ndarray
    events: tuple
    status: str


def base_motion(time: np.ndarray, base: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free-flyer velocity and acceleration (N x 6 each: linear [m/s], angular [rad/s] in the
    base frame, and their time derivatives) of sampled base configurations (N x 7) by second-order
    finite differences (a GaitPlan carries poses only)."""
    position, quaternion = base[:, :3], base[:, 3:7].copy()
    # q and -q are the same rotation: keep neighbours in one hemisphere before differentiating.
    for k in range(1, len(quaternion)):
        if quaternion[k] @ quaternion[k - 1] < 0.0:
            quaternion[k] = -quaternion[k]
    order = 2 if len(time) >= 3 else 1
    world_linear = np.gradient(position, time, axis=0, edge_order=order)
    rate = np.gradient(quaternion, time, axis=0, edge_order=order)
    x, y, z, w = quaternion.T
    # omega_world = 2 (dq/dt) q^* (vector part), with q = (x, y, z, w).
    dx, dy, dz, dw = rate.T
    world_angular = 2.0 * np.stack(
        [
            dx * w - dw * x - (dy * z - dz * y),
            dy * w - dw * y - (dz * x - dx * z),
            dz * w - dw * z - (dx * y - dy * x),
        ],
        axis=1,
    )
    rotation = _rotation_matrices(quaternion)
    velocity = np.concatenate(
        [
            np.einsum("kji,kj->ki", rotation, world_linear),
            np.einsum("kji,kj->ki", rotation, world_angular),
        ],
        axis=1,
    )
    return velocity, np.gradient(velocity, time, axis=0, edge_order=order)


def _rotation_matrices(quaternion: np.ndarray) -> np.ndarray:
    """N x 3 x 3 rotation matrices of unit quaternions (x, y, z, w)."""
    x, y, z, w = (quaternion / np.linalg.norm(quaternion, axis=1, keepdims=True)).T
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def planned_feedforward(
    robot: RobotModel,
    target: JointTrajectoryTarget,
    plan: PlanSchedule,
    ground_height: float = 0.0,
) -> JointTrajectoryTarget:
    """``target`` with the inverse-dynamics efforts of the whole-body motion it and its plan
    describe (the plan's base poses, differentiated, with the trajectory's joint motion); plan
    and target must share their sample times."""
    count = len(target.time)
    q = np.tile(robot.q_standing, (count, 1))
    v, a = np.zeros((count, robot.model.nv)), np.zeros((count, robot.model.nv))
    joint_v = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
    q[:, :7] = plan.base
    q[:, robot.joint_q_indices()] = target.positions
    v[:, :6], a[:, :6] = base_motion(target.time, plan.base)
    v[:, joint_v], a[:, joint_v] = target.velocities, target.accelerations
    motion = SimpleNamespace(time=target.time, q=q, v=v, a=a)
    return JointTrajectoryTarget.from_motion(robot, motion, plan.stance, ground_height)


def cop_margins(samples: Samples) -> np.ndarray:
    """Per step: the CoP's signed distance [m] inside the polygon of the feet in contact (nan
    without CoP).  Stuck feet do not move, so one polygon serves each run of an unchanged
    contact set (and each return to it: contacts chatter at liftoff and touchdown)."""
    margins = np.full(len(samples.time), math.nan)
    if not len(margins):
        return margins
    masks = samples.contact.astype(int) @ _LEG_WEIGHTS
    starts = np.concatenate([[0], np.flatnonzero(np.diff(masks)) + 1, [len(masks)]])
    polygons: dict = {}
    for begin, end in zip(starts[:-1], starts[1:]):
        legs = samples.contact[begin]
        rows = begin + np.flatnonzero(np.isfinite(samples.cop[begin:end, 0]))
        if legs.any() and len(rows):
            points = samples.foot_position[begin][legs][:, :2]
            key = (int(masks[begin]), tuple(np.round(points, 4).ravel()))
            polygon = polygons.get(key)
            if polygon is None:
                polygon = polygons[key] = SupportPolygon.from_points(points)
            margins[rows] = polygon.signed_distance(samples.cop[rows])
    return margins


@dataclass
class Execution:
    """One trajectory being executed: its (time-shifted) target and schedule, the targets of
    every step for stepping from a timer, and the running summary.

    start [s]: simulated time at which the trajectory's first sample is due; the target's and
    the schedule's times are shifted onto it.
    """

    queued: QueuedTrajectory
    target: JointTrajectoryTarget
    schedule: Optional[ContactSchedule]
    note: str
    start: float
    start_x: float
    wall_start: float
    count: int
    index: int = 0
    steps: Optional[tuple] = None
    tips: int = 0
    slips: int = 0
    falls: int = 0
    min_margin: float = math.inf
    max_torque: float = 0.0
    events: list = field(default_factory=list)
    end_x: float = math.nan
    # The planned normal forces (their times on the simulated clock, N x 4 [N]) and the largest
    # |measured - planned| so far, as a share of the weight.
    planned_loads: Optional[tuple[np.ndarray, np.ndarray]] = None
    weight: float = math.nan
    time_step: float = math.nan
    max_load_error: float = math.nan

    @classmethod
    def prepare(
        cls,
        queued: QueuedTrajectory,
        plan: Optional[PlanSchedule],
        plan_note: str,
        robot: RobotModel,
        feedforward: str,
        start: float,
        start_x: float,
        config: PlantConfig,
        wall_start: float,
    ) -> "Execution":
        """Match the plan, choose the feed-forward and shift everything onto ``start`` [s]
        (start_x [m]: the base's x there; wall_start: monotonic [s], for the real-time factor)."""
        target, schedule, note = queued.target, None, plan_note
        if plan is not None and not (
            len(plan.time) == len(target.time) and np.allclose(plan.time, target.time, atol=1e-6)
        ):
            if np.allclose(plan.time[[0, -1]], target.time[[0, -1]], atol=1e-6):
                # Over the same span the trajectory's points are a few of its plan's samples (the
                # planner keeps those its quintic needs): its feed-forward is computed along the
                # plan's whole-body motion, so the trajectory is resampled at the plan's samples.
                target = JointTrajectoryTarget(
                    plan.time, target.joint_names, *target.sample(plan.time, config.interpolation)
                )
            else:
                note = (
                    f"its gait_plan does not match ({len(plan.time)} samples over "
                    f"[{plan.time[0]:.3f}, {plan.time[-1]:.3f}] s against {len(target.time)} "
                    f"points over [{target.time[0]:.3f}, {target.time[-1]:.3f}] s): "
                    "no contact schedule, tips not checked"
                )
                plan = None
        if plan is not None:
            schedule = ContactSchedule(plan.time, plan.stance)
            if feedforward == "plan" and target.efforts is None:
                target = planned_feedforward(robot, target, plan, config.ground_height)
                note = "contact schedule and inverse-dynamics feed-forward of its gait_plan"
            elif feedforward == "plan":
                note = "contact schedule of its gait_plan, feed-forward of its efforts"
            else:
                note = "contact schedule of its gait_plan"
        if feedforward == "online" and target.efforts is not None:
            target = JointTrajectoryTarget(
                target.time,
                target.joint_names,
                target.positions,
                target.velocities,
                target.accelerations,
            )
        offset = start - float(target.time[0])
        target = JointTrajectoryTarget(
            target.time + offset,
            target.joint_names,
            target.positions,
            target.velocities,
            target.accelerations,
            target.efforts,
        )
        if schedule is not None:
            schedule = ContactSchedule(schedule.time + offset, schedule.stance)
        duration = float(target.time[-1] - target.time[0])
        count = int(math.floor(duration / config.time_step + 1e-9))
        execution = cls(queued, target, schedule, note, start, start_x, wall_start, count)
        if plan is not None and plan.normal_force is not None:
            execution.planned_loads = (plan.time + offset, plan.normal_force)
            execution.weight = robot.total_mass * float(-robot.model.gravity.linear[2])
            execution.time_step = config.time_step
        return execution

    @property
    def duration(self) -> float:
        """Simulated time of the trajectory [s]."""
        return float(self.target.time[-1] - self.target.time[0])

    def step_targets(self, config: PlantConfig) -> tuple:
        """(q*, v*, a*, efforts or None, tip stance or None) at the end of every step, as
        ``PlantSimulator.run`` samples them (for stepping one step at a time)."""
        if self.steps is None:
            dt = config.time_step
            ends = self.start + dt * np.arange(1, self.count + 1)
            q, v, a, efforts = self.target.sample(ends, config.interpolation)
            tip = None
            if self.schedule is not None:
                middle = ends - 0.5 * dt
                tip = self.schedule.stance_at(middle) & self.schedule.stance_at(
                    middle + config.tip_grace
                )
            self.steps = (q, v, a, efforts, tip)
        return self.steps

    def absorb(self, samples: Samples) -> np.ndarray:
        """Add executed steps to the summary; returns their CoP margins [m]."""
        margins = cop_margins(samples)
        three = (samples.contact.sum(axis=1) >= 3) & np.isfinite(margins)
        if three.any():
            self.min_margin = min(self.min_margin, float(margins[three].min()))
        if len(samples.torque):
            self.max_torque = max(self.max_torque, float(np.abs(samples.torque).max()))
            self.end_x = float(samples.q[-1, 0])
            if self.planned_loads is not None:
                times, planned = self.planned_loads
                # The force over a step against the plan at the step's middle.
                middle = samples.time - 0.5 * self.time_step
                wanted = np.column_stack(
                    [np.interp(middle, times, planned[:, leg]) for leg in range(4)]
                )
                error = float(np.abs(samples.contact_force[:, :, 2] - wanted).max()) / self.weight
                self.max_load_error = float(np.fmax(self.max_load_error, error))
        for event in samples.events:
            self.events.append(event)
            self.tips += event.kind == EventKind.TIP
            self.slips += event.kind == EventKind.SLIP
            self.falls += event.kind == EventKind.FALL
        self.index += len(samples.time)
        return margins

    def counts(self) -> dict:
        """The running summary, as PlantStatus fields."""
        return dict(
            tips=self.tips,
            slips=self.slips,
            falls=self.falls,
            min_cop_margin=self.min_margin if math.isfinite(self.min_margin) else math.nan,
            distance=0.0 if math.isnan(self.end_x) else self.end_x - self.start_x,
            max_torque=self.max_torque,
            max_load_error=float(self.max_load_error),
        )
