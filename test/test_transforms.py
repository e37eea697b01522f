"""ros.transforms: the TF tree of a robot's URDF (/tf_static from the fixed joints, /tf from the
base pose and the moving joints), composed from odom down to every link, is pinocchio's forward
kinematics of the original robot model."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from tf2_msgs.msg import TFMessage

from planning_fixtures import shipped_robot
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot
from quad_gait_planner.model.urdf_export import robot_urdf
from quad_gait_planner.ros.transforms import RobotTransforms

pytestmark = pytest.mark.ros  # messages of the ROS wheels (no rclpy context)

ROBOTS = ROBOT_NAMES
SAMPLES = 50


def placement(transform) -> pin.SE3:
    """The SE3 of a geometry_msgs/Transform."""
    t, r = transform.translation, transform.rotation
    quaternion = pin.Quaternion(r.w, r.x, r.y, r.z)  # pinocchio's constructor takes w first
    return pin.SE3(quaternion.toRotationMatrix(), np.array([t.x, t.y, t.z]))


def tree_of(transforms) -> dict:
    """{child frame: (parent frame, SE3 parent -> child)} of TransformStamped messages; a child
    twice is an error (a TF tree has one parent per frame)."""
    tree = {}
    for transform in transforms:
        assert transform.child_frame_id not in tree, transform.child_frame_id
        tree[transform.child_frame_id] = (
            transform.header.frame_id,
            placement(transform.transform),
        )
    return tree


def world_placement(tree: dict, frame: str, world: str) -> pin.SE3:
    """world -> frame, composed along the tree."""
    composed = pin.SE3.Identity()
    while frame != world:
        parent, step = tree[frame]
        composed, frame = step * composed, parent
    return composed


def random_configuration(robot, rng) -> np.ndarray:
    q = pin.neutral(robot.model)
    q[:3] = rng.uniform(-2.0, 2.0, 3)
    quaternion = rng.normal(size=4)
    q[3:7] = quaternion / np.linalg.norm(quaternion)
    q[robot.joint_q_indices()] = rng.uniform(-np.pi, np.pi, 12)
    return q


def link_frames(robot) -> dict:
    """{URDF link name: pinocchio frame id} for the links the original model has as frames.

    A link is a BODY (or OP_FRAME, SENSOR) frame, never a JOINT or FIXED_JOINT frame of the same
    name: ANYmal C's link LF_HAA is fixed on the base, its joint LF_HAA turns the hip below it."""
    joints = (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT)
    names = {
        frame.name: f for f, frame in enumerate(robot.model.frames) if frame.type not in joints
    }
    links = [link.get("name") for link in ET.fromstring(robot_urdf(robot)).findall("link")]
    return {name: names[name] for name in links if name in names}


@pytest.mark.parametrize("name", ROBOTS)
def test_composed_transforms_are_pinocchio_forward_kinematics(name):
    robot = shipped_robot(name)
    urdf = robot_urdf(robot)
    transforms = RobotTransforms(urdf, robot.joint_names, "odom", "base_link")
    fixed = [j for j in ET.fromstring(urdf).findall("joint") if j.get("type") == "fixed"]
    static = transforms.static_message(Time(sec=3))
    assert len(static.transforms) == len(fixed) and all(
        t.header.stamp == Time(sec=3) for t in static.transforms
    )
    assert {(t.header.frame_id, t.child_frame_id) for t in static.transforms} == {
        (j.find("parent").get("link"), j.find("child").get("link")) for j in fixed
    }
    feet = [robot.model.frames[f].name for f in robot.foot_frame_ids]
    frames = link_frames(robot)
    assert set(feet) <= set(frames) and len(frames) >= 17
    data = robot.model.createData()
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(SAMPLES):
        q = random_configuration(robot, rng)
        message = transforms.transforms(
            12, 345, q[:7].tolist(), q[robot.joint_q_indices()].tolist()
        )
        assert (
            len(message.transforms) == 13 and message.transforms[0].child_frame_id == "base_link"
        )
        assert all(
            (t.header.stamp.sec, t.header.stamp.nanosec) == (12, 345) for t in message.transforms
        )
        assert [t.child_frame_id for t in message.transforms[1:]] != []
        tree = tree_of(list(static.transforms) + list(message.transforms))
        pin.framesForwardKinematics(robot.model, data, q)
        for link, frame in frames.items():
            expected = data.oMf[frame]
            got = world_placement(tree, link, "odom")
            worst = max(worst, float(np.max(np.abs(got.homogeneous - expected.homogeneous))))
    assert worst < 1e-12, worst


@pytest.mark.parametrize("name", ROBOTS)
def test_moving_joints_carry_the_joint_states_names_in_any_order(name):
    robot = shipped_robot(name)
    order = list(reversed(robot.joint_names))
    transforms = RobotTransforms(robot_urdf(robot), order)
    assert sorted(transforms.moving_names) == sorted(robot.joint_names)
    q = random_configuration(robot, np.random.default_rng(1))
    positions = dict(zip(robot.joint_names, q[robot.joint_q_indices()]))
    reversed_message = transforms.transforms(0, 0, q[:7].tolist(), [positions[n] for n in order])
    rotations = [tuple(vars_of(t.transform.rotation)) for t in reversed_message.transforms]
    straight = RobotTransforms(robot_urdf(robot), robot.joint_names)
    message = straight.transforms(0, 0, q[:7].tolist(), q[robot.joint_q_indices()].tolist())
    assert rotations == [tuple(vars_of(t.transform.rotation)) for t in message.transforms]


def vars_of(rotation) -> tuple:
    return (rotation.x, rotation.y, rotation.z, rotation.w)


def test_a_base_frame_other_than_the_root_link_hangs_the_tree_below_it():
    robot = load_robot("default")
    transforms = RobotTransforms(robot_urdf(robot), robot.joint_names, "world", "robot_base")
    static = transforms.static_transforms(Time())
    first = static[0]
    assert (first.header.frame_id, first.child_frame_id) == ("robot_base", "base_link")
    assert placement(first.transform).isIdentity(0)
    message = transforms.transforms(0, 0, [0.0] * 6 + [1.0], [0.0] * 12)
    assert (message.transforms[0].header.frame_id, message.transforms[0].child_frame_id) == (
        "world",
        "robot_base",
    )


def test_a_frame_prefix_names_every_link_frame():
    robot = load_robot("default")
    urdf = robot_urdf(robot)
    plain = RobotTransforms(urdf, robot.joint_names)
    prefixed = RobotTransforms(urdf, robot.joint_names, "r1/odom", "r1/base_link", "r1/")
    static, message = prefixed.static_transforms(Time()), prefixed.transforms(
        0, 0, [0.0] * 6 + [1.0], [0.1] * 12
    )
    frames = [(t.header.frame_id, t.child_frame_id) for t in static + message.transforms]
    assert all(parent.startswith("r1/") and child.startswith("r1/") for parent, child in frames)
    expected = [
        ("r1/" + t.header.frame_id, "r1/" + t.child_frame_id)
        for t in plain.static_transforms(Time())
        + plain.transforms(0, 0, [0.0] * 6 + [1.0], [0.1] * 12).transforms
    ]
    assert frames == expected  # the same tree, renamed (no base_frame -> root link joint)


PRISMATIC_URDF = """<?xml version="1.0"?>
<robot name="slider">
  <link name="base"/>
  <link name="carriage"/>
  <link name="arm"/>
  <link name="tip"/>
  <joint name="slide" type="prismatic">
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/>
    <parent link="base"/><child link="carriage"/>
    <axis xyz="0 2 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="turn" type="continuous">
    <origin xyz="0 0 0.4" rpy="-0.1 0.7 0.2"/>
    <parent link="carriage"/><child link="arm"/>
    <axis xyz="1 1 0"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <origin xyz="0.5 0 0" rpy="0 0 1.0"/>
    <parent link="arm"/><child link="tip"/>
  </joint>
</robot>
"""


def test_prismatic_and_continuous_joints_follow_pinocchio():
    model = pin.buildModelFromXML(PRISMATIC_URDF, pin.JointModelFreeFlyer())
    data = model.createData()
    transforms = RobotTransforms(PRISMATIC_URDF, ["turn", "slide"], "odom", "base")
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = pin.randomConfiguration(
            model, -np.ones(model.nq), np.ones(model.nq)
        )  # continuous joints are (cos, sin) in pinocchio
        q[3:7] /= np.linalg.norm(q[3:7])
        slide = float(rng.uniform(-1.0, 1.0))
        angle = float(rng.uniform(-np.pi, np.pi))
        iq_slide = model.idx_qs[model.getJointId("slide")]
        iq_turn = model.idx_qs[model.getJointId("turn")]
        q[iq_slide] = slide
        q[iq_turn : iq_turn + 2] = np.cos(angle), np.sin(angle)
        pin.framesForwardKinematics(model, data, q)
        message = transforms.transforms(0, 0, q[:7].tolist(), [angle, slide])
        tree = tree_of(list(transforms.static_transforms(Time())) + list(message.transforms))
        got = world_placement(tree, "tip", "odom")
        expected = data.oMf[model.getFrameId("tip")]
        assert np.max(np.abs(got.homogeneous - expected.homogeneous)) < 1e-12


def test_a_urdf_whose_joints_are_not_the_joint_names_is_refused():
    robot = load_robot("default")
    with pytest.raises(ValueError, match="not the URDF's moving joints"):
        RobotTransforms(robot_urdf(robot), list(robot.joint_names)[:-1] + ["elbow"])


@pytest.mark.parametrize("name", ROBOTS)
def test_serialized_is_the_serialized_message(name):
    robot = shipped_robot(name)
    transforms = RobotTransforms(robot_urdf(robot), robot.joint_names, "odom", "base_link")
    rng = np.random.default_rng(11)
    for sec, nanosec in ((0, 0), (1_700_000_000, 999_999_999), (-5, 1)):
        q = random_configuration(robot, rng)
        pose, positions = q[:7].tolist(), q[robot.joint_q_indices()].tolist()
        data = transforms.serialized(sec, nanosec, pose, positions)
        message = transforms.transforms(sec, nanosec, pose, positions)
        # equal messages (CDR padding bytes are not defined: compare the decoded fields)
        assert len(data) == len(serialize_message(message))
        assert deserialize_message(data, TFMessage) == message
        assert message.transforms[0].header.stamp == Time(sec=sec, nanosec=nanosec)


def test_prismatic_serialized_is_the_serialized_message():
    transforms = RobotTransforms(PRISMATIC_URDF, ["turn", "slide"], "odom", "base")
    for angle, slide in ((0.3, -0.7), (-2.0, 0.25)):
        pose = [0.1, 0.2, 0.3, 0.0, 0.0, 0.6, 0.8]
        data = transforms.serialized(4, 5, pose, [angle, slide])
        message = transforms.transforms(4, 5, pose, [angle, slide])
        assert deserialize_message(data, TFMessage) == message


def test_serialized_without_a_template_converts_the_message():
    robot = load_robot("default")
    transforms = RobotTransforms(robot_urdf(robot), robot.joint_names)
    q = random_configuration(robot, np.random.default_rng(2))
    pose, positions = q[:7].tolist(), q[robot.joint_q_indices()].tolist()
    with_template = transforms.serialized(3, 4, pose, positions)
    transforms._template = None  # what a serialization the template cannot follow falls back to
    without = transforms.serialized(3, 4, pose, positions)
    assert deserialize_message(with_template, TFMessage) == deserialize_message(without, TFMessage)
