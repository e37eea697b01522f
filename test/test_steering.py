"""Steering: step commands with a sideways stride and a turn.

The steering construction without a stride or a turn is the level one; the symbolic ZMP of the
yawed model is pinocchio's along turning plans; turning plans hold at the 1 kHz re-check, chain
C2 into straight cycles and turn back correctly from any heading; bad directions are refused in
one line; and in the plant a turn in place by 90 degrees ends within 2 degrees of it, a sideways
stride walks within 10 % of its length, and a square ends within 5 cm and 3 degrees of its start.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planning_fixtures import planner_for, shipped_robot, standing
from quad_gait_planner.evaluation.robot_walks import execute, plan_route, walk
from quad_gait_planner.gait import crawl
from quad_gait_planner.gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from quad_gait_planner.gait.motion import sampled_motion
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.model.kinematics import leg_geometries
from quad_gait_planner.planning.command_checks import CommandError
from quad_gait_planner.planning.heading import turned_state
from quad_gait_planner.planning.routes import RouteLimits, rest_offset, route_commands, wrapped
from quad_gait_planner.planning.symbolic_model import keypoint_function

TOL = 1e-9  # [m]
TURN_IN_PLACE = StepCommand(0.0, 0.05, 0.015, turn=math.pi / 10)
SIDEWAYS = StepCommand(0.0, 0.05, 0.02, lateral=0.1)
ARC = StepCommand(0.1, 0.05, 0.02, turn=0.1)
STEERING = {"turn in place": TURN_IN_PLACE, "sideways": SIDEWAYS, "arc": ARC}
SOLO12_STEERING = {
    "turn in place": StepCommand(0.0, 0.03, 0.01, turn=0.2),
    "sideways": StepCommand(0.0, 0.03, 0.01, lateral=0.04),
    "arc": StepCommand(0.05, 0.03, 0.01, turn=0.1),
}


def _motion_of(robot, sampled):
    return sampled_motion(robot, leg_geometries(robot), sampled)


def test_the_steering_construction_without_a_stride_or_turn_is_the_level_one() -> None:
    robot = shipped_robot("default")
    start = crawl.GaitState.standing(robot)
    moving = crawl.end_state(StepCommand(0.2, 0.05, 0.05), start, "B", 0.6, 0.08)
    command = StepCommand(0.2, 0.05, 0.05)
    for state in (start, moving):
        level = sample_cycle(cycle_segments(command, state, "B", 0.6, 0.08), 0.0, 100.0)
        steering = sample_cycle(
            crawl._steering_segments(command, state, "B", 0.6, 0.08, command.step_duration),
            0.0,
            100.0,
        )
        for field in ("body_position", "body_velocity", "body_acceleration", "foot_position"):
            np.testing.assert_allclose(
                getattr(steering, field), getattr(level, field), rtol=0, atol=1e-12
            )
        assert not np.any(steering.body_yaw)


@pytest.mark.parametrize("name", ["default", "solo12", "go2"])
def test_the_yawed_symbolic_zmp_is_pinocchios_along_turning_cycles(name: str) -> None:
    """The yawed key-point model's joints and ZMP equal the numeric IK's and pinocchio's along
    cycles that turn, walk sideways and both (200 Hz, uncompiled)."""
    robot = shipped_robot(name)
    function = keypoint_function(robot, leg_geometries(robot), yawed=True)
    length, height, _ = robot.default_command
    for command in (
        StepCommand(0.0, height, 0.02, turn=0.3),
        StepCommand(0.0, height, 0.02, lateral=length / 2),
        StepCommand(length / 2, height, 0.02, lateral=-length / 4, turn=-0.2),
    ):
        command = replace(command, travel=0.1)  # the timing does not move the ZMP check
        state = GaitState.standing(robot)
        half_width = 0.5 * np.ptp(state.feet[:, 1])
        sampled = sample_cycle(
            cycle_segments(command, state, "B", 0.5, 0.4 * half_width), 0.0, 200.0
        )
        assert np.ptp(sampled.body_yaw[:, 0]) > 0 or command.turn == 0
        motion = _motion_of(robot, sampled)
        outputs = dict(
            zip(
                function.name_out(),
                function(*crawl.keypoint_columns(*sampled.keypoints(), sampled.body_yaw)),
            )
        )
        joints_q, joints_v = robot.joint_q_indices(), robot.joint_v_indices()
        np.testing.assert_allclose(
            np.array(outputs["joints"]).T, motion.q[:, joints_q], rtol=0, atol=1e-9
        )
        np.testing.assert_allclose(
            np.array(outputs["joint_velocities"]).T, motion.v[:, joints_v], rtol=0, atol=1e-8
        )
        np.testing.assert_allclose(
            np.array(outputs["zmp"]).T,
            zmp_trajectory(robot, motion.q, motion.v, motion.a),
            rtol=0,
            atol=TOL,
        )


@pytest.mark.parametrize("name, kind", [(n, k) for n in ("default", "solo12") for k in STEERING])
def test_steering_plans_hold_at_the_1khz_recheck_and_move_the_feet_rigidly(name, kind) -> None:
    planner = planner_for(name)
    command = (STEERING if name == "default" else SOLO12_STEERING)[kind]
    start = standing(name)
    plan = planner.plan(command, start)
    assert plan.success, plan.reason
    assert plan.recheck_margin >= planner.config.nlp.zmp_margin - 1e-4
    end = plan.end_state
    assert end.yaw == pytest.approx(command.turn, abs=1e-12)
    # The feet's pattern moved as one rigid body: the same distances between feet, the centre
    # moved by the stride in the body frame (quarter chords).
    before, after = np.asarray(start.feet), np.asarray(end.feet)
    distances = [np.linalg.norm(f[:, None, :2] - f[None, :, :2], axis=2) for f in (before, after)]
    np.testing.assert_allclose(distances[1], distances[0], rtol=0, atol=1e-12)
    if command.turn == 0.0:
        np.testing.assert_allclose(
            after[:, :2] - before[:, :2],
            np.tile([command.length, command.lateral], (4, 1)),
            rtol=0,
            atol=1e-12,
        )
    # The plan's motion is the numeric IK's of its samples; the ZMP pinocchio's.
    motion = _motion_of(planner.robot, plan.samples)
    np.testing.assert_allclose(plan.motion.q, motion.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        plan.zmp,
        zmp_trajectory(planner.robot, plan.motion.q, plan.motion.v, plan.motion.a),
        rtol=0,
        atol=TOL,
    )


def test_a_straight_cycle_after_a_turn_is_smooth_and_keeps_the_heading() -> None:
    planner = planner_for("default")
    turning = planner.plan(TURN_IN_PLACE, standing("default"))
    straight = planner.plan(StepCommand(0.2, 0.05, 0.05), turning.end_state, turning.warm_start)
    assert turning.success and straight.success, straight.reason
    # C1 across the seam: the joint motion and the base's velocity (its yaw rate too) go on.
    np.testing.assert_allclose(straight.motion.q[0], turning.motion.q[-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(straight.motion.v[0], turning.motion.v[-1], rtol=0, atol=1e-9)
    assert turning.motion.v[-1, 5] != 0.0  # it was still turning
    heading = turning.end_state.yaw
    travel = straight.end_state.feet[:, :2] - turning.end_state.feet[:, :2]
    np.testing.assert_allclose(
        travel, np.tile([0.2 * math.cos(heading), 0.2 * math.sin(heading)], (4, 1)), atol=1e-12
    )
    assert straight.end_state.yaw == pytest.approx(heading, abs=1e-12)


def test_a_plan_from_a_turned_state_is_the_turned_plan() -> None:
    """Planning from a heading is planning in the heading frame and turning the answer."""
    planner = planner_for("default")
    command = StepCommand(0.2, 0.05, 0.05)
    base = planner.plan(command, standing("default"))
    angle = 2.0
    turned = planner.plan(command, turned_state(standing("default"), angle))
    assert base.success and turned.success
    assert turned.per == base.per and turned.yh == base.yh
    rotation = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    np.testing.assert_allclose(turned.zmp, base.zmp @ rotation.T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(turned.margin, base.margin, rtol=0, atol=1e-12)
    np.testing.assert_allclose(turned.motion.q[:, 7:], base.motion.q[:, 7:], rtol=0, atol=1e-12)


@pytest.mark.parametrize(
    "command, field, words",
    [
        (StepCommand(0.2, 0.05, 0.05, lateral=math.nan), "lateral", "finite"),
        (StepCommand(0.2, 0.05, 0.05, turn="left"), "turn", "number"),
        (StepCommand(0.0, 0.05, 0.02, turn=3.0), "turn", "reach"),
        (StepCommand(0.0, 0.05, 0.02, lateral=2.0), "lateral", "reach"),
        (StepCommand(0.0, 0.05, 0.02, turn=1e-4), "length", "smallest stride"),
        (StepCommand(0.0, 0.05, 0.02), "length", "positive"),
        (StepCommand(0.0, 0.05, 1.0, turn=0.3), "speed", "step must last"),
    ],
)
def test_bad_directions_are_refused_in_one_line(command, field, words) -> None:
    plan = planner_for("default").plan(command, standing("default"))
    assert not plan.success
    assert plan.reason.startswith(f"{field}: ") and words in plan.reason
    assert "\n" not in plan.reason


def test_a_turns_speed_is_the_feet_mean_travel() -> None:
    planner = planner_for("default")
    command = planner.command_checks.validate(TURN_IN_PLACE, standing("default"))
    feet = standing("default").feet
    radius = np.linalg.norm(feet[:, :2] - feet[:, :2].mean(axis=0), axis=1).mean()
    assert command.travel == pytest.approx(2 * radius * math.sin(math.pi / 20), rel=1e-12)
    assert command.step_duration == pytest.approx(command.travel / (4 * 0.015), rel=1e-12)


def test_a_route_to_a_goal_is_turn_walk_turn_and_ends_at_the_goal() -> None:
    planner = planner_for("default")
    start = standing("default")
    limits = RouteLimits(
        stride=0.2, max_turn=math.pi / 10, height=0.05, speed=0.04, turn_speed=0.015
    )
    goal = (0.5, 0.5, -math.pi / 2)
    commands = route_commands(start, goal, rest_offset(start), limits)
    turns = [c.turn for c in commands if c.turn]
    assert sum(turns) == pytest.approx(-math.pi / 2)
    assert all(abs(t) <= limits.max_turn + 1e-12 for t in turns)
    plans = plan_route(planner, commands)
    assert all(p.success for p in plans), plans[-1].reason
    rest = plans[-1].end_state
    assert rest.body_position[:2] == pytest.approx(goal[:2], abs=1e-9)
    assert wrapped(rest.yaw - goal[2]) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("physics", ["pinocchio", "mujoco"])
def test_a_turn_in_place_by_90_degrees_in_the_plant(physics: str) -> None:
    walked = walk(planner_for("default"), TURN_IN_PLACE, 5, physics=physics)
    assert walked.clean, (walked.status, walked.tips, walked.slips, walked.falls)
    assert walked.planned_pose[2] == pytest.approx(math.pi / 2, abs=1e-12)
    assert abs(math.degrees(walked.walked_pose[2]) - 90.0) <= 2.0


@pytest.mark.parametrize("physics", ["pinocchio", "mujoco"])
def test_a_sideways_stride_walks_its_length(physics: str) -> None:
    walked = walk(planner_for("default"), SIDEWAYS, 3, physics=physics)
    assert walked.clean, (walked.status, walked.tips, walked.slips, walked.falls)
    planned, moved = walked.planned_pose[1], walked.walked_pose[1]
    # The cycles' strides plus the sway at the end (3 x 0.1 m + yh).
    assert abs(moved - planned) <= 0.10 * 3 * SIDEWAYS.lateral
    assert abs(walked.walked_pose[0]) <= 0.10 * 3 * SIDEWAYS.lateral


@pytest.mark.slow
def test_a_square_ends_where_it_started() -> None:
    """4 x (1 m straight, a 90 degree turn in place), then a stop: the base at rest within 5 cm
    and 3 degrees of where it started, with no tip, slip or fall."""
    planner = planner_for("default")
    side = [StepCommand(0.2, 0.05, 0.05)] * 5 + [TURN_IN_PLACE] * 5
    plans = plan_route(planner, side * 4)
    assert all(p.success for p in plans), plans[-1].reason
    walked = execute(planner, plans)
    assert walked.clean, (walked.status, walked.tips, walked.slips, walked.falls)
    assert walked.planned_pose[2] == pytest.approx(2 * math.pi, abs=1e-9)
    assert math.hypot(*walked.planned_pose[:2]) <= 1e-9
    assert math.hypot(*walked.walked_pose[:2]) <= 0.05
    assert abs(math.degrees(walked.walked_pose[2] - 2 * math.pi)) <= 3.0


@settings(max_examples=300, deadline=None)
@given(
    length=st.one_of(st.floats(-0.3, 0.3), st.floats(allow_nan=True, allow_infinity=True)),
    lateral=st.one_of(st.floats(-0.3, 0.3), st.just(0.0), st.floats(allow_nan=True)),
    turn=st.one_of(st.floats(-1.0, 1.0), st.just(0.0), st.floats(allow_nan=True)),
    speed=st.floats(min_value=-1.0, max_value=1.0),
)
def test_any_direction_is_accepted_with_its_travel_or_refused_in_one_line(
    length, lateral, turn, speed
) -> None:
    checks = planner_for("default").command_checks
    command = StepCommand(length, 0.05, speed, lateral=lateral, turn=turn)
    try:
        valid = checks.validate(command, standing("default"))
    except CommandError as error:
        text = str(error)
        assert "\n" not in text
        assert text.split(":")[0] in ("length", "height", "speed", "lateral", "turn"), text
    else:
        assert valid.steers == (lateral != 0.0 or turn != 0.0)
        assert valid.travel is None if not valid.steers else valid.travel >= 0.02
        assert 0.25 <= valid.step_duration <= 10.0


@pytest.mark.slow
def test_a_scaled_square_ends_where_it_started_for_solo12() -> None:
    """Solo-12's square: 4 x (0.3 m straight, a 90 degree turn in place in 5 cycles)."""
    planner = planner_for("solo12")
    side = [StepCommand(0.1, 0.03, 0.025)] * 3 + [
        StepCommand(0.0, 0.03, 0.015, turn=math.pi / 10)
    ] * 5
    plans = plan_route(planner, side * 4)
    assert all(p.success for p in plans), plans[-1].reason
    walked = execute(planner, plans)
    assert walked.clean, (walked.status, walked.tips, walked.slips, walked.falls)
    assert math.hypot(*walked.walked_pose[:2]) <= 0.05
    assert abs(math.degrees(walked.walked_pose[2] - 2 * math.pi)) <= 3.0
