"""The symbolic (CasADi) multibody model against pinocchio: the NLP's ZMP is the exact ZMP.

The issue's key check: the symbolic ZMP (``zmp_function``) equals pinocchio's numeric ZMP
(``zmp.zmp_centroidal``) to 1e-9 m, on random states of both robots (random base orientation
too) and along a whole planned trajectory; and ``keypoint_function`` (key points -> ZMP, IK
joints and their exact rates, reach residuals, knee heights) equals the numeric pipeline
``motion.whole_body_motion`` + ``zmp_centroidal`` on the same key points.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from planning_fixtures import COMMANDS, knee_heights, planner_for, reference_plan, standing
from quad_gait_planner.gait.crawl import cycle_segments, sample_cycle
from quad_gait_planner.gait.motion import sampled_motion
from quad_gait_planner.planning.symbolic_model import (
    keypoint_function,
    symbolic_bodies,
    zmp_function,
)
from quad_gait_planner.gait.zmp import zmp_centroidal, zmp_trajectory

TOL = 1e-9
ROBOTS = ("default", "solo12")


@pytest.fixture(scope="module", params=ROBOTS)
def name(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def planner(name):
    return planner_for(name)


@pytest.fixture(scope="module")
def zmp_of(planner) -> ca.Function:
    return zmp_function(planner.robot)


@pytest.fixture(scope="module")
def keypoints_of(planner) -> ca.Function:
    return keypoint_function(planner.robot, planner.geometries)


@pytest.fixture(scope="module")
def plan(name):
    plan = reference_plan(name)
    assert plan.success, plan.reason
    return plan


@pytest.fixture(scope="module")
def dense_keypoints(name, plan):
    """The plan's cycle at 1 kHz: key points and the keypoint function's outputs there."""
    return sample_cycle(
        cycle_segments(COMMANDS[name], standing(name), plan.sequence, plan.per, plan.yh),
        0.0,
        1000.0,
    )


def _keypoint_outputs(function: ca.Function, sampled) -> dict[str, np.ndarray]:
    """keypoint_function mapped over samples: every output by name, as N x rows."""
    count = len(sampled.time)
    inputs = [
        sampled.body_position.T,
        sampled.body_velocity.T,
        sampled.body_acceleration.T,
        sampled.foot_position.reshape(count, 12).T,
        sampled.foot_velocity.reshape(count, 12).T,
        sampled.foot_acceleration.reshape(count, 12).T,
    ]
    return {
        name: np.array(out).T
        for name, out in zip(function.name_out(), function.map(count).call(inputs))
    }


def _random_state(robot, random_q, rng, scale: float = 1.0):
    q = random_q(robot, rng)
    return q, scale * rng.normal(size=robot.model.nv), scale * rng.normal(size=robot.model.nv)


# --- zmp_function --------------------------------------------------------------------------------
def test_symbolic_zmp_equals_pinocchio_on_random_states(planner, zmp_of, random_q) -> None:
    robot = planner.robot
    rng = np.random.default_rng(2024)
    data = robot.model.createData()
    worst = 0.0
    for scale in (0.1, 1.0, 3.0):
        for _ in range(40):
            q, v, a = _random_state(robot, random_q, rng, scale)
            symbolic = np.array(zmp_of(q, v, a)).ravel()
            numeric = zmp_centroidal(robot, q, v, a, data=data)
            # Random accelerations can push M g + dP_z towards 0 and the ZMP far away: compare
            # relative to its distance from the origin beyond 1 m.
            worst = max(worst, np.abs(symbolic - numeric).max() / max(1.0, np.abs(numeric).max()))
    assert worst <= TOL


def test_random_base_orientation_matters_and_is_matched(planner, zmp_of, random_q) -> None:
    """The same joint state under two base orientations gives different ZMPs, both matched."""
    robot = planner.robot
    rng = np.random.default_rng(5)
    q, v, a = _random_state(robot, random_q, rng)
    q_level = q.copy()
    q_level[3:7] = [0.0, 0.0, 0.0, 1.0]
    tilted, level = (np.array(zmp_of(x, v, a)).ravel() for x in (q, q_level))
    assert np.abs(tilted - level).max() > 1e-3
    np.testing.assert_allclose(tilted, zmp_centroidal(robot, q, v, a), atol=TOL)
    np.testing.assert_allclose(level, zmp_centroidal(robot, q_level, v, a), atol=TOL)


def test_symbolic_zmp_at_rest_is_the_com(planner, zmp_of) -> None:
    robot = planner.robot
    q = robot.q_standing
    zero = np.zeros(robot.model.nv)
    com = pin.centerOfMass(robot.model, robot.model.createData(), q)
    np.testing.assert_allclose(np.array(zmp_of(q, zero, zero)).ravel(), com[:2], atol=TOL)


def test_symbolic_bodies_match_pinocchio_kinematics(planner, random_q) -> None:
    """Joint placements, body COM positions, angular velocities and accelerations (world)."""
    robot = planner.robot
    model = robot.model
    q_sym, v_sym, a_sym = (
        ca.SX.sym(n, size) for n, size in (("q", model.nq), ("v", model.nv), ("a", model.nv))
    )
    placements, bodies = symbolic_bodies(robot, q_sym, v_sym, a_sym)
    outputs = [ca.vertcat(ca.reshape(R, 9, 1), p) for R, p in placements[1:]]
    outputs += [ca.vertcat(b.position, b.omega, b.alpha, b.acceleration) for b in bodies]
    function = ca.Function("bodies", [q_sym, v_sym, a_sym], [ca.horzcat(*outputs)])
    rng = np.random.default_rng(9)
    data = model.createData()
    for _ in range(5):
        q, v, a = _random_state(robot, random_q, rng)
        values = np.array(function(q, v, a))
        pin.forwardKinematics(model, data, q, v, a)
        for joint in range(1, model.njoints):
            placement = data.oMi[joint]
            np.testing.assert_allclose(
                values[:9, joint - 1], placement.rotation.ravel(order="F"), atol=TOL
            )
            np.testing.assert_allclose(values[9:12, joint - 1], placement.translation, atol=TOL)
            body = values[:, model.njoints - 2 + joint]
            lever = model.inertias[joint].lever
            rotation = placement.rotation
            np.testing.assert_allclose(body[:3], placement.act(lever), atol=TOL)
            np.testing.assert_allclose(body[3:6], rotation @ data.v[joint].angular, atol=TOL)
            np.testing.assert_allclose(body[6:9], rotation @ data.a[joint].angular, atol=TOL)
            point_velocity = data.v[joint].linear + np.cross(data.v[joint].angular, lever)
            point_acceleration = (
                data.a[joint].linear
                + np.cross(data.a[joint].angular, lever)
                + np.cross(data.v[joint].angular, point_velocity)
            )
            np.testing.assert_allclose(body[9:12], rotation @ point_acceleration, atol=1e-8)


def test_symbolic_zmp_along_a_planned_trajectory(planner, zmp_of, plan) -> None:
    """The issue's key check: the exact ZMP of the plan's whole-body motion (q, v, a)."""
    motion = plan.motion
    symbolic = np.array(zmp_of.map(len(motion.time))(motion.q.T, motion.v.T, motion.a.T)).T
    numeric = zmp_trajectory(planner.robot, motion.q, motion.v, motion.a)
    np.testing.assert_allclose(symbolic, numeric, rtol=0, atol=TOL)
    # ... and what the plan reports is that ZMP.
    np.testing.assert_allclose(plan.zmp, numeric, rtol=0, atol=TOL)
    # Not a trivial trajectory: the ZMP leaves the body's ground projection by centimetres.
    assert np.abs(numeric - plan.samples.body_position[:, :2]).max() > 0.01


# --- keypoint_function ---------------------------------------------------------------------------
def test_keypoint_function_equals_the_numeric_pipeline(
    planner, keypoints_of, dense_keypoints
) -> None:
    """zmp, joints, joint_velocities, joint_accelerations against whole_body_motion + pinocchio."""
    robot = planner.robot
    sampled = dense_keypoints
    outputs = _keypoint_outputs(keypoints_of, sampled)
    zmp, joints = outputs["zmp"], outputs["joints"]
    rates, accelerations = outputs["joint_velocities"], outputs["joint_accelerations"]
    # A family's output is the quantity it bounds: the joint limits' are the joints themselves.
    np.testing.assert_array_equal(outputs["joint_limits"], joints)
    motion = sampled_motion(robot, planner.geometries, sampled)
    joint_q, joint_v = robot.joint_q_indices(), robot.joint_v_indices()
    np.testing.assert_allclose(joints, motion.q[:, joint_q], rtol=0, atol=TOL)
    # Rates and accelerations relative to their peak (the swing leg's knee reaches hundreds of
    # rad/s^2 near full extension on the default robot).
    for name, symbolic, numeric in (
        ("joint_velocities", rates, motion.v[:, joint_v]),
        ("joint_accelerations", accelerations, motion.a[:, joint_v]),
    ):
        np.testing.assert_allclose(
            symbolic, numeric, rtol=0, atol=TOL * max(1.0, np.abs(numeric).max()), err_msg=name
        )
    np.testing.assert_allclose(
        zmp, zmp_trajectory(robot, motion.q, motion.v, motion.a), rtol=0, atol=TOL
    )
    # The key points drive the base directly: level body at the body key point.
    np.testing.assert_array_equal(motion.q[:, :3], sampled.body_position)


def test_knee_height_is_the_knee_joint_placement(planner, keypoints_of, dense_keypoints) -> None:
    sampled = dense_keypoints
    outputs = _keypoint_outputs(keypoints_of, sampled)
    joints, knee = outputs["joints"], outputs["knee_clearance"]
    robot = planner.robot
    q = np.tile(pin.neutral(robot.model), (len(sampled.time), 1))
    q[:, :3] = sampled.body_position
    q[:, robot.joint_q_indices()] = joints
    for k in range(0, len(q), 25):
        np.testing.assert_allclose(knee[k], knee_heights(robot, q[k]), atol=TOL)
    # The knees sit between the feet and the hips.
    assert np.all(knee > 0.0) and np.all(knee < sampled.body_position[:, 2:3] + 0.1)


def test_reach_residuals_hold_along_a_valid_plan(planner, keypoints_of, dense_keypoints) -> None:
    """At 1 kHz (the NLP samples the kinematic constraints at 50 Hz): every reach residual >= 0,
    the knee-angle ones >= the configured reach margin, knees above the clearance, joints within
    limits."""
    outputs = _keypoint_outputs(keypoints_of, dense_keypoints)
    joints, reach, knee = outputs["joints"], outputs["reach"], outputs["knee_clearance"]
    np.testing.assert_array_equal(outputs["reach_residuals"], reach)
    assert outputs["swing_clearance"].min() >= 0.0  # no foot below the ground
    options = planner.config.nlp
    assert reach.min() >= 0.0
    knee_angle_residuals = reach[:, [k for k in range(12) if k % 3]]
    assert knee_angle_residuals.min() >= options.reach_margin - 1e-6
    assert knee.min() >= options.knee_clearance - 1e-6
    robot = planner.robot
    assert np.all(joints >= robot.lower_limit - 1e-9) and np.all(
        joints <= robot.upper_limit + 1e-9
    )


def test_reach_residual_goes_negative_out_of_reach(name, keypoints_of) -> None:
    """The residuals are a real test: a foot 1 m below the body is out of reach."""
    state = standing(name)
    feet = np.array(state.feet, dtype=float)
    feet[0, 2] -= 1.0
    zero3, zero12 = np.zeros(3), np.zeros(12)
    outputs = keypoints_of.call(
        dict(
            body_p=state.body_position,
            body_v=zero3,
            body_a=zero3,
            feet_p=feet.ravel(),
            feet_v=zero12,
            feet_a=zero12,
        )
    )
    reach = np.array(outputs["reach"]).ravel()
    assert reach[:3].min() < 0.0
    assert reach[3:].min() > 0.0
