"""Write a loaded robot's pinocchio model as a URDF (the ``robot_description`` of RViz and TF).

The URDF is the model below its free-flyer root: the floating base is implicit, so the root
body is the link ``base_link`` and every other pinocchio joint is a URDF joint whose child link
is that joint's body, in the joint's frame, with the joint's placement (origin xyz + rpy), axis
and limits (position from model.lower/upperPositionLimit, effort from model.effortLimit,
velocity from model.velocityLimit) and the body's inertia exactly as pinocchio holds it (mass,
COM and rotational inertia about the COM, in the link frame; for a URDF robot that is each
moving link with the fixed links below it merged in, as pinocchio merges them).  Numbers are
written with repr() precision, so pinocchio reads the same model back to rounding.

Link names: a joint's link takes the name of the BODY frame pinocchio keeps in the joint frame
(the original URDF link name for URDF robots), else ``<joint>_link``, else (a frame already has
that name elsewhere, as the DH robot's ``<joint>_link`` frames in the DH frames i) the first
free one of ``<joint>_body``, ``<joint>_body_1``, ...  Every other BODY, OP_FRAME or SENSOR frame
of the model (the feet, the DH robot's DH frames, Solo-12's fixed foot links) is a massless link
on a fixed joint, named after the frame and placed where pinocchio places it; the fixed joint
takes the name of the FIXED_JOINT frame pinocchio kept in front of it, else ``<frame>_joint``.
Link names are not kept apart from joint names (URDF and TF name links and joints apart): ANYmal
C's link LF_HAA, fixed on the base where the joint LF_HAA turns, keeps that name as in its own
URDF, and pinocchio reads back a BODY frame and a JOINT frame LF_HAA, as in the robot's model.

URDF parsers order a link's child joints by joint name, and pinocchio numbers the joints in
that order; where the model's order differs (the DH robot's legs lf, rf, lh, rh), each child
joint hangs below a massless link ``<parent>_branch_<k>`` on a fixed joint at the identity, so
that the joints come back in the model's order (and q and v with them).

Visual geometry, for RViz only (no collision geometry): the robot's size s is the length of its
longest parent-to-child vector (root to hip, thigh, shank, ...).  The root link draws a box
spanning its child joints in x and y (each side at least s/4) and s/4 high; every other body
draws a cylinder of radius s/20 along each vector from its origin to a child joint or a foot;
each foot draws a sphere of the robot's foot radius (s/15 for point feet, so they show).

Not in the URDF, having no field there: armature (rotor inertia), asymmetric effort and
velocity limits (only the upper ones are written), and frames attached to the universe.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from typing import Iterable, Optional

import numpy as np
import pinocchio as pin

from .robot_model import RobotModel

ROOT_LINK = "base_link"
"""Name of the URDF root link (the body of the free-flyer root joint)."""

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}

_VISUAL_COLOR = "0.6 0.6 0.65 1.0"
_FOOT_COLOR = "0.2 0.2 0.2 1.0"


def _num(value: float) -> str:
    return repr(float(value))


def _nums(values: Iterable[float]) -> str:
    return " ".join(_num(v) for v in values)


def _origin(parent: ET.Element, placement: pin.SE3) -> None:
    ET.SubElement(
        parent,
        "origin",
        xyz=_nums(placement.translation),
        rpy=_nums(pin.rpy.matrixToRpy(placement.rotation)),
    )


def _joint_kind(model: pin.Model, joint: int) -> tuple[str, np.ndarray]:
    """(URDF joint type, axis) of a one-axis pinocchio joint; ValueError for other joints."""
    joint_model = model.joints[joint]
    name = joint_model.shortname()
    for prefix, kind in (
        ("JointModelRevoluteUnboundedUnaligned", "continuous"),
        ("JointModelRevoluteUnaligned", "revolute"),
        ("JointModelPrismaticUnaligned", "prismatic"),
    ):
        if name == prefix:
            return kind, np.array(joint_model.extract().axis, dtype=float)
    for prefix, kind in (("JointModelRUB", "continuous"), ("JointModelR", "revolute")):
        if name[:-1] == prefix and name[-1] in _AXES:
            return kind, np.array(_AXES[name[-1]])
    if name[:-1] == "JointModelP" and name[-1] in _AXES:
        return "prismatic", np.array(_AXES[name[-1]])
    raise ValueError(
        f"joint {model.names[joint]!r} is a {name}; a URDF joint is revolute, continuous "
        "or prismatic about one axis"
    )


def _link_names(model: pin.Model) -> tuple[dict[int, str], set[int]]:
    """({joint id: its link's name}, ids of the frames those names were taken from)."""
    taken = {frame.name for frame in model.frames}
    names, used, consumed = {1: ROOT_LINK}, {ROOT_LINK}, set()
    for f, frame in enumerate(model.frames):
        if frame.name == ROOT_LINK and frame.parentJoint == 1 and frame.placement.isIdentity(0):
            consumed.add(f)
    for joint in range(2, model.njoints):
        own = next(
            (
                f
                for f, frame in enumerate(model.frames)
                if frame.type == pin.FrameType.BODY
                and frame.parentJoint == joint
                and frame.placement.isIdentity(0)
                and frame.name not in used
            ),
            None,
        )
        if own is not None:
            name = model.frames[own].name
            consumed.add(own)
        else:
            base = model.names[joint]
            candidates = [f"{base}_link", f"{base}_body"]
            candidates += (f"{base}_body_{k}" for k in range(1, model.nframes + 2))
            name = next(c for c in candidates if c not in taken and c not in used)
        names[joint] = name
        used.add(name)
    return names, consumed


def _frame_parent(model: pin.Model, frame_id: int, frame_links: dict[int, str]) -> Optional[int]:
    """The nearest exported frame above frame_id on the same joint, else None (the body)."""
    joint = model.frames[frame_id].parentJoint
    f = model.frames[frame_id].parentFrame
    while f != 0 and model.frames[f].parentJoint == joint:
        if f in frame_links:
            return f
        f = model.frames[f].parentFrame
    return None


def _fixed_joint_name(model: pin.Model, frame_id: int, used: set[str]) -> str:
    frame = model.frames[frame_id]
    before = model.frames[frame.parentFrame]
    if (
        frame.parentFrame != 0
        and before.type == pin.FrameType.FIXED_JOINT
        and before.parentJoint == frame.parentJoint
        and np.array_equal(before.placement.homogeneous, frame.placement.homogeneous)
        and before.name not in used
    ):
        return before.name
    name, k = f"{frame.name}_joint", 1
    while name in used:
        name, k = f"{frame.name}_joint_{k}", k + 1
    return name


def _free(name: str, used_links: set[str], used_joints: set[str]) -> str:
    """name, else name_1, name_2, ...: the first one that is a free link name and whose
    ``<name>_joint`` is a free joint name; both are then taken."""
    free, k = name, 1
    while free in used_links or f"{free}_joint" in used_joints:
        free, k = f"{name}_{k}", k + 1
    used_links.add(free)
    used_joints.add(f"{free}_joint")
    return free


def _add_link(robot: ET.Element, name: str, inertia: Optional[pin.Inertia]) -> ET.Element:
    link = ET.SubElement(robot, "link", name=name)
    if inertia is not None:
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz=_nums(inertia.lever), rpy="0.0 0.0 0.0")
        ET.SubElement(inertial, "mass", value=_num(inertia.mass))
        i = inertia.inertia
        ET.SubElement(
            inertial,
            "inertia",
            ixx=_num(i[0, 0]),
            ixy=_num(i[0, 1]),
            ixz=_num(i[0, 2]),
            iyy=_num(i[1, 1]),
            iyz=_num(i[1, 2]),
            izz=_num(i[2, 2]),
        )
    return link


def _add_fixed(robot: ET.Element, name: str, parent: str, child: str, at: pin.SE3) -> None:
    joint = ET.SubElement(robot, "joint", name=name, type="fixed")
    _origin(joint, at)
    ET.SubElement(joint, "parent", link=parent)
    ET.SubElement(joint, "child", link=child)


def _visual(link: ET.Element, placement: pin.SE3, material: str, shape: str, **size) -> None:
    visual = ET.SubElement(link, "visual")
    _origin(visual, placement)
    geometry = ET.SubElement(visual, "geometry")
    ET.SubElement(
        geometry,
        shape,
        **{key: _nums(v) if np.ndim(v) else _num(v) for key, v in size.items()},
    )
    ET.SubElement(visual, "material", name=material)


def _segment(link: ET.Element, vector: np.ndarray, radius: float) -> None:
    """A cylinder from the link origin to vector (URDF cylinders lie along their z axis)."""
    length = float(np.linalg.norm(vector))
    if length <= 0.0:
        return
    rotation = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), vector / length)
    centre = pin.SE3(rotation.toRotationMatrix(), vector / 2.0)
    _visual(link, centre, "qgp_link", "cylinder", radius=radius, length=length)


def _child_order(model: pin.Model) -> dict[int, list[int]]:
    children: dict[int, list[int]] = {j: [] for j in range(1, model.njoints)}
    for joint in range(2, model.njoints):
        children[model.parents[joint]].append(joint)
    return children


def robot_urdf(robot: RobotModel) -> str:
    """The URDF (XML text) of a loaded robot's pinocchio model, below its free-flyer root.

    pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer()) gives back the robot's joints in the
    same order, their placements, axes and position limits, every body's inertia, and every
    foot (and other named) frame at its place.  Raises ValueError for a model whose root is not
    a free-flyer at the identity or that has a joint other than a one-axis revolute or
    prismatic one.
    """
    model = robot.model
    if (
        model.njoints < 2
        or model.joints[1].shortname() != "JointModelFreeFlyer"
        or model.parents[1] != 0
        or not model.jointPlacements[1].isIdentity(0)
        or any(model.parents[j] == 0 for j in range(2, model.njoints))
    ):
        raise ValueError(
            f"robot {robot.name!r}: the URDF export needs a model with one free-flyer root "
            "joint at the identity and every other joint below it"
        )
    kinds = {joint: _joint_kind(model, joint) for joint in range(2, model.njoints)}
    link_of, consumed = _link_names(model)
    used_links = set(link_of.values())
    frame_links: dict[int, str] = {}
    for f, frame in enumerate(model.frames):
        if (
            f in consumed
            or frame.parentJoint < 1
            or frame.type in (pin.FrameType.JOINT, pin.FrameType.FIXED_JOINT)
            or frame.name in used_links
        ):
            continue
        frame_links[f] = frame.name
        used_links.add(frame.name)

    children = _child_order(model)
    feet = set(robot.foot_frame_ids)
    vectors = {j: [model.jointPlacements[c].translation for c in children[j]] for j in children}
    for f in feet:
        vectors[model.frames[f].parentJoint].append(model.frames[f].placement.translation)
    size = max((float(np.linalg.norm(v)) for vs in vectors.values() for v in vs), default=0.0)

    root = ET.Element("robot", name=robot.name)
    root.append(
        ET.Comment(
            f" {robot.name}: written by quad_gait_planner.model.urdf_export from its pinocchio "
            "model; the floating base (free-flyer) is implicit "
        )
    )
    for material, color in (("qgp_link", _VISUAL_COLOR), ("qgp_foot", _FOOT_COLOR)):
        ET.SubElement(ET.SubElement(root, "material", name=material), "color", rgba=color)

    links = {j: _add_link(root, link_of[j], model.inertias[j]) for j in range(1, model.njoints)}
    hips = np.array(vectors[1]).reshape(-1, 3)
    if size > 0.0 and len(hips):
        low, high = hips.min(axis=0), hips.max(axis=0)
        sides = [max(float(high[k] - low[k]), size / 4.0) for k in (0, 1)] + [size / 4.0]
        centre = (low + high) / 2.0
        centre[2] = 0.0
        _visual(links[1], pin.SE3(np.eye(3), centre), "qgp_link", "box", size=sides)
    for joint in range(2, model.njoints):
        for vector in vectors[joint]:
            _segment(links[joint], np.asarray(vector, dtype=float), size / 20.0)

    used_joints = {model.names[j] for j in range(model.njoints)}
    above = {}
    for joint in range(1, model.njoints):
        kids = children[joint]
        keys = [model.names[c].encode("utf-8") for c in kids]
        branch = len(kids) > 1 and keys != sorted(keys)
        width = len(str(len(kids) - 1))
        for k, child in enumerate(kids):
            above[child] = link_of[joint]
            if branch:
                name = _free(f"{link_of[joint]}_branch_{k:0{width}d}", used_links, used_joints)
                _add_link(root, name, None)
                _add_fixed(root, f"{name}_joint", link_of[joint], name, pin.SE3.Identity())
                above[child] = name
    for child in range(2, model.njoints):
        kind, axis = kinds[child]
        element = ET.SubElement(root, "joint", name=model.names[child], type=kind)
        _origin(element, model.jointPlacements[child])
        ET.SubElement(element, "parent", link=above[child])
        ET.SubElement(element, "child", link=link_of[child])
        ET.SubElement(element, "axis", xyz=_nums(axis))
        iq, iv = model.idx_qs[child], model.idx_vs[child]
        limits = {"effort": model.effortLimit[iv], "velocity": model.velocityLimit[iv]}
        if kind != "continuous":
            limits = {
                "lower": model.lowerPositionLimit[iq],
                "upper": model.upperPositionLimit[iq],
                **limits,
            }
        ET.SubElement(element, "limit", **{key: _num(v) for key, v in limits.items()})
        if model.damping[iv] != 0.0 or model.friction[iv] != 0.0:
            ET.SubElement(
                element,
                "dynamics",
                damping=_num(model.damping[iv]),
                friction=_num(model.friction[iv]),
            )

    for f, name in frame_links.items():
        frame = model.frames[f]
        above = _frame_parent(model, f, frame_links)
        if above is None:
            parent_link, at = link_of[frame.parentJoint], frame.placement
        else:
            parent_link = frame_links[above]
            at = model.frames[above].placement.actInv(frame.placement)
        link = _add_link(root, name, None)
        if f in feet:
            radius = robot.foot_radius if robot.foot_radius > 0.0 else size / 15.0
            if radius > 0.0:
                _visual(link, pin.SE3.Identity(), "qgp_foot", "sphere", radius=radius)
        joint_name = _fixed_joint_name(model, f, used_joints)
        used_joints.add(joint_name)
        _add_fixed(root, joint_name, parent_link, name, at)

    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
