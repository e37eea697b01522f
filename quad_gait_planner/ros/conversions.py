"""Between the ROS-free core and ROS messages: the only non-node module that imports messages.

Frames: every pose, point and polygon is in the world frame (``frame_id`` given by the caller,
"odom" by default), REP 103; times are seconds from the trajectory's ``header.stamp``.
"""

from __future__ import annotations

import array
import math

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, PointStamped, Pose, PoseStamped, Vector3
from nav_msgs.msg import Odometry, Path
from quad_gait_msgs.msg import ContactState as ContactStateMsg
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import PlantStatus as PlantStatusMsg
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from ..gait.crawl import StepCommand
from ..planning.planner import GaitPlan
from ..sim.events import PlantEvent
from ..sim.targets import JointTrajectoryTarget
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES


def command_from_msg(msg: StepCommandMsg) -> StepCommand:
    """The core's command from a message (values are validated by the planner)."""
    return StepCommand(length=float(msg.length), height=float(msg.height), speed=float(msg.speed))


def _split(seconds: float) -> tuple[int, int]:
    """(whole seconds, nanoseconds in [0, 1e9)) of ``seconds``."""
    whole = math.floor(seconds)
    nanoseconds = int(round((seconds - whole) * 1e9))
    if nanoseconds >= 1_000_000_000:
        whole, nanoseconds = whole + 1, nanoseconds - 1_000_000_000
    return int(whole), nanoseconds


def duration_msg(seconds: float) -> Duration:
    """A builtin_interfaces/Duration of ``seconds`` >= 0."""
    whole, nanoseconds = _split(seconds)
    return Duration(sec=whole, nanosec=nanoseconds)


def time_msg(seconds: float) -> Time:
    """A builtin_interfaces/Time of ``seconds`` since the clock's epoch."""
    stamp = duration_msg(seconds)
    return Time(sec=stamp.sec, nanosec=stamp.nanosec)


def seconds_of(stamp) -> float:
    """Seconds of a builtin_interfaces Time or Duration."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def split_stamps(seconds: np.ndarray) -> tuple[list[int], list[int]]:
    """``_split`` of every entry of a float array [s]: (whole seconds, nanoseconds) lists, each
    as a Time message's fields would hold it (``time_msg``)."""
    whole = np.floor(seconds)
    nanoseconds = np.rint((seconds - whole) * 1e9)  # rint rounds half to even, as round() does
    carry = nanoseconds >= 1e9
    whole[carry] += 1.0
    nanoseconds[carry] -= 1e9
    return whole.astype(np.int64).tolist(), nanoseconds.astype(np.int64).tolist()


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
    plan: GaitPlan, robot: RobotModel, start: float, frame_id: str
) -> JointTrajectory:
    """The 12 joint positions, velocities and accelerations at the plan's trajectory points;
    header.stamp = ``start`` [s], the time execution should begin; time_from_start strictly
    increasing from 0."""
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
) -> GaitPlanMsg:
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
        message.time = _float_list(motion.time - motion.time[0])
        message.base_positions = _float_list(motion.q[:, :3])
        message.base_orientations = _float_list(motion.q[:, 3:7])
        message.planned_zmp_x = _float_list(plan.zmp[:, 0])
        message.planned_zmp_y = _float_list(plan.zmp[:, 1])
        message.contact_mask = array.array("B", contact_mask(plan.samples.stance))
        message.foot_positions = _float_list(plan.samples.foot_position.reshape(-1, 12))
    return message


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(points: np.ndarray, z: float | None = None) -> list[Point]:
    """A Point per row (x, y, and z from the row or, when given, ``z``)."""
    if z is not None:
        return [Point(x=x, y=y, z=z) for x, y in np.asarray(points, dtype=float)[:, :2].tolist()]
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(points, dtype=float)[:, :3].tolist()]


def zmp_markers(
    plan: GaitPlan, stamp: float, frame_id: str, namespace: str = "planned"
) -> MarkerArray:
    """The planned ZMP route (line strip), every support polygon (closed line strips) and the
    COM's ground projection (line strip), on the ground plane."""
    header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    markers = MarkerArray()
    route = Marker(
        header=header, ns=f"{namespace}_zmp", id=0, type=Marker.LINE_STRIP, action=Marker.ADD
    )
    route.scale.x, route.color = 0.005, _color(0.85, 0.1, 0.1)
    route.pose.orientation.w = 1.0
    route.points = _points(plan.zmp, 0.002)
    markers.markers.append(route)
    samples = plan.samples
    seen, index = set(), 0
    for k, key in enumerate(zip(samples.step.tolist(), samples.phase.tolist())):
        if key in seen:
            continue
        seen.add(key)
        vertices = samples.support_polygon(k).vertices
        polygon = Marker(
            header=header,
            ns=f"{namespace}_support_polygon",
            id=index,
            type=Marker.LINE_STRIP,
            action=Marker.ADD,
        )
        polygon.scale.x, polygon.color = 0.003, _color(0.1, 0.3, 0.9, 0.6)
        polygon.pose.orientation.w = 1.0
        polygon.points = _points(np.vstack([vertices, vertices[:1]]), 0.001)
        markers.markers.append(polygon)
        index += 1
    com = Marker(
        header=header,
        ns=f"{namespace}_com_ground",
        id=0,
        type=Marker.LINE_STRIP,
        action=Marker.ADD,
    )
    com.scale.x, com.color = 0.004, _color(0.1, 0.1, 0.1, 0.8)
    com.pose.orientation.w = 1.0
    com.points = _points(samples.body_position[:, :2], 0.0)
    markers.markers.append(com)
    return markers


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


# --- the plant's messages ------------------------------------------------------------------


def trajectory_target_from_msg(msg: JointTrajectory, robot: RobotModel) -> JointTrajectoryTarget:
    """The trajectory to track, columns in the robot's joint order (the message's may be any);
    time [s] = time_from_start.  Accelerations and effort (the feed-forward torque [N m]) are
    optional (given for every point or for none; absent accelerations are zero).

    Raises ValueError whose text starts with the offending field: ``joint_names: ...``,
    ``points: ...`` or ``points[k].<field>: ...``.
    """
    names = list(msg.joint_names)
    wanted = list(robot.joint_names)
    if len(set(names)) != len(names):
        repeated = sorted({name for name in names if names.count(name) > 1})
        raise ValueError(f"joint_names: repeated names {repeated}")
    if set(names) != set(wanted):
        raise ValueError(
            f"joint_names: must be the {len(wanted)} joints of robot {robot.name!r} (any "
            f"order); missing {sorted(set(wanted) - set(names))}, unknown "
            f"{sorted(set(names) - set(wanted))}"
        )
    points = msg.points
    if len(points) < 2:
        raise ValueError(f"points: need at least 2 points, got {len(points)}")
    # The common case in bulk (this runs on the node's executor thread while the simulation runs
    # on another, so per-element Python work here slows the simulation down); a trajectory it
    # does not accept is walked point by point to name the first offending field.
    columns = _regular_columns(points, len(names))
    if columns is None:
        columns = _checked_columns(points, names)
    times, positions, velocities, accelerations, efforts = columns
    return JointTrajectoryTarget(
        times, tuple(names), positions, velocities, accelerations, efforts
    ).for_robot(robot)


_POINT_FIELDS = ("positions", "velocities", "accelerations", "effort")


def _regular_columns(points, width: int) -> tuple | None:
    """(times, positions, velocities, accelerations, efforts or None) of points whose times are
    finite, >= 0 and strictly increasing and whose fields all have ``width`` finite values
    (accelerations and effort: or none, in every point); None for any other points."""
    times = np.array([seconds_of(point.time_from_start) for point in points])
    if not (np.all(np.isfinite(times)) and times[0] >= 0.0 and np.all(np.diff(times) > 0.0)):
        return None
    columns = []
    for field in _POINT_FIELDS:
        rows = [getattr(point, field) for point in points]
        sizes = set(map(len, rows))
        if sizes == {0} and field in ("accelerations", "effort"):
            columns.append(np.zeros((len(points), width)) if field == "accelerations" else None)
            continue
        if sizes != {width}:
            return None
        # float64[] fields hold array.array('d') (the generated setters convert anything else),
        # whose buffers join without a Python float per value.
        values = np.frombuffer(b"".join(rows), dtype=float).reshape(len(points), width)
        if not np.all(np.isfinite(values)):
            return None
        columns.append(values)
    return (times, *columns)


def _checked_columns(points, names: list[str]) -> tuple:
    """_regular_columns' result, point by point; raises ValueError naming the first offending
    point and field."""
    count, width = len(points), len(names)
    times = np.empty(count)
    columns = {field: np.zeros((count, width)) for field in _POINT_FIELDS}
    optional_given = {}
    for k, point in enumerate(points):
        t = seconds_of(point.time_from_start)
        if not math.isfinite(t) or t < 0.0:
            raise ValueError(f"points[{k}].time_from_start: must be >= 0, got {t} s")
        if k and t <= times[k - 1]:
            raise ValueError(
                f"points[{k}].time_from_start: {t:.9f} s is not after points[{k - 1}]'s "
                f"{times[k - 1]:.9f} s; times must be strictly increasing"
            )
        times[k] = t
        for field, values in columns.items():
            given = len(getattr(point, field))
            if field in ("accelerations", "effort"):
                expected = optional_given.setdefault(field, given)
                if given not in (0, width) or given != expected:
                    raise ValueError(
                        f"points[{k}].{field}: expected "
                        f"{expected if given != expected else width} values (give {width}, "
                        f"one per joint, for every point or none), got {given}"
                    )
                if given == 0:
                    continue
            elif given != width:
                raise ValueError(
                    f"points[{k}].{field}: expected {width} values (one per joint), got {given}"
                )
            row = np.asarray(getattr(point, field), dtype=float)
            if not np.all(np.isfinite(row)):
                bad = names[int(np.argmin(np.isfinite(row)))]
                raise ValueError(f"points[{k}].{field}: non-finite value for joint {bad!r}")
            values[k] = row
    efforts = columns["effort"] if optional_given.get("effort") else None
    return times, columns["positions"], columns["velocities"], columns["accelerations"], efforts


def plan_schedule_from_msg(msg: GaitPlanMsg) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time [s] from execution_start (N), base configuration N x 7 (position [m], quaternion x
    y z w), planned stance N x 4 bool in LEG_NAMES order) of a successful GaitPlan.

    Raises ValueError naming the field when the series are missing or of unequal length.
    """
    count = len(msg.time)
    if count < 2:
        raise ValueError(f"time: need at least 2 samples, got {count}")
    for field, per_sample in (
        ("base_positions", 3),
        ("base_orientations", 4),
        ("contact_mask", 1),
    ):
        if len(getattr(msg, field)) != per_sample * count:
            raise ValueError(
                f"{field}: expected {per_sample * count} values ({per_sample} per sample, "
                f"{count} samples), got {len(getattr(msg, field))}"
            )
    if list(msg.leg_names) not in ([], list(LEG_NAMES)):
        raise ValueError(f"leg_names: expected {list(LEG_NAMES)}, got {list(msg.leg_names)}")
    base = np.column_stack(
        [
            np.asarray(msg.base_positions, dtype=float).reshape(count, 3),
            np.asarray(msg.base_orientations, dtype=float).reshape(count, 4),
        ]
    )
    return np.asarray(msg.time, dtype=float), base, stance_from_mask(msg.contact_mask)


class PlantSampleMessages:
    """The plant's per-sample messages, one reusable object per topic (a publisher serializes
    a message when it publishes it, so one object can be refilled for every sample): clock
    (rosgraph_msgs/Clock), joint_states (sensor_msgs/JointState), odom (nav_msgs/Odometry of the
    free-flyer base: pose in the world, twist in the base frame), contact_state
    (quad_gait_msgs/ContactState) and measured_zmp (geometry_msgs/PointStamped).

    ``fill`` takes plain Python values (the node converts a run's outputs to lists in bulk), so
    that a sample costs field assignments only; what never changes (names, frames, the four
    force vectors) is set once here.
    """

    def __init__(self, joint_names, frame_id: str, child_frame_id: str):
        self.clock = Clock()
        self.joint_state = JointState()
        self.joint_state.name = list(joint_names)
        self.odometry = Odometry()
        self.odometry.header.frame_id = frame_id
        self.odometry.child_frame_id = child_frame_id
        self.contact_state = ContactStateMsg()
        self.contact_state.header.frame_id = frame_id
        self.contact_state.leg_names = list(LEG_NAMES)
        self.contact_state.forces = [Vector3() for _ in LEG_NAMES]
        self.zmp = PointStamped()
        self.zmp.header.frame_id = frame_id
        # The sub-messages filled at every sample, looked up once.
        self._stamps = (
            self.clock.clock,
            self.joint_state.header.stamp,
            self.odometry.header.stamp,
            self.contact_state.header.stamp,
            self.zmp.header.stamp,
        )
        pose, twist = self.odometry.pose.pose, self.odometry.twist.twist
        self._pose = (pose.position, pose.orientation)
        self._twist = (twist.linear, twist.angular)

    def fill(
        self,
        sec: int,
        nanosec: int,
        position: list,
        velocity: list,
        effort: list,
        pose: list,
        twist: list,
        contact: list,
        forces: list,
        cop: list,
        margin: float,
    ) -> None:
        """One sample: stamp (sec, nanosec, as ``_split``), joint angles [rad], rates [rad/s],
        torques [N m] (12 lists each, the names' order), base pose (7: position [m], quaternion
        x y z w), base twist (6: linear [m/s], angular [rad/s], base frame), contact flags (4
        bools), ground forces (12: x y z per leg [N], world), centre of pressure (x, y) [m]
        (nan: none) and its support margin [m].  The zmp message is filled with the centre of
        pressure whether or not it is valid (the node publishes it only when it is)."""
        for stamp in self._stamps:
            stamp.sec, stamp.nanosec = sec, nanosec
        joint_state = self.joint_state
        joint_state.position, joint_state.velocity, joint_state.effort = position, velocity, effort
        point, orientation = self._pose
        point.x, point.y, point.z, orientation.x, orientation.y, orientation.z, orientation.w = (
            pose
        )
        linear, angular = self._twist
        linear.x, linear.y, linear.z, angular.x, angular.y, angular.z = twist
        message = self.contact_state
        message.in_contact = contact
        for vector, i in zip(message.forces, range(0, 12, 3)):
            vector.x, vector.y, vector.z = forces[i : i + 3]
        x, y = cop
        valid = math.isfinite(x) and math.isfinite(y)
        message.centre_of_pressure_valid = valid
        centre = message.centre_of_pressure
        centre.x, centre.y, centre.z = (x, y, 0.0) if valid else (0.0, 0.0, 0.0)
        message.support_margin = margin
        zmp = self.zmp.point
        zmp.x, zmp.y, zmp.z = x, y, 0.0


def clock_msg(stamp: float) -> Clock:
    """rosgraph_msgs/Clock at ``stamp`` [s] of simulated time."""
    return Clock(clock=time_msg(stamp))


def route_point(x: float, y: float) -> Point:
    """A point [m] of the measured CoP route, just above the ground."""
    return Point(x=float(x), y=float(y), z=0.003)


class MeasuredZmpMarkers:
    """measured_zmp_markers: the measured CoP route's newest piece (``route_point``s, line strip
    ``piece`` of namespace measured_zmp: the pieces, each starting where the previous one ended,
    draw the whole route while each message stays small; none when it has fewer than 2 points)
    and the current contact polygon (k x 2 vertices in order [m], closed line strip; deleted when
    it has fewer than 2).  Its two Marker objects are made once and refilled for every message
    (a Marker builds about twenty default sub-messages when constructed)."""

    def __init__(self, frame_id: str):
        self.line = Marker(ns="measured_zmp", type=Marker.LINE_STRIP, action=Marker.ADD)
        self.line.scale.x, self.line.color = 0.004, _color(0.1, 0.6, 0.1)
        self.outline = Marker(ns="measured_contact_polygon", id=0, type=Marker.LINE_STRIP)
        self.outline.scale.x, self.outline.color = 0.003, _color(0.9, 0.5, 0.0, 0.8)
        for marker in (self.line, self.outline):
            marker.header.frame_id = frame_id
            marker.pose.orientation.w = 1.0

    def message(
        self, stamp: float, route: list[Point], piece: int, polygon: np.ndarray
    ) -> MarkerArray:
        """The MarkerArray at ``stamp`` [s]; it holds this object's markers, so it is valid until
        the next call."""
        sec, nanosec = _split(stamp)
        markers = MarkerArray()
        if len(route) >= 2:
            line = self.line
            line.header.stamp.sec, line.header.stamp.nanosec = sec, nanosec
            line.id = int(piece)
            line.points = list(route)
            markers.markers.append(line)
        outline = self.outline
        outline.header.stamp.sec, outline.header.stamp.nanosec = sec, nanosec
        vertices = np.asarray(polygon).reshape(-1, 2)
        if len(vertices) >= 2:
            outline.action = Marker.ADD
            outline.points = _points(np.vstack([vertices, vertices[:1]]), 0.002)
        else:
            outline.action = Marker.DELETE
            outline.points = []
        markers.markers.append(outline)
        return markers


def plant_event_text(event: PlantEvent, origin: float = 0.0) -> str:
    """One PlantStatus.events entry: "kind leg t=...: detail", t [s] from ``origin`` (the
    trajectory's start), leg "-" for whole-robot events such as a fall."""
    return (
        f"{event.kind.value} {event.leg_name or '-'} t={event.time - origin:.4f}: {event.detail}"
    )


def plant_status_msg(
    stamp: float,
    state: str,
    reason: str,
    trajectory_stamp: Time,
    events=(),
    tips: int = 0,
    slips: int = 0,
    falls: int = 0,
    min_cop_margin: float = math.nan,
    distance: float = 0.0,
    max_torque: float = 0.0,
    duration: float = 0.0,
    real_time_factor: float = 0.0,
    event_origin: float = 0.0,
) -> PlantStatusMsg:
    """quad_gait_msgs/PlantStatus (see the message for the fields' meaning and units); event
    times are given from ``event_origin`` [s] (``plant_event_text``)."""
    message = PlantStatusMsg(
        state=state,
        reason=reason,
        trajectory_stamp=trajectory_stamp,
        events=[plant_event_text(e, event_origin) for e in events],
        tips=int(tips),
        slips=int(slips),
        falls=int(falls),
        min_cop_margin=float(min_cop_margin),
        distance=float(distance),
        max_torque=float(max_torque),
        duration=float(duration),
        real_time_factor=float(real_time_factor),
    )
    message.header.stamp = time_msg(stamp)
    return message
