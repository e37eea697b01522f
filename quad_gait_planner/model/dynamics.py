"""The robot's equation of motion D(q) q'' + C(q, q') q' + g(q) = tau (paper eq. 5-9), from
pinocchio, plus the paper's own Jacobian form of D (eq. 5) as an independent cross-check.

q is the pinocchio configuration (nq = 19: base position, base quaternion x y z w, 12 joints);
q' and q'' are tangent vectors (nv = 18: base linear and angular velocity in the base frame,
12 joint rates).  Units: kg, m, s, rad; D in kg m^2 (mixed), torques in N and N m.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .robot_model import RobotModel


def mass_matrix(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """D(q): the joint-space inertia matrix (CRBA), symmetric positive definite, nv x nv."""
    data = robot.model.createData()
    upper = pin.crba(robot.model, data, q)
    return np.triu(upper) + np.triu(upper, 1).T


def coriolis_matrix(robot: RobotModel, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C(q, q'): the Coriolis and centrifugal matrix with D' - 2C skew-symmetric (nv x nv)."""
    return pin.computeCoriolisMatrix(robot.model, robot.model.createData(), q, v).copy()


def gravity_vector(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """g(q): the generalized gravity force (nv), gravity -9.81 m/s^2 along world z."""
    return pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q).copy()


def inverse_dynamics(robot: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """tau = D q'' + C q' + g by the recursive Newton-Euler algorithm (nv)."""
    return pin.rnea(robot.model, robot.model.createData(), q, v, a).copy()


def mass_matrix_from_jacobians(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """D(q) = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i (paper eq. 5), link by link.

    Jv_i is the Jacobian of body i's centre of mass and Jw_i of its angular velocity, both in
    world axes; I_i is the body's inertia about its COM in its own frame.
    """
    model, data = robot.model, robot.model.createData()
    pin.computeJointJacobians(model, data, q)
    inertia_matrix = np.zeros((model.nv, model.nv))
    for joint in range(1, model.njoints):
        body = model.inertias[joint]
        placement = data.oMi[joint]
        jacobian = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        jv, jw = jacobian[:3], jacobian[3:]
        lever = placement.rotation @ body.lever  # joint origin -> body COM, world axes
        jv_com = jv - pin.skew(lever) @ jw  # v_com = v_origin + w x lever
        inertia_world = placement.rotation @ body.inertia @ placement.rotation.T
        inertia_matrix += body.mass * jv_com.T @ jv_com + jw.T @ inertia_world @ jw
    return inertia_matrix
