"""Every shipped robot file (config/robots/*.yaml): it loads, has 12 joints and 4 feet in the
planner's leg order lf, rf, lh, rh, stands on the ground within its joint limits, and its
closed-form leg IK inverts pinocchio's forward kinematics to 1e-10.

Only pinocchio models are built here (no symbolic model, no NLP): a few seconds per robot, most
of it example-robot-data reading meshes.
"""

from __future__ import annotations

import casadi
import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.model.kinematics import (
    leg_geometries,
    leg_ik_expression,
    leg_reach_residuals,
    solve_leg_ik,
    solve_leg_ik_numeric,
)
from quad_gait_planner.model.robot_file import LEG_NAMES, UrdfRobotSpec
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot

SHIPPED = {
    # name: (total mass [kg] as example-robot-data loads it, foot radius [m], legs in the URDF's q)
    "default": (30.0, 0.0, "lf, rf, lh, rh"),
    "solo12": (2.5, 0.0, "lf, rf, lh, rh"),
    "go1": (13.1, 0.02, "lf, rf, lh, rh"),
    "go2": (16.1, 0.0227, "lf, rf, lh, rh"),
    "a1": (13.7, 0.02, "lf, rf, lh, rh"),
    "b1": (55.7, 0.04, "lf, rf, lh, rh"),
    "laikago": (25.4, 0.0265, "lf, rf, lh, rh"),
    "anymal": (30.5, 0.0, "lf, lh, rf, rh"),
    "anymal_c": (52.1, 0.0, "lf, lh, rf, rh"),
    "hyq": (86.8, 0.02175, "lf, lh, rf, rh"),
}

SAMPLES_PER_LEG = 400
"""Joint-angle samples per leg for the IK round trip."""

BELOW_HIP_MARGIN = 0.05
"""The round trip's workspace: the foot below the hip, in the haa-rotated leg plane, by at least
this fraction of the thigh + shank length.  At the hip's own level the IK's two abduction
solutions merge (foot above / below) and the abduction angle is ill-conditioned."""

_LOADED: dict = {}


@pytest.fixture(scope="module", params=sorted(SHIPPED))
def robot(request: pytest.FixtureRequest):
    if request.param not in _LOADED:
        _LOADED[request.param] = load_robot(request.param)
    return _LOADED[request.param]


def _feet(robot, q: np.ndarray) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[f].translation for f in robot.foot_frame_ids])


def test_every_robot_file_is_listed_here() -> None:
    assert set(ROBOT_NAMES) == set(SHIPPED)


def test_structure(robot) -> None:
    model = robot.model
    assert model.nq == 19 and model.nv == 18
    assert len(robot.joint_names) == 12 and len(set(robot.joint_names)) == 12
    assert len(robot.foot_frame_ids) == 4 and len(set(robot.foot_frame_ids)) == 4
    # The model's q and v hold the joints in the planner's order: q[7:] and v[6:] are
    # lf, rf, lh, rh x haa, hfe, kfe.
    np.testing.assert_array_equal(robot.joint_q_indices(), np.arange(7, 19))
    np.testing.assert_array_equal(robot.joint_v_indices(), np.arange(6, 18))
    assert tuple(model.names[2:]) == robot.joint_names
    for leg, ids in enumerate(robot.leg_joint_ids):
        assert [model.names[j] for j in ids] == list(robot.joint_names[3 * leg : 3 * leg + 3])
        assert model.parents[ids[1]] == ids[0] and model.parents[ids[2]] == ids[1]
        assert model.frames[robot.foot_frame_ids[leg]].parentJoint == ids[2]
    mass, radius, _ = SHIPPED[robot.name]
    assert robot.total_mass == pytest.approx(mass, abs=0.05)
    assert robot.foot_radius == radius


def test_legs_are_where_their_names_say(robot) -> None:
    """lf is left-front (hip at x > 0, y > 0), rf right-front, lh left-hind, rh right-hind."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    for leg, name in enumerate(LEG_NAMES):
        hip = data.oMi[robot.leg_joint_ids[leg][0]].translation
        foot = data.oMf[robot.foot_frame_ids[leg]].translation
        for point in (hip, foot):
            assert np.sign(point[0]) == (1 if name[1] == "f" else -1), name
            assert np.sign(point[1]) == (1 if name[0] == "l" else -1), name


def test_standing_pose_on_the_ground_within_limits(robot) -> None:
    q = robot.q_standing
    np.testing.assert_array_equal(q[:2], [0.0, 0.0])
    np.testing.assert_array_equal(q[3:7], [0.0, 0.0, 0.0, 1.0])
    feet = _feet(robot, q)
    np.testing.assert_allclose(feet[:, 2], robot.foot_radius, atol=1e-9, rtol=0)
    joints = q[robot.joint_q_indices()]
    assert np.all(joints >= robot.lower_limit) and np.all(joints <= robot.upper_limit)
    assert np.all(robot.lower_limit < robot.upper_limit)
    assert np.all(robot.effort_limit > 0) and np.all(robot.velocity_limit > 0)
    # The limits are the model's too (the robot file's written over the URDF's).
    model = robot.model
    np.testing.assert_array_equal(model.lowerPositionLimit[7:], robot.lower_limit)
    np.testing.assert_array_equal(model.upperPositionLimit[7:], robot.upper_limit)
    np.testing.assert_array_equal(model.effortLimit[6:], robot.effort_limit)
    np.testing.assert_array_equal(model.velocityLimit[6:], robot.velocity_limit)
    # The base stands well above the ground (the smallest robot, Solo-12, at 0.216 m).
    assert q[2] > 0.15


def _workspace_sample(robot, geometry, leg: int, rng: np.random.Generator):
    """Joint angles uniform within the leg's limits with the knee on its standing side, the FK
    foot, and whether that foot is in the round trip's workspace (BELOW_HIP_MARGIN)."""
    model = robot.model
    iq = robot.leg_q_indices(leg)
    lower, upper = (
        robot.lower_limit[3 * leg : 3 * leg + 3],
        robot.upper_limit[3 * leg : 3 * leg + 3],
    )
    knee = robot.q_standing[iq][2]
    lower, upper = lower.copy(), upper.copy()
    if knee < 0.0:
        upper[2] = min(upper[2], 0.0)
    else:
        lower[2] = max(lower[2], 0.0)
    q = pin.neutral(model)
    q[iq] = rng.uniform(lower, upper)
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    foot = data.oMf[robot.foot_frame_ids[leg]].translation.copy()
    # The foot with the haa rotation undone: its height below the hip in the leg plane.
    haa = robot.leg_joint_ids[leg][0]
    rotated = data.oMi[haa].rotation.copy()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    unrotated = data.oMi[haa].rotation @ rotated.T @ (foot - geometry.hip)
    length = np.linalg.norm(geometry.r2) + np.linalg.norm(geometry.r3)
    return q[iq], foot, bool(unrotated[2] < -BELOW_HIP_MARGIN * length)


def test_ik_inverts_fk(robot) -> None:
    """IK(FK(q)) = q to 1e-10 over each leg's workspace; FK(IK(p)) = p for every sample."""
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(17)
    for leg, geometry in enumerate(leg_geometries(robot)):
        kept, worst, worst_foot = 0, 0.0, 0.0
        for _ in range(SAMPLES_PER_LEG):
            q_leg, foot, in_workspace = _workspace_sample(robot, geometry, leg, rng)
            solution = solve_leg_ik(geometry, foot)
            q = pin.neutral(model)
            q[robot.leg_q_indices(leg)] = solution
            pin.framesForwardKinematics(model, data, q)
            worst_foot = max(
                worst_foot, np.abs(data.oMf[robot.foot_frame_ids[leg]].translation - foot).max()
            )
            if in_workspace:
                kept += 1
                worst = max(worst, np.abs(solution - q_leg).max())
        name = f"{robot.name} {LEG_NAMES[leg]}"
        assert kept > SAMPLES_PER_LEG // 2, name
        assert worst < 1e-10, f"{name}: IK(FK(q)) off by {worst:.3g} rad"
        assert worst_foot < 1e-10, f"{name}: FK(IK(p)) off by {worst_foot:.3g} m"


def test_ik_standing(robot) -> None:
    q = robot.q_standing.copy()
    q[:7] = pin.neutral(robot.model)[:7]
    feet = _feet(robot, q)
    for leg, geometry in enumerate(leg_geometries(robot)):
        np.testing.assert_allclose(
            solve_leg_ik(geometry, feet[leg]), q[robot.leg_q_indices(leg)], atol=1e-12, rtol=0
        )


def test_casadi_expression_equals_numeric(robot) -> None:
    """The symbolic IK and reach residuals the NLP uses are the numeric ones, leg frame or not."""
    symbol = casadi.SX.sym("p", 3)
    rng = np.random.default_rng(20)
    for leg, geometry in enumerate(leg_geometries(robot)):
        ik = casadi.Function(
            "ik", [symbol], [casadi.vertcat(*leg_ik_expression(geometry, symbol, casadi))]
        )
        reach = casadi.Function(
            "reach", [symbol], [casadi.vertcat(*leg_reach_residuals(geometry, symbol, casadi))]
        )
        for _ in range(10):
            _, target, _ = _workspace_sample(robot, geometry, leg, rng)
            np.testing.assert_allclose(
                np.array(ik(target)).ravel(), solve_leg_ik(geometry, target), atol=1e-12, rtol=0
            )
            np.testing.assert_allclose(
                np.array(reach(target)).ravel(),
                leg_reach_residuals(geometry, target),
                atol=1e-12,
                rtol=0,
            )


def test_leg_frame_only_where_the_urdf_axes_are_off_the_body_axes(robot) -> None:
    """Legs whose axes lie exactly along body x and y keep the plain formulas (frame None);
    ANYmal C's and HyQ's URDF axes are off by about 5e-12 rad (rounded rpy angles)."""
    framed = [geometry.frame is not None for geometry in leg_geometries(robot)]
    assert framed == [robot.name in ("anymal_c", "hyq")] * 4


def test_numeric_ik_agrees_with_closed_form(robot) -> None:
    """The damped-least-squares IK (the fallback for legs without a closed form) finds the same
    angles near the standing pose."""
    q = robot.q_standing.copy()
    q[:7] = pin.neutral(robot.model)[:7]
    feet = _feet(robot, q)
    rng = np.random.default_rng(18)
    for leg, geometry in enumerate(leg_geometries(robot)):
        guess = robot.q_standing[robot.leg_q_indices(leg)]
        for _ in range(3):
            target = feet[leg] + rng.uniform(-0.1, 0.1, 3) * robot.q_standing[2]
            success, q_numeric, reason = solve_leg_ik_numeric(robot, leg, target, guess)
            assert success, reason
            np.testing.assert_allclose(
                q_numeric, solve_leg_ik(geometry, target), atol=1e-9, rtol=0
            )


@pytest.mark.parametrize("name", ["anymal", "anymal_c", "hyq"])
def test_other_leg_order_in_the_urdf(name: str) -> None:
    """The URDF keeps its legs lf, lh, rf, rh in q; the loaded model has them lf, rf, lh, rh and
    is the URDF's model with its joints permuted: the same frames, dynamics and standing pose."""
    import example_robot_data

    robot = _LOADED.get(name) or load_robot(name)
    urdf = example_robot_data.load(name).model
    assert SHIPPED[name][2] == "lf, lh, rf, rh"
    assert [n.lower()[:2] for n in robot.joint_names[::3]] == ["lf", "rf", "lh", "rh"]
    assert [urdf.names[j].lower()[:2] for j in range(2, urdf.njoints, 3)] == [
        "lf",
        "lh",
        "rf",
        "rh",
    ]
    q_of = [urdf.idx_qs[urdf.getJointId(n)] for n in robot.joint_names]
    v_of = [urdf.idx_vs[urdf.getJointId(n)] for n in robot.joint_names]
    reference = np.array(urdf.referenceConfigurations["standing"])
    np.testing.assert_array_equal(robot.q_standing[7:], reference[q_of])
    model, data, urdf_data = robot.model, robot.model.createData(), urdf.createData()
    assert model.nframes == urdf.nframes
    rng = np.random.default_rng(19)
    for _ in range(5):
        q_urdf = pin.randomConfiguration(urdf, -np.full(19, 1.0), np.full(19, 1.0))
        q_urdf[7:] = rng.uniform(-2.0, 2.0, 12)
        v_urdf, a_urdf = rng.normal(size=18), rng.normal(size=18)
        q = np.concatenate([q_urdf[:7], q_urdf[q_of]])
        v = np.concatenate([v_urdf[:6], v_urdf[v_of]])
        a = np.concatenate([a_urdf[:6], a_urdf[v_of]])
        pin.framesForwardKinematics(model, data, q)
        pin.framesForwardKinematics(urdf, urdf_data, q_urdf)
        for frame in range(model.nframes):
            assert model.frames[frame].name == urdf.frames[frame].name
            np.testing.assert_allclose(
                data.oMf[frame].homogeneous, urdf_data.oMf[frame].homogeneous, atol=1e-12
            )
        tau = pin.rnea(model, data, q, v, a)
        tau_urdf = pin.rnea(urdf, urdf_data, q_urdf, v_urdf, a_urdf)
        np.testing.assert_allclose(tau, np.concatenate([tau_urdf[:6], tau_urdf[v_of]]), atol=1e-9)


def test_robot_files_are_urdf_files_but_the_papers() -> None:
    for name in ROBOT_NAMES:
        spec = (_LOADED.get(name) or load_robot(name)).spec
        assert isinstance(spec, UrdfRobotSpec) == (name != "default"), name
        if name != "default":
            assert spec.source.example_robot_data == name
