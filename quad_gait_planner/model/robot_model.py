"""The two robots behind one interface: a pinocchio model plus what a gait planner needs of it.

- ``default``: the paper's robot, built in code from its DH file (``config/default_robot.yaml``).
- ``solo12``: Solo-12 from example-robot-data, unchanged but for joint limits
  (``config/solo12.yaml``; the URDF's are placeholders).

Both have a free-flyer root joint (q = [x, y, z, qx, qy, qz, qw, 12 joints], v of size 18)
and the 12 actuated joints in the order lf, rf, lh, rh x haa, hfe, kfe.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import pinocchio as pin

from .dh import dh_transform, mount_transform
from .robot_file import (CONFIG_DIR, JOINT_KINDS, LEG_NAMES, DHRobotSpec, RobotSpecError,
                         load_dh_robot, read_yaml)

ROBOT_NAMES: tuple[str, ...] = ("default", "solo12")


@dataclass(frozen=True)
class RobotModel:
    """A quadruped's pinocchio model and its leg bookkeeping.

    joint_names: the 12 actuated joints, in model order (leg-major, lf rf lh rh).
    foot_frame_ids: pinocchio frame id of each foot, in LEG_NAMES order.
    leg_joint_ids: pinocchio joint ids (haa, hfe, kfe) of each leg.
    q_standing: standing configuration (nq), base on flat ground at z = 0 under the feet.
    lower_limit, upper_limit [rad], effort_limit [N m], velocity_limit [rad/s]: per joint (12).
    dh_spec: the DH description, for robots defined by one (None for URDF robots).
    """

    name: str
    model: pin.Model
    joint_names: tuple[str, ...]
    foot_frame_ids: tuple[int, ...]
    leg_joint_ids: tuple[tuple[int, int, int], ...]
    q_standing: np.ndarray
    lower_limit: np.ndarray
    upper_limit: np.ndarray
    effort_limit: np.ndarray
    velocity_limit: np.ndarray
    dh_spec: Optional[DHRobotSpec] = None

    leg_names: tuple[str, ...] = LEG_NAMES

    @property
    def total_mass(self) -> float:
        """Total mass [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def leg_q_indices(self, leg: int) -> np.ndarray:
        """Indices into q (nq) of a leg's three joints."""
        return np.array([self.model.idx_qs[j] for j in self.leg_joint_ids[leg]])

    def leg_v_indices(self, leg: int) -> np.ndarray:
        """Indices into v (nv) of a leg's three joints."""
        return np.array([self.model.idx_vs[j] for j in self.leg_joint_ids[leg]])

    def joint_q_indices(self) -> np.ndarray:
        """Indices into q of the 12 actuated joints, in joint_names order."""
        return np.concatenate([self.leg_q_indices(leg) for leg in range(len(self.leg_names))])

    def joint_v_indices(self) -> np.ndarray:
        """Indices into v of the 12 actuated joints, in joint_names order."""
        return np.concatenate([self.leg_v_indices(leg) for leg in range(len(self.leg_names))])

    def standing_com_height(self) -> float:
        """Height [m] of the whole-robot COM above the ground in the standing configuration."""
        data = self.model.createData()
        return float(pin.centerOfMass(self.model, data, self.q_standing)[2])


def _se3(transform: np.ndarray) -> pin.SE3:
    return pin.SE3(transform[:3, :3].copy(), transform[:3, 3].copy())


def _place_on_ground(model: pin.Model, q: np.ndarray, foot_frame_ids: tuple[int, ...]) -> np.ndarray:
    """Shift the base height so that the lowest foot touches z = 0."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    lowest = min(data.oMf[f].translation[2] for f in foot_frame_ids)
    placed = q.copy()
    placed[2] -= lowest
    return placed


def build_dh_robot(spec: DHRobotSpec) -> RobotModel:
    """Build the pinocchio model of a DH robot (revolute-z joints at the DH frames i-1)."""
    model = pin.Model()
    model.name = spec.name
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(root, pin.Inertia(spec.body.mass, spec.body.com, spec.body.inertia),
                            pin.SE3.Identity())
    model.addFrame(pin.Frame("base_link", root, pin.SE3.Identity(), pin.FrameType.BODY))
    joint_names, foot_ids, leg_joint_ids = [], [], []
    for leg in spec.legs:
        parent, placement, ids = root, _se3(mount_transform(leg)), []
        for k, (kind, row, link) in enumerate(zip(JOINT_KINDS, leg.dh, leg.links)):
            name = f"{leg.name}_{kind}"
            joint = model.addJoint(
                parent, pin.JointModelRZ(), placement, name,
                np.array([leg.effort_limit[k]]), np.array([leg.velocity_limit[k]]),
                np.array([leg.lower_limit[k]]), np.array([leg.upper_limit[k]]))
            # DH frame i = joint frame * A_i(q=0), i.e. Rz(offset) Tz(d) Tx(a) Rx(alpha); the
            # link's inertia is given in DH frame i, so move it into the joint frame.
            fixed = _se3(dh_transform(row, 0.0))
            model.appendBodyToJoint(joint, fixed.act(pin.Inertia(link.mass, link.com, link.inertia)),
                                    pin.SE3.Identity())
            model.addFrame(pin.Frame(f"{name}_link", joint, fixed, pin.FrameType.BODY))
            joint_names.append(name)
            ids.append(joint)
            parent, placement = joint, fixed
        foot_ids.append(model.addFrame(pin.Frame(f"{leg.name}_foot", parent, placement,
                                                 pin.FrameType.OP_FRAME)))
        leg_joint_ids.append(tuple(ids))
    q = pin.neutral(model)
    q[7:] = np.concatenate([leg.standing for leg in spec.legs])
    return RobotModel(
        name=spec.name, model=model, joint_names=tuple(joint_names),
        foot_frame_ids=tuple(foot_ids), leg_joint_ids=tuple(leg_joint_ids),
        q_standing=_place_on_ground(model, q, tuple(foot_ids)),
        lower_limit=np.concatenate([leg.lower_limit for leg in spec.legs]),
        upper_limit=np.concatenate([leg.upper_limit for leg in spec.legs]),
        effort_limit=np.concatenate([leg.effort_limit for leg in spec.legs]),
        velocity_limit=np.concatenate([leg.velocity_limit for leg in spec.legs]),
        dh_spec=spec)


def _solo_limits(raw: dict, key: str) -> np.ndarray:
    value = raw.get(key)
    if value is None:
        raise RobotSpecError(f"solo12.{key}: missing field")
    if isinstance(value, dict):
        rows = [value.get("front"), value.get("front"), value.get("hind"), value.get("hind")]
    else:
        rows = [value] * 4
    try:
        limits = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise RobotSpecError(f"solo12.{key}: expected 3 numbers (or front/hind triples)") from None
    if limits.shape != (4, 3) or not np.all(np.isfinite(limits)):
        raise RobotSpecError(f"solo12.{key}: expected 3 finite numbers (or front/hind triples)")
    return limits.reshape(12)


def load_solo12(config_path: Path = CONFIG_DIR / "solo12.yaml") -> RobotModel:
    """Solo-12 from example-robot-data, with the joint limits of its config file."""
    raw = read_yaml(config_path)
    if not isinstance(raw, dict):
        raise RobotSpecError(f"{config_path}: expected a mapping")
    limits = {key: _solo_limits(raw, key)
              for key in ("lower_limit", "upper_limit", "effort_limit", "velocity_limit")}
    if np.any(limits["lower_limit"] >= limits["upper_limit"]):
        raise RobotSpecError("solo12.lower_limit: must be below upper_limit")
    prefixes = raw.get("leg_prefixes", {"lf": "FL", "rf": "FR", "lh": "HL", "rh": "HR"})
    import example_robot_data  # imported here: loading it is slow and only Solo-12 needs it

    model = example_robot_data.load("solo12").model
    joint_names = tuple(f"{prefixes[leg]}_{kind.upper()}" for leg in LEG_NAMES for kind in JOINT_KINDS)
    leg_joint_ids = tuple(tuple(model.getJointId(joint_names[3 * leg + k]) for k in range(3))
                          for leg in range(4))
    foot_ids = tuple(model.getFrameId(f"{prefixes[leg]}_FOOT") for leg in LEG_NAMES)
    flat_ids = [j for ids in leg_joint_ids for j in ids]
    for index, joint in enumerate(flat_ids):
        iq, iv = model.idx_qs[joint], model.idx_vs[joint]
        model.lowerPositionLimit[iq] = limits["lower_limit"][index]
        model.upperPositionLimit[iq] = limits["upper_limit"][index]
        model.effortLimit[iv] = limits["effort_limit"][index]
        model.velocityLimit[iv] = limits["velocity_limit"][index]
    q = np.array(model.referenceConfigurations["standing"])
    return RobotModel(
        name="solo12", model=model, joint_names=joint_names, foot_frame_ids=foot_ids,
        leg_joint_ids=leg_joint_ids, q_standing=_place_on_ground(model, q, foot_ids), **limits)


def load_robot(name_or_path: str) -> RobotModel:
    """Load a robot by name ("default", "solo12") or from a DH robot file path."""
    if name_or_path == "default":
        return build_dh_robot(load_dh_robot(CONFIG_DIR / "default_robot.yaml"))
    if name_or_path == "solo12":
        return load_solo12()
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return build_dh_robot(load_dh_robot(path))
    raise RobotSpecError(f"robot: unknown robot name {name_or_path!r}; expected one of "
                         f"{list(ROBOT_NAMES)} or a path to a DH robot .yaml file")
