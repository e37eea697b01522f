"""The planner node as a separate process: commands in, one GaitPlan each, trajectories out."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from nav_msgs.msg import Path
from quad_gait_msgs.msg import GaitPlan, StepCommand
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.planner import Planner
from quad_gait_planner.ros.nodes.planner import PARAMETERS, planner_config
from ros_harness import (
    close_client,
    domain_id,
    make_client,
    start_node,
    stop_node,
    wait_for_planner,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]  # slow: the 1,000-command property test

DOMAIN = domain_id(11)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


class Session(tuple):
    """The fixture's pieces, with a short repr (hypothesis prints its arguments on failure)."""

    def __repr__(self) -> str:
        return "<planner node session>"


@pytest.fixture(scope="module")
def session():
    process = start_node("planner", DOMAIN, "-p", "queue_length:=1000")
    client = make_client(DOMAIN, "planner_node_test")
    plans = client.collect(GaitPlan, "gait_plan")
    trajectories = client.collect(JointTrajectory, "joint_trajectory")
    markers = client.collect(MarkerArray, "zmp_markers")
    publisher = client.node.create_publisher(StepCommand, "step_command", RELIABLE)
    wait_for_planner(client, publisher, process)
    client.wait_for(  # the trajectory and markers of the first command must not go unseen
        lambda: client.node.count_publishers("joint_trajectory") > 0
        and client.node.count_publishers("zmp_markers") > 0,
        30,
        "the planner's trajectory and marker publishers",
        process,
    )
    try:
        yield Session((client, process, publisher, plans, trajectories, markers))
    finally:
        close_client(client)
        stop_node(process)


def send(session, length: float, height: float, speed: float, timeout: float = 120.0) -> GaitPlan:
    """Publish one command and return the GaitPlan that answers it."""
    client, process, publisher, plans, _, _ = session
    before = len(plans)
    publisher.publish(StepCommand(length=length, height=height, speed=speed))
    client.wait_for(lambda: len(plans) > before, timeout, "a GaitPlan", process)
    assert len(plans) == before + 1, "exactly one GaitPlan per command"
    return plans[-1]


def test_a_command_yields_a_valid_trajectory_and_plan(session):
    client, process, _, _, trajectories, markers = session
    before = len(trajectories)
    plan = send(session, 0.2, 0.05, 0.05)
    assert plan.success, plan.reason
    assert 0.0 < plan.per < 1.0 and plan.yh >= 0.0
    assert plan.min_zmp_margin >= 0.02 - 1e-4
    assert plan.command.length == pytest.approx(0.2)
    assert len(plan.time) == len(plan.planned_zmp_x) == len(plan.contact_mask) > 300
    assert (len(plan.base_positions), len(plan.base_orientations), len(plan.foot_positions)) == (
        3 * len(plan.time),
        4 * len(plan.time),
        12 * len(plan.time),
    )
    assert list(plan.leg_names) == ["lf", "rf", "lh", "rh"]
    assert {bin(m).count("1") for m in plan.contact_mask} == {3, 4}
    client.wait_for(
        lambda: len(trajectories) > before and len(markers) > 0, 10, "the trajectory", process
    )
    trajectory = trajectories[-1]
    assert list(trajectory.joint_names) == list(load_robot("default").joint_names)
    times = [p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in trajectory.points]
    assert all(b > a for a, b in zip(times, times[1:])), "time_from_start strictly increasing"
    assert times[-1] == pytest.approx(4 * plan.step_duration, abs=1e-6)
    for point in trajectory.points:
        assert len(point.positions) == len(point.velocities) == len(point.accelerations) == 12
        assert len(point.effort) == 0  # adaptive points: the plant computes the torques
    # The planned contact forces: every sample's four feet, carrying the robot's weight on
    # average (its momentum returns to rest), every stance foot at least min_load_share.
    forces = np.array(plan.contact_forces).reshape(len(plan.time), 4, 3)
    weight = load_robot("default").total_mass * 9.81
    assert np.mean(forces[:, :, 2].sum(axis=1)) == pytest.approx(weight, rel=0.02)
    assert 0.0 < plan.min_load_share < 0.25
    start = trajectory.header.stamp.sec + 1e-9 * trajectory.header.stamp.nanosec
    produced = plan.header.stamp.sec + 1e-9 * plan.header.stamp.nanosec
    assert start > produced, "execution starts after the plan was made"
    namespaces = {m.ns for m in markers[-1].markers}
    assert {"planned_zmp", "planned_support_polygon", "planned_com_ground"} <= namespaces


def test_a_negative_min_foot_load_parameter_is_the_robot_files():
    """The parameter's default (-1) leaves the share to the robot file; a value overrides it."""
    parameters = {spec.name: spec.default for spec in PARAMETERS}
    assert parameters["min_foot_load"] < 0.0
    assert planner_config(parameters).nlp.min_foot_load is None
    robot = load_robot("default")
    assert Planner(planner_config(parameters), robot=robot).config.nlp.min_foot_load == 0.07
    parameters["min_foot_load"] = 0.0
    assert Planner(planner_config(parameters), robot=robot).config.nlp.min_foot_load == 0.0


def test_an_infeasible_command_gets_a_reason_and_no_trajectory(session):
    client, _, _, _, trajectories, _ = session
    before = len(trajectories)
    plan = send(session, 0.2, 0.05, 0.15)  # a third of it is feasible
    assert not plan.success
    assert re.match(r"infeasible: (zmp|foot_load): ", plan.reason), plan.reason
    assert "largest feasible speed" in plan.reason
    client.spin_for(1.0)
    assert len(trajectories) == before


def test_a_late_viewer_gets_the_newest_feasible_plan_markers_and_path(session):
    client, process, _, plans, _, _ = session
    feasible = send(session, 0.16, 0.04, 0.05)
    assert feasible.success, feasible.reason
    assert not send(session, 0.2, 0.05, 0.2).success  # an answer, but nothing to draw
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    late = {topic: [] for topic in ("latest_gait_plan", "zmp_markers", "planned_path")}
    for topic, kind in zip(late, (GaitPlan, MarkerArray, Path)):
        client.node.create_subscription(kind, topic, late[topic].append, latched)
    client.wait_for(lambda: all(late.values()), 10, "the latched messages", process)
    client.spin_for(0.5)
    assert {topic: len(messages) for topic, messages in late.items()} == dict.fromkeys(late, 1)
    newest = late["latest_gait_plan"][0]
    assert newest.header.stamp == feasible.header.stamp
    assert newest.command.length == pytest.approx(0.16) and newest.success
    assert late["planned_path"][0].poses[-1].pose.position.x == pytest.approx(
        newest.base_positions[-3], abs=1e-9
    )


@pytest.mark.parametrize(
    "length, height, speed, field",
    [
        (math.nan, 0.05, 0.05, "length"),
        (math.inf, 0.05, 0.05, "length"),
        (-0.2, 0.05, 0.05, "length"),
        (0.0, 0.05, 0.05, "length"),
        (1e9, 0.05, 0.05, "length"),
        (0.2, math.nan, 0.05, "height"),
        (0.2, -math.inf, 0.05, "height"),
        (0.2, 5.0, 0.05, "height"),
        (0.2, 0.05, 0.0, "speed"),
        (0.2, 0.05, -1.0, "speed"),
        (0.2, 0.05, 1e6, "speed"),
        (0.2, 0.05, 1e-6, "speed"),
    ],
)
def test_bad_commands_are_rejected_naming_the_field_and_the_node_keeps_serving(
    session, length, height, speed, field
):
    client, process, _, _, trajectories, _ = session
    before = len(trajectories)
    plan = send(session, length, height, speed)
    assert not plan.success
    assert plan.reason.startswith(field + ":"), plan.reason
    assert process.poll() is None
    client.spin_for(0.2)
    assert len(trajectories) == before


def test_the_node_still_plans_after_bad_commands(session):
    plan = send(session, 0.2, 0.05, 0.05)
    assert plan.success, plan.reason


# --- property: every command is either planned correctly or rejected with a reason -----------
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

WILD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300]),
    st.floats(-1.0, 1.0),
)
# The plausible command is the default one: chained after itself it stays feasible and each
# solve is warm (~0.3 s); other valid commands chained at random often need the slow
# largest-feasible-speed search (seconds each), which other tests cover.
PLAUSIBLE = st.just((0.2, 0.05, 0.05))
KNOWN_PREFIXES = ("length:", "height:", "speed:", "infeasible", "reach:", "queue:")
# About one command in forty is plausible enough to be solved (each solve costs ~0.3-3 s; a
# rejection a few ms), so that 1,000 commands stay within the test budget.
COMMANDS = st.one_of(*([st.tuples(WILD, WILD, WILD)] * 39), PLAUSIBLE)


@settings(
    max_examples=1000,
    deadline=None,
    derandomize=True,
    database=None,
    phases=[Phase.generate],
    suppress_health_check=list(HealthCheck),
)
@given(command=COMMANDS)
def test_every_random_command_is_planned_or_rejected_with_a_reason(session, command):
    length, height, speed = command
    client, process, _, _, trajectories, _ = session
    before = len(trajectories)
    plan = send(session, length, height, speed)
    assert process.poll() is None, "the node must survive every command"
    if plan.success:
        assert 0.0 < plan.per < 1.0 and plan.yh >= 0.0
        assert plan.min_zmp_margin >= 0.02 - 1e-4
        assert plan.step_duration == pytest.approx(length / (4 * speed))
        client.wait_for(
            lambda: len(trajectories) > before, 10, "the trajectory of a feasible plan", process
        )
    else:
        assert plan.reason.startswith(KNOWN_PREFIXES), plan.reason
        assert len(plan.time) == 0
