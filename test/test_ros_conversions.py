"""Messages <-> core values: what the nodes publish holds exactly the plan's numbers, and the
plant reads the trajectory (in bulk or point by point) and the plan back."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_msgs.msg import Path
from quad_gait_msgs.msg import GaitPlan
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from planning_fixtures import reference_plan
from quad_gait_planner.ros.markers import zmp_markers
from quad_gait_planner.ros.plant_messages import (
    _checked_columns,
    _regular_columns,
    plan_schedule_from_msg,
    trajectory_target_from_msg,
)
from quad_gait_planner.ros.planner_messages import (
    base_path_msg,
    gait_plan_msg,
    joint_trajectory_msg,
    stance_from_mask,
)
from quad_gait_planner.ros.stamps import duration_msg, split_seconds, split_stamps
from quad_gait_planner.model.robot_model import load_robot


def round_trip(message):
    """``message`` as a subscriber gets it."""
    return deserialize_message(serialize_message(message), type(message))


def seconds(stamp) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


@pytest.fixture(scope="module")
def plan():
    plan = reference_plan("default")
    assert plan.success
    return plan


@pytest.fixture(scope="module")
def robot():
    return load_robot("default")


def test_split_stamps_is_split_of_every_entry():
    rng = np.random.default_rng(3)
    values = np.concatenate(
        [
            rng.uniform(0.0, 1e4, 2000),
            [0.0, 0.9999999995, 1.9999999996, 2.5e-10, 7.0, 12.5 + 5e-10, 1e-9 * 1.5, 1e-9 * 2.5],
        ]
    )
    whole, nanoseconds = split_stamps(values)
    assert list(zip(whole, nanoseconds)) == [split_seconds(float(v)) for v in values]
    assert all(0 <= n < 1_000_000_000 for n in nanoseconds)


def test_joint_trajectory_holds_the_plans_joint_motion(plan, robot):
    message = round_trip(joint_trajectory_msg(plan, robot, 12.5, "odom"))
    motion = plan.trajectory
    assert motion.time[[0, -1]].tolist() == plan.motion.time[[0, -1]].tolist()  # the plan's span
    assert seconds(message.header.stamp) == pytest.approx(12.5, abs=1e-9)
    assert list(message.joint_names) == list(robot.joint_names)
    for column, field, values in (
        ("q", "positions", motion.q[:, robot.joint_q_indices()]),
        ("v", "velocities", motion.v[:, robot.joint_v_indices()]),
        ("a", "accelerations", motion.a[:, robot.joint_v_indices()]),
    ):
        got = np.array([getattr(point, field) for point in message.points])
        assert np.array_equal(got, values), column
    assert all(len(point.effort) == 0 for point in message.points)
    stamps = [(p.time_from_start.sec, p.time_from_start.nanosec) for p in message.points]
    assert stamps == [split_seconds(float(t)) for t in motion.time - motion.time[0]]


def test_gait_plan_holds_the_plans_series(plan):
    message = round_trip(gait_plan_msg(plan, StepCommandMsg(length=0.2), 12.0, "odom", 12.5))
    motion, samples = plan.motion, plan.samples
    assert message.success and message.command.length == 0.2
    assert np.array_equal(message.time, motion.time - motion.time[0])
    assert np.array_equal(np.reshape(message.base_positions, (-1, 3)), motion.q[:, :3])
    assert np.array_equal(np.reshape(message.base_orientations, (-1, 4)), motion.q[:, 3:7])
    assert np.array_equal(message.planned_zmp_x, plan.zmp[:, 0])
    assert np.array_equal(message.planned_zmp_y, plan.zmp[:, 1])
    assert np.array_equal(np.reshape(message.foot_positions, (-1, 4, 3)), samples.foot_position)
    assert np.array_equal(stance_from_mask(message.contact_mask), samples.stance)
    assert (message.execution_start.sec, message.execution_start.nanosec) == (12, 500_000_000)


def test_the_plants_schedule_is_read_from_the_plan_message(plan):
    time, base, stance, normal = plan_schedule_from_msg(
        round_trip(gait_plan_msg(plan, StepCommandMsg(), 1.0, "odom", 7.25))
    )
    assert np.array_equal(time, plan.motion.time - plan.motion.time[0])
    assert np.array_equal(base, plan.motion.q[:, :7]) and np.array_equal(
        stance, plan.samples.stance
    )
    assert normal is None  # no planned forces in this message
    forces = np.random.default_rng(3).uniform(0.0, 50.0, (len(time), 4, 3))
    message = gait_plan_msg(plan, StepCommandMsg(), 1.0, "odom", 7.25, "", forces)
    *_, normal = plan_schedule_from_msg(round_trip(message))
    assert np.array_equal(normal, forces[:, :, 2])
    message.contact_forces = message.contact_forces[:-1]
    with pytest.raises(ValueError, match=r"^contact_forces: expected \d+ values \(12 per"):
        plan_schedule_from_msg(message)


@pytest.mark.parametrize(
    "spoil, error",
    [
        (
            lambda m: setattr(m, "base_positions", m.base_positions[:-3]),
            "base_positions: expected",
        ),
        (
            lambda m: setattr(m, "base_orientations", m.base_orientations[:-1]),
            "base_orientations: expected",
        ),
        (lambda m: setattr(m, "contact_mask", m.contact_mask[1:]), "contact_mask: expected"),
        (lambda m: setattr(m, "time", m.time[:1]), "time: need at least 2 samples"),
        (lambda m: setattr(m, "leg_names", ["a", "b", "c", "d"]), "leg_names: expected"),
    ],
)
def test_a_bad_plan_names_its_field(plan, spoil, error):
    message = gait_plan_msg(plan, StepCommandMsg(), 1.0, "odom", 2.0)
    spoil(message)
    with pytest.raises(ValueError, match="^" + error):
        plan_schedule_from_msg(message)


def test_base_path_stamps_each_pose_at_its_time(plan):
    path = round_trip(base_path_msg(plan, 3.25, "odom"))
    motion = plan.motion
    assert isinstance(path, Path) and len(path.poses) == len(motion.time)
    assert [(p.header.stamp.sec, p.header.stamp.nanosec) for p in path.poses] == [
        split_seconds(3.25 + float(t) - float(motion.time[0])) for t in motion.time
    ]
    assert {p.header.frame_id for p in path.poses} == {"odom"}
    poses = np.array(
        [
            (
                p.pose.position.x,
                p.pose.position.y,
                p.pose.position.z,
                p.pose.orientation.x,
                p.pose.orientation.y,
                p.pose.orientation.z,
                p.pose.orientation.w,
            )
            for p in path.poses
        ]
    )
    assert np.array_equal(poses, motion.q[:, :7])


def test_zmp_markers_draw_the_route_polygons_and_com(plan):
    markers = round_trip(zmp_markers(plan, 1.0, "odom")).markers
    route, com = markers[0], markers[-1]
    assert (route.ns, com.ns) == ("planned_zmp", "planned_com_ground")
    assert np.array_equal([(p.x, p.y) for p in route.points], plan.zmp[:, :2])
    assert {p.z for p in route.points} == {0.002}
    assert np.array_equal(
        [(p.x, p.y, p.z) for p in com.points],
        np.column_stack([plan.samples.body_position[:, :2], np.zeros(len(com.points))]),
    )
    polygons = markers[1:-1]
    assert polygons and all(m.ns == "planned_support_polygon" for m in polygons)
    assert all(
        (m.points[0].x, m.points[0].y) == (m.points[-1].x, m.points[-1].y) for m in polygons
    )


def test_a_regular_trajectory_converts_as_point_by_point(plan, robot):
    message = round_trip(joint_trajectory_msg(plan, robot, 0.0, "odom"))
    names = list(message.joint_names)
    message.joint_names = names[3:] + names[:3]  # any order: the columns follow the names
    for point in message.points:
        for field in ("positions", "velocities", "accelerations"):
            values = list(getattr(point, field))
            setattr(point, field, values[3:] + values[:3])
    target = trajectory_target_from_msg(message, robot)
    checked = _checked_columns(message.points, list(message.joint_names))
    assert _regular_columns(message.points, 12) is not None
    assert np.array_equal(target.positions, plan.trajectory.q[:, robot.joint_q_indices()])
    assert np.array_equal(target.time, checked[0])
    assert target.efforts is None


def _trajectory(robot, count=3):
    message = JointTrajectory(joint_names=list(robot.joint_names))
    message.points = [
        JointTrajectoryPoint(
            positions=[0.1] * 12, velocities=[0.0] * 12, time_from_start=duration_msg(0.1 * k)
        )
        for k in range(count)
    ]
    return message


@pytest.mark.parametrize(
    "spoil, error",
    [
        (
            lambda m: setattr(m.points[1], "time_from_start", duration_msg(0.0)),
            "points[1].time_from_start: 0.000000000 s is not after",
        ),
        (
            lambda m: setattr(m.points[2], "velocities", [0.0] * 11),
            "points[2].velocities: expected 12 values",
        ),
        (
            lambda m: setattr(m.points[1], "effort", [1.0] * 12),
            "points[1].effort: expected 0 values",
        ),
        (
            lambda m: setattr(m.points[0], "positions", [math.nan] + [0.0] * 11),
            "points[0].positions: non-finite",
        ),
    ],
)
def test_a_bad_trajectory_names_its_first_offending_field(robot, spoil, error):
    message = _trajectory(robot)
    assert _regular_columns(message.points, 12) is not None
    spoil(message)
    assert _regular_columns(message.points, 12) is None
    with pytest.raises(ValueError, match=r"^" + error.replace("[", r"\[").replace("]", r"\]")):
        trajectory_target_from_msg(round_trip(message), robot)


def test_optional_efforts_and_accelerations(robot):
    message = _trajectory(robot)
    for point in message.points:
        point.effort = [2.0] * 12
    target = trajectory_target_from_msg(round_trip(message), robot)
    assert np.array_equal(target.efforts, np.full((3, 12), 2.0))
    assert np.array_equal(target.accelerations, np.zeros((3, 12)))


def test_a_failed_plan_carries_its_reason_and_no_series(plan):
    from dataclasses import replace

    failed = replace(plan, success=False, reason="too fast")
    message = round_trip(gait_plan_msg(failed, StepCommandMsg(), 1.0, "odom"))
    assert isinstance(message, GaitPlan) and not message.success and message.reason == "too fast"
    assert len(message.time) == 0 and len(message.base_positions) == 0
