"""The URDF export: pinocchio reads every shipped robot's URDF back into the same model."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from planning_fixtures import shipped_robot
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot
from quad_gait_planner.model.urdf_export import ROOT_LINK, robot_urdf

TOL = 1e-12
N_CONFIGURATIONS = 20
LINK = pin.FrameType(
    int(pin.FrameType.BODY) | int(pin.FrameType.OP_FRAME) | int(pin.FrameType.SENSOR)
)
"""The frame types a URDF link can be (an OP_FRAME foot comes back a BODY): getFrameId(name,
LINK) tells a link from a joint of the same name, as URDF allows (ANYmal C's link LF_HAA, fixed
on the base, and the joint LF_HAA below it)."""


@pytest.fixture(scope="module", params=ROBOT_NAMES)
def exported(request):
    """(robot, its URDF, the model pinocchio builds from that URDF)."""
    robot = shipped_robot(request.param)
    urdf = robot_urdf(robot)
    return robot, urdf, pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())


def _configurations(robot, count: int, seed: int = 7) -> list[np.ndarray]:
    """Random q: base anywhere within 1 m, any orientation, joints within their limits."""
    rng = np.random.default_rng(seed)
    model = robot.model
    configurations = []
    for _ in range(count):
        q = pin.neutral(model)
        q[:3] = rng.uniform(-1.0, 1.0, 3)
        quaternion = rng.normal(size=4)
        q[3:7] = quaternion / np.linalg.norm(quaternion)
        q[7:] = rng.uniform(model.lowerPositionLimit[7:], model.upperPositionLimit[7:])
        configurations.append(q)
    return configurations


def _named_frames(model: pin.Model) -> list[str]:
    """Names of the model's frames a URDF keeps as links (bodies, feet, other op frames)."""
    return [
        frame.name
        for frame in model.frames
        if frame.parentJoint >= 1
        and frame.type not in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT)
    ]


def _placement_error(original: pin.Model, rebuilt: pin.Model, q: np.ndarray, frames) -> float:
    """Largest |difference| of the world placements of every joint and of the named frames."""
    data, data_back = original.createData(), rebuilt.createData()
    pin.framesForwardKinematics(original, data, q)
    pin.framesForwardKinematics(rebuilt, data_back, q)
    errors = [
        np.abs(data.oMi[j].homogeneous - data_back.oMi[j].homogeneous).max()
        for j in range(1, original.njoints)
    ]
    errors += [
        np.abs(
            data.oMf[original.getFrameId(name, LINK)].homogeneous
            - data_back.oMf[rebuilt.getFrameId(name, LINK)].homogeneous
        ).max()
        for name in frames
    ]
    return float(max(errors))


def _inertia_error(original: pin.Model, rebuilt: pin.Model) -> float:
    """Largest |difference| of mass, lever and rotational inertia over the joints' bodies."""
    errors = []
    for a, b in zip(original.inertias, rebuilt.inertias):
        errors.append(abs(a.mass - b.mass))
        errors.append(np.abs(a.lever - b.lever).max())
        errors.append(np.abs(a.inertia - b.inertia).max())
    return float(max(errors))


def _mass_matrix(model: pin.Model, q: np.ndarray) -> np.ndarray:
    matrix = pin.crba(model, model.createData(), q)
    return np.triu(matrix) + np.triu(matrix, 1).T


def test_every_shipped_robot_is_covered():
    assert {"default", "solo12", "go2", "anymal", "hyq"} <= set(ROBOT_NAMES)


def test_xml_parses_and_every_joint_names_existing_links(exported):
    robot, urdf, _ = exported
    root = ET.fromstring(urdf)
    assert root.tag == "robot" and root.get("name") == robot.name
    links = [link.get("name") for link in root.findall("link")]
    assert len(links) == len(set(links))
    joints = root.findall("joint")
    assert len({joint.get("name") for joint in joints}) == len(joints)
    children = []
    for joint in joints:
        parent, child = joint.find("parent").get("link"), joint.find("child").get("link")
        assert parent in links and child in links, joint.get("name")
        children.append(child)
    assert len(children) == len(set(children))
    assert [link for link in links if link not in children] == [ROOT_LINK]
    moving = [joint.get("name") for joint in joints if joint.get("type") != "fixed"]
    assert moving == list(robot.model.names[2:])
    for joint in joints:
        if joint.get("type") == "revolute":
            limit = joint.find("limit")
            assert {"lower", "upper", "effort", "velocity"} <= set(limit.attrib)


def test_same_joints_in_the_same_order(exported):
    robot, _, rebuilt = exported
    original = robot.model
    assert list(rebuilt.names) == list(original.names)
    assert (rebuilt.nq, rebuilt.nv, rebuilt.njoints) == (
        original.nq,
        original.nv,
        original.njoints,
    )
    assert [j.shortname() for j in rebuilt.joints] == [j.shortname() for j in original.joints]
    assert list(rebuilt.parents) == list(original.parents)
    for name in robot.joint_names:
        assert rebuilt.getJointId(name) == original.getJointId(name)


def test_joint_and_foot_placements_match_at_random_configurations(exported):
    robot, _, rebuilt = exported
    original = robot.model
    feet = [original.frames[f].name for f in robot.foot_frame_ids]
    for name in feet:
        assert rebuilt.existFrame(name, LINK)
        assert rebuilt.frames[rebuilt.getFrameId(name, LINK)].parentJoint == (
            original.frames[original.getFrameId(name, LINK)].parentJoint
        )
    frames = list(dict.fromkeys(feet + _named_frames(original)))
    for q in _configurations(robot, N_CONFIGURATIONS):
        assert _placement_error(original, rebuilt, q, frames) < TOL
    assert _placement_error(original, rebuilt, robot.q_standing, frames) < TOL


def test_joint_placements_are_exact_in_the_parent_joint_frame(exported):
    robot, _, rebuilt = exported
    for j in range(1, robot.model.njoints):
        difference = (
            robot.model.jointPlacements[j].homogeneous - rebuilt.jointPlacements[j].homogeneous
        )
        assert np.abs(difference).max() < TOL, robot.model.names[j]


def test_every_body_inertia_matches(exported):
    robot, _, rebuilt = exported
    assert _inertia_error(robot.model, rebuilt) < TOL
    total = sum(inertia.mass for inertia in rebuilt.inertias)
    assert abs(total - robot.total_mass) < TOL
    q = robot.q_standing
    com = pin.centerOfMass(robot.model, robot.model.createData(), q)
    com_back = pin.centerOfMass(rebuilt, rebuilt.createData(), q)
    assert np.abs(com - com_back).max() < TOL


def test_limits_match(exported):
    robot, _, rebuilt = exported
    original = robot.model
    np.testing.assert_array_equal(rebuilt.lowerPositionLimit[7:], original.lowerPositionLimit[7:])
    np.testing.assert_array_equal(rebuilt.upperPositionLimit[7:], original.upperPositionLimit[7:])
    np.testing.assert_array_equal(rebuilt.effortLimit[6:], original.effortLimit[6:])
    np.testing.assert_array_equal(rebuilt.velocityLimit[6:], original.velocityLimit[6:])
    idx = robot.joint_q_indices()
    np.testing.assert_array_equal(rebuilt.lowerPositionLimit[idx], robot.lower_limit)
    np.testing.assert_array_equal(rebuilt.upperPositionLimit[idx], robot.upper_limit)


def test_mass_matrices_match(exported):
    robot, _, rebuilt = exported
    (q,) = _configurations(robot, 1, seed=11)
    difference = _mass_matrix(robot.model, q) - _mass_matrix(rebuilt, q)
    assert np.abs(difference).max() < TOL
    assert np.abs(_mass_matrix(robot.model, q)).max() > 1.0


def test_visual_geometry_reads_back(exported):
    robot, urdf, rebuilt = exported
    visuals = pin.buildGeomFromUrdfString(rebuilt, urdf, pin.GeometryType.VISUAL)
    names = {rebuilt.frames[g.parentFrame].name for g in visuals.geometryObjects}
    assert ROOT_LINK in names
    assert {robot.model.frames[f].name for f in robot.foot_frame_ids} <= names
    root = ET.fromstring(urdf)
    for link in root.findall("link"):
        if link.find("visual") is not None:
            assert link.find("visual/material").get("name") in {
                m.get("name") for m in root.findall("material")
            }


def test_a_changed_model_is_told_apart(exported):
    robot, _, _ = exported
    model = pin.Model(robot.model)
    model.inertias[3] = pin.Inertia(
        model.inertias[3].mass * (1.0 + 1e-9), model.inertias[3].lever, model.inertias[3].inertia
    )
    placement = model.jointPlacements[4].copy()
    placement.translation = placement.translation + np.array([0.0, 0.0, 1e-9])
    model.jointPlacements[4] = placement
    changed = pin.buildModelFromXML(
        robot_urdf(dataclasses.replace(robot, model=model)), pin.JointModelFreeFlyer()
    )
    (q,) = _configurations(robot, 1)
    assert _inertia_error(robot.model, changed) > 1e-10
    assert _placement_error(robot.model, changed, q, []) > 1e-10
    assert _inertia_error(model, changed) < TOL
    assert _placement_error(model, changed, q, []) < TOL


def test_damping_and_friction_are_written():
    robot = load_robot("default")
    model = pin.Model(robot.model)
    model.damping[7] = 0.5
    model.friction[9] = 0.25
    rebuilt = pin.buildModelFromXML(
        robot_urdf(dataclasses.replace(robot, model=model)), pin.JointModelFreeFlyer()
    )
    np.testing.assert_array_equal(rebuilt.damping, model.damping)
    np.testing.assert_array_equal(rebuilt.friction, model.friction)


def test_a_model_without_a_free_flyer_root_is_refused():
    robot = load_robot("default")
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge")
    with pytest.raises(ValueError, match="free-flyer"):
        robot_urdf(dataclasses.replace(robot, model=model))
