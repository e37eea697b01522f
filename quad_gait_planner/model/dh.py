"""Denavit-Hartenberg forward kinematics (paper eq. 1-2), written directly from the convention.

This is the paper's own kinematics, kept independent of pinocchio so that the two can be
compared: A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), theta_i = q_i + theta_offset_i, and
H = A_1(q_1) ... A_n(q_n).
"""

from __future__ import annotations

import numpy as np

from .robot_file import DHRow, LegSpec


def dh_transform(row: DHRow, q: float) -> np.ndarray:
    """Homogeneous 4x4 transform A_i from DH frame i to frame i-1 for joint angle q [rad]."""
    theta = q + row.theta_offset
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(row.alpha), np.sin(row.alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, row.a * ct],
            [st, ct * ca, -ct * sa, row.a * st],
            [0.0, sa, ca, row.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """Rotation matrix Rz(yaw) Ry(pitch) Rx(roll) of URDF roll-pitch-yaw angles [rad]."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    return rz @ ry @ rx


def mount_transform(leg: LegSpec) -> np.ndarray:
    """4x4 transform of DH frame 0 of a leg in the body frame."""
    transform = np.eye(4)
    transform[:3, :3] = rpy_matrix(leg.mount_rpy)
    transform[:3, 3] = leg.mount_xyz
    return transform


def leg_frames(leg: LegSpec, q_leg: np.ndarray) -> list[np.ndarray]:
    """4x4 transforms of DH frames 1..n in the body frame; the last one is the foot."""
    transform = mount_transform(leg)
    frames = []
    for row, q in zip(leg.dh, q_leg):
        transform = transform @ dh_transform(row, float(q))
        frames.append(transform)
    return frames


def foot_position(leg: LegSpec, q_leg: np.ndarray) -> np.ndarray:
    """Foot tip position [m] in the body frame, H = mount A_1 A_2 A_3 applied to the origin."""
    return leg_frames(leg, q_leg)[-1][:3, 3]
