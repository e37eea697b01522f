"""The Zero Moment Point of a whole-body motion (paper section 4-1, eq. 14-19).

With P the total linear momentum, H the total angular momentum about the world origin, M the
total mass, c the COM and gravity g along -z, the ground reaction's moment has no horizontal
component at the point (on the ground plane z = z_g)

    x_zmp = (M g c_x - dH_y + z_g dP_x) / (M g + dP_z)
    y_zmp = (M g c_y + dH_x + z_g dP_y) / (M g + dP_z)

(Kajita et al. 2003, the paper's ref. [12]).  The paper prints eq. 19 with -dH_x and eq. 18-19
with dP_x in the denominator; both are typesetting slips: the moment balance about the x axis
gives +dH_x, and the vertical force balance gives M g + dP_z.

Three ways to get it, all from (q, q', q''), floating base included:
- ``zmp_centroidal``: P' and H' from pinocchio's centroidal momentum time variation;
- ``zmp_link_sum``: the paper's eq. 17, H' = sum_i p_i x m_i p_i'' + I_i w_i' + w_i x I_i w_i,
  summed over the links from their own accelerations;
- ``zmp_cart_table``: the cart-table approximation x_zmp = c_x - (c_z - z_g) c_x'' / g, which
  ignores the links' angular momentum and the vertical acceleration.
Positions in metres, world frame (REP 103).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel

GRAVITY = 9.81
"""[m/s^2], pinocchio's default model gravity magnitude."""


def zmp_from_momentum_rates(
    mass: float,
    com: np.ndarray,
    linear_rate: np.ndarray,
    angular_rate_origin: np.ndarray,
    ground_height: float = 0.0,
    gravity: float = GRAVITY,
) -> np.ndarray:
    """ZMP (x, y) [m] from M [kg], c [m], dP [N] and dH about the world origin [N m]."""
    vertical = mass * gravity + linear_rate[2]
    x = (
        mass * gravity * com[0] - angular_rate_origin[1] + ground_height * linear_rate[0]
    ) / vertical
    y = (
        mass * gravity * com[1] + angular_rate_origin[0] + ground_height * linear_rate[1]
    ) / vertical
    return np.array([x, y])


def _gravity(robot: RobotModel) -> float:
    return float(-robot.model.gravity.linear[2])


def zmp_centroidal(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    ground_height: float = 0.0,
    data: pin.Data | None = None,
) -> np.ndarray:
    """ZMP (x, y) [m] from pinocchio's rate of centroidal momentum."""
    model = robot.model
    data = model.createData() if data is None else data
    pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
    com = data.com[0]
    linear_rate, angular_rate_com = data.dhg.linear, data.dhg.angular
    # Moving the moment from the COM to the origin: dH_O = dH_G + c x dP (c' x P vanishes).
    angular_rate_origin = angular_rate_com + np.cross(com, linear_rate)
    return zmp_from_momentum_rates(
        data.mass[0], com, linear_rate, angular_rate_origin, ground_height, _gravity(robot)
    )


def link_momentum_rates(
    robot: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray, data: pin.Data | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c [m], dP [N], dH about the world origin [N m]) summed link by link (paper eq. 14-17)."""
    model = robot.model
    data = model.createData() if data is None else data
    pin.forwardKinematics(model, data, q, v, a)
    mass_times_com = np.zeros(3)
    linear_rate = np.zeros(3)
    angular_rate = np.zeros(3)
    for joint in range(1, model.njoints):
        body = model.inertias[joint]
        rotation = data.oMi[joint].rotation
        omega, alpha = data.v[joint].angular, data.a[joint].angular  # body frame
        point_velocity = data.v[joint].linear + np.cross(omega, body.lever)
        # Classical acceleration of the COM: spatial acceleration at the point plus w x v.
        point_acceleration = (
            data.a[joint].linear + np.cross(alpha, body.lever) + np.cross(omega, point_velocity)
        )
        position = data.oMi[joint].act(body.lever)
        acceleration = rotation @ point_acceleration
        omega_world, alpha_world = rotation @ omega, rotation @ alpha
        inertia_world = rotation @ body.inertia @ rotation.T
        mass_times_com += body.mass * position
        linear_rate += body.mass * acceleration
        angular_rate += (
            np.cross(position, body.mass * acceleration)
            + inertia_world @ alpha_world
            + np.cross(omega_world, inertia_world @ omega_world)
        )
    return mass_times_com / robot.total_mass, linear_rate, angular_rate


def zmp_link_sum(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    ground_height: float = 0.0,
    data: pin.Data | None = None,
) -> np.ndarray:
    """ZMP (x, y) [m] from the paper's link-by-link sum of momentum rates (eq. 17)."""
    com, linear_rate, angular_rate = link_momentum_rates(robot, q, v, a, data)
    return zmp_from_momentum_rates(
        robot.total_mass, com, linear_rate, angular_rate, ground_height, _gravity(robot)
    )


def zmp_cart_table(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    ground_height: float = 0.0,
    data: pin.Data | None = None,
) -> np.ndarray:
    """ZMP (x, y) [m] of the cart-table model: the COM as a point mass at its current height."""
    model = robot.model
    data = model.createData() if data is None else data
    pin.centerOfMass(model, data, q, v, a)
    com, com_acceleration = data.com[0], data.acom[0]
    return com[:2] - (com[2] - ground_height) * com_acceleration[:2] / _gravity(robot)


_METHODS = {"centroidal": zmp_centroidal, "link_sum": zmp_link_sum, "cart_table": zmp_cart_table}


def zmp_trajectory(
    robot: RobotModel,
    q: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
    method: str = "centroidal",
    ground_height: float = 0.0,
) -> np.ndarray:
    """ZMP (N x 2) [m] of N samples at once; q is N x nq, v and a are N x nv.

    method: "centroidal" (default), "link_sum" or "cart_table".
    """
    if method not in _METHODS:
        raise ValueError(
            f"method: unknown ZMP method {method!r}; expected one of {list(_METHODS)}"
        )
    q, v, a = np.atleast_2d(q), np.atleast_2d(v), np.atleast_2d(a)
    model = robot.model
    if q.shape[1] != model.nq or v.shape[1] != model.nv or a.shape[1] != model.nv:
        raise ValueError(
            f"q, v, a: expected N x {model.nq}, N x {model.nv}, N x {model.nv}; "
            f"got {q.shape}, {v.shape}, {a.shape}"
        )
    if not (len(q) == len(v) == len(a)):
        raise ValueError(f"q, v, a: sample counts differ ({len(q)}, {len(v)}, {len(a)})")
    data = model.createData()  # one data object for the whole batch
    function = _METHODS[method]
    return np.array(
        [function(robot, qi, vi, ai, ground_height, data) for qi, vi, ai in zip(q, v, a)]
    )
