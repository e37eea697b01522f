"""Symbolic (CasADi) multibody kinematics and ZMP, built from a pinocchio model's own data.

PyPI pinocchio has no CasADi bindings, so this walks the pinocchio model (joint types,
joint placements, body inertias) and writes the first pass of the recursive Newton-Euler
algorithm in CasADi SX: for every joint i with parent p,

    v_i = X_i v_p + S_i q'_i,    a_i = X_i a_p + S_i q''_i + v_i x S_i q'_i

(spatial motion vectors in the joint frame, as pinocchio does).  The link-by-link momentum rates
and the ZMP then follow the paper's eq. 14-19 exactly as ``zmp.link_momentum_rates`` does.  It is
generic over pinocchio's free-flyer and revolute joints, so it serves both robots; the tests
compare it with pinocchio's numeric ZMP to 1e-9 m.

``sample_quantities`` gives one sample's quantities from its key points (the IK joints and their
exact rates, reach residuals, joint placements, the ZMP); ``keypoint_function`` compiles from them
the joint motion and what every constraint family (``constraints``) bounds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import casadi as ca
import numpy as np
import pinocchio as pin

from ..model.kinematics import LegGeometry, leg_ik_expression, leg_reach_residuals
from ..model.robot_model import RobotModel
from .constraints import FAMILIES, ConstraintFamily

_REVOLUTE_AXES = {
    "JointModelRX": (1.0, 0.0, 0.0),
    "JointModelRY": (0.0, 1.0, 0.0),
    "JointModelRZ": (0.0, 0.0, 1.0),
}


def _quaternion_matrix(x, y, z, w) -> ca.SX:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return ca.vertcat(
        ca.horzcat(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        ca.horzcat(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        ca.horzcat(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def _axis_rotation(axis: np.ndarray, angle) -> ca.SX:
    """Rodrigues' rotation about a unit axis by a symbolic angle [rad]."""
    k = ca.DM(pin.skew(axis))
    return ca.DM.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


def _joint_axis(joint: pin.JointModel) -> np.ndarray | None:
    """Unit axis of a revolute joint in its own frame; None for the free flyer."""
    name = joint.shortname()
    if name == "JointModelFreeFlyer":
        return None
    if name in _REVOLUTE_AXES:
        return np.array(_REVOLUTE_AXES[name])
    if name == "JointModelRevoluteUnaligned":
        concrete = joint.extract() if hasattr(joint, "extract") else joint  # a variant's type
        return np.array(concrete.axis)
    raise ValueError(f"joint type {name}: not supported by the symbolic model")


@dataclass(frozen=True)
class SymbolicBody:
    """One body's world-frame kinematics as SX: COM position [m], rotation, angular velocity
    [rad/s] and acceleration [rad/s^2], COM classical acceleration [m/s^2]."""

    position: ca.SX
    rotation: ca.SX
    omega: ca.SX
    alpha: ca.SX
    acceleration: ca.SX


def symbolic_bodies(
    robot: RobotModel, q: ca.SX, v: ca.SX, a: ca.SX
) -> tuple[list, list[SymbolicBody]]:
    """World placements (R, p) of every joint and the kinematics of every body, for SX q, v, a."""
    model = robot.model
    placements: list = [(ca.DM.eye(3), ca.DM.zeros(3))]
    velocities: list = [(ca.DM.zeros(3), ca.DM.zeros(3))]  # (angular, linear), joint frame
    accelerations: list = [(ca.DM.zeros(3), ca.DM.zeros(3))]
    bodies: list[SymbolicBody] = []
    for i in range(1, model.njoints):
        joint = model.joints[i]
        iq, iv = joint.idx_q, joint.idx_v
        fixed = model.jointPlacements[i]
        axis = _joint_axis(joint)
        if axis is None:
            rotation_j = _quaternion_matrix(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6])
            translation_j = q[iq : iq + 3]
            s_lin, s_ang = v[iv : iv + 3], v[iv + 3 : iv + 6]
            ds_lin, ds_ang = a[iv : iv + 3], a[iv + 3 : iv + 6]
        else:
            rotation_j = _axis_rotation(axis, q[iq])
            translation_j = ca.DM.zeros(3)
            s_lin, s_ang = ca.DM.zeros(3), ca.DM(axis) * v[iv]
            ds_lin, ds_ang = ca.DM.zeros(3), ca.DM(axis) * a[iv]
        # parent -> child: fixed placement, then the joint's own motion.
        rotation = ca.DM(fixed.rotation) @ rotation_j
        translation = ca.DM(fixed.translation) + ca.DM(fixed.rotation) @ translation_j
        parent = model.parents[i]
        parent_rotation, parent_position = placements[parent]
        placements.append(
            (parent_rotation @ rotation, parent_position + parent_rotation @ translation)
        )
        w_p, v_p = velocities[parent]
        dw_p, dv_p = accelerations[parent]
        # Motion transform from the parent frame to this joint's frame.
        w_x = rotation.T @ w_p
        v_x = rotation.T @ (v_p + ca.cross(w_p, translation))
        dw_x = rotation.T @ dw_p
        dv_x = rotation.T @ (dv_p + ca.cross(dw_p, translation))
        w_i, v_i = w_x + s_ang, v_x + s_lin
        # a_i = X a_p + S q'' + v_i x (S q') (the free flyer's S is constant in its own frame).
        dw_i = dw_x + ds_ang + ca.cross(w_i, s_ang)
        dv_i = dv_x + ds_lin + ca.cross(w_i, s_lin) + ca.cross(v_i, s_ang)
        velocities.append((w_i, v_i))
        accelerations.append((dw_i, dv_i))
        lever = ca.DM(model.inertias[i].lever)
        point_velocity = v_i + ca.cross(w_i, lever)
        point_acceleration = dv_i + ca.cross(dw_i, lever) + ca.cross(w_i, point_velocity)
        world_rotation, world_position = placements[-1]
        bodies.append(
            SymbolicBody(
                position=world_position + world_rotation @ lever,
                rotation=world_rotation,
                omega=world_rotation @ w_i,
                alpha=world_rotation @ dw_i,
                acceleration=world_rotation @ point_acceleration,
            )
        )
    return placements, bodies


def symbolic_zmp(
    robot: RobotModel, q: ca.SX, v: ca.SX, a: ca.SX, ground_height: float = 0.0
) -> ca.SX:
    """ZMP (x, y) [m] as SX, from the link-by-link momentum rates (paper eq. 14-19)."""
    model = robot.model
    _, bodies = symbolic_bodies(robot, q, v, a)
    mass = robot.total_mass
    gravity = float(-model.gravity.linear[2])
    mass_times_com, linear_rate, angular_rate = ca.DM.zeros(3), ca.DM.zeros(3), ca.DM.zeros(3)
    for i, body in enumerate(bodies, start=1):
        m_i = model.inertias[i].mass
        inertia_world = body.rotation @ ca.DM(model.inertias[i].inertia) @ body.rotation.T
        mass_times_com += m_i * body.position
        linear_rate += m_i * body.acceleration
        angular_rate += (
            ca.cross(body.position, m_i * body.acceleration)
            + inertia_world @ body.alpha
            + ca.cross(body.omega, inertia_world @ body.omega)
        )
    com = mass_times_com / mass
    vertical = mass * gravity + linear_rate[2]
    return ca.vertcat(
        (mass * gravity * com[0] - angular_rate[1] + ground_height * linear_rate[0]) / vertical,
        (mass * gravity * com[1] + angular_rate[0] + ground_height * linear_rate[1]) / vertical,
    )


def zmp_function(robot: RobotModel) -> ca.Function:
    """casadi.Function zmp(q[nq], v[nv], a[nv]) -> (x, y) [m]."""
    q, v, a = (
        ca.SX.sym("q", robot.model.nq),
        ca.SX.sym("v", robot.model.nv),
        ca.SX.sym("a", robot.model.nv),
    )
    return ca.Function("zmp", [q, v, a], [symbolic_zmp(robot, q, v, a)], ["q", "v", "a"], ["zmp"])


def _leg_ik_derivatives(geometry: LegGeometry) -> ca.Function:
    """(p, p', p'') of the foot relative to the body -> the IK angles and their time
    derivatives."""
    p, dp, ddp = ca.SX.sym("p", 3), ca.SX.sym("dp", 3), ca.SX.sym("ddp", 3)
    angles = ca.vertcat(*leg_ik_expression(geometry, p, ca))
    rate = ca.jtimes(angles, p, dp)
    acceleration = ca.jtimes(angles, p, ddp) + ca.jtimes(rate, p, dp)
    return ca.Function("leg_ik", [p, dp, ddp], [angles, rate, acceleration])


MODEL_OUTPUTS = ("joints", "joint_velocities", "joint_accelerations", "reach_residuals")
"""The key-point function's outputs besides one per constraint family: the joint motion a plan
is made of, and the reach residuals, which tell where the closed-form IK holds."""


@dataclass(frozen=True)
class SampleQuantities:
    """One sample's symbolic (SX) quantities, built from its key points: what a constraint
    family's ``quantity`` is made of.

    robot and geometries (the legs'); the key points: body_p, body_v, body_a (3 each) [m, m/s,
    m/s^2], world, level body; body_yaw (3: yaw [rad], its rate [rad/s] and acceleration
    [rad/s^2]; None: the body faces x); feet_p, feet_v, feet_a (12 each, legs in LEG_NAMES
    order, world); feet_relative (12) [m]: every foot relative to the body, in the body frame;
    q (nq), v, a (nv): the whole-body state (a yawed sample's in its heading frame: the base
    over the origin, facing x); joints (12) [rad], the IK angles in joint_names
    order, joint_velocities [rad/s] and joint_accelerations [rad/s^2], their exact time
    derivatives; reach (12): leg_reach_residuals
    of every leg (all >= 0 when reachable); placements: world (R, p) [-, m] of every joint,
    pinocchio's joint order (the universe first); zmp (2) [m].
    """

    robot: RobotModel
    geometries: tuple[LegGeometry, ...]
    body_p: ca.SX
    body_v: ca.SX
    body_a: ca.SX
    feet_p: ca.SX
    feet_v: ca.SX
    feet_a: ca.SX
    body_yaw: ca.SX | None
    feet_relative: ca.SX
    q: ca.SX
    v: ca.SX
    a: ca.SX
    joints: ca.SX
    joint_velocities: ca.SX
    joint_accelerations: ca.SX
    reach: ca.SX
    placements: list
    zmp: ca.SX
    contact_force: ca.SX


def _yawed_base(body_v: ca.SX, body_a: ca.SX, body_yaw: ca.SX):
    """The body frame's rotation (world to body: R^T) and the free flyer's local velocity and
    acceleration (6 each, linear then angular) of a level body turning about z."""
    c, s = ca.cos(body_yaw[0]), ca.sin(body_yaw[0])
    to_body = ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))
    omega = ca.vertcat(0, 0, body_yaw[1])
    linear = to_body @ body_v
    # The free flyer's acceleration is d/dt of its local velocity: R^T p'' - omega x (R^T p').
    return (
        to_body,
        omega,
        ca.vertcat(linear, omega),
        (ca.vertcat(to_body @ body_a - ca.cross(omega, linear), 0, 0, body_yaw[2])),
    )


def sample_quantities(
    robot: RobotModel, geometries: tuple[LegGeometry, ...], yawed: bool = False
) -> SampleQuantities:
    """The symbolic quantities of one sample, on fresh key-point symbols (with ``yawed``, also
    the body's yaw, its rate and acceleration: the steering cycles').

    The joint rates and accelerations are the exact time derivatives of the closed-form IK:
    q' = dIK/dp p' and q'' = dIK/dp p'' + p'^T d2IK/dp2 p', of the feet relative to the body
    in the body frame (r = R^T d, r' = R^T d' - w x r, r'' = R^T d'' - w x R^T d' - a x r -
    w x r' for d the world-frame difference, w and a the yaw rate and acceleration about z).
    """
    model = robot.model
    body_p, body_v, body_a = (ca.SX.sym(n, 3) for n in ("body_p", "body_v", "body_a"))
    feet_p, feet_v, feet_a = (ca.SX.sym(n, 12) for n in ("feet_p", "feet_v", "feet_a"))
    body_yaw = ca.SX.sym("body_yaw", 3) if yawed else None
    q, v, a = ca.SX.zeros(model.nq), ca.SX.zeros(model.nv), ca.SX.zeros(model.nv)
    if yawed:
        # The dynamics in the body's heading frame at this instant (the base over its origin,
        # facing x, turning at the yaw rate): on flat ground the ZMP turns and moves with the
        # frame, and a constant base orientation keeps the model as small as the level one's.
        to_body, omega, base_v, base_a = _yawed_base(body_v, body_a, body_yaw)
        alpha = ca.vertcat(0, 0, body_yaw[2])
        q[2], q[6] = body_p[2], 1.0
        v[:6], a[:6] = base_v, base_a
    else:
        q[:3], q[6] = body_p, 1.0
        v[:3], a[:3] = body_v, body_a
    relatives, joints, rates, accelerations, reach = [], [], [], [], []
    for leg, geometry in enumerate(geometries):
        relative = feet_p[3 * leg : 3 * leg + 3] - body_p
        relative_v = feet_v[3 * leg : 3 * leg + 3] - body_v
        relative_a = feet_a[3 * leg : 3 * leg + 3] - body_a
        if yawed:
            relative = to_body @ relative
            rotated_v = to_body @ relative_v
            relative_v = rotated_v - ca.cross(omega, relative)
            relative_a = (
                to_body @ relative_a
                - ca.cross(omega, rotated_v)
                - ca.cross(alpha, relative)
                - ca.cross(omega, relative_v)
            )
        angles, rate, acceleration = _leg_ik_derivatives(geometry)(
            relative, relative_v, relative_a
        )
        iq, iv = robot.leg_q_indices(leg), robot.leg_v_indices(leg)
        for k in range(3):
            q[int(iq[k])], v[int(iv[k])], a[int(iv[k])] = angles[k], rate[k], acceleration[k]
        relatives.append(relative)
        joints.append(angles)
        rates.append(rate)
        accelerations.append(acceleration)
        reach.append(ca.vertcat(*leg_reach_residuals(geometry, relative, ca)))
    placements, bodies = symbolic_bodies(robot, q, v, a)
    weight = robot.total_mass * float(-model.gravity.linear[2])
    contact_force = sum(
        (model.inertias[i].mass * body.acceleration for i, body in enumerate(bodies, start=1)),
        ca.DM([0.0, 0.0, weight]),
    )
    zmp = symbolic_zmp(robot, q, v, a)
    if yawed:  # from the heading frame back to the world
        to_world, ground = to_body.T, ca.vertcat(body_p[0], body_p[1], 0)
        placements = [(to_world @ r, ground + to_world @ p) for r, p in placements]
        contact_force = to_world @ contact_force
        zmp = body_p[:2] + to_world[:2, :2] @ zmp
    return SampleQuantities(
        robot=robot,
        geometries=tuple(geometries),
        body_p=body_p,
        body_v=body_v,
        body_a=body_a,
        feet_p=feet_p,
        feet_v=feet_v,
        feet_a=feet_a,
        body_yaw=body_yaw,
        feet_relative=ca.vertcat(*relatives),
        q=q,
        v=v,
        a=a,
        joints=ca.vertcat(*joints),
        joint_velocities=ca.vertcat(*rates),
        joint_accelerations=ca.vertcat(*accelerations),
        reach=ca.vertcat(*reach),
        placements=placements,
        zmp=zmp,
        contact_force=contact_force,
    )


def keypoint_function(
    robot: RobotModel,
    geometries: tuple[LegGeometry, ...],
    families: Sequence[ConstraintFamily] = FAMILIES,
    yawed: bool = False,
) -> ca.Function:
    """casadi.Function from key points to what the gait NLP constrains and a plan is made of.

    Inputs: body_p, body_v, body_a (3 each) and feet_p, feet_v, feet_a (12 each), as in
    ``SampleQuantities``, and with ``yawed`` body_yaw (3).  Outputs, by name: MODEL_OUTPUTS
    (joints [rad], joint_velocities [rad/s], joint_accelerations [rad/s^2], 12 each in
    joint_names order; reach_residuals (12)), then one per constraint family, named after it:
    its ``quantity`` (the shipped ones: zmp (2) [m]; joint_limits, the joints; reach, the
    residuals; knee_clearance, the knee heights (4) [m]; swing_clearance, the feet's heights (4)
    [m]).
    """
    names = MODEL_OUTPUTS + tuple(family.name for family in families)
    if len(set(names)) != len(names):
        raise ValueError(f"families: a family's name repeats another output's, in {list(names)}")
    s = sample_quantities(robot, geometries, yawed)
    expressions = [s.joints, s.joint_velocities, s.joint_accelerations, s.reach]
    for family in families:
        quantity = ca.SX(family.quantity(s))
        if quantity.size2() != 1 or quantity.size1() < 1:
            raise ValueError(
                f"families: {family.name!r}: quantity must be a column, got {quantity.shape}"
            )
        expressions.append(ca.densify(quantity))
    # Common subexpressions (the IK's and the bodies' shared terms) computed once: 14 % fewer
    # instructions, ~9 % faster compiled, bit-identical results.
    outputs = ca.cse(expressions)
    inputs = [s.body_p, s.body_v, s.body_a, s.feet_p, s.feet_v, s.feet_a]
    input_names = ["body_p", "body_v", "body_a", "feet_p", "feet_v", "feet_a"]
    if yawed:
        inputs, input_names = inputs + [s.body_yaw], input_names + ["body_yaw"]
    return ca.Function(
        "keypoints_yawed" if yawed else "keypoints", inputs, outputs, input_names, list(names)
    )
