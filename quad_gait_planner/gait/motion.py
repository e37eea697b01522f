"""Key points to joint motion: body COM and foot-tip trajectories -> (q, q', q'') over time.

This is step 3 of the paper's trajectory planning (section 3): the key points (the body and the
four foot tips, world frame) are given with their velocities and accelerations, the body keeps
its orientation level (identity quaternion: the paper's body translates only), and each leg's
joint angles follow from the closed-form IK; the joint rates from the leg Jacobian,
q'_leg = J^-1 (p'_foot - p'_body), and the joint accelerations from
q''_leg = J^-1 (p''_foot - p''_body - J' q'_leg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.kinematics import LegGeometry, UnreachableError, solve_leg_ik
from ..model.robot_model import RobotModel


@dataclass(frozen=True)
class WholeBodyMotion:
    """A sampled whole-body motion: time [s] (N), q (N x nq), v and a (N x nv), pinocchio order."""

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray


def whole_body_motion(
    robot: RobotModel,
    geometries: tuple[LegGeometry, ...],
    time: np.ndarray,
    base_position: np.ndarray,
    base_velocity: np.ndarray,
    base_acceleration: np.ndarray,
    foot_position: np.ndarray,
    foot_velocity: np.ndarray,
    foot_acceleration: np.ndarray,
    body_yaw: np.ndarray | None = None,
) -> WholeBodyMotion:
    """Joint motion of a level body at base_* (N x 3 [m, m/s, m/s^2]) with feet at foot_*
    (N x 4 x 3), facing x or, with ``body_yaw`` (N x 3: yaw [rad], its rate and acceleration),
    turned about z.

    Raises UnreachableError naming the leg and the time when a foot is out of reach.
    """
    if body_yaw is not None and np.any(np.asarray(body_yaw) != 0.0):
        return _yawed_motion(
            robot,
            geometries,
            np.asarray(time, dtype=float),
            base_position,
            base_velocity,
            base_acceleration,
            foot_position,
            foot_velocity,
            foot_acceleration,
            np.asarray(body_yaw, dtype=float),
        )
    model, data = robot.model, robot.model.createData()
    count = len(time)
    q = np.tile(pin.neutral(model), (count, 1))
    v = np.zeros((count, model.nv))
    a = np.zeros((count, model.nv))
    q[:, :3] = base_position
    v[:, :3] = base_velocity  # free-flyer velocity is in the base frame: level body -> world
    a[:, :3] = base_acceleration
    leg_q = [robot.leg_q_indices(leg) for leg in range(len(geometries))]
    leg_v = [robot.leg_v_indices(leg) for leg in range(len(geometries))]
    for k in range(count):
        for leg, geometry in enumerate(geometries):
            try:
                q[k, leg_q[leg]] = solve_leg_ik(geometry, foot_position[k, leg] - base_position[k])
            except UnreachableError as error:
                raise UnreachableError(f"t = {time[k]:.3f} s: {error}") from None
        pin.computeJointJacobians(model, data, q[k])
        pin.framesForwardKinematics(model, data, q[k])
        jacobians = [
            pin.getFrameJacobian(
                model, data, robot.foot_frame_ids[leg], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )[:3, leg_v[leg]]
            for leg in range(len(geometries))
        ]
        for leg in range(len(geometries)):
            v[k, leg_v[leg]] = np.linalg.solve(
                jacobians[leg], foot_velocity[k, leg] - base_velocity[k]
            )
        # J' q' of each foot: its classical acceleration when only the joint rates act.
        v_joints = v[k].copy()
        v_joints[:6] = 0.0
        pin.forwardKinematics(model, data, q[k], v_joints, np.zeros(model.nv))
        for leg in range(len(geometries)):
            drift = pin.getFrameClassicalAcceleration(
                model, data, robot.foot_frame_ids[leg], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            ).linear
            a[k, leg_v[leg]] = np.linalg.solve(
                jacobians[leg], foot_acceleration[k, leg] - base_acceleration[k] - drift
            )
    return WholeBodyMotion(time=np.asarray(time, dtype=float), q=q, v=v, a=a)


def quaternion_yaw(x: float, y: float, z: float, w: float) -> float:
    """The heading [rad] of a unit quaternion (x, y, z, w): the yaw of its z-y-x Euler angles,
    in (-pi, pi]."""
    return float(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


def yawed_base(
    position: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray, yaw: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The free flyer's q (N x 7), v and a (N x 6, local frame) of a level body at world
    position, velocity and acceleration (N x 3) with yaw (N x 3: yaw, rate, acceleration)."""
    c, s = np.cos(yaw[:, 0]), np.sin(yaw[:, 0])
    count = len(yaw)
    q = np.zeros((count, 7))
    q[:, :3], q[:, 5], q[:, 6] = position, np.sin(yaw[:, 0] / 2), np.cos(yaw[:, 0] / 2)

    def to_body(vectors):
        return np.column_stack(
            [
                c * vectors[:, 0] + s * vectors[:, 1],
                -s * vectors[:, 0] + c * vectors[:, 1],
                vectors[:, 2],
            ]
        )

    omega = np.zeros((count, 3))
    omega[:, 2] = yaw[:, 1]
    v, a = np.zeros((count, 6)), np.zeros((count, 6))
    v[:, :3], v[:, 5] = to_body(velocity), yaw[:, 1]
    # The free flyer's acceleration is d/dt of its local velocity.
    a[:, :3], a[:, 5] = to_body(acceleration) - np.cross(omega, v[:, :3]), yaw[:, 2]
    return q, v, a


def _yawed_motion(
    robot,
    geometries,
    time,
    base_position,
    base_velocity,
    base_acceleration,
    foot_position,
    foot_velocity,
    foot_acceleration,
    body_yaw,
) -> WholeBodyMotion:
    """``whole_body_motion`` of a turning body: the IK in the body frame, the joint rates and
    accelerations from pinocchio's whole-body foot Jacobians (the base's motion known)."""
    model, data = robot.model, robot.model.createData()
    count = len(time)
    q = np.tile(pin.neutral(model), (count, 1))
    v, a = np.zeros((count, model.nv)), np.zeros((count, model.nv))
    q[:, :7], v[:, :6], a[:, :6] = yawed_base(
        base_position, base_velocity, base_acceleration, body_yaw
    )
    leg_q = [robot.leg_q_indices(leg) for leg in range(len(geometries))]
    leg_v = [robot.leg_v_indices(leg) for leg in range(len(geometries))]
    for k in range(count):
        c, s = np.cos(body_yaw[k, 0]), np.sin(body_yaw[k, 0])
        to_body = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
        for leg, geometry in enumerate(geometries):
            try:
                q[k, leg_q[leg]] = solve_leg_ik(
                    geometry, to_body @ (foot_position[k, leg] - base_position[k])
                )
            except UnreachableError as error:
                raise UnreachableError(f"t = {time[k]:.3f} s: {error}") from None
        pin.computeJointJacobians(model, data, q[k])
        pin.framesForwardKinematics(model, data, q[k])
        world = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        jacobians = [
            pin.getFrameJacobian(model, data, robot.foot_frame_ids[leg], world)[:3]
            for leg in range(len(geometries))
        ]
        for leg in range(len(geometries)):
            base_part = jacobians[leg][:, :6] @ v[k, :6]
            v[k, leg_v[leg]] = np.linalg.solve(
                jacobians[leg][:, leg_v[leg]], foot_velocity[k, leg] - base_part
            )
        # The feet's classical accelerations with the base's acceleration alone: the rest is the
        # legs' joint accelerations.
        base_only = np.zeros(model.nv)
        base_only[:6] = a[k, :6]
        pin.forwardKinematics(model, data, q[k], v[k], base_only)
        for leg in range(len(geometries)):
            known = pin.getFrameClassicalAcceleration(
                model, data, robot.foot_frame_ids[leg], world
            ).linear
            a[k, leg_v[leg]] = np.linalg.solve(
                jacobians[leg][:, leg_v[leg]], foot_acceleration[k, leg] - known
            )
    return WholeBodyMotion(time=time, q=q, v=v, a=a)


def sampled_motion(
    robot: RobotModel, geometries: tuple[LegGeometry, ...], sampled
) -> WholeBodyMotion:
    """``whole_body_motion`` of a ``crawl.SampledCycle``'s key points (its body yaw too)."""
    return whole_body_motion(
        robot, geometries, sampled.time, *sampled.keypoints(), sampled.body_yaw
    )
