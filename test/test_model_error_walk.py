"""Under model error the closed loop keeps the planned footholds on the measured ones.

The plant simulates a robot whose base body is 1.2 times as heavy as the planner's model
(``body_mass_scale``), as fast as it can (real_time false).  The installed planner and plant walk
10 cycles of the default robot's command, one at a time, each sent after the previous
trajectory's "done".  Every foothold of every cycle (where a leg's contact_mask bit goes from
swing to stance in the GaitPlan) is compared with the foot measured at that instant: forward
kinematics of the plant's joint_states and odom stamped nearest it.  In fast mode the plant's
clock starts at 0 and stands still between trajectories, so a trajectory's plan time t is at
the plant's stamp ``done.header.stamp - (time[-1] - time[0]) + t`` (its "done" status is stamped
where it ends; its "executing" status, where it starts).

The same walk with the planner's state_timeout 0 (never planning from the measured state) is the
open-loop reference: its footholds drift from the measured ones cycle after cycle; the closed
loop's stay closer, and within 1 cm.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.start_states import measured_gait_state
from quad_gait_planner.ros.measured_state import base_state, joint_positions
from quad_gait_planner.ros.node_processes import node_output
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
COMMAND = (0.2, 0.05, 0.05)  # the default robot's (length [m], height [m], speed [m/s])
CYCLES = 10
BODY_MASS_SCALE = 1.2
FOOTHOLD_TOLERANCE = 0.01  # [m] horizontal
SAMPLE_TOLERANCE = 0.0105  # [s] a sample within one publish period (100 Hz) of a touchdown
ROBOT = load_robot("default")


def seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def touchdowns(plan: GaitPlan) -> list[tuple[int, float, np.ndarray]]:
    """(leg, time from execution_start [s], planned foothold x, y [m]) where a leg lands: its
    contact_mask bit set at a sample and clear at the one before."""
    feet = np.asarray(plan.foot_positions).reshape(len(plan.time), 4, 3)
    masks = list(plan.contact_mask)
    found = []
    for k in range(1, len(masks)):
        for leg in range(4):
            if masks[k] >> leg & 1 and not masks[k - 1] >> leg & 1:
                found.append((leg, plan.time[k] - plan.time[0], feet[k, leg, :2].copy()))
    return found


class Samples:
    """The plant's odom and joint_states by stamp."""

    def __init__(self) -> None:
        self.odom: dict[int, Odometry] = {}
        self.joints: dict[int, JointState] = {}

    @staticmethod
    def key(stamp) -> int:
        return stamp.sec * 1_000_000_000 + stamp.nanosec

    def add_odom(self, msg: Odometry) -> None:
        self.odom[self.key(msg.header.stamp)] = msg

    def add_joints(self, msg: JointState) -> None:
        self.joints[self.key(msg.header.stamp)] = msg

    def feet_at(self, stamp: float) -> np.ndarray:
        """The feet's measured x, y [m] (4 x 2) from the odom and the joint_states stamped
        nearest ``stamp`` [s] (each within SAMPLE_TOLERANCE; their stamps may differ by a
        nanosecond of rounding)."""
        nearest = []
        for messages in (self.odom, self.joints):
            assert messages, "no odom or joint_states"
            key = min(messages, key=lambda key: abs(key * 1e-9 - stamp))
            assert abs(key * 1e-9 - stamp) <= SAMPLE_TOLERANCE, (key * 1e-9, stamp)
            nearest.append(key)
        odom, joints = self.odom[nearest[0]], self.joints[nearest[1]]
        position, quaternion, velocity = base_state(odom.pose.pose, odom.twist.twist)
        angles = joint_positions(joints, list(ROBOT.joint_names))
        state = measured_gait_state(ROBOT, position, quaternion, velocity, angles)
        return np.asarray(state.feet)[:, :2]


def walk(salt: int, *planner_args: str) -> dict:
    """Walk CYCLES cycles with a heavier plant; per cycle the plan, its "done" status and the
    horizontal foothold errors [m]."""
    domain = domain_id(salt)
    planner = start_node("planner", domain, *planner_args)
    plant = start_node(
        "plant",
        domain,
        "-p",
        f"body_mass_scale:={BODY_MASS_SCALE}",
        "-p",
        "real_time:=false",
    )
    client = make_client(domain, f"model_error_walk_{salt}")
    samples = Samples()
    plans: list = []
    status: list = []
    node = client.node
    node.create_subscription(GaitPlan, "gait_plan", plans.append, KEEP_ALL)
    node.create_subscription(PlantStatus, "plant_status", status.append, KEEP_ALL)
    node.create_subscription(Odometry, "odom", samples.add_odom, KEEP_ALL)
    node.create_subscription(JointState, "joint_states", samples.add_joints, KEEP_ALL)
    commands = node.create_publisher(StepCommand, "step_command", KEEP_ALL)
    cycles = []
    try:
        client.wait_for(
            lambda: commands.get_subscription_count() > 0
            and node.count_publishers("gait_plan") > 0
            and node.count_publishers("odom") > 0
            and node.count_publishers("plant_status") > 0
            and node.count_subscribers("joint_trajectory") > 0,
            120,
            "the planner and the plant",
            planner,
        )
        for cycle in range(CYCLES):
            before = len(plans)
            commands.publish(StepCommand(length=COMMAND[0], height=COMMAND[1], speed=COMMAND[2]))
            client.wait_for(lambda: len(plans) > before, 60, f"GaitPlan {cycle}", planner)
            plan = plans[-1]
            assert plan.success, f"cycle {cycle}: {plan.reason}\n{node_output(planner)[-3000:]}"

            def answers(*states):
                return [
                    s
                    for s in status
                    if s.trajectory_stamp == plan.execution_start and s.state in states
                ]

            client.wait_for(
                lambda: answers("done", "rejected", "aborted"), 60, f"cycle {cycle}'s end", plant
            )
            (done,) = answers("done", "rejected", "aborted")
            assert done.state == "done", f"cycle {cycle}: {done.state}: {done.reason}"
            # Its start ("N points, D s; ..."); fast mode publishes its slips at its end, also as
            # "executing".
            starts = [s for s in answers("executing") if " points, " in s.reason]
            # the samples up to the end's stamp (the plant publishes them before "done")
            end = seconds(done.header.stamp)
            client.wait_for(
                lambda: any(key * 1e-9 >= end - 0.011 for key in samples.odom)
                and any(key * 1e-9 >= end - 0.011 for key in samples.joints),
                10,
                f"cycle {cycle}'s last samples",
                plant,
            )
            # The plant's clock at the start: the end less the duration (as the start status
            # says, when it is received: one published before the subscription matched is not).
            start = end - (plan.time[-1] - plan.time[0])
            for started in starts:
                assert abs(seconds(started.header.stamp) - start) < 1e-6, (started, end)
            errors = [
                float(np.linalg.norm(samples.feet_at(start + t)[leg] - planned))
                for leg, t, planned in touchdowns(plan)
            ]
            assert errors, f"cycle {cycle}: no touchdown in its plan"
            cycles.append(dict(plan=plan, done=done, errors=errors))
            client.spin_for(0.1)  # the planner takes "done" in before the next command
    finally:
        close_client(client)
        output = stop_node(planner) + stop_node(plant)
    assert "Traceback" not in output, output[-3000:]
    return cycles


def largest(cycles: list) -> float:
    return max(max(cycle["errors"]) for cycle in cycles)


def describe(cycles: list) -> str:
    return ", ".join(
        f"{cycle['plan'].start_state} {max(cycle['errors']) * 1000:.2f}" for cycle in cycles
    )


def test_the_closed_loop_keeps_the_footholds_on_the_measured_ones_under_model_error():
    began = time.monotonic()
    closed = walk(161)
    closed_time = time.monotonic() - began
    opened = walk(162, "-p", "state_timeout:=0.0")
    open_time = time.monotonic() - began - closed_time
    print(
        f"\nbody_mass_scale {BODY_MASS_SCALE}, {CYCLES} cycles of {COMMAND}, largest foothold "
        f"error: closed loop {largest(closed) * 1000:.2f} mm ({closed_time:.1f} s), open loop "
        f"(state_timeout 0) {largest(opened) * 1000:.2f} mm ({open_time:.1f} s)\n"
        f"  closed, per cycle [mm]: {describe(closed)}\n"
        f"  open, per cycle [mm]: {describe(opened)}"
    )
    for name, cycles in (("closed", closed), ("open", opened)):
        assert len(cycles) == CYCLES
        for k, cycle in enumerate(cycles):
            done = cycle["done"]
            assert (done.tips, done.falls) == (0, 0), f"{name} loop, cycle {k}: {done.events}"
    assert any(cycle["plan"].start_state == "measured" for cycle in closed), describe(closed)
    assert largest(closed) <= FOOTHOLD_TOLERANCE, describe(closed)
    assert largest(closed) < largest(opened), (describe(closed), describe(opened))
