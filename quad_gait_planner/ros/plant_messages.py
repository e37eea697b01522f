"""The plant node's messages <-> the core's values: the JointTrajectory it tracks
(``JointTrajectoryTarget``) and the GaitPlan's planned schedule it reads, and the per-sample
messages (clock, joint_states, odom, contact_state, measured_zmp) and PlantStatus it publishes.

Frames: poses, points and ground forces in the world frame (``frame_id`` given by the caller,
"odom" by default), the odometry's twist in the base frame, REP 103; lengths [m], joint angles
[rad], rates [rad/s], torques [N m], forces [N]; times are seconds [s] (simulated time; a
trajectory's from its ``header.stamp``).
"""

from __future__ import annotations

import math
from collections import Counter

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, Vector3
from nav_msgs.msg import Odometry
from quad_gait_msgs.msg import ContactState as ContactStateMsg
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import PlantStatus as PlantStatusMsg
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from ..sim.events import PlantEvent
from ..sim.targets import JointTrajectoryTarget
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES
from .planner_messages import stance_from_mask
from .stamps import seconds_of, time_msg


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
        repeated = sorted(name for name, count in Counter(names).items() if count > 1)
        raise ValueError(f"joint_names: repeated names {_few(repeated)}")
    if set(names) != set(wanted):
        raise ValueError(
            f"joint_names: must be the {len(wanted)} joints of robot {robot.name!r} (any "
            f"order); missing {_few(sorted(set(wanted) - set(names)))}, unknown "
            f"{_few(sorted(set(names) - set(wanted)))}"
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


def _few(names: list, at_most: int = 12) -> str:
    """A list of names as text, the first ``at_most`` of them (a hostile message may hold
    thousands: its answer stays one short line)."""
    shown = [name[:40] for name in names[:at_most]]
    more = f" and {len(names) - at_most} more" if len(names) > at_most else ""
    return f"{shown}{more}"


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


QUATERNION_TOLERANCE = 1e-3
"""How far from 1 a gait_plan's base quaternion's norm may be (the planner's are unit to 1e-15;
a drawn-out quaternion is a corrupt message, not rounding)."""


def plan_schedule_from_msg(
    msg: GaitPlanMsg, max_samples: int | None = None, max_duration: float = math.inf
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """(time [s] from execution_start (N), base configuration N x 7 (position [m], quaternion x
    y z w), planned stance N x 4 bool in LEG_NAMES order, planned normal force of each foot N x
    4 [N] or None when contact_forces is empty) of a successful GaitPlan.

    Raises ValueError whose text starts with the offending field when the series are missing
    or of unequal length, a value is not finite, the times do not strictly increase, a
    quaternion's norm is not 1 within ``QUATERNION_TOLERANCE``, execution_start.nanosec is
    not below 1e9, or it has more than ``max_samples`` samples or lasts beyond ``max_duration``
    [s] (what the plant keeps of a plan stays bounded).
    """
    stamp_error = nanosec_error(msg.execution_start, "execution_start")
    if stamp_error:
        raise ValueError(stamp_error)
    count = len(msg.time)
    if count < 2:
        raise ValueError(f"time: need at least 2 samples, got {count}")
    if max_samples is not None and count > max_samples:
        raise ValueError(f"time: {count} samples, more than the {max_samples} the plant keeps")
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
    times = np.asarray(msg.time, dtype=float)
    positions = np.asarray(msg.base_positions, dtype=float).reshape(count, 3)
    orientations = np.asarray(msg.base_orientations, dtype=float).reshape(count, 4)
    for field, values in (
        ("time", times[:, None]),
        ("base_positions", positions),
        ("base_orientations", orientations),
    ):
        finite = np.isfinite(values).all(axis=1)
        if not finite.all():
            k = int(np.argmin(finite))
            raise ValueError(f"{field}: sample {k} holds a non-finite value {values[k].tolist()}")
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0)) + 1
        raise ValueError(
            f"time: sample {k} ({times[k]!r} s) is not after sample {k - 1} "
            f"({times[k - 1]!r} s); times must be strictly increasing"
        )
    if times[-1] - times[0] > max_duration:
        raise ValueError(
            f"time: the plan lasts {times[-1] - times[0]:.9g} s, beyond {max_duration:g} s "
            "(max_trajectory_duration)"
        )
    norms = np.linalg.norm(orientations, axis=1)
    off = np.abs(norms - 1.0) > QUATERNION_TOLERANCE
    if off.any():
        k = int(np.argmax(off))
        raise ValueError(
            f"base_orientations: sample {k} has norm {norms[k]:.6g}; a unit quaternion "
            f"(x y z w) within {QUATERNION_TOLERANCE:g} is expected"
        )
    base = np.column_stack([positions, orientations])
    normal = None
    if len(msg.contact_forces):
        if len(msg.contact_forces) != 12 * count:
            raise ValueError(
                f"contact_forces: expected {12 * count} values (12 per sample, {count} samples) "
                f"or none, got {len(msg.contact_forces)}"
            )
        forces = np.asarray(msg.contact_forces, dtype=float).reshape(count, 4, 3)
        if not np.isfinite(forces).all():
            k = int(np.argmin(np.isfinite(forces).all(axis=(1, 2))))
            raise ValueError(f"contact_forces: sample {k} holds a non-finite value")
        normal = forces[:, :, 2]
    return times, base, stance_from_mask(msg.contact_mask), normal


def nanosec_error(stamp, field: str) -> str | None:
    """``<field>.nanosec: ...`` when a Time or Duration's nanosec is not below 1e9, else None
    (rclpy accepts any uint32 there, and seconds_of would read 3e9 ns as 3 s)."""
    if stamp.nanosec >= 1_000_000_000:
        return f"{field}.nanosec: {stamp.nanosec} is not below 1e9 (a second's nanoseconds)"
    return None


def trajectory_limit_error(
    msg: JointTrajectory, max_points: int, max_duration: float
) -> str | None:
    """Why a trajectory is too large to execute (its field first), or None: more than
    ``max_points`` points, a header.stamp or time_from_start nanosec of 1e9 or more, or a last
    time_from_start beyond ``max_duration`` [s].  Checked before the points are converted, so
    that a huge trajectory costs no more than its message."""
    error = nanosec_error(msg.header.stamp, "header.stamp")
    if error:
        return error
    points = msg.points
    if len(points) > max_points:
        return (
            f"points: {len(points)} points, more than max_trajectory_points ({max_points}); "
            "nothing executed"
        )
    for k, point in enumerate(points):
        error = nanosec_error(point.time_from_start, f"points[{k}].time_from_start")
        if error:
            return error
    if points:
        k = len(points) - 1
        last = seconds_of(points[k].time_from_start)
        if last > max_duration:
            return (
                f"points[{k}].time_from_start: {last:.9g} s is beyond max_trajectory_duration "
                f"({max_duration:g} s); nothing executed"
            )
    return None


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
        """One sample: stamp (sec, nanosec, as ``split_seconds``), joint angles [rad], rates
        [rad/s], torques [N m] (12 lists each, the names' order), base pose (7: position [m],
        quaternion x y z w), base twist (6: linear [m/s], angular [rad/s], base frame), contact
        flags (4 bools), ground forces (12: x y z per leg [N], world), centre of pressure (x, y)
        [m] (nan: none) and its support margin [m].  The zmp message is filled with the centre
        of pressure whether or not it is valid (the node publishes it only when it is)."""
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
    max_load_error: float = math.nan,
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
        max_load_error=float(max_load_error),
        duration=float(duration),
        real_time_factor=float(real_time_factor),
    )
    message.header.stamp = time_msg(stamp)
    return message
