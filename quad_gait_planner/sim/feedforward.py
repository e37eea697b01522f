"""The inverse-dynamics feed-forward torque: the joint torques that make the robot follow a
target motion with its stance feet on the ground.

Contact-consistent inverse dynamics: tau = RNEA(q, v, a)_joints - J_joints^T f, with ground
forces f that carry the base rows of RNEA (the wrench the ground must supply) through their
centre of pressure (``distribute_wrench``).  Two forms:

- ``motion_feedforward``: along a whole-body motion (a plan's ``motion``, whose base
  acceleration is known), precomputed once and handed to the plant as a trajectory's efforts;
- ``contact_feedforward``: online, from the state and joint accelerations only; the base
  acceleration is the rigid-body motion the stance feet imply (``_rigid_fit``).

Frames and units: q and v in pinocchio's order (free-flyer first: base linear and angular
velocity in the base frame); torques [N m] (12, robot joint order); points [m], forces [N]
and accelerations [m/s^2] in world axes (REP 103, z up).
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel
from .wrench_distribution import LOAD_FLOOR, distribute_wrench

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

_LIFTING_MISFIT = 2.0
"""[m/s^2] A stance foot whose target joint motion accelerates it this much (about 0.2 g)
relative to the rigid-body motion the other stance feet imply is treated by the online
feed-forward as lifting: a consistent plan misfits by far less (tracking error only)."""


def motion_feedforward(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    stance: np.ndarray,
    ground_height: float = 0.0,
    floor: float = LOAD_FLOOR,
) -> np.ndarray:
    """The joint torques of ``motion_contact_wrenches`` (N x 12): a trajectory's ``efforts``."""
    return motion_contact_wrenches(robot, q, v, a, stance, ground_height, floor)[0]


def motion_contact_wrenches(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    stance: np.ndarray,
    ground_height: float = 0.0,
    floor: float = LOAD_FLOOR,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint torques [N m] (N x 12, robot joint order) that realise a whole-body motion (q N x
    nq, v and a N x nv, e.g. a plan's ``motion``) with the ``stance`` feet (N x 4 bool) on the
    ground: tau = RNEA(q, v, a)_joints - J_joints^T f, the ground forces f spread over the
    stance feet by ``distribute_wrench`` at the feet's frames, ``robot.foot_radius`` above the
    ground at ``ground_height`` [m] (``floor``: ``support_weights``').  Returns (the torques, N
    x 12 [N m], the contact forces, N x 4 x 3 [N], world axes, ground on robot, zero for the
    feet not in stance)."""
    model, data = robot.model, robot.model.createData()
    feet = robot.foot_frame_ids
    torques = np.empty((len(q), 12))
    contact_forces = np.zeros((len(q), 4, 3))
    for q_k, v_k, a_k, stance_k, torque, at_k in zip(
        q, v, a, np.asarray(stance, dtype=bool).tolist(), torques, contact_forces
    ):
        tau_full = pin.rnea(model, data, q_k, v_k, a_k)
        torque[:] = tau_full[6:]
        legs = [leg for leg in range(4) if stance_k[leg]]
        if not legs:
            continue
        pin.computeJointJacobians(model, data, q_k)
        placement = data.oMi[1]
        rotation = placement.rotation
        jacobians = [pin.getFrameJacobian(model, data, feet[leg], _LWA)[:3, 6:] for leg in legs]
        # getFrameJacobian has placed the feet's frames: updateFramePlacement reads one cheaply.
        points = [
            pin.updateFramePlacement(model, data, feet[leg]).translation.tolist() for leg in legs
        ]
        forces = distribute_wrench(
            (rotation @ tau_full[:3]).tolist(),
            (rotation @ tau_full[3:6]).tolist(),
            placement.translation.tolist(),
            points,
            ground_height + robot.foot_radius,
            floor,
        )
        for leg, jacobian, force in zip(legs, jacobians, forces):
            torque -= jacobian.T @ np.asarray(force)
            at_k[leg] = force
    return torques, contact_forces


def contact_feedforward(
    model: pin.Model,
    data: pin.Data,
    feet: Sequence[int],
    q: np.ndarray,
    v: np.ndarray,
    joint_acceleration: np.ndarray,
    stance: Sequence[bool],
    ground_height: float = 0.0,
    floor: float = LOAD_FLOOR,
) -> np.ndarray:
    """Joint torques [N m] (12) that produce ``joint_acceleration`` [rad/s^2] (12) at (q, v)
    with the ``stance`` feet (4 bool; ``feet``: their frame ids) fixed on the ground.

    The base acceleration is the one the fixed feet imply: the rigid-body acceleration
    field (A + B x r, world axes) that best fits (least squares) the foot accelerations
    -(J_j a_j + J' v) the joints alone would give (a foot misfitting by more than
    ``_LIFTING_MISFIT``, which the target moves like a swing foot, is left out of the fit
    and of the load); tau_full = RNEA(q, v, a); its base rows are the wrench the ground must
    supply, spread over the stance feet as forces f by ``distribute_wrench`` (with ``floor``,
    at the feet's frames, at height ``ground_height`` [m]: the ground's plus a spherical foot's
    radius); the joint torques are tau_full_joints - J_j^T f.
    With no stance foot the base acceleration is taken as zero (no ground to push on).
    ``data`` (of ``model``) is a work buffer.
    """
    acceleration = np.zeros(model.nv)
    acceleration[6:] = joint_acceleration
    legs = [leg for leg in range(4) if stance[leg]]
    if not legs:
        return pin.rnea(model, data, q, v, acceleration)[6:].copy()
    pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
    pin.computeJointJacobians(model, data)
    placement = data.oMi[1]
    rotation, origin = placement.rotation, placement.translation.tolist()
    blocks, points, targets = [], [], []
    for leg in legs:
        frame = feet[leg]
        block = pin.getFrameJacobian(model, data, frame, _LWA)[:3, 6 + 3 * leg : 9 + 3 * leg]
        drift = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
        blocks.append(block)
        points.append(pin.updateFramePlacement(model, data, frame).translation.tolist())
        targets.append((-(block @ joint_acceleration[3 * leg : 3 * leg + 3] + drift)).tolist())
    levers = [[p[i] - origin[i] for i in range(3)] for p in points]
    linear, angular = _rigid_fit(levers, targets)
    # A stance foot the target moves away from the others has no consistent base motion: drop it.
    while len(legs) >= 3:
        misfit = [
            _norm3(
                [
                    d[i]
                    - linear[i]
                    - (
                        angular[(i + 1) % 3] * r[(i + 2) % 3]
                        - angular[(i + 2) % 3] * r[(i + 1) % 3]
                    )
                    for i in range(3)
                ]
            )
            for r, d in zip(levers, targets)
        ]
        worst = max(range(len(legs)), key=misfit.__getitem__)
        if misfit[worst] <= _LIFTING_MISFIT:
            break
        for items in (legs, blocks, points, targets, levers):
            del items[worst]
        linear, angular = _rigid_fit(levers, targets)
    acceleration[:3] = rotation.T @ np.array(linear)
    acceleration[3:6] = rotation.T @ np.array(angular)
    tau_full = pin.rnea(model, data, q, v, acceleration)
    forces = distribute_wrench(
        (rotation @ tau_full[:3]).tolist(),
        (rotation @ tau_full[3:6]).tolist(),
        origin,
        points,
        ground_height,
        floor,
    )
    torque = tau_full[6:].copy()
    for leg, block, force in zip(legs, blocks, forces):
        torque[3 * leg : 3 * leg + 3] -= block.T @ np.array(force)
    return torque


def _rigid_fit(
    points: Sequence[Sequence[float]], values: Sequence[Sequence[float]]
) -> tuple[list[float], list[float]]:
    """The rigid-body acceleration field A + B x r (A, B: 3-vectors) that best fits (least
    squares) the values d_i (3-vectors) at the points r_i.  One point: B = 0.  Two: B has no
    component along the line through them (the minimum-norm solution)."""
    n = len(points)
    mean_p = [sum(p[i] for p in points) / n for i in range(3)]
    mean_d = [sum(d[i] for d in values) / n for i in range(3)]
    if n == 1:
        return list(values[0]), [0.0, 0.0, 0.0]
    # sum over i of [r]x^T [r]x B = sum r x (d - mean_d), r = p - mean_p:
    # S = sum (|r|^2 I - r r^T), rhs = sum r x d.
    s = [[0.0] * 3 for _ in range(3)]
    rhs = [0.0, 0.0, 0.0]
    for p, d in zip(points, values):
        r = [p[0] - mean_p[0], p[1] - mean_p[1], p[2] - mean_p[2]]
        e = [d[0] - mean_d[0], d[1] - mean_d[1], d[2] - mean_d[2]]
        rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        for a in range(3):
            for b in range(3):
                s[a][b] += (rr if a == b else 0.0) - r[a] * r[b]
        rhs[0] += r[1] * e[2] - r[2] * e[1]
        rhs[1] += r[2] * e[0] - r[0] * e[2]
        rhs[2] += r[0] * e[1] - r[1] * e[0]
    angular = _solve_symmetric3(s, rhs)
    # A = mean_d - B x mean_p
    linear = [
        mean_d[0] - (angular[1] * mean_p[2] - angular[2] * mean_p[1]),
        mean_d[1] - (angular[2] * mean_p[0] - angular[0] * mean_p[2]),
        mean_d[2] - (angular[0] * mean_p[1] - angular[1] * mean_p[0]),
    ]
    return linear, angular


def _norm3(vector: Sequence[float]) -> float:
    """The Euclidean norm of a 3-vector."""
    return math.sqrt(vector[0] * vector[0] + vector[1] * vector[1] + vector[2] * vector[2])


def _solve_symmetric3(s: list[list[float]], rhs: list[float]) -> list[float]:
    """Solve the 3 x 3 symmetric positive semi-definite system s x = rhs (Cramer's rule;
    the minimum-norm least-squares solution when s is singular)."""
    (a, b, c), (_, d, e), (_, _, f) = s
    cof = [
        d * f - e * e,
        c * e - b * f,
        b * e - c * d,
        a * f - c * c,
        b * c - a * e,
        a * d - b * b,
    ]
    det = a * cof[0] + b * cof[1] + c * cof[2]
    scale = max(abs(a), abs(d), abs(f), 1e-300)
    if abs(det) > 1e-9 * scale**3:
        inverse = [[cof[0], cof[1], cof[2]], [cof[1], cof[3], cof[4]], [cof[2], cof[4], cof[5]]]
        return [sum(inverse[i][j] * rhs[j] for j in range(3)) / det for i in range(3)]
    return np.linalg.lstsq(np.array(s), np.array(rhs), rcond=None)[0].tolist()
