"""The plant's runtime parameters, set on the running node through its parameter services
(rclpy's AsyncParameterClient): a lower friction coefficient makes the next walking cycle slip, a
lower max_trajectory_points rejects a trajectory naming ``points``; a read-only parameter and a
value out of range are refused with their reasons.

Installed planner and plant (real_time false: as fast as it can) on a private ROS domain.
"""

from __future__ import annotations

import re

import pytest
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from hostile_inputs import hold_trajectory
from quad_gait_planner.ros.node_processes import node_output
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = pytest.mark.ros

KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
COMMAND = StepCommand(length=0.2, height=0.05, speed=0.05)  # the default robot's, a 4 s cycle


class Session:
    """A planner and a fast plant, the test's client and a parameter client of the plant."""

    def __init__(self, domain: int) -> None:
        self.planner = start_node("planner", domain)
        self.plant = start_node("plant", domain, "-p", "real_time:=false")
        self.client = make_client(domain, "plant_runtime_parameters_test")
        node = self.client.node
        self.plans: list = []
        self.status: list = []
        node.create_subscription(GaitPlan, "gait_plan", self.plans.append, KEEP_ALL)
        node.create_subscription(PlantStatus, "plant_status", self.status.append, KEEP_ALL)
        self.commands = node.create_publisher(StepCommand, "step_command", KEEP_ALL)
        self.trajectories = node.create_publisher(JointTrajectory, "joint_trajectory", KEEP_ALL)
        self.parameters = AsyncParameterClient(node, "plant")
        self.client.wait_for(
            lambda: self.commands.get_subscription_count() > 0
            and node.count_publishers("gait_plan") > 0
            and self.trajectories.get_subscription_count() > 0
            and self.parameters.services_are_ready(),
            120,
            "the planner and the plant",
            self.plant,
        )
        self.next_stamp = 1000  # [s] header.stamps of the test's own trajectories

    def set(self, name: str, value):
        """The plant's SetParametersResult of one parameter."""
        future = self.parameters.set_parameters([Parameter(name, value=value)])
        self.client.wait_for(future.done, 30, f"setting {name}", self.plant)
        (result,) = future.result().results
        return result

    def answer(self, stamp: Time, timeout: float = 60.0) -> PlantStatus:
        """The plant's last answer (done, rejected, aborted) about the trajectory ``stamp``."""

        def found():
            return [
                s
                for s in self.status
                if s.trajectory_stamp == stamp and s.state in ("done", "rejected", "aborted")
            ]

        self.client.wait_for(found, timeout, "the plant's answer", self.plant)
        return found()[0]

    def walk(self) -> PlantStatus:
        """One planned cycle of COMMAND executed: its "done" answer."""
        before = len(self.plans)
        self.commands.publish(COMMAND)
        self.client.wait_for(lambda: len(self.plans) > before, 60, "a GaitPlan", self.planner)
        plan = self.plans[-1]
        assert plan.success, plan.reason + "\n" + node_output(self.planner)[-3000:]
        done = self.answer(plan.execution_start)
        assert done.state == "done", f"{done.state}: {done.reason}"
        return done

    def publish_hold(self) -> Time:
        """A 5-point trajectory (hold standing) under a fresh stamp; its stamp."""
        self.next_stamp += 1
        stamp = Time(sec=self.next_stamp)
        self.trajectories.publish(hold_trajectory(stamp))
        return stamp

    def close(self) -> str:
        close_client(self.client)
        return stop_node(self.planner) + stop_node(self.plant)


@pytest.fixture(scope="module")
def session():
    made = Session(domain_id(163))
    try:
        yield made
    finally:
        output = made.close()
        assert "Traceback" not in output, output[-3000:]


def test_a_read_only_parameter_is_refused_as_read_only(session):
    result = session.set("time_step", 0.002)
    assert not result.successful
    assert "read-only" in result.reason and "time_step" in result.reason, result.reason


def test_a_value_out_of_range_is_refused_naming_the_range(session):
    result = session.set("mu", -1.0)
    assert not result.successful
    assert re.search(r"\bmu\b.*\b0\.0\b.*\b10\.0\b", result.reason), result.reason


def test_a_lower_max_trajectory_points_rejects_a_longer_trajectory(session):
    result = session.set("max_trajectory_points", 3)
    assert result.successful, result.reason
    try:
        answer = session.answer(session.publish_hold())
        assert answer.state == "rejected" and answer.reason.startswith("points"), answer.reason
    finally:
        assert session.set("max_trajectory_points", 10000).successful
    answer = session.answer(session.publish_hold())  # runs once its plan_timeout has passed
    assert answer.state == "done", answer.reason


def test_a_lower_friction_coefficient_makes_the_next_cycle_slip(session):
    before = session.walk()
    assert (before.tips, before.slips, before.falls) == (0, 0, 0), before.events
    result = session.set("mu", 0.05)
    assert result.successful, result.reason
    after = session.walk()
    assert after.slips > 0, after.events
    assert any(event.startswith("slip") for event in after.events), after.events
