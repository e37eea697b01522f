"""The plant node with physics:=mujoco (``sim.mujoco_plant.MujocoPlant``) behind the planner:
step commands walk the MuJoCo robot as fast as it can (the default robot) and in real time
(Solo-12).

One planner and one plant process per test, started through their installed executables on a
private ROS domain; every wait has a deadline.  Run with -s to see the distances walked.
"""

from __future__ import annotations

import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
READY_TIMEOUT = 300.0  # [s] the planner's first start on a machine compiles its C code
ANSWER_TIMEOUT = 120.0  # [s] one command planned and executed


class Session:
    """A planner and a MuJoCo plant for one robot, and the test's own client."""

    def __init__(self, robot: str, domain: int, real_time: bool, *planner_arguments: str):
        self.processes = [
            start_node("planner", domain, "-p", f"robot:={robot}", *planner_arguments),
            start_node(
                "plant",
                domain,
                "-p",
                f"robot:={robot}",
                "-p",
                "physics:=mujoco",
                "-p",
                f"real_time:={'true' if real_time else 'false'}",
            ),
        ]
        self.client = make_client(domain, f"mujoco_node_test_{robot}")
        self.status = self.client.collect(PlantStatus, "plant_status")
        self.plans = self.client.collect(GaitPlan, "gait_plan")
        self.health = self.client.collect(DiagnosticArray, "/diagnostics", depth=10)
        self.commands = self.client.node.create_publisher(StepCommand, "step_command", RELIABLE)
        self.wait(
            lambda: self.commands.get_subscription_count() > 0
            and self.client.node.count_publishers("plant_status") > 0
            and self.client.node.count_subscribers("joint_trajectory") > 0
            and self.client.node.count_subscribers("gait_plan") >= 2,
            READY_TIMEOUT,
            "the planner and plant nodes",
        )

    def wait(self, predicate, timeout: float, what: str) -> None:
        """Spin until predicate() holds; fail naming ``what`` (with the nodes' output) on a
        timeout or when a node exits."""
        deadline = time.monotonic() + timeout
        while not predicate():
            exited = [p for p in self.processes if p.poll() is not None]
            if exited or time.monotonic() > deadline:
                logs = "\n".join(stop_node(p)[-3000:] for p in self.processes)
                pytest.fail(
                    f"{'a node exited' if exited else f'timed out after {timeout:.0f} s'} "
                    f"waiting for {what}; node output:\n{logs}"
                )
            self.client.executor.spin_once(timeout_sec=0.05)

    def walk(self, command: tuple, count: int) -> list:
        """Publish ``count`` step commands; the "done" summary of each planned trajectory."""
        before = len(self.plans)
        for _ in range(count):
            length, height, speed = command
            self.commands.publish(StepCommand(length=length, height=height, speed=speed))
        self.wait(lambda: len(self.plans) >= before + count, ANSWER_TIMEOUT, "the gait plans")
        plans = self.plans[before : before + count]
        assert all(plan.success for plan in plans), [plan.reason for plan in plans]
        stamps = [plan.execution_start for plan in plans]
        self.wait(
            lambda: all(self.of(stamp, "done") for stamp in stamps),
            ANSWER_TIMEOUT * count,
            "the done summaries",
        )
        return [self.of(stamp, "done") for stamp in stamps]

    def of(self, stamp, *states: str) -> list:
        return [
            s
            for s in self.status
            if s.trajectory_stamp == stamp and (not states or s.state in states)
        ]

    def close(self) -> str:
        close_client(self.client)
        return "".join(stop_node(process) for process in self.processes)


def test_three_step_commands_walk_the_mujoco_robot_as_fast_as_it_can():
    session = Session("default", domain_id(137), False, "-p", "queue_length:=100")
    try:
        answers = session.walk((0.2, 0.05, 0.05), 3)
        for done in answers:
            assert len(done) == 1, "exactly one summary per trajectory"
            summary = done[0]
            print(f"\ndefault: walked {summary.distance:.4f} m, {summary.reason}")
            assert (summary.tips, summary.slips, summary.falls) == (0, 0, 0), summary.events
            assert summary.distance == pytest.approx(0.2, rel=0.10), summary.reason
            assert summary.duration == pytest.approx(0.2 / 0.05, abs=2e-3)
            assert "no contact schedule" not in summary.reason
            assert any(event.startswith("touchdown") for event in summary.events)
        assert not [s for s in session.status if s.state in ("rejected", "aborted", "fell")]
    finally:
        output = session.close()
    assert "Hz mujoco physics, as fast as possible" in output


def test_a_step_command_walks_the_mujoco_solo12_in_real_time():
    session = Session("solo12", domain_id(139), True, "-p", "start_delay:=1.0")
    try:
        (done,) = session.walk((0.1, 0.03, 0.03), 1)
        summary = done[0]
        print(
            f"\nsolo12: walked {summary.distance:.4f} m at {summary.real_time_factor:.3f}x "
            f"real time, {summary.tips} tips, {summary.slips} slips"
        )
        assert summary.falls == 0, summary.events
        assert summary.duration == pytest.approx(0.1 / 0.03, abs=2e-3)
        assert summary.real_time_factor == pytest.approx(1.0, rel=0.25)
        assert summary.distance == pytest.approx(0.1, rel=0.10), summary.reason
        # /diagnostics name the engine among the execution's values.
        session.wait(
            lambda: any(
                value.key == "physics" and value.value == "mujoco"
                for array in session.health
                for status in array.status
                for value in status.values
            ),
            10.0,
            "the engine in /diagnostics",
        )
    finally:
        output = session.close()
    assert "Hz mujoco physics, real time" in output
