"""Two robots on one ROS domain, each a planner and a plant under its own namespace (/r1, /r2),
walk side by side without crosstalk: each plant executes exactly its own planner's trajectories,
and neither planner reports the other as a second planner; a viewer started in /r2 follows /r2."""

from __future__ import annotations

import pytest
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from tf2_msgs.msg import TFMessage

from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
COMMANDS = {"r1": [(0.2, 0.05, 0.05)] * 2, "r2": [(0.16, 0.04, 0.05)]}


def frames(ns: str, node: str) -> tuple:
    """The frame parameters that keep a robot's frames apart in the one TF tree (the planner
    has frame_id only)."""
    odom = ("-p", f"frame_id:={ns}/odom")
    if node == "planner":
        return odom
    return odom + ("-p", f"base_frame:={ns}/base_link", "-p", f"frame_prefix:={ns}/")


def test_two_namespaced_robots_walk_without_crosstalk():
    domain = domain_id(95)
    processes = {
        (ns, node): start_node(node, domain, "-r", f"__ns:=/{ns}", *frames(ns, node), *more)
        for ns in COMMANDS
        for node, more in (("planner", ()), ("plant", ("-p", "real_time:=false")))
    }
    processes[("r2", "viewer")] = start_node("viewer", domain, "-r", "__ns:=/r2", "-p", "port:=0")
    client = make_client(domain, "namespaces_test")
    try:
        plans = {ns: [] for ns in COMMANDS}
        status = {ns: client.collect(PlantStatus, f"/{ns}/plant_status") for ns in COMMANDS}
        tf = client.collect(TFMessage, "/tf")
        publishers = {}
        for ns in COMMANDS:
            client.node.create_subscription(
                GaitPlan, f"/{ns}/gait_plan", plans[ns].append, KEEP_ALL
            )
            publishers[ns] = client.node.create_publisher(
                StepCommand, f"/{ns}/step_command", KEEP_ALL
            )
        client.wait_for(
            lambda: all(
                publishers[ns].get_subscription_count() > 0
                and client.node.count_subscribers(f"/{ns}/joint_trajectory") > 0
                for ns in COMMANDS
            ),
            180,
            "both robots",
        )
        for ns, commands in COMMANDS.items():
            for length, height, speed in commands:
                publishers[ns].publish(StepCommand(length=length, height=height, speed=speed))
        client.wait_for(
            lambda: all(
                len([s for s in status[ns] if s.state == "done"]) == len(COMMANDS[ns])
                for ns in COMMANDS
            ),
            120,
            "every trajectory done",
        )
        client.spin_for(1.0)  # nothing more may come
        followers = {
            ns: {
                (info.node_namespace, info.node_name)
                for topic in ("latest_gait_plan", "odom", "joint_states", "contact_state")
                for info in client.node.get_subscriptions_info_by_topic(f"/{ns}/{topic}")
            }
            for ns in COMMANDS
        }
    finally:
        close_client(client)
        outputs = {key: stop_node(process) for key, process in processes.items()}
    for ns, commands in COMMANDS.items():
        assert [plan.command.length for plan in plans[ns]] == [c[0] for c in commands]
        done = [s for s in status[ns] if s.state == "done"]
        assert [s.trajectory_stamp for s in done] == [p.execution_start for p in plans[ns]]
        assert sum(s.distance for s in done) == pytest.approx(sum(c[0] for c in commands), 0.05)
        assert all(s.tips == s.slips == s.falls == 0 for s in done)
        assert "another publisher on" not in outputs[(ns, "planner")], outputs[(ns, "planner")]
    assert not [key for key, output in outputs.items() if "Traceback" in output]
    assert ("/r2", "viewer") in followers["r2"] and ("/r2", "viewer") not in followers["r1"]
    assert "live view of robot default at http" in outputs[("r2", "viewer")]
    frames_seen = {(t.header.frame_id, t.child_frame_id) for m in tf for t in m.transforms}
    assert frames_seen and all(
        parent.split("/")[0] == child.split("/")[0] in COMMANDS for parent, child in frames_seen
    ), sorted(frames_seen)[:5]
    assert {child.split("/")[0] for _, child in frames_seen} == set(COMMANDS)  # two trees
