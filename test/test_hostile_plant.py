"""The plant node keeps its promise under hostile input: every joint_trajectory gets exactly one
terminal plant_status (done, rejected or aborted) naming the offending field, the node keeps
executing afterwards, and a signal during execution ends it cleanly.

The plant runs through its installed executable on a private ROS domain, in real time and as
fast as possible; every wait has a deadline.  The checks themselves are tested without a node in
test_plant_input_checks.py (which uses this module's cases).
"""

from __future__ import annotations

import math
import os
import signal
import tempfile
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from quad_gait_msgs.msg import GaitPlan, PlantStatus
from rclpy.qos import QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_gait_planner.model.robot_file import LEG_NAMES
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.ros.node_processes import node_output
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
READY_TIMEOUT = 120.0  # [s] the plant loads its robot
ANSWER_TIMEOUT = 60.0  # [s] one trajectory answered
TERMINAL = ("done", "rejected", "aborted")
BIG = 2**31 - 1
ROBOT = load_robot("default")
STANDING = ROBOT.q_standing[ROBOT.joint_q_indices()].tolist()
HOLD_TIMES = [0.1 * k for k in range(5)]


def hold_trajectory(stamp: Time) -> JointTrajectory:
    """A valid trajectory: hold the standing joint angles for 0.4 s (5 points)."""
    message = JointTrajectory(joint_names=list(ROBOT.joint_names))
    message.header.stamp = stamp
    message.points = [
        JointTrajectoryPoint(
            positions=STANDING,
            velocities=[0.0] * 12,
            accelerations=[0.0] * 12,
            time_from_start=Duration(sec=0, nanosec=k * 100_000_000),
        )
        for k in range(5)
    ]
    return message


def hold_plan(stamp: Time) -> GaitPlan:
    """The valid GaitPlan of ``hold_trajectory``: the standing base, four feet down."""
    base = ROBOT.q_standing[:7]
    return GaitPlan(
        execution_start=stamp,
        success=True,
        reason="ok",
        time=HOLD_TIMES,
        base_positions=np.tile(base[:3], len(HOLD_TIMES)).tolist(),
        base_orientations=np.tile(base[3:7], len(HOLD_TIMES)).tolist(),
        contact_mask=[15] * len(HOLD_TIMES),
        leg_names=list(LEG_NAMES),
    )


def _nan_base_position(plan):
    positions = list(plan.base_positions)
    positions[4] = math.nan
    plan.base_positions = positions


def _inf_quaternion(plan):
    orientations = list(plan.base_orientations)
    orientations[11] = math.inf
    plan.base_orientations = orientations


def _repeated_time(plan):
    times = list(plan.time)
    times[2] = times[1]
    plan.time = times


def _huge_time_from_start(message):
    message.points[-1].time_from_start = Duration(sec=BIG)


def _huge_stamp(message):
    message.header.stamp = Time(sec=BIG)


_MANY_POINTS: list = []


def _many_points(message):
    if not _MANY_POINTS:  # built once for both plants (a few seconds)
        _MANY_POINTS.extend(
            JointTrajectoryPoint(
                positions=STANDING,
                velocities=[0.0] * 12,
                time_from_start=Duration(sec=k // 1000, nanosec=(k % 1000) * 1_000_000),
            )
            for k in range(100_000)
        )
    message.points = _MANY_POINTS


def _overflowing_positions(message):
    message.points[2].positions = [1e308] * 12  # finite, but its interpolation overflows


def _stamp_nanosec(message):
    message.header.stamp = Time(sec=message.header.stamp.sec, nanosec=3_000_000_000)


def _point_nanosec(message):
    message.points[2].time_from_start = Duration(sec=0, nanosec=3_000_000_000)


# (name, spoil the plan, spoil the trajectory, the rejection's field; None: it is "aborted")
CASES = [
    ("nan_base_position", _nan_base_position, None, "gait_plan.base_positions:"),
    ("inf_quaternion", _inf_quaternion, None, "gait_plan.base_orientations:"),
    ("repeated_time", _repeated_time, None, "gait_plan.time:"),
    ("huge_time_from_start", None, _huge_time_from_start, "points[4].time_from_start:"),
    ("huge_stamp", None, _huge_stamp, "header.stamp:"),
    ("100000_points", None, _many_points, "points:"),
    ("stamp_nanosec_3e9", None, _stamp_nanosec, "header.stamp.nanosec:"),
    ("point_nanosec_3e9", None, _point_nanosec, "points[2].time_from_start.nanosec:"),
    ("overflowing_positions", None, _overflowing_positions, None),
]


class Plant:
    """A plant process and the test's client."""

    def __init__(self, domain: int, real_time: bool, *ros_args: str):
        self.real_time = real_time
        self.process = start_node(
            "plant", domain, "-p", f"real_time:={'true' if real_time else 'false'}", *ros_args
        )
        self.client = make_client(domain, f"hostile_plant_test_{int(real_time)}")
        self.status = self.client.collect(PlantStatus, "plant_status")
        node = self.client.node
        self.trajectories = node.create_publisher(JointTrajectory, "joint_trajectory", RELIABLE)
        self.plans = node.create_publisher(GaitPlan, "gait_plan", RELIABLE)
        self.next_stamp = 1000  # [s] unique header.stamps, in the past of the node clock
        self.client.wait_for(
            lambda: self.trajectories.get_subscription_count() > 0
            and self.plans.get_subscription_count() > 0
            and node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the plant node",
            self.process,
        )

    def stamp(self) -> Time:
        self.next_stamp += 1
        return Time(sec=self.next_stamp)

    def of(self, stamp: Time, *states: str) -> list:
        return [
            s
            for s in self.status
            if s.trajectory_stamp == stamp and (not states or s.state in states)
        ]

    def wait_terminal(self, stamp: Time, timeout: float = ANSWER_TIMEOUT) -> PlantStatus:
        """The one terminal status of a trajectory (after a moment to see that no second
        one follows)."""
        self.client.wait_for(
            lambda: self.of(stamp, *TERMINAL), timeout, "a terminal plant_status", self.process
        )
        self.client.spin_for(0.3)
        answers = self.of(stamp, *TERMINAL)
        assert len(answers) == 1, [(a.state, a.reason) for a in answers]
        return answers[0]

    def close(self) -> str:
        close_client(self.client)
        return stop_node(self.process)


@pytest.fixture(scope="module", params=[True, False], ids=["real_time", "fast"])
def plant(request):
    plant = Plant(domain_id(61 + int(request.param)), request.param)
    try:
        yield plant
    finally:
        output = plant.close()
        assert "Traceback" not in output, output[-3000:]


@pytest.mark.parametrize(
    "spoil_plan, spoil_trajectory, field",
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_hostile_input_gets_one_answer_naming_the_field(
    plant, spoil_plan, spoil_trajectory, field
):
    stamp = plant.stamp()
    trajectory = hold_trajectory(stamp)
    if spoil_trajectory is not None:
        spoil_trajectory(trajectory)
    plan = hold_plan(trajectory.header.stamp)
    if spoil_plan is not None:
        spoil_plan(plan)
    plant.plans.publish(plan)
    plant.trajectories.publish(trajectory)
    answer = plant.wait_terminal(trajectory.header.stamp)
    if field is None:
        assert answer.state == "aborted", (answer.state, answer.reason)
        assert answer.reason and "\n" not in answer.reason
    elif field == "header.stamp:" and not plant.real_time:
        # As fast as possible a stamp only identifies the trajectory: it runs at once.
        assert answer.state == "done", (answer.state, answer.reason)
    else:
        assert answer.state == "rejected", (answer.state, answer.reason)
        assert answer.reason.startswith(field), answer.reason
        assert "\n" not in answer.reason
    # And a valid trajectory with its valid plan runs afterwards.
    stamp = plant.stamp()
    plant.plans.publish(hold_plan(stamp))
    plant.trajectories.publish(hold_trajectory(stamp))
    done = plant.wait_terminal(stamp)
    assert done.state == "done", (done.state, done.reason)
    assert done.duration == pytest.approx(0.4, abs=2e-3) and done.falls == 0
    executing = plant.of(stamp, "executing")
    assert executing and "contact schedule" in executing[0].reason, executing


@pytest.mark.parametrize("signal_number", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
@pytest.mark.parametrize("real_time", [True, False], ids=["real_time", "fast"])
def test_a_signal_during_execution_stops_the_plant_cleanly(real_time, signal_number):
    directory = tempfile.mkdtemp(prefix="hostile-plant-")
    mcap = os.path.join(directory, "plant.mcap")
    salt = 63 + 2 * int(real_time) + int(signal_number == signal.SIGTERM)
    plant = Plant(domain_id(salt), real_time, "-p", f"mcap_path:={mcap}")
    try:
        stamp = plant.stamp()
        message = hold_trajectory(stamp)
        message.points[-1].time_from_start = Duration(sec=55)  # long enough to be in hand
        plant.trajectories.publish(message)
        plant.client.wait_for(
            lambda: plant.of(stamp, "executing"), ANSWER_TIMEOUT, "executing", plant.process
        )
        plant.client.spin_for(0.5)
        plant.process.send_signal(signal_number)
        start = time.monotonic()
        try:
            code = plant.process.wait(timeout=5.0)
        except Exception:  # noqa: BLE001 - reported below with the output
            code = None
        elapsed = time.monotonic() - start
        output = node_output(plant.process)
    finally:
        plant.close()
    assert code == 0, (code, output[-3000:])
    assert elapsed < 1.0, (elapsed, output[-3000:])
    assert "Traceback" not in output and "ERROR" not in output, output[-3000:]
    assert "wrote" in output and os.path.getsize(mcap) > 0, output[-3000:]
    with open(mcap, "rb") as file:
        data = file.read()
    assert data[:8] == data[-8:] == b"\x89MCAP0\r\n", "the MCAP file is closed (footer magic)"
