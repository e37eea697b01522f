"""The ``viewer`` node: a live 3D view in the browser (viser) of what the planner and
plant publish.

Topics (relative, so remappable), all in:
    joint_states   sensor_msgs/JointState       the plant's joint angles (matched by joint name)
    odom           nav_msgs/Odometry            the plant's base pose in the world frame
    contact_state  quad_gait_msgs/ContactState  which feet are in contact, the measured ZMP (CoP)
    latest_gait_plan  quad_gait_msgs/GaitPlan   each feasible plan's ZMP route (latched: a
                                                viewer that starts late draws the newest)

Open ``http://<host>:<port>/`` (logged at start; when the port is taken, viser takes the next
free one, and port 0 asks the system for any free port).  The scene (``viz/live_view.py``) is
redrawn at update_rate [Hz] wall-clock with the newest state, whatever rate the messages come
at: a plant running faster than real time shows its latest pose, while the routes keep every
sample.  The routes are resent whole (up to trail_length points each), so less often:
route_rate [Hz].
"""

from __future__ import annotations

from .. import quiet_start  # noqa: F401

import math

import numpy as np
import viser
from nav_msgs.msg import Odometry
from quad_gait_msgs.msg import ContactState as ContactStateMsg
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from ...viz.live_view import LiveView
from ...model.robot_model import ROBOT_NAMES, load_robot
from ...model.robot_file import LEG_NAMES
from ..parameters import ParameterSpec, declare, run_node

PARAMETERS = (
    ParameterSpec(
        "robot",
        "default",
        f"a shipped robot's name ({', '.join(ROBOT_NAMES)}) or a robot file path; "
        "must be the plant's",
    ),
    ParameterSpec(
        "host", "127.0.0.1", "address the web server listens on ('0.0.0.0': every interface)"
    ),
    ParameterSpec(
        "port", 8080, "web server port (taken: the next free one; 0: any free port)", 0, 65535
    ),
    ParameterSpec(
        "update_rate",
        30.0,
        "scene updates sent to the browsers per second (wall clock) [Hz]",
        1.0,
        120.0,
    ),
    ParameterSpec(
        "route_rate",
        5.0,
        "route resends per second at most (each carries the whole route) " "[Hz]",
        0.1,
        120.0,
    ),
    ParameterSpec(
        "trail_length",
        5000,
        "points kept per route (planned and measured ZMP, body path)",
        10,
        1000000,
    ),
    ParameterSpec(
        "trail_spacing",
        0.002,
        "a route point closer than this to the previous one is not " "kept [m]",
        0.0,
        0.1,
    ),
)


def joint_positions_from_msg(msg: JointState, joint_names: tuple[str, ...]) -> np.ndarray:
    """The joint angles [rad] of a JointState in ``joint_names`` order (the message's may be any).

    Raises ValueError naming the field when joints are missing or the lengths differ.
    """
    names = list(msg.name)
    if len(msg.position) != len(names):
        raise ValueError(
            f"position: expected {len(names)} values (one per name), got {len(msg.position)}"
        )
    missing = sorted(set(joint_names) - set(names))
    if missing:
        raise ValueError(f"name: the robot's joints {missing} are missing")
    index = {name: k for k, name in enumerate(names)}
    return np.array([msg.position[index[name]] for name in joint_names], dtype=float)


def contact_from_msg(msg: ContactStateMsg) -> tuple[np.ndarray, tuple[float, float] | None]:
    """(contact flags in LEG_NAMES order, measured ZMP (x, y) [m] or None) of a ContactState.

    Raises ValueError naming the field when the legs are not LEG_NAMES.
    """
    if list(msg.leg_names) != list(LEG_NAMES):
        raise ValueError(f"leg_names: expected {list(LEG_NAMES)}, got {list(msg.leg_names)}")
    if len(msg.in_contact) != len(LEG_NAMES):
        raise ValueError(f"in_contact: expected {len(LEG_NAMES)} flags, got {len(msg.in_contact)}")
    zmp = None
    if msg.centre_of_pressure_valid:
        zmp = (float(msg.centre_of_pressure.x), float(msg.centre_of_pressure.y))
    return np.array(msg.in_contact, dtype=bool), zmp


def planned_zmp_from_msg(msg: GaitPlanMsg) -> np.ndarray:
    """The planned ZMP route (N x 2) [m] of a GaitPlan (0 x 2 for a rejected command).

    Raises ValueError naming the field when x and y differ in length.
    """
    if len(msg.planned_zmp_x) != len(msg.planned_zmp_y):
        raise ValueError(
            f"planned_zmp_y: expected {len(msg.planned_zmp_x)} values (as planned_zmp_x), "
            f"got {len(msg.planned_zmp_y)}"
        )
    return np.column_stack(
        [np.asarray(msg.planned_zmp_x, dtype=float), np.asarray(msg.planned_zmp_y, dtype=float)]
    )


class ViewerNode(Node):
    """Keeps a LiveView up to date from the plant's and the planner's topics."""

    def __init__(self) -> None:
        super().__init__("viewer")
        self.settings = declare(self, PARAMETERS)
        p = self.settings
        self.robot = load_robot(p["robot"])
        self.server = viser.ViserServer(
            host=p["host"], port=p["port"], label="quad_gait_planner", verbose=False
        )
        self.view = LiveView(self.server, self.robot, p["trail_length"], p["trail_spacing"])
        self.joints = self.robot.q_standing[self.robot.joint_q_indices()].copy()
        self.base = self.robot.q_standing[:7].copy()
        self.stamp = math.nan
        self.fresh = False  # a pose arrived since the last redraw
        self.warned: set[str] = set()
        # The plant publishes these at up to 1 kHz: keep every sample for the routes.
        samples = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, "joint_states", self.on_joint_state, samples)
        self.create_subscription(Odometry, "odom", self.on_odometry, samples)
        self.create_subscription(ContactStateMsg, "contact_state", self.on_contact_state, samples)
        latched = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.create_subscription(GaitPlanMsg, "latest_gait_plan", self.on_gait_plan, latched)
        self.create_timer(1.0 / p["update_rate"], self.on_timer)
        self.ticks, self.route_every = 0, max(1, round(p["update_rate"] / p["route_rate"]))
        # test_viewer_browser.py and ros/demo.py (--view) read the address from this line:
        # keep its form.
        self.get_logger().info(
            f"live view of robot {self.robot.name} at "
            f"http://{self.server.get_host()}:{self.server.get_port()}/"
        )

    def warn_once(self, topic: str, error: Exception) -> None:
        """Log a bad message once per topic (the same fault would repeat at message rate)."""
        if topic not in self.warned:
            self.warned.add(topic)
            self.get_logger().warning(f"{topic}: message ignored: {error}")

    def on_joint_state(self, msg: JointState) -> None:
        try:
            self.joints = joint_positions_from_msg(msg, self.robot.joint_names)
        except ValueError as error:
            self.warn_once("joint_states", error)
            return
        self.stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        self.fresh = True

    def on_odometry(self, msg: Odometry) -> None:
        pose = msg.pose.pose
        base = np.array(
            [
                pose.position.x,
                pose.position.y,
                pose.position.z,
                pose.orientation.x,
                pose.orientation.y,
                pose.orientation.z,
                pose.orientation.w,
            ]
        )
        if not np.all(np.isfinite(base)) or np.linalg.norm(base[3:]) < 0.5:
            self.warn_once("odom", ValueError("pose: non-finite or not a unit quaternion"))
            return
        self.base = base
        self.fresh = True
        # The body path keeps every pose, not only those that happen to be drawn.
        self.view.add_body_position(base[:3])

    def on_contact_state(self, msg: ContactStateMsg) -> None:
        try:
            contact, zmp = contact_from_msg(msg)
        except ValueError as error:
            self.warn_once("contact_state", error)
            return
        self.view.set_contact(contact)
        self.view.add_measured_zmp(zmp)

    def on_gait_plan(self, msg: GaitPlanMsg) -> None:
        if not msg.success:
            return
        try:
            self.view.add_planned_zmp(planned_zmp_from_msg(msg))
        except ValueError as error:
            self.warn_once("gait_plan", error)

    def on_timer(self) -> None:
        if self.fresh:
            q = self.robot.q_standing.copy()
            q[:7] = self.base
            q[self.robot.joint_q_indices()] = self.joints
            self.view.show_robot(q, stamp=self.stamp)
            self.fresh = False
        self.view.render(trails=self.ticks % self.route_every == 0)
        self.ticks += 1

    def stop(self) -> None:
        """Stop the web server (its thread would otherwise keep the process alive)."""
        self.server.stop()


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``ros2 run quad_gait_planner viewer``."""
    run_node(ViewerNode, "viewer", argv)


if __name__ == "__main__":
    main()
