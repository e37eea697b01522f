"""The planner node's messages <-> the core's values: the StepCommand it reads, and the
GaitPlan, JointTrajectory and nav_msgs/Path it publishes for a plan (with the GaitPlan's contact
mask encoding, which the plant and the demo decode).

Frames: every pose and point is in the world frame (``frame_id`` given by the caller, "odom" by
default), REP 103; lengths [m], speeds [m/s], joint angles [rad] (rates [rad/s], accelerations
[rad/s^2]); times are seconds [s], a trajectory's from its ``header.stamp``.
"""

from __future__ import annotations

import array
import math

import numpy as np
from geometry_msgs.msg import Pose, PoseStamped
from nav_msgs.msg import Path
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..gait.crawl import StepCommand
from ..planning.planner import GaitPlan
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES
from .stamps import split_stamps, time_msg


def command_from_msg(msg: StepCommandMsg) -> StepCommand:
    """The core's command from a message (values are validated by the planner)."""
    return StepCommand(
        length=float(msg.length),
        height=float(msg.height),
        speed=float(msg.speed),
        lateral=float(msg.lateral),
        turn=float(msg.turn),
    )


def command_msg(command: StepCommand) -> StepCommandMsg:
    """The message of a core command (its header left empty)."""
    return StepCommandMsg(
        length=float(command.length),
        height=float(command.height),
        speed=float(command.speed),
        lateral=float(command.lateral),
        turn=float(command.turn),
    )


def _float_list(values) -> array.array:
    """float64[] field content without the generated setter's per-element checks."""
    return array.array("d", np.ascontiguousarray(values, dtype=float).tobytes())


def _float_rows(matrix: np.ndarray) -> list[array.array]:
    """The rows of an N x M matrix as float64[] field contents (see _float_list)."""
    flat, width = _float_list(matrix), matrix.shape[1]
    return [flat[k : k + width] for k in range(0, len(flat), width)]


def _set_pose(
    pose: Pose, x: float, y: float, z: float, qx: float, qy: float, qz: float, qw: float
) -> Pose:
    """Fill ``pose`` in place (message constructors build every default sub-message anyway)."""
    position, orientation = pose.position, pose.orientation
    position.x, position.y, position.z = x, y, z
    orientation.x, orientation.y, orientation.z, orientation.w = qx, qy, qz, qw
    return pose


def joint_trajectory_msg(
    plan: GaitPlan,
    robot: RobotModel,
    start: float,
    frame_id: str,
    efforts: np.ndarray | None = None,
) -> JointTrajectory:
    """The 12 joint positions, velocities and accelerations at the plan's trajectory points and,
    when given, their efforts (the planned joint torques, points x 12 [N m]); header.stamp =
    ``start`` [s], the time execution should begin; time_from_start strictly increasing from
    0."""
    message = JointTrajectory()
    message.header = Header(stamp=time_msg(start), frame_id=frame_id)
    message.joint_names = list(robot.joint_names)
    v_index, motion = robot.joint_v_indices(), plan.trajectory
    rows = zip(
        _float_rows(motion.q[:, robot.joint_q_indices()]),
        _float_rows(motion.v[:, v_index]),
        _float_rows(motion.a[:, v_index]),
        *split_stamps(motion.time - motion.time[0]),
    )
    points = []
    for positions, velocities, accelerations, sec, nanosec in rows:
        point = JointTrajectoryPoint()
        point.positions, point.velocities, point.accelerations = (
            positions,
            velocities,
            accelerations,
        )
        point.time_from_start.sec, point.time_from_start.nanosec = sec, nanosec
        points.append(point)
    if efforts is not None:
        for point, effort in zip(points, _float_rows(efforts)):
            point.effort = effort
    message.points = points
    return message


def contact_mask(stance: np.ndarray) -> list[int]:
    """One byte per sample: bit i set when leg i (LEG_NAMES order) is in stance."""
    weights = 1 << np.arange(len(LEG_NAMES))
    return [int(v) for v in (np.asarray(stance, dtype=int) @ weights)]


def stance_from_mask(mask) -> np.ndarray:
    """Inverse of contact_mask: N x 4 booleans."""
    values = np.array(mask, dtype=int)
    return ((values[:, None] >> np.arange(len(LEG_NAMES))) & 1).astype(bool)


def gait_plan_msg(
    plan: GaitPlan,
    command: StepCommandMsg,
    stamp: float,
    frame_id: str,
    execution_start: float = 0.0,
    start_state: str = "",
    contact_forces: np.ndarray | None = None,
) -> GaitPlanMsg:
    """The GaitPlan message of a plan (or of a rejection: success false with the reason);
    execution_start [s] is its trajectory's header.stamp, start_state where the cycle starts
    (``planning.start_states``: nominal, chained, measured), contact_forces the planned ground
    force on each foot at each sample (samples x 4 x 3 [N]; None: left empty)."""
    message = GaitPlanMsg()
    message.header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    message.execution_start = time_msg(execution_start)
    message.command = command
    message.success = bool(plan.success)
    message.reason = plan.reason
    message.start_state = start_state
    message.sequence = plan.sequence
    for field in ("per", "yh", "step_duration"):
        value = getattr(plan, field)
        setattr(message, field, float(value) if value is not None else math.nan)
    message.min_zmp_margin = float(plan.recheck_margin)
    message.min_load_share = float(plan.min_load_share)
    message.solve_time = float(plan.solve_time)
    message.iterations = int(plan.iterations)
    message.solver_status = plan.solver_status
    message.leg_names = list(LEG_NAMES)
    if plan.success:
        motion = plan.motion
        message.time = _float_list(motion.time - motion.time[0])
        message.base_positions = _float_list(motion.q[:, :3])
        message.base_orientations = _float_list(motion.q[:, 3:7])
        message.planned_zmp_x = _float_list(plan.zmp[:, 0])
        message.planned_zmp_y = _float_list(plan.zmp[:, 1])
        message.contact_mask = array.array("B", contact_mask(plan.samples.stance))
        message.foot_positions = _float_list(plan.samples.foot_position.reshape(-1, 12))
        if contact_forces is not None:
            message.contact_forces = _float_list(np.asarray(contact_forces).reshape(-1, 12))
    return message


def base_path_msg(plan: GaitPlan, stamp: float, frame_id: str) -> Path:
    """The planned base path as nav_msgs/Path (one pose per output sample)."""
    header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    path = Path(header=header)
    motion = plan.motion
    poses = []
    stamps = split_stamps(stamp + motion.time - float(motion.time[0]))
    for row, sec, nanosec in zip(motion.q[:, :7].tolist(), *stamps):
        stamped = PoseStamped()
        stamped.header.stamp.sec, stamped.header.stamp.nanosec = sec, nanosec
        stamped.header.frame_id = frame_id
        _set_pose(stamped.pose, *row)
        poses.append(stamped)
    path.poses = poses
    return path
