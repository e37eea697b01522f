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


MAX_LISTED = 40
"""An error message lists at most this many of the URDF's joint or frame names."""


def _listed(names: list[str]) -> str:
    """names joined with commas, the list cut after MAX_LISTED names with how many there are."""
    if len(names) <= MAX_LISTED:
        return ", ".join(names)
    return f"{', '.join(names[:MAX_LISTED])}, ... ({len(names)} in all)"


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
            f"nq {model.nq}, nv {model.nv} (joints: {_listed(list(model.names[1:]))})",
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
        f"leg_prefixes or legs.<leg>.foot (frames: {_listed(_frame_names(model))})",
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
                f"no frame {foot!r} in the URDF (frames: {_listed(_frame_names(model))})",
            )
    else:
        foot = _default_foot(model, prefixes[leg])
        if foot is None:
            raise fail(
                f"leg_prefixes.{leg}",
                f"no frame {prefixes[leg] + '_FOOT'!r} (any case) in the URDF; "
                f"give {where}.foot (frames: {_listed(_frame_names(model))})",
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
                f"no joint {given!r} in the URDF " f"(joints: {_listed(_joint_names(model))})",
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
        for other, other_ids in enumerate(joints):
            if set(ids) & set(other_ids):
                raise fail(
                    f"legs.{leg}.foot",
                    f"frame {model.frames[foot_id].name!r} hangs on the joints of "
                    f"{LEG_NAMES[other]}'s foot {model.frames[feet[other]].name!r} "
                    f"({', '.join(model.names[j] for j in ids)})",
                )
        feet.append(foot_id)
        joints.append(ids)
    return tuple(feet), tuple(joints)


def leg_order_in_q(model: pin.Model, leg_joint_ids: tuple) -> str:
    """The legs in the order the model keeps them in q, e.g. 'lf, lh, rf, rh' (ANYmal)."""
    first_q = [model.idx_qs[ids[0]] for ids in leg_joint_ids]
    return ", ".join(LEG_NAMES[leg] for leg in np.argsort(first_q))


_Q_FIELDS = ("lowerPositionLimit", "upperPositionLimit", "positionLimitMargin")
"""pin.Model's per-q arrays (nq)."""

# effortLimit and velocityLimit are the upper limits under their older names: set last, they
# leave the same values.
_V_FIELDS = (
    "lowerEffortLimit",
    "upperEffortLimit",
    "lowerVelocityLimit",
    "upperVelocityLimit",
    "lowerDryFrictionLimit",
    "upperDryFrictionLimit",
    "friction",
    "damping",
    "armature",
    "rotorInertia",
    "rotorGearRatio",
    "effortLimit",
    "velocityLimit",
)
"""pin.Model's per-v arrays (nv)."""


def _permuted(values: np.ndarray, order: list[int]) -> np.ndarray:
    return np.asarray(values)[order].copy()


def reorder_joints(model: pin.Model, joint_order: list[int]) -> pin.Model:
    """A copy of model with its joints added in joint_order (old joint ids, the root first; every
    joint after its parent), so that their q and v come in that order.

    Names, placements, inertias, frames (same ids), limits, friction, damping, armature, rotor
    data and reference configurations are carried over: only the joint ids and the q / v order
    change.
    """
    new = pin.Model()
    new.name = model.name
    new.gravity = model.gravity
    new_id = {0: 0}
    for old in joint_order:
        new_id[old] = new.addJoint(
            new_id[model.parents[old]],
            model.joints[old],
            model.jointPlacements[old],
            model.names[old],
        )
        new.inertias[new_id[old]] = model.inertias[old]
    for frame in list(model.frames)[1:]:
        new.addFrame(
            pin.Frame(
                frame.name,
                new_id[frame.parentJoint],
                frame.parentFrame,
                frame.placement,
                frame.type,
                frame.inertia,
            ),
            False,
        )
    q_order = [
        i
        for old in joint_order
        for i in range(model.idx_qs[old], model.idx_qs[old] + model.nqs[old])
    ]
    v_order = [
        i
        for old in joint_order
        for i in range(model.idx_vs[old], model.idx_vs[old] + model.nvs[old])
    ]
    for name in _Q_FIELDS:
        setattr(new, name, _permuted(getattr(model, name), q_order))
    for name in _V_FIELDS:
        setattr(new, name, _permuted(getattr(model, name), v_order))
    for entry in model.referenceConfigurations:
        new.referenceConfigurations[entry.key()] = _permuted(entry.data(), q_order)
    return new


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


GROUND_TOLERANCE = 1e-6
"""[m]: in the standing pose every foot frame is within this of z = foot_radius."""


def _check_on_ground(
    model: pin.Model, q: np.ndarray, foot_ids: tuple[int, ...], foot_radius: float, fail: _Fail
) -> None:
    """Refuse a standing pose (put on the ground by its lowest foot) whose other feet do not
    reach the ground, or whose base does not stand above every foot."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    heights = [data.oMf[f].translation[2] - foot_radius for f in foot_ids]
    lifted = [(leg, h) for leg, h in zip(LEG_NAMES, heights) if h > GROUND_TOLERANCE]
    if lifted:
        raise fail(
            "standing",
            "the pose does not reach the ground with every foot: with the lowest foot on it, "
            + ", ".join(f"{leg} is {h:.4g} m above it" for leg, h in lifted),
        )
    if q[2] <= 0.0:
        raise fail(
            "standing",
            f"the pose puts the base {-q[2]:.4g} m below the ground with the feet on it",
        )


def build_urdf_robot(spec: UrdfRobotSpec) -> RobotModel:
    """Load a URDF robot's model, check the robot file against it, and write in its limits."""
    fail = _Fail(spec.file)
    model = _load_model(spec, fail)
    _check_structure(model, fail)
    foot_ids, leg_joint_ids = _legs(spec, model, fail)
    flat_ids = [j for ids in leg_joint_ids for j in ids]
    if [model.idx_qs[j] for j in flat_ids] != list(range(7, 19)):
        # Another leg order in q (ANYmal: lf, lh, rf, rh): the model is rebuilt with its joints
        # in the planner's order, so that q[7:] and v[6:] are lf, rf, lh, rh for every consumer.
        names = [model.names[j] for j in flat_ids]
        model = reorder_joints(model, [1] + flat_ids)
        flat_ids = [model.getJointId(name) for name in names]
        leg_joint_ids = tuple(tuple(flat_ids[3 * leg : 3 * leg + 3]) for leg in range(4))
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
    q_standing = place_on_ground(model, q, foot_ids, spec.foot_radius)
    _check_on_ground(model, q_standing, foot_ids, spec.foot_radius, fail)
    return RobotModel(
        name=spec.name,
        model=model,
        joint_names=tuple(model.names[j] for j in flat_ids),
        foot_frame_ids=foot_ids,
        leg_joint_ids=leg_joint_ids,
        q_standing=q_standing,
        foot_radius=spec.foot_radius,
        spec=spec,
        **limits,
    )
