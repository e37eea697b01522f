"""McapRecorder: messages published on a private domain come back from the MCAP file, decoded
with mcap_ros2's own reader (ros2msg schemas, CDR messages), without starting the heavy nodes."""

from __future__ import annotations

import warnings
from collections import Counter

import pytest
from mcap.reader import make_reader
from quad_gait_msgs.msg import GaitPlan, StepCommand
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from quad_gait_planner.ros.recording import McapRecorder, message_definition
from ros_harness import close_client, domain_id, make_client

pytestmark = pytest.mark.ros  # an rclpy context on a private domain (no node processes)

# the module warns that McapReader + DecoderFactory is the newer way
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

LENGTHS = [0.1, 0.12, 0.14]
JOINTS = ["lf_haa", "lf_hfe", "lf_kfe"]


def _plan(index: int) -> GaitPlan:
    plan = GaitPlan(success=index == 0, reason=f"reason {index}", sequence="B", per=0.4, yh=0.02)
    plan.header.frame_id = "odom"
    plan.command = StepCommand(length=LENGTHS[index], height=0.03, speed=0.05)
    plan.execution_start.sec = 7 + index
    plan.time = [0.0, 0.1, 0.2]
    plan.base_positions = [0.0] * 9
    plan.base_positions[6] = 0.05 * (index + 1)  # the third sample's x
    plan.planned_zmp_x = [0.01, 0.02, 0.03]
    plan.planned_zmp_y = [-0.01, 0.0, 0.01]
    plan.contact_mask = [15, 14, 15]
    plan.leg_names = ["lf", "rf", "lh", "rh"]
    return plan


def test_message_definition_has_dependencies():
    text = message_definition(GaitPlan)
    assert "MSG: std_msgs/Header" in text and "MSG: builtin_interfaces/Time" in text
    assert "MSG: quad_gait_msgs/StepCommand" in text and text.count("MSG: std_msgs/Header") == 1


def test_recorded_messages_read_back(tmp_path):
    path = tmp_path / "run.mcap"
    client = make_client(domain_id(41), "mcap_test")
    try:
        recorder = McapRecorder(
            client.node,
            path,
            [("step_command", StepCommand), ("gait_plan", GaitPlan), ("joint_states", JointState)],
        )
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        publishers = {
            topic: client.node.create_publisher(kind, topic, qos)
            for topic, kind in [
                ("step_command", StepCommand),
                ("gait_plan", GaitPlan),
                ("joint_states", JointState),
            ]
        }
        client.wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in publishers.values()),
            10.0,
            "the recorder's subscriptions",
        )
        for index, length in enumerate(LENGTHS):
            publishers["step_command"].publish(StepCommand(length=length, height=0.03, speed=0.05))
            publishers["gait_plan"].publish(_plan(index))
        for index in range(5):
            publishers["joint_states"].publish(JointState(name=JOINTS, position=[0.1 * index] * 3))
        client.wait_for(lambda: recorder.count >= 11, 10.0, "11 recorded messages")
        recorder.close()
        recorder.close()  # idempotent
    finally:
        close_client(client)

    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert {s.name: s.encoding for s in summary.schemas.values()} == {
        "quad_gait_msgs/msg/StepCommand": "ros2msg",
        "quad_gait_msgs/msg/GaitPlan": "ros2msg",
        "sensor_msgs/msg/JointState": "ros2msg",
    }
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}

    messages = list(read_ros2_messages(str(path)))
    by_topic: dict = {}
    for message in messages:
        by_topic.setdefault(message.channel.topic, []).append(message.ros_msg)
    assert Counter({t: len(m) for t, m in by_topic.items()}) == Counter(
        {"/step_command": 3, "/gait_plan": 3, "/joint_states": 5}
    )
    assert [m.length for m in by_topic["/step_command"]] == LENGTHS
    plans = by_topic["/gait_plan"]
    assert [p.reason for p in plans] == ["reason 0", "reason 1", "reason 2"]
    assert [p.success for p in plans] == [True, False, False]
    assert [p.command.length for p in plans] == LENGTHS
    assert [p.execution_start.sec for p in plans] == [7, 8, 9]
    assert list(plans[1].planned_zmp_x) == [0.01, 0.02, 0.03]
    assert list(plans[1].contact_mask) == [15, 14, 15]
    assert abs(plans[2].base_positions[6] - 0.15) < 1e-12
    assert (
        list(plans[0].leg_names) == ["lf", "rf", "lh", "rh"] and plans[0].header.frame_id == "odom"
    )
    states = by_topic["/joint_states"]
    assert all(list(s.name) == JOINTS for s in states)
    assert [round(s.position[0], 9) for s in states] == [0.0, 0.1, 0.2, 0.3, 0.4]
    log_times = [m.log_time_ns for m in messages]
    assert log_times == sorted(log_times) and log_times[0] > 0
