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
) -> WholeBodyMotion:
    """Joint motion of a level body at base_* (N x 3 [m, m/s, m/s^2]) with feet at foot_*
    (N x 4 x 3).

    Raises UnreachableError naming the leg and the time when a foot is out of reach.
    """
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
