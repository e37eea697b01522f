"""Between the ROS-free core and ROS messages: the only non-node module that imports messages.

Frames: every pose, point and polygon is in the world frame (``frame_id`` given by the caller,
"odom" by default), REP 103; times are seconds from the trajectory's ``header.stamp``.
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, PoseStamped
from nav_msgs.msg import Path
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from .gait import StepCommand
from .planner import GaitPlan
from .robot_model import RobotModel
from .robot_spec import LEG_NAMES
from .support_polygon import SupportPolygon


def command_from_msg(msg: StepCommandMsg) -> StepCommand:
    """The core's command from a message (values are validated by the planner)."""
    return StepCommand(length=float(msg.length), height=float(msg.height), speed=float(msg.speed))


def duration_msg(seconds: float) -> Duration:
    """A builtin_interfaces/Duration of ``seconds`` >= 0."""
    whole = math.floor(seconds)
    nanoseconds = int(round((seconds - whole) * 1e9))
    if nanoseconds >= 1_000_000_000:
        whole, nanoseconds = whole + 1, nanoseconds - 1_000_000_000
    return Duration(sec=int(whole), nanosec=nanoseconds)


def time_msg(seconds: float) -> Time:
    """A builtin_interfaces/Time of ``seconds`` since the clock's epoch."""
    stamp = duration_msg(seconds)
    return Time(sec=stamp.sec, nanosec=stamp.nanosec)


def seconds_of(stamp) -> float:
    """Seconds of a builtin_interfaces Time or Duration."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def _pose(position: np.ndarray, quaternion: np.ndarray) -> Pose:
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in position)
    (pose.orientation.x, pose.orientation.y, pose.orientation.z,
     pose.orientation.w) = (float(v) for v in quaternion)
    return pose


def joint_trajectory_msg(plan: GaitPlan, robot: RobotModel, start: float, frame_id: str) -> JointTrajectory:
    """The plan's 12 joint positions, velocities and accelerations; header.stamp = ``start`` [s],
    the time execution should begin; time_from_start strictly increasing from 0."""
    message = JointTrajectory()
    message.header = Header(stamp=time_msg(start), frame_id=frame_id)
    message.joint_names = list(robot.joint_names)
    q_index, v_index = robot.joint_q_indices(), robot.joint_v_indices()
    motion, origin = plan.motion, float(plan.motion.time[0])
    for k in range(len(motion.time)):
        point = JointTrajectoryPoint()
        point.positions = motion.q[k, q_index].tolist()
        point.velocities = motion.v[k, v_index].tolist()
        point.accelerations = motion.a[k, v_index].tolist()
        point.time_from_start = duration_msg(float(motion.time[k]) - origin)
        message.points.append(point)
    return message


def contact_mask(stance: np.ndarray) -> list[int]:
    """One byte per sample: bit i set when leg i (LEG_NAMES order) is in stance."""
    weights = 1 << np.arange(len(LEG_NAMES))
    return [int(v) for v in (np.asarray(stance, dtype=int) @ weights)]


def stance_from_mask(mask) -> np.ndarray:
    """Inverse of contact_mask: N x 4 booleans."""
    values = np.asarray(list(mask), dtype=int)
    return ((values[:, None] >> np.arange(len(LEG_NAMES))) & 1).astype(bool)


def gait_plan_msg(plan: GaitPlan, command: StepCommandMsg, stamp: float, frame_id: str,
                  execution_start: float = 0.0) -> GaitPlanMsg:
    """The GaitPlan message of a plan (or of a rejection: success false with the reason);
    execution_start [s] is its trajectory's header.stamp."""
    message = GaitPlanMsg()
    message.header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    message.execution_start = time_msg(execution_start)
    message.command = command
    message.success = bool(plan.success)
    message.reason = plan.reason
    message.sequence = plan.sequence
    for field in ("per", "yh", "step_duration"):
        value = getattr(plan, field)
        setattr(message, field, float(value) if value is not None else math.nan)
    message.min_zmp_margin = float(plan.recheck_margin)
    message.solve_time = float(plan.solve_time)
    message.iterations = int(plan.iterations)
    message.solver_status = plan.solver_status
    message.leg_names = list(LEG_NAMES)
    if plan.success:
        motion = plan.motion
        message.time = (motion.time - motion.time[0]).tolist()
        message.base_poses = [_pose(q[:3], q[3:7]) for q in motion.q]
        message.planned_zmp_x = plan.zmp[:, 0].tolist()
        message.planned_zmp_y = plan.zmp[:, 1].tolist()
        message.contact_mask = contact_mask(plan.samples.stance)
        message.foot_positions = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))
                                  for p in plan.samples.foot_position.reshape(-1, 3)]
    return message


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(xy: np.ndarray, z: float = 0.0) -> list[Point]:
    return [Point(x=float(p[0]), y=float(p[1]), z=z) for p in xy]


def zmp_markers(plan: GaitPlan, stamp: float, frame_id: str, namespace: str = "planned") -> MarkerArray:
    """The planned ZMP route (line strip), every support polygon (closed line strips) and the
    COM's ground projection (line strip), on the ground plane."""
    header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    markers = MarkerArray()
    route = Marker(header=header, ns=f"{namespace}_zmp", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    route.scale.x, route.color = 0.005, _color(0.85, 0.1, 0.1)
    route.pose.orientation.w = 1.0
    route.points = _points(plan.zmp, 0.002)
    markers.markers.append(route)
    samples = plan.samples
    seen, index = set(), 0
    for k in range(len(samples.time)):
        key = (int(samples.step[k]), int(samples.phase[k]))
        if key in seen:
            continue
        seen.add(key)
        vertices = SupportPolygon.from_points(samples.foot_position[k][samples.stance[k]][:, :2]).vertices
        polygon = Marker(header=header, ns=f"{namespace}_support_polygon", id=index,
                         type=Marker.LINE_STRIP, action=Marker.ADD)
        polygon.scale.x, polygon.color = 0.003, _color(0.1, 0.3, 0.9, 0.6)
        polygon.pose.orientation.w = 1.0
        polygon.points = _points(np.vstack([vertices, vertices[:1]]), 0.001)
        markers.markers.append(polygon)
        index += 1
    com = Marker(header=header, ns=f"{namespace}_com_ground", id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    com.scale.x, com.color = 0.004, _color(0.1, 0.1, 0.1, 0.8)
    com.pose.orientation.w = 1.0
    com.points = _points(samples.body_position[:, :2], 0.0)
    markers.markers.append(com)
    return markers


def base_path_msg(plan: GaitPlan, stamp: float, frame_id: str) -> Path:
    """The planned base path as nav_msgs/Path (one pose per output sample)."""
    header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    path = Path(header=header)
    origin = float(plan.motion.time[0])
    for q, t in zip(plan.motion.q, plan.motion.time):
        path.poses.append(PoseStamped(header=Header(stamp=time_msg(stamp + float(t) - origin),
                                                    frame_id=frame_id), pose=_pose(q[:3], q[3:7])))
    return path
