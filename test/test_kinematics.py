"""Leg kinematics: the paper's DH forward kinematics against pinocchio, and the closed-form IK.

Foot positions are in the body frame (base at the origin, level); pinocchio's frame placements
with the base at its neutral pose are the reference.
"""

from __future__ import annotations

import casadi
import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.model import dh
from quad_gait_planner.model.kinematics import (
    UnreachableError,
    leg_ik_expression,
    leg_reach_residuals,
    solve_leg_ik,
    solve_leg_ik_numeric,
)
from quad_gait_planner.model.robot_file import JOINT_KINDS


def _random_joint_q(robot, rng: np.random.Generator) -> np.ndarray:
    """A configuration with the base at its neutral pose and the joints uniform within limits."""
    q = pin.neutral(robot.model)
    q[robot.joint_q_indices()] = rng.uniform(robot.lower_limit, robot.upper_limit)
    return q


def _feet(robot, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[f].translation for f in robot.foot_frame_ids])


def _on_standing_branch(geometry, foot: np.ndarray, q_haa: float) -> bool:
    """Foot below the hip in the haa-rotated leg plane (haa axis along +x: rotate back by -q1)."""
    p = foot - geometry.hip
    return bool(-np.sin(q_haa) * p[1] + np.cos(q_haa) * p[2] < 0.0)


# --- DH forward kinematics (paper eq. 1-2) against pinocchio --------------------------------


def test_dh_fk_equals_pinocchio(default_robot) -> None:
    robot, model = default_robot, default_robot.model
    data = model.createData()
    rng = np.random.default_rng(1)
    worst_foot = worst_frame = 0.0
    for _ in range(200):
        q = _random_joint_q(robot, rng)
        pin.framesForwardKinematics(model, data, q)
        for index, leg in enumerate(robot.dh_spec.legs):
            q_leg = q[robot.leg_q_indices(index)]
            foot = dh.foot_position(leg, q_leg)
            worst_foot = max(
                worst_foot, np.abs(foot - data.oMf[robot.foot_frame_ids[index]].translation).max()
            )
            frames = dh.leg_frames(leg, q_leg)
            assert len(frames) == 3
            for kind, frame in zip(JOINT_KINDS, frames):
                placement = data.oMf[model.getFrameId(f"{leg.name}_{kind}_link")]
                worst_frame = max(
                    worst_frame,
                    np.abs(frame[:3, :3] - placement.rotation).max(),
                    np.abs(frame[:3, 3] - placement.translation).max(),
                )
                np.testing.assert_array_equal(frame[3], [0, 0, 0, 1])
            np.testing.assert_array_equal(frames[-1][:3, 3], foot)
    assert worst_foot < 1e-12
    assert worst_frame < 1e-12


def test_dh_transform_by_hand() -> None:
    """A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha) for one row, multiplied out by hand."""
    row = dh.DHRow(theta_offset=0.1, d=0.2, a=0.3, alpha=0.4)
    q = 0.5
    theta = q + 0.1
    rz = np.array(
        [
            [np.cos(theta), -np.sin(theta), 0, 0],
            [np.sin(theta), np.cos(theta), 0, 0],
            [0, 0, 1, 0],
            [0, 0, 0, 1],
        ]
    )
    tz = np.eye(4)
    tz[2, 3] = 0.2
    tx = np.eye(4)
    tx[0, 3] = 0.3
    rx = np.array(
        [
            [1, 0, 0, 0],
            [0, np.cos(0.4), -np.sin(0.4), 0],
            [0, np.sin(0.4), np.cos(0.4), 0],
            [0, 0, 0, 1],
        ]
    )
    np.testing.assert_allclose(dh.dh_transform(row, q), rz @ tz @ tx @ rx, atol=1e-15)


# --- closed-form IK --------------------------------------------------------------------------


def test_geometry_is_the_filtered_branch(robots, geometries_of) -> None:
    """The branch filter assumes haa about +x and the foot below the hip at standing."""
    for geometry in geometries_of(robots):
        assert geometry.haa_sign == 1.0
        assert geometry.foot_below == -1.0


def test_ik_inverts_fk(robots, geometries_of) -> None:
    robot = robots
    geometries = geometries_of(robot)
    rng = np.random.default_rng(2)
    kept = total = 0
    for _ in range(150):
        q = _random_joint_q(robot, rng)
        feet = _feet(robot, q)
        for leg, geometry in enumerate(geometries):
            q_leg = q[robot.leg_q_indices(leg)]
            p = feet[leg] - geometry.hip
            # The haa-rotated frame is the right one: in it the foot's pitch-axis component is the
            # leg's constant lateral offset, whatever the joint angles.
            assert np.cos(q_leg[0]) * p[1] + np.sin(q_leg[0]) * p[2] == pytest.approx(
                geometry.lateral_offset, abs=1e-12
            )
            solution = solve_leg_ik(geometry, feet[leg])
            total += 1
            if _on_standing_branch(geometry, feet[leg], q_leg[0]):
                kept += 1
                np.testing.assert_allclose(solution, q_leg, atol=1e-9, rtol=0)
            else:
                # Off the branch the IK gives the other (foot-above) solution: a different q that
                # still reaches the same foot, so the filter rejects exactly the samples it should.
                assert np.abs(solution - q_leg).max() > 1e-3
                q_other = q.copy()
                q_other[robot.leg_q_indices(leg)] = solution
                np.testing.assert_allclose(_feet(robot, q_other)[leg], feet[leg], atol=1e-9)
    assert kept / total > 0.5


def test_fk_of_ik_reaches_target(robots, geometries_of) -> None:
    """Targets made by FK of arbitrary joint angles (any branch) are reachable by construction."""
    robot = robots
    geometries = geometries_of(robot)
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = pin.neutral(robot.model)
        q[robot.joint_q_indices()] = rng.uniform(-np.pi, np.pi, 12)
        targets = _feet(robot, q)
        q_ik = q.copy()
        for leg, geometry in enumerate(geometries):
            residuals = leg_reach_residuals(geometry, targets[leg])
            assert min(residuals) >= -1e-12
            q_ik[robot.leg_q_indices(leg)] = solve_leg_ik(geometry, targets[leg])
        np.testing.assert_allclose(_feet(robot, q_ik), targets, atol=1e-9, rtol=0)


def test_ik_standing(robots, geometries_of) -> None:
    feet = _feet(robots, np.concatenate([pin.neutral(robots.model)[:7], robots.q_standing[7:]]))
    for leg, geometry in enumerate(geometries_of(robots)):
        np.testing.assert_allclose(
            solve_leg_ik(geometry, feet[leg]),
            robots.q_standing[robots.leg_q_indices(leg)],
            atol=1e-12,
        )


def test_unreachable_beyond_reach(robots, geometries_of) -> None:
    for geometry in geometries_of(robots):
        reach = sum(np.linalg.norm(r) for r in (geometry.r1, geometry.r2, geometry.r3))
        target = geometry.hip + np.array([0.0, geometry.lateral_offset, -1.5 * reach])
        lateral, outer, inner = leg_reach_residuals(geometry, target)
        assert lateral > 0.0 and inner > 0.0 and outer < 0.0
        with pytest.raises(UnreachableError, match=rf"leg {geometry.leg_name}\b.*beyond"):
            solve_leg_ik(geometry, target)


def test_unreachable_on_abduction_axis_solo12(solo12_robot, geometries_of) -> None:
    for geometry in geometries_of(solo12_robot):
        assert abs(geometry.lateral_offset) > 0.01
        target = geometry.hip + np.array([0.05, 0.0, 0.0])  # on the haa axis
        with np.errstate(invalid="ignore"):  # the in-plane residuals are NaN off the leg plane
            lateral = leg_reach_residuals(geometry, target)[0]
        assert lateral == pytest.approx(-geometry.lateral_offset**2, abs=1e-15)
        assert lateral < 0.0
        with pytest.raises(UnreachableError, match=rf"leg {geometry.leg_name}\b.*abduction"):
            solve_leg_ik(geometry, target)


@pytest.mark.parametrize("target", [[np.nan, 0.0, 0.0], [0.0, 0.0], [np.inf, 0.0, -0.2]])
def test_bad_target_raises(default_robot, geometries_of, target) -> None:
    with pytest.raises(UnreachableError, match="leg lf"):
        solve_leg_ik(geometries_of(default_robot)[0], np.array(target))


def test_numeric_ik_agrees_with_closed_form(robots, geometries_of) -> None:
    robot = robots
    rng = np.random.default_rng(4)
    standing_feet = _feet(
        robot, np.concatenate([pin.neutral(robot.model)[:7], robot.q_standing[7:]])
    )
    scale = float(robot.q_standing[2])
    for leg, geometry in enumerate(geometries_of(robot)):
        guess = robot.q_standing[robot.leg_q_indices(leg)]
        for _ in range(5):
            target = standing_feet[leg] + rng.uniform(-0.2, 0.2, 3) * scale
            success, q_numeric, reason = solve_leg_ik_numeric(robot, leg, target, guess)
            assert success, reason
            np.testing.assert_allclose(
                q_numeric, solve_leg_ik(geometry, target), atol=1e-9, rtol=0
            )


def test_numeric_ik_reports_failure(default_robot) -> None:
    success, _, reason = solve_leg_ik_numeric(
        default_robot,
        0,
        np.array([0.25, 0.25, -2.0]),
        default_robot.q_standing[7:10],
        max_iterations=20,
    )
    assert not success
    assert "no convergence" in reason


def test_casadi_expression_equals_numeric(robots, geometries_of) -> None:
    robot = robots
    symbol = casadi.SX.sym("p", 3)
    rng = np.random.default_rng(5)
    for leg, geometry in enumerate(geometries_of(robot)):
        ik = casadi.Function(
            "ik", [symbol], [casadi.vertcat(*leg_ik_expression(geometry, symbol, casadi))]
        )
        reach = casadi.Function(
            "reach", [symbol], [casadi.vertcat(*leg_reach_residuals(geometry, symbol, casadi))]
        )
        for _ in range(20):
            q = pin.neutral(robot.model)
            q[robot.joint_q_indices()] = rng.uniform(robot.lower_limit, robot.upper_limit)
            target = _feet(robot, q)[leg]
            np.testing.assert_allclose(
                np.array(ik(target)).ravel(), solve_leg_ik(geometry, target), atol=1e-12, rtol=0
            )
            np.testing.assert_allclose(
                np.array(reach(target)).ravel(),
                leg_reach_residuals(geometry, target),
                atol=1e-12,
                rtol=0,
            )


def test_knee_branch_continuous_along_a_sweep(robots, geometries_of) -> None:
    """A straight line of targets from a stretched foot to a tucked one: no branch jumps."""
    robot = robots
    for leg, geometry in enumerate(geometries_of(robot)):
        length = np.linalg.norm(geometry.r2[[0, 2]]) + np.linalg.norm(geometry.r3[[0, 2]])
        w = geometry.lateral_offset
        start = geometry.hip + np.array([-0.4 * length, w, -0.85 * length])
        end = geometry.hip + np.array([0.45 * length, w + 0.1 * length, -0.35 * length])
        samples = np.linspace(0.0, 1.0, 400)
        targets = start + samples[:, None] * (end - start)
        solutions = np.array([solve_leg_ik(geometry, target) for target in targets])
        jumps = np.abs(np.diff(solutions, axis=0)).max(axis=1)
        assert jumps.max() < 0.02  # rad per sample (the whole sweep spans about 2 rad at the knee)
        assert jumps.max() < 5.0 * np.median(jumps)
        # The knee keeps the standing side, and every solution puts the foot on the line.
        standing_knee = robot.q_standing[robot.leg_q_indices(leg)][2]
        assert np.all(np.sign(solutions[:, 2]) == np.sign(standing_knee))
        for target, solution in zip(targets[::40], solutions[::40]):
            q = pin.neutral(robot.model)
            q[robot.leg_q_indices(leg)] = solution
            np.testing.assert_allclose(_feet(robot, q)[leg], target, atol=1e-12)
