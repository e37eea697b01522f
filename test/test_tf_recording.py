"""The plant node's robot_description, /tf_static and /tf: recorded into its MCAP file (the
robot and its motion as RViz and Foxglove draw them) and latched for late subscribers.

One plant (fast mode, ``mcap_path`` set) executes one short hold trajectory with its gait plan;
the file read back holds the URDF (pinocchio rebuilds the robot's kinematics from it), every
fixed joint in /tf_static, and /tf samples whose base transform is odom's pose and whose
transforms, composed down to the feet, are pinocchio's forward kinematics of joint_states."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import GaitPlan, PlantStatus
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory

from hostile_inputs import HOLD_TIMES, hold_plan, hold_trajectory
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.ros.recording import DEMO_TOPICS, McapRecorder
from ros_harness import close_client, domain_id, make_client, start_node, stop_node
from test_transforms import random_configuration, tree_of, world_placement

pytestmark = pytest.mark.ros

# the module warns that McapReader + DecoderFactory is the newer way
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

DOMAIN = domain_id(59)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
READY_TIMEOUT = 120.0  # [s]
ANSWER_TIMEOUT = 60.0  # [s] the trajectory executed
STAMP = Time(sec=5)


def stamp_of(message) -> tuple:
    return (message.header.stamp.sec, message.header.stamp.nanosec)


def run_plant(path, late_path) -> tuple[list, list, list]:
    """Run a plant recording to ``path`` through one hold trajectory, and a late McapRecorder
    of DEMO_TOPICS (the demo's) to ``late_path``; (robot_description and /tf_static as a late
    subscriber got them, /tf as the test received it live)."""
    plant = start_node("plant", DOMAIN, "-p", "real_time:=false", "-p", f"mcap_path:={path}")
    client = make_client(DOMAIN, "tf_recording_test")
    try:
        status = client.collect(PlantStatus, "plant_status")
        live_tf = client.collect(TFMessage, "/tf")
        trajectories = client.node.create_publisher(JointTrajectory, "joint_trajectory", RELIABLE)
        plans = client.node.create_publisher(GaitPlan, "gait_plan", RELIABLE)
        # The plant subscribes to joint_trajectory after publishing its latched messages.
        client.wait_for(
            lambda: trajectories.get_subscription_count() > 0
            and plans.get_subscription_count() > 0
            and client.node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the plant node",
            plant,
        )
        late = McapRecorder(client.node, late_path, DEMO_TOPICS)
        descriptions, statics = [], []
        client.node.create_subscription(String, "robot_description", descriptions.append, LATCHED)
        client.node.create_subscription(TFMessage, "/tf_static", statics.append, LATCHED)
        client.wait_for(
            lambda: descriptions and statics, 30.0, "robot_description and /tf_static", plant
        )
        plans.publish(hold_plan(STAMP))
        client.spin_for(0.2)
        trajectories.publish(hold_trajectory(STAMP))
        client.wait_for(
            lambda: any(s.state == "done" and s.trajectory_stamp == STAMP for s in status),
            ANSWER_TIMEOUT,
            "the plant's summary",
            plant,
        )
        client.spin_for(1.0)  # the plant's recorder takes the last samples
        late.close()
        done = next(s for s in status if s.state == "done")
        assert (done.tips, done.slips, done.falls) == (0, 0, 0), done.reason
    finally:
        close_client(client)
        output = stop_node(plant)
    assert plant.returncode == 0, output
    return descriptions, statics, live_tf


def read_back(path) -> dict:
    """{topic: [decoded messages]} of an MCAP file."""
    recorded: dict = {}
    for message in read_ros2_messages(str(path)):
        recorded.setdefault(message.channel.topic, []).append(message.ros_msg)
    return recorded


def fields_of(message) -> list:
    """A TFMessage's transforms as tuples (decoded MCAP messages do not compare by value)."""
    return [
        (
            stamp_of(t),
            t.header.frame_id,
            t.child_frame_id,
            *(getattr(t.transform.translation, a) for a in "xyz"),
            *(getattr(t.transform.rotation, a) for a in "xyzw"),
        )
        for t in message.transforms
    ]


def fixed_joints(urdf: str) -> set:
    return {
        (j.find("parent").get("link"), j.find("child").get("link"))
        for j in ET.fromstring(urdf).findall("joint")
        if j.get("type") == "fixed"
    }


def test_the_plant_records_and_latches_robot_description_and_tf(tmp_path):
    path, late_path = tmp_path / "plant.mcap", tmp_path / "late.mcap"
    descriptions, statics, live_tf = run_plant(path, late_path)
    robot = load_robot("default")

    recorded, late = read_back(path), read_back(late_path)
    assert len(recorded["/robot_description"]) == 1 and len(recorded["/tf_static"]) == 1
    urdf = recorded["/robot_description"][0].data
    # what late subscribers got: the test's own and a recorder of the demo's topics
    assert urdf == descriptions[0].data == late["/robot_description"][0].data
    assert [fields_of(m) for m in late["/tf_static"]] == [fields_of(recorded["/tf_static"][0])]

    # The recorded URDF is the robot: same joints in the same order, same kinematics.
    model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    assert list(model.names) == list(robot.model.names)
    assert (model.nq, model.nv) == (robot.model.nq, robot.model.nv)
    feet = [robot.model.frames[f].name for f in robot.foot_frame_ids]
    data, expected_data = model.createData(), robot.model.createData()
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = random_configuration(robot, rng)
        pin.framesForwardKinematics(model, data, q)
        pin.framesForwardKinematics(robot.model, expected_data, q)
        for joint in range(1, model.njoints):
            error = data.oMi[joint].homogeneous - expected_data.oMi[joint].homogeneous
            assert np.max(np.abs(error)) < 1e-12
        for foot in feet:
            error = (
                data.oMf[model.getFrameId(foot)].homogeneous
                - expected_data.oMf[robot.model.getFrameId(foot)].homogeneous
            )
            assert np.max(np.abs(error)) < 1e-12

    # /tf_static: every fixed joint of the URDF, in one message (recorded and latched alike).
    static = recorded["/tf_static"][0].transforms
    assert {(t.header.frame_id, t.child_frame_id) for t in static} == fixed_joints(urdf)
    assert len(static) == len(fixed_joints(urdf))
    assert fields_of(statics[0]) == fields_of(recorded["/tf_static"][0])

    # /tf: one message per joint_states sample, at its stamp.
    tf_messages = recorded["/tf"]
    samples = round((HOLD_TIMES[-1] - HOLD_TIMES[0]) * 100)  # publish_rate 100 Hz
    assert len(tf_messages) >= samples and len(live_tf) >= samples
    assert len(late["/tf"]) >= samples and len(late["/joint_states"]) >= samples
    joint_states = {stamp_of(m): m for m in recorded["/joint_states"]}
    odometry = {stamp_of(m): m for m in recorded["/odom"]}
    stamps = [stamp_of(m.transforms[0]) for m in tf_messages]
    assert set(stamps) == set(joint_states) == set(odometry) and len(set(stamps)) == len(stamps)
    q_index = robot.joint_q_indices()
    worst = 0.0
    for message in tf_messages:
        transforms = message.transforms
        stamp = stamp_of(transforms[0])
        assert all(stamp_of(t) == stamp for t in transforms) and len(transforms) == 13
        base, odom = transforms[0], odometry[stamp]
        assert (base.header.frame_id, base.child_frame_id) == ("odom", "base_link")
        t, r = base.transform.translation, base.transform.rotation
        p, o = odom.pose.pose.position, odom.pose.pose.orientation
        assert (t.x, t.y, t.z, r.x, r.y, r.z, r.w) == (p.x, p.y, p.z, o.x, o.y, o.z, o.w)
        state = joint_states[stamp]
        q = np.zeros(robot.model.nq)
        q[:7] = [p.x, p.y, p.z, o.x, o.y, o.z, o.w]
        order = [list(state.name).index(name) for name in robot.joint_names]
        q[q_index] = np.array(state.position)[order]
        pin.framesForwardKinematics(robot.model, expected_data, q)
        tree = tree_of(list(static) + list(transforms))
        for foot in feet:
            got = world_placement(tree, foot, "odom").homogeneous
            expected = expected_data.oMf[robot.model.getFrameId(foot)].homogeneous
            worst = max(worst, float(np.max(np.abs(got - expected))))
    assert worst < 1e-9, worst
