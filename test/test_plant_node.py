"""The planner and plant nodes as separate processes: step commands walk the simulated robot.

Per robot one planner and one plant (real_time:=false: as fast as it can, on simulated time) are
started through their installed executables on a private ROS domain; every wait has a deadline.
"""

from __future__ import annotations

import time

import pytest
from builtin_interfaces.msg import Duration, Time
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_gait_planner.model.robot_model import load_robot
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = pytest.mark.ros

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
COMMANDS = {
    "default": (0.2, 0.05, 0.05),
    "solo12": (0.1, 0.03, 0.03),
    "go2": (0.15, 0.05, 0.0375),  # a URDF robot beyond the paper's two, through the nodes
}
"""(length [m], height [m], speed [m/s]) of the walking test, per robot: its default command."""
MAX_LOAD_ERROR = 0.25
"""[weights] The largest |measured - planned| normal force of a foot over a walking cycle (17-19
% measured, at load changes: a rigid point contact takes up a landing foot's load at once)."""
READY_TIMEOUT = 300.0  # [s] the planner's first start on a machine compiles its C code
ANSWER_TIMEOUT = 120.0  # [s] one command planned and executed, or one trajectory answered


def seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class Session:
    """A planner and a plant process for one robot, and the test's own client."""

    def __init__(self, robot: str, domain: int):
        self.robot = load_robot(robot)
        self.length, self.height, self.speed = COMMANDS[robot]
        self.processes = [
            start_node("planner", domain, "-p", f"robot:={robot}", "-p", "queue_length:=100"),
            start_node("plant", domain, "-p", f"robot:={robot}", "-p", "real_time:=false"),
        ]
        self.client = make_client(domain, f"plant_node_test_{robot}")
        self.status = self.client.collect(PlantStatus, "plant_status")
        self.plans = self.client.collect(GaitPlan, "gait_plan")
        self.trajectories = self.client.collect(JointTrajectory, "joint_trajectory")
        self.clock = self.client.collect(Clock, "clock")
        self.joint_states = self.client.collect(JointState, "joint_states")
        node = self.client.node
        self.commands = node.create_publisher(StepCommand, "step_command", RELIABLE)
        self.direct = node.create_publisher(JointTrajectory, "joint_trajectory", RELIABLE)
        self.next_stamp = 1000  # [s] unique header.stamps of directly published trajectories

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

    def close(self) -> None:
        close_client(self.client)
        for process in self.processes:
            stop_node(process)

    def of(self, stamp, *states: str) -> list:
        """Status messages about the trajectory with header.stamp ``stamp`` (in these states)."""
        return [
            s
            for s in self.status
            if s.trajectory_stamp == stamp and (not states or s.state in states)
        ]

    def publish_direct(self, trajectory: JointTrajectory) -> Time:
        """Publish a trajectory to the plant under a fresh header.stamp (no plan has it)."""
        self.next_stamp += 1
        trajectory.header.stamp = Time(sec=self.next_stamp)
        self.direct.publish(trajectory)
        return trajectory.header.stamp

    def hold_trajectory(self) -> JointTrajectory:
        """A valid trajectory: hold for 0.4 s (5 points) the joint angles where the last planned
        trajectory ends (the standing ones before the first)."""
        starts = [plan.execution_start for plan in self.plans if plan.success]
        planned = [t for t in self.trajectories if t.header.stamp in starts]  # not the test's own
        if planned:
            last = planned[-1]
            order = [list(last.joint_names).index(name) for name in self.robot.joint_names]
            hold = [last.points[-1].positions[i] for i in order]
        else:
            hold = self.robot.q_standing[self.robot.joint_q_indices()].tolist()
        message = JointTrajectory(joint_names=list(self.robot.joint_names))
        for k in range(5):
            message.points.append(
                JointTrajectoryPoint(
                    positions=hold,
                    velocities=[0.0] * 12,
                    accelerations=[0.0] * 12,
                    time_from_start=Duration(sec=0, nanosec=k * 100_000_000),
                )
            )
        return message


@pytest.fixture(scope="module", params=sorted(COMMANDS))
def session(request):
    session = Session(request.param, domain_id(23 + sorted(COMMANDS).index(request.param)))
    try:
        session.wait(
            lambda: session.commands.get_subscription_count() > 0
            and session.direct.get_subscription_count() > 0
            and session.client.node.count_publishers("plant_status") > 0
            and session.client.node.count_subscribers("gait_plan") >= 2,
            READY_TIMEOUT,
            "the planner and plant nodes",
        )
        yield session
    finally:
        session.close()


def test_three_step_commands_walk_without_tip_slip_or_fall(session):
    plans_before, status_before = len(session.plans), len(session.status)
    for _ in range(3):
        session.commands.publish(
            StepCommand(length=session.length, height=session.height, speed=session.speed)
        )
    session.wait(
        lambda: len(session.plans) >= plans_before + 3, ANSWER_TIMEOUT, "three gait plans"
    )
    plans = session.plans[plans_before : plans_before + 3]
    assert all(plan.success for plan in plans), [plan.reason for plan in plans]
    stamps = [plan.execution_start for plan in plans]
    session.wait(
        lambda: all(session.of(stamp, "done") for stamp in stamps),
        ANSWER_TIMEOUT,
        "three done summaries",
    )
    session.client.spin_for(0.3)
    assert (
        len([t for t in session.trajectories if t.header.stamp in stamps]) == 3
    ), "one trajectory per plan"
    total = 0.0
    for stamp in stamps:
        done = session.of(stamp, "done")
        assert len(done) == 1, "exactly one summary per trajectory"
        summary = done[0]
        assert len(session.of(stamp, "executing")) >= 1
        assert (summary.tips, summary.slips, summary.falls) == (0, 0, 0), summary.events
        assert summary.min_cop_margin >= 0.0, "the CoP stays inside the support polygon"
        assert (
            "contact schedule and inverse-dynamics feed-forward"
            in session.of(stamp, "executing")[0].reason
        )
        # The feet's measured loads against the gait_plan's planned forces.
        assert 0.0 < summary.max_load_error < MAX_LOAD_ERROR, summary.max_load_error
        assert "no contact schedule" not in summary.reason
        assert summary.duration == pytest.approx(session.length / session.speed, abs=2e-3)
        assert summary.real_time_factor > 1.0
        assert 0.0 < summary.max_torque <= max(session.robot.effort_limit) + 1e-9
        assert any(event.startswith("touchdown") for event in summary.events)
        total += summary.distance
    assert total == pytest.approx(3 * session.length, rel=0.10)
    assert not [s for s in session.status[status_before:] if s.state in ("rejected", "fell")]
    # Simulated time: a monotonic clock, and joint states in the robot's joint names.
    assert len(session.clock) > 10 and len(session.joint_states) > 10
    clock = [seconds(c.clock) for c in session.clock]
    assert all(b >= a for a, b in zip(clock, clock[1:]))
    assert list(session.joint_states[-1].name) == list(session.robot.joint_names)


def _wrong_names(session):
    message = session.hold_trajectory()
    message.joint_names[3] = "bogus_joint"
    return message


def _non_increasing_times(session):
    message = session.hold_trajectory()
    message.points[2].time_from_start = message.points[1].time_from_start
    return message


def _missing_velocities(session):
    message = session.hold_trajectory()
    for point in message.points:
        point.velocities = []
    return message


@pytest.mark.parametrize(
    "make, field",
    [
        (_wrong_names, "joint_names:"),
        (_non_increasing_times, "points[2].time_from_start:"),
        (_missing_velocities, "points[0].velocities:"),
    ],
    ids=["wrong_joint_names", "non_increasing_times", "missing_velocities"],
)
def test_a_bad_trajectory_is_rejected_naming_the_field(session, make, field):
    stamp = session.publish_direct(make(session))
    session.wait(lambda: session.of(stamp), ANSWER_TIMEOUT, "the answer to a bad trajectory")
    session.client.spin_for(0.3)
    answers = session.of(stamp)
    assert [a.state for a in answers] == ["rejected"], [(a.state, a.reason) for a in answers]
    assert answers[0].reason.startswith(field), answers[0].reason


def test_the_plant_keeps_serving_after_rejections(session):
    # Joint names in another order are fine; without a gait plan there is no contact schedule.
    message = session.hold_trajectory()
    message.joint_names = list(reversed(message.joint_names))
    for point in message.points:
        point.positions = list(reversed(point.positions))
    stamp = session.publish_direct(message)
    session.wait(
        lambda: session.of(stamp, "done"), ANSWER_TIMEOUT, "the summary of a valid trajectory"
    )
    summary = session.of(stamp, "done")[0]
    assert "no contact schedule" in summary.reason and summary.falls == 0
    assert summary.duration == pytest.approx(0.4, abs=2e-3)
    assert abs(summary.distance) < 0.01
    # And the planner's trajectories still run.
    before = len(session.plans)
    session.commands.publish(
        StepCommand(length=session.length, height=session.height, speed=session.speed)
    )
    session.wait(lambda: len(session.plans) > before, ANSWER_TIMEOUT, "a gait plan")
    plan = session.plans[before]
    assert plan.success, plan.reason
    session.wait(lambda: session.of(plan.execution_start, "done"), ANSWER_TIMEOUT, "its summary")
    summary = session.of(plan.execution_start, "done")[0]
    assert (summary.tips, summary.slips, summary.falls) == (0, 0, 0), summary.events
    assert summary.distance == pytest.approx(session.length, rel=0.10)


def test_after_a_fall_the_run_ends_and_later_trajectories_are_rejected(session):
    # Fold every knee as far as the hip allows: the body drops below half its standing height.
    message = session.hold_trajectory()
    final = message.points[-1]
    standing = session.robot.q_standing[session.robot.joint_q_indices()].tolist()
    fold = 2.6 / abs(
        standing[2]
    )  # knees bent to 2.6 rad, hips along: each foot stays below its hip
    final.positions = [value if k % 3 == 0 else value * fold for k, value in enumerate(standing)]
    final.time_from_start = Duration(sec=1)
    stamp = session.publish_direct(message)
    session.wait(
        lambda: session.of(stamp, "done"), ANSWER_TIMEOUT, "the summary of a falling trajectory"
    )
    assert session.of(stamp, "fell"), [(s.state, s.reason) for s in session.of(stamp)]
    summary = session.of(stamp, "done")[0]
    assert summary.falls == 1 and "restart the node" in summary.reason
    later = session.publish_direct(session.hold_trajectory())
    session.wait(lambda: session.of(later), ANSWER_TIMEOUT, "the answer after a fall")
    answer = session.of(later)[0]
    assert answer.state == "rejected" and answer.reason.startswith("fell:"), answer.reason


# --- real time: each trajectory at its header.stamp on the node clock ------------------------


@pytest.fixture(scope="module")
def real_time_plant():
    domain = domain_id(29)
    process = start_node("plant", domain)  # real_time: true, from config/plant.yaml
    client = make_client(domain, "plant_node_real_time_test")
    status = client.collect(PlantStatus, "plant_status")
    joint_states = client.collect(JointState, "joint_states")
    publisher = client.node.create_publisher(JointTrajectory, "joint_trajectory", RELIABLE)
    try:
        client.wait_for(
            lambda: publisher.get_subscription_count() > 0 and len(joint_states) > 0,
            READY_TIMEOUT,
            "the plant node",
            process,
        )
        yield client, process, publisher, status, joint_states
    finally:
        close_client(client)
        stop_node(process)


def test_real_time_runs_a_trajectory_at_its_stamp(real_time_plant):
    client, process, publisher, status, joint_states = real_time_plant
    robot = load_robot("default")
    standing = robot.q_standing[robot.joint_q_indices()].tolist()
    message = JointTrajectory(joint_names=list(robot.joint_names))
    message.points = [
        JointTrajectoryPoint(
            positions=standing,
            velocities=[0.0] * 12,
            time_from_start=Duration(nanosec=k * 100_000_000),
        )
        for k in range(5)
    ]
    start = client.node.get_clock().now().nanoseconds * 1e-9 + 1.0
    message.header.stamp = Time(sec=int(start), nanosec=int((start - int(start)) * 1e9))
    publisher.publish(message)
    stamp = message.header.stamp
    client.wait_for(
        lambda: any(s.state == "done" and s.trajectory_stamp == stamp for s in status),
        30,
        "the summary of a real-time trajectory",
        process,
    )
    executing = next(s for s in status if s.state == "executing" and s.trajectory_stamp == stamp)
    done = next(s for s in status if s.state == "done" and s.trajectory_stamp == stamp)
    began = seconds(executing.header.stamp)
    assert (
        start <= began <= start + 0.01
    ), "starts at its stamp on the node clock (on the 1 ms step grid)"
    assert seconds(done.header.stamp) - began == pytest.approx(0.4, abs=2e-3)
    assert 0.8 < done.real_time_factor < 1.25
    assert (done.tips, done.slips, done.falls) == (0, 0, 0) and done.min_cop_margin > 0.0
    # Between trajectories the plant holds the pose and keeps publishing on the node clock.
    count = len(joint_states)
    client.spin_for(0.5)
    assert 30 <= len(joint_states) - count <= 70, "about 100 Hz"
    lag = client.node.get_clock().now().nanoseconds * 1e-9 - seconds(joint_states[-1].header.stamp)
    assert 0.0 <= lag < 0.2
