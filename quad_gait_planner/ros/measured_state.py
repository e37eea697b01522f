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


class StateListener:
    """The measured base pose and velocity, and joint angles, of one robot."""

    def __init__(self, node, robot: RobotModel, odom_topic: str, joint_states_topic: str):
        self.node, self.robot = node, robot
        self.names = list(robot.joint_names)
        self._lock = threading.Lock()
        self._odom: deque = deque(maxlen=HISTORY)  # (stamp [s], position, quaternion, velocity)
        self._joints: deque = deque(maxlen=HISTORY)  # (stamp [s], joint angles in robot order)
        self._received = {"odom": -np.inf, "joints": -np.inf}
        self.problem: Optional[str] = None  # why the last message could not be used
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(Odometry, odom_topic, self.on_odom, qos)
        node.create_subscription(JointState, joint_states_topic, self.on_joints, qos)

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def on_odom(self, msg: Odometry) -> None:
        pose, twist = msg.pose.pose, msg.twist.twist
        quaternion = [
            pose.orientation.x,
            pose.orientation.y,
            pose.orientation.z,
            pose.orientation.w,
        ]
        position = [pose.position.x, pose.position.y, pose.position.z]
        linear = [twist.linear.x, twist.linear.y, twist.linear.z]
        values = np.array(quaternion + position + linear, dtype=float)
        if not np.all(np.isfinite(values)) or np.linalg.norm(quaternion) < 1e-9:
            self.problem = "odom: pose or twist not finite"
            return
        x, y, z, w = np.asarray(quaternion) / np.linalg.norm(quaternion)
        velocity = pin.Quaternion(w, x, y, z).toRotationMatrix() @ linear  # base -> world
        with self._lock:
            self._odom.append((seconds_of(msg.header.stamp), position, quaternion, velocity))
            self._received["odom"] = self._now()

    def on_joints(self, msg: JointState) -> None:
        index = {name: k for k, name in enumerate(msg.name)}
        missing = [name for name in self.names if name not in index]
        if missing or len(msg.position) != len(msg.name):
            self.problem = (
                f"joint_states: no position of {missing[:3]}"
                if missing
                else "joint_states: name and position differ in length"
            )
            return
        joints = np.array([msg.position[index[name]] for name in self.names], dtype=float)
        if not np.all(np.isfinite(joints)):
            self.problem = "joint_states: position not finite"
            return
        with self._lock:
            self._joints.append((seconds_of(msg.header.stamp), joints))
            self._received["joints"] = self._now()

    def _state(self, odom, joints) -> Optional[GaitState]:
        try:
            return measured_gait_state(self.robot, odom[1], odom[2], odom[3], joints[1])
        except ValueError as error:
            self.problem = str(error)
            return None

    def fresh(self, now: float, timeout: float) -> Optional[tuple[float, GaitState]]:
        """(odom stamp [s], the latest measured state), if both topics arrived within
        ``timeout`` [s] of ``now``."""
        with self._lock:
            if not self._odom or not self._joints:
                return None
            if now - min(self._received.values()) > timeout:
                return None
            odom, joints = self._odom[-1], self._joints[-1]
        state = self._state(odom, joints)
        return None if state is None else (odom[0], state)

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
