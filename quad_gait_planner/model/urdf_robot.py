"""Build a URDF robot (``kind: urdf`` robot file): load its model, find its legs, set its limits.

The model is loaded as it is (from example-robot-data, or from a URDF file under a free-flyer
root, with the SRDF's reference configurations); the robot file only names the legs, picks the
standing pose and gives the limits the URDF lacks or gets wrong, which are written into the
model.  Every mismatch between the robot file and the URDF is a one-line RobotSpecError naming
the robot file, the field and the names the URDF does have.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin

from .robot_file import (
    JOINT_KINDS,
    LEG_NAMES,
    LIMIT_FIELDS,
    URDF_JOINT_FIELDS,
    RobotSpecError,
    UrdfRobotSpec,
    check_limits,
)
from .robot_model import RobotModel, place_on_ground

PREFIX_CONVENTIONS: tuple[dict[str, str], ...] = (
    {"lf": "LF", "rf": "RF", "lh": "LH", "rh": "RH"},  # ANYmal, HyQ
    {"lf": "FL", "rf": "FR", "lh": "HL", "rh": "HR"},  # Solo
    {"lf": "FL", "rf": "FR", "lh": "RL", "rh": "RR"},  # Unitree
)
"""Leg name prefixes tried, in turn, when a robot file gives no leg_prefixes."""


class _Fail:
    """Raises RobotSpecError("<robot file>: <field>: <message>")."""

    def __init__(self, file: str):
        self.file = file

    def __call__(self, field: str, message: str) -> RobotSpecError:
        return RobotSpecError(
            f"{self.file}: {field}: {message}" if self.file else f"{field}: {message}"
        )


def _joint_names(model: pin.Model) -> list[str]:
    return [model.names[j] for j in range(2, model.njoints)]


def _frame_names(model: pin.Model) -> list[str]:
    return list(dict.fromkeys(frame.name for frame in model.frames[1:]))


def _load_model(spec: UrdfRobotSpec, fail: _Fail) -> pin.Model:
    source = spec.source
    if source.example_robot_data is not None:
        try:
            # Imported here: it is slow to import, and only example-robot-data robots need it.
            import example_robot_data
            from example_robot_data.robots_loader import ROBOTS
        except ImportError as exc:
            raise fail(
                "model.example_robot_data", f"cannot import example_robot_data ({exc})"
            ) from None
        if source.example_robot_data not in ROBOTS:
            raise fail(
                "model.example_robot_data",
                f"no robot {source.example_robot_data!r} in "
                f"example-robot-data (robots: {', '.join(sorted(ROBOTS))})",
            )
        return example_robot_data.load(source.example_robot_data).model
    try:
        model = pin.buildModelFromUrdf(str(source.urdf), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise fail(
            "model.urdf",
            f"pinocchio cannot read {str(source.urdf)!r}: " f"{' '.join(str(exc).split())}",
        ) from None
    if source.srdf is not None:
        try:
            pin.loadReferenceConfigurations(model, str(source.srdf), False)
        except (RuntimeError, ValueError) as exc:
            raise fail(
                "model.srdf",
                f"pinocchio cannot read {str(source.srdf)!r}: " f"{' '.join(str(exc).split())}",
            ) from None
    return model


def _check_structure(model: pin.Model, fail: _Fail) -> None:
    free = model.njoints > 1 and model.joints[1].shortname() == "JointModelFreeFlyer"
    if not free or model.nq != 19 or model.nv != 18:
        raise fail(
            "model",
            f"expected a free-flyer root and 12 one-DOF joints (nq 19, nv 18), got "
            f"nq {model.nq}, nv {model.nv} (joints: {', '.join(model.names[1:])})",
        )


def _find_frame(model: pin.Model, name: str) -> Optional[int]:
    """Id of the frame called name (pinocchio's choice among same-named frames), else None."""
    return model.getFrameId(name) if model.existFrame(name) else None


def _default_foot(model: pin.Model, prefix: str) -> Optional[str]:
    """The frame named <prefix>_FOOT, else the first one named so in another case."""
    wanted = f"{prefix}_FOOT"
    if model.existFrame(wanted):
        return wanted
    return next(
        (frame.name for frame in model.frames if frame.name.lower() == wanted.lower()), None
    )


def _prefixes(spec: UrdfRobotSpec, model: pin.Model, fail: _Fail) -> dict[str, str]:
    if spec.leg_prefixes is not None:
        return dict(spec.leg_prefixes)
    for convention in PREFIX_CONVENTIONS:
        if all(_default_foot(model, prefix) is not None for prefix in convention.values()):
            return dict(convention)
    tried = ", ".join("/".join(c.values()) for c in PREFIX_CONVENTIONS)
    raise fail(
        "leg_prefixes",
        f"no foot frames '<prefix>_foot' for the prefixes {tried}; give "
        f"leg_prefixes or legs.<leg>.foot (frames: {', '.join(_frame_names(model))})",
    )


def _chain(model: pin.Model, joint: int) -> list[int]:
    """Joint ids from the root's first child down to joint (the root joint left out)."""
    ids = []
    while joint > 1:
        ids.append(joint)
        joint = model.parents[joint]
    return ids[::-1]


def _leg(
    spec: UrdfRobotSpec,
    model: pin.Model,
    index: int,
    prefixes: Optional[dict[str, str]],
    fail: _Fail,
) -> tuple[int, tuple[int, int, int]]:
    """(foot frame id, (haa, hfe, kfe) joint ids) of leg index, checked against the URDF."""
    leg, names = LEG_NAMES[index], spec.legs[index]
    where = f"legs.{leg}"
    if names.foot is not None:
        foot = names.foot
        if _find_frame(model, foot) is None:
            raise fail(
                f"{where}.foot",
                f"no frame {foot!r} in the URDF (frames: {', '.join(_frame_names(model))})",
            )
    else:
        foot = _default_foot(model, prefixes[leg])
        if foot is None:
            raise fail(
                f"leg_prefixes.{leg}",
                f"no frame {prefixes[leg] + '_FOOT'!r} (any case) in the URDF; "
                f"give {where}.foot (frames: {', '.join(_frame_names(model))})",
            )
    foot_id = _find_frame(model, foot)
    chain = _chain(model, model.frames[foot_id].parentJoint)
    chain_names = ", ".join(model.names[j] for j in chain) or "none"
    if len(chain) != len(JOINT_KINDS):
        raise fail(
            f"{where}.foot",
            f"frame {foot!r} hangs on {len(chain)} joints below the base "
            f"({chain_names}); a leg has {len(JOINT_KINDS)}",
        )
    for field, joint in zip(URDF_JOINT_FIELDS, chain):
        given = getattr(names, field)
        if given is None:
            continue
        if not model.existJointName(given) or model.getJointId(given) < 2:
            raise fail(
                f"{where}.{field}",
                f"no joint {given!r} in the URDF " f"(joints: {', '.join(_joint_names(model))})",
            )
        if model.getJointId(given) != joint:
            raise fail(
                f"{where}.{field}",
                f"joint {given!r} is not the {field} joint of the foot "
                f"{foot!r} (its joints from the base: {chain_names})",
            )
    for joint in chain:
        if model.joints[joint].nq != 1 or model.joints[joint].nv != 1:
            raise fail(
                where,
                f"joint {model.names[joint]!r} is a {model.joints[joint].shortname()}, "
                "not a one-DOF joint",
            )
    return foot_id, (chain[0], chain[1], chain[2])


def _legs(spec: UrdfRobotSpec, model: pin.Model, fail: _Fail) -> tuple[tuple[int, ...], tuple]:
    unnamed_feet = any(names.foot is None for names in spec.legs)
    prefixes = _prefixes(spec, model, fail) if unnamed_feet else None
    feet, joints = [], []
    for index, leg in enumerate(LEG_NAMES):
        foot_id, ids = _leg(spec, model, index, prefixes, fail)
        if foot_id in feet:
            raise fail(
                f"legs.{leg}.foot",
                f"frame {model.frames[foot_id].name!r} is already "
                f"{LEG_NAMES[feet.index(foot_id)]}'s foot",
            )
        feet.append(foot_id)
        joints.append(ids)
    order = [model.idx_qs[j] for ids in joints for j in ids]
    if order != list(range(7, 19)):
        in_q = ", ".join(
            name
            for _, name in sorted((model.idx_qs[j], model.names[j]) for ids in joints for j in ids)
        )
        raise fail(
            "legs",
            f"the URDF orders the joints {in_q} in q; the planner and the plant need "
            "them in the order lf, rf, lh, rh x hip_abduction, hip_flexion, knee",
        )
    return tuple(feet), tuple(joints)


def _limits(spec: UrdfRobotSpec, model: pin.Model, joint_ids: list[int]) -> dict[str, np.ndarray]:
    """The 12 joints' limits: the robot file's where given, else the URDF's."""
    iq = [model.idx_qs[j] for j in joint_ids]
    iv = [model.idx_vs[j] for j in joint_ids]
    from_urdf = {
        "lower_limit": model.lowerPositionLimit[iq],
        "upper_limit": model.upperPositionLimit[iq],
        "effort_limit": model.effortLimit[iv],
        "velocity_limit": model.velocityLimit[iv],
    }
    return {
        key: np.array(
            getattr(spec, key) if getattr(spec, key) is not None else from_urdf[key], dtype=float
        )
        for key in LIMIT_FIELDS
    }


def _standing(
    spec: UrdfRobotSpec, model: pin.Model, joint_q: np.ndarray, fail: _Fail
) -> np.ndarray:
    if spec.standing_joints is not None:
        q = pin.neutral(model)
        q[joint_q] = spec.standing_joints
        return q
    names = [entry.key() for entry in model.referenceConfigurations]
    if spec.standing_reference not in names:
        known = (
            f"has: {', '.join(names)}"
            if names
            else "it has none; give model.srdf or standing.joints"
        )
        raise fail(
            "standing.reference",
            f"no reference configuration {spec.standing_reference!r} " f"in the SRDF ({known})",
        )
    return np.array(model.referenceConfigurations[spec.standing_reference])


def build_urdf_robot(spec: UrdfRobotSpec) -> RobotModel:
    """Load a URDF robot's model, check the robot file against it, and write in its limits."""
    fail = _Fail(spec.file)
    model = _load_model(spec, fail)
    _check_structure(model, fail)
    foot_ids, leg_joint_ids = _legs(spec, model, fail)
    flat_ids = [j for ids in leg_joint_ids for j in ids]
    limits = _limits(spec, model, flat_ids)
    joint_q = np.array([model.idx_qs[j] for j in flat_ids])
    q = _standing(spec, model, joint_q, fail)
    try:
        check_limits(
            limits["lower_limit"],
            limits["upper_limit"],
            limits["effort_limit"],
            limits["velocity_limit"],
            q[joint_q],
        )
    except RobotSpecError as exc:
        raise RobotSpecError(f"{spec.file}: {exc}" if spec.file else str(exc)) from None
    for index, joint in enumerate(flat_ids):
        iq, iv = model.idx_qs[joint], model.idx_vs[joint]
        model.lowerPositionLimit[iq] = limits["lower_limit"][index]
        model.upperPositionLimit[iq] = limits["upper_limit"][index]
        model.effortLimit[iv] = limits["effort_limit"][index]
        model.velocityLimit[iv] = limits["velocity_limit"][index]
    return RobotModel(
        name=spec.name,
        model=model,
        joint_names=tuple(model.names[j] for j in flat_ids),
        foot_frame_ids=foot_ids,
        leg_joint_ids=leg_joint_ids,
        q_standing=place_on_ground(model, q, foot_ids, spec.foot_radius),
        foot_radius=spec.foot_radius,
        spec=spec,
        **limits,
    )
