"""Build a DH robot (``kind: dh`` robot file) into a pinocchio model, in code.

Each leg is a chain of revolute-z joints placed at the DH frames i-1 (paper eq. 1-2), the body
is the free-flyer root's inertia, and the foot is an operational frame at the end of the shank.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .dh import dh_transform, mount_transform
from .robot_file import JOINT_KINDS, DHRobotSpec
from .robot_model import RobotModel, place_on_ground


def _se3(transform: np.ndarray) -> pin.SE3:
    return pin.SE3(transform[:3, :3].copy(), transform[:3, 3].copy())


def build_dh_robot(spec: DHRobotSpec) -> RobotModel:
    """Build the pinocchio model of a DH robot (revolute-z joints at the DH frames i-1)."""
    model = pin.Model()
    model.name = spec.name
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(
        root, pin.Inertia(spec.body.mass, spec.body.com, spec.body.inertia), pin.SE3.Identity()
    )
    model.addFrame(pin.Frame("base_link", root, pin.SE3.Identity(), pin.FrameType.BODY))
    joint_names, foot_ids, leg_joint_ids = [], [], []
    for leg in spec.legs:
        parent, placement, ids = root, _se3(mount_transform(leg)), []
        for k, (kind, row, link) in enumerate(zip(JOINT_KINDS, leg.dh, leg.links)):
            name = f"{leg.name}_{kind}"
            joint = model.addJoint(
                parent,
                pin.JointModelRZ(),
                placement,
                name,
                np.array([leg.effort_limit[k]]),
                np.array([leg.velocity_limit[k]]),
                np.array([leg.lower_limit[k]]),
                np.array([leg.upper_limit[k]]),
            )
            # DH frame i = joint frame * A_i(q=0), i.e. Rz(offset) Tz(d) Tx(a) Rx(alpha); the
            # link's inertia is given in DH frame i, so move it into the joint frame.
            fixed = _se3(dh_transform(row, 0.0))
            model.appendBodyToJoint(
                joint,
                fixed.act(pin.Inertia(link.mass, link.com, link.inertia)),
                pin.SE3.Identity(),
            )
            model.addFrame(pin.Frame(f"{name}_link", joint, fixed, pin.FrameType.BODY))
            joint_names.append(name)
            ids.append(joint)
            parent, placement = joint, fixed
        foot_ids.append(
            model.addFrame(
                pin.Frame(f"{leg.name}_foot", parent, placement, pin.FrameType.OP_FRAME)
            )
        )
        leg_joint_ids.append(tuple(ids))
    q = pin.neutral(model)
    q[7:] = np.concatenate([leg.standing for leg in spec.legs])
    return RobotModel(
        name=spec.name,
        model=model,
        joint_names=tuple(joint_names),
        foot_frame_ids=tuple(foot_ids),
        leg_joint_ids=tuple(leg_joint_ids),
        q_standing=place_on_ground(model, q, tuple(foot_ids), spec.foot_radius),
        lower_limit=np.concatenate([leg.lower_limit for leg in spec.legs]),
        upper_limit=np.concatenate([leg.upper_limit for leg in spec.legs]),
        effort_limit=np.concatenate([leg.effort_limit for leg in spec.legs]),
        velocity_limit=np.concatenate([leg.velocity_limit for leg in spec.legs]),
        foot_radius=spec.foot_radius,
        spec=spec,
    )
