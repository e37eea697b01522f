"""The nodes' recording option: planner and plant started with ``mcap_path`` write the topics they
publish into MCAP files, finished when the nodes stop; the files are read back with mcap_ros2."""

from __future__ import annotations

import warnings
from collections import Counter

import pytest
from mcap.reader import make_reader
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import QoSProfile, ReliabilityPolicy

from quad_gait_planner.model.robot_model import load_robot
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = pytest.mark.ros

# the module warns that McapReader + DecoderFactory is the newer way
with warnings.catch_warnings():
    warnings.simplefilter("ignore", DeprecationWarning)
    from mcap_ros2.reader import read_ros2_messages

DOMAIN = domain_id(47)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
READY_TIMEOUT = 300.0  # [s] the planner's first start on a machine compiles its C code
ANSWER_TIMEOUT = 120.0  # [s] one command planned and executed
LENGTH, HEIGHT, SPEED = 0.2, 0.05, 0.05


def read_back(path) -> tuple[dict, dict]:
    """({topic: [decoded messages]}, {schema name: encoding}) of an MCAP file."""
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    by_topic: dict = {}
    for message in read_ros2_messages(str(path)):
        by_topic.setdefault(message.channel.topic, []).append(message.ros_msg)
    return by_topic, {s.name: s.encoding for s in summary.schemas.values()}


def test_planner_and_plant_record_their_published_topics(tmp_path):
    planner_file, plant_file = tmp_path / "planner.mcap", tmp_path / "out" / "plant.mcap"
    planner = start_node("planner", DOMAIN, "-p", f"mcap_path:={planner_file}")
    plant = start_node("plant", DOMAIN, "-p", "real_time:=false", "-p", f"mcap_path:={plant_file}")
    client = make_client(DOMAIN, "node_recording_test")
    try:
        plans = client.collect(GaitPlan, "gait_plan")
        status = client.collect(PlantStatus, "plant_status")
        commands = client.node.create_publisher(StepCommand, "step_command", RELIABLE)
        # gait_plan's readers: the plant, the planner's own recorder and this client
        client.wait_for(
            lambda: commands.get_subscription_count() > 0
            and client.node.count_subscribers("gait_plan") >= 3
            and client.node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the planner and plant nodes",
            planner,
        )
        commands.publish(StepCommand(length=LENGTH, height=HEIGHT, speed=SPEED))
        client.wait_for(lambda: len(plans) > 0, ANSWER_TIMEOUT, "the GaitPlan", planner)
        plan = plans[0]
        assert plan.success, plan.reason
        client.wait_for(
            lambda: any(
                s.state == "done" and s.trajectory_stamp == plan.execution_start for s in status
            ),
            ANSWER_TIMEOUT,
            "the plant's summary",
            plant,
        )
        client.spin_for(1.0)  # the nodes' own subscriptions take the last burst of samples
    finally:
        close_client(client)
        outputs = {"planner": stop_node(planner), "plant": stop_node(plant)}
    assert planner.returncode == 0 and plant.returncode == 0, outputs
    assert f"wrote 4 messages to {planner_file}" in outputs["planner"], outputs["planner"]
    assert f"to {plant_file}" in outputs["plant"], outputs["plant"]

    recorded, schemas = read_back(planner_file)
    assert Counter({topic: len(messages) for topic, messages in recorded.items()}) == Counter(
        {"/gait_plan": 1, "/joint_trajectory": 1, "/zmp_markers": 1, "/planned_path": 1}
    )
    assert set(schemas.values()) == {"ros2msg"} and "quad_gait_msgs/msg/GaitPlan" in schemas
    kept = recorded["/gait_plan"][0]
    assert kept.success and kept.command.length == pytest.approx(LENGTH)
    assert (kept.per, kept.yh, kept.min_zmp_margin) == (plan.per, plan.yh, plan.min_zmp_margin)
    assert (kept.execution_start.sec, kept.execution_start.nanosec) == (
        plan.execution_start.sec,
        plan.execution_start.nanosec,
    )
    assert list(kept.planned_zmp_y) == list(plan.planned_zmp_y) and len(
        kept.base_positions
    ) == 3 * len(plan.time)
    trajectory = recorded["/joint_trajectory"][0]
    assert list(trajectory.joint_names) == list(load_robot("default").joint_names)
    assert (trajectory.header.stamp.sec, trajectory.header.stamp.nanosec) == (
        plan.execution_start.sec,
        plan.execution_start.nanosec,
    )
    assert {m.ns for m in recorded["/zmp_markers"][0].markers} >= {
        "planned_zmp",
        "planned_support_polygon",
    }

    recorded, schemas = read_back(plant_file)
    assert set(recorded) == {
        "/plant_status",
        "/joint_states",
        "/odom",
        "/contact_state",
        "/measured_zmp",
        "/measured_zmp_markers",
        "/clock",
        "/robot_description",
        "/tf_static",
        "/tf",
    }
    states = [s.state for s in recorded["/plant_status"]]
    assert states.count("executing") == 1 and states.count("done") == 1, states
    done = next(s for s in recorded["/plant_status"] if s.state == "done")
    assert done.trajectory_stamp.sec == plan.execution_start.sec and (
        done.tips,
        done.slips,
        done.falls,
    ) == (0, 0, 0)
    assert done.distance == pytest.approx(LENGTH, rel=0.05)
    # 4 s of walking sampled at publish_rate 100 Hz: every sample of the burst was recorded
    samples = round(done.duration * 100)
    assert len(recorded["/joint_states"]) >= samples and len(recorded["/odom"]) >= samples
    assert list(recorded["/joint_states"][-1].name) == list(load_robot("default").joint_names)
    assert recorded["/odom"][-1].pose.pose.position.x == pytest.approx(LENGTH, abs=0.02)
    clock = [c.clock.sec + 1e-9 * c.clock.nanosec for c in recorded["/clock"]]
    assert clock == sorted(clock) and clock[-1] == pytest.approx(done.duration, abs=0.02)


def test_an_unwritable_mcap_path_stops_the_node_naming_the_parameter(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    plant = start_node("plant", DOMAIN, "-p", f"mcap_path:={blocker / 'run.mcap'}")
    try:
        plant.wait(timeout=60)
    finally:
        output = stop_node(plant)
    assert plant.returncode != 0
    assert "parameter mcap_path: cannot write" in output, output
