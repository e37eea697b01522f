"""The robot's measured state from ``odom`` (``nav_msgs/Odometry``: base pose in the world, twist
in the base frame, REP 105) and ``joint_states`` (``sensor_msgs/JointState``, by joint name), as
``planning.start_states`` GaitStates.

``StateListener(node, robot, odom_topic, joint_states_topic)`` subscribes; ``fresh(now,
timeout)`` is the latest state when both topics arrived within ``timeout`` seconds of ``now``
(the node clock at reception), ``at(stamp)`` the state whose header stamps are nearest
``stamp`` (within STAMP_TOLERANCE), from the last HISTORY messages of each.  Thread-safe: the
executor writes, the planner's worker reads.
"""

from __future__ import annotations

import threading
from collections import deque
from typing import Optional

import numpy as np
import pinocchio as pin
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from ..gait.crawl import GaitState
from ..model.robot_model import RobotModel
from ..planning.start_states import measured_gait_state
from .stamps import seconds_of

HISTORY = 400
"""Messages of each topic kept for ``at`` (4 s at the plant's 100 Hz)."""
STAMP_TOLERANCE = 0.006
"""[s] how far from the asked stamp a message may be stamped."""


def base_state(pose, twist) -> tuple[list, list, np.ndarray]:
    """(position, unit quaternion x y z w, world-frame velocity) of a geometry_msgs Pose and
    its Twist in the base frame (REP 105); ValueError when not finite or not a rotation."""
    quaternion = [pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w]
    position = [pose.position.x, pose.position.y, pose.position.z]
    linear = [twist.linear.x, twist.linear.y, twist.linear.z]
    if not np.all(np.isfinite(quaternion + position + linear)):
        raise ValueError("pose or twist not finite")
    norm = np.linalg.norm(quaternion)
    if norm < 1e-9:
        raise ValueError("orientation: not a rotation (zero quaternion)")
    x, y, z, w = np.asarray(quaternion) / norm
    velocity = pin.Quaternion(w, x, y, z).toRotationMatrix() @ linear  # base -> world
    return position, [x, y, z, w], velocity


def joint_positions(msg: JointState, names: list) -> np.ndarray:
    """The positions of ``names`` (in that order) in a JointState; ValueError naming what is
    missing or not finite."""
    if len(msg.position) != len(msg.name):
        raise ValueError(
            f"name and position differ in length ({len(msg.name)}, {len(msg.position)})"
        )
    index = {name: k for k, name in enumerate(msg.name)}
    missing = [name for name in names if name not in index]
    if missing:
        shown = ", ".join(missing[:3]) + (", ..." if len(missing) > 3 else "")
        raise ValueError(f"no position of {shown}")
    joints = np.array([msg.position[index[name]] for name in names], dtype=float)
    if not np.all(np.isfinite(joints)):
        raise ValueError("position not finite")
    return joints


class StateListener:
    """The measured base pose and velocity, and joint angles, of one robot."""

    def __init__(self, node, robot: RobotModel, odom_topic: str, joint_states_topic: str):
        self.node, self.robot = node, robot
        self.names = list(robot.joint_names)
        self._lock = threading.Lock()
        self._odom: deque = deque(maxlen=HISTORY)  # (stamp [s], position, quaternion, velocity)
        self._joints: deque = deque(maxlen=HISTORY)  # (stamp [s], joint angles in robot order)
        self._received = {"odom": -np.inf, "joints": -np.inf}
        self.problem: Optional[str] = None  # why the last message could not be used (if it was)
        # A short history: a busy executor then reads recent states, not a backlog.
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(Odometry, odom_topic, self.on_odom, qos)
        node.create_subscription(JointState, joint_states_topic, self.on_joints, qos)

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def on_odom(self, msg: Odometry) -> None:
        try:
            position, quaternion, velocity = base_state(msg.pose.pose, msg.twist.twist)
        except ValueError as error:
            self.problem = f"odom: {error}"
            return
        with self._lock:
            self._odom.append((seconds_of(msg.header.stamp), position, quaternion, velocity))
            self._received["odom"] = self._now()
        self.problem = None

    def on_joints(self, msg: JointState) -> None:
        try:
            joints = joint_positions(msg, self.names)
        except ValueError as error:
            self.problem = f"joint_states: {error}"
            return
        with self._lock:
            self._joints.append((seconds_of(msg.header.stamp), joints))
            self._received["joints"] = self._now()
        self.problem = None

    def _state(self, odom, joints) -> Optional[GaitState]:
        try:
            return measured_gait_state(self.robot, odom[1], odom[2], odom[3], joints[1])
        except ValueError as error:
            self.problem = str(error)
            return None

    def age(self, now: float) -> float:
        """[s] since the older of the two topics last arrived (inf: one never did)."""
        with self._lock:
            return now - min(self._received.values())

    def fresh(self, now: float, timeout: float) -> Optional[tuple[float, GaitState]]:
        """(stamp [s], the latest measured state: the odom and joint_states of one stamp), if
        both topics arrived within ``timeout`` [s] of ``now``."""
        with self._lock:
            if not self._odom or not self._joints:
                return None
            if now - min(self._received.values()) > timeout:
                return None
            stamp = min(self._odom[-1][0], self._joints[-1][0])
        state = self.at(stamp)
        return None if state is None else (stamp, state)

    def at(self, stamp: float) -> Optional[GaitState]:
        """The measured state stamped nearest ``stamp`` [s] (None: none within
        STAMP_TOLERANCE in both topics' histories)."""
        with self._lock:
            odom = min(self._odom, key=lambda item: abs(item[0] - stamp), default=None)
            joints = min(self._joints, key=lambda item: abs(item[0] - stamp), default=None)
        if odom is None or joints is None:
            return None
        if abs(odom[0] - stamp) > STAMP_TOLERANCE or abs(joints[0] - stamp) > STAMP_TOLERANCE:
            return None
        return self._state(odom, joints)
