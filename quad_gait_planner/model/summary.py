"""A robot model's summary for people: masses, COM height, joint limits, hips and feet."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .robot_model import RobotModel


def standing_points(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """World positions [m] of the hips (haa joints) and feet in the standing configuration."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    hips = np.array([data.oMi[ids[0]].translation for ids in robot.leg_joint_ids])
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    return hips, feet


def print_summary(robot: RobotModel) -> None:
    """Print the model summary (SI units) to stdout."""
    model = robot.model
    body_mass = model.inertias[model.getJointId("root_joint")].mass
    print(
        f"robot {robot.name}: nq = {model.nq}, nv = {model.nv}, "
        f"total mass {robot.total_mass:.3f} kg, body {body_mass:.3f} kg, "
        f"standing COM height {robot.standing_com_height():.4f} m"
    )
    print(
        f"  {'joint':<8} {'lower':>7} {'upper':>7} {'stand':>7} {'effort':>7} {'vel':>6}   "
        "[rad, N m, rad/s]"
    )
    standing = robot.q_standing[robot.joint_q_indices()]
    for i, name in enumerate(robot.joint_names):
        print(
            f"  {name:<8} {robot.lower_limit[i]:>7.3f} {robot.upper_limit[i]:>7.3f} "
            f"{standing[i]:>7.3f} {robot.effort_limit[i]:>7.1f} {robot.velocity_limit[i]:>6.1f}"
        )
    hips, feet = standing_points(robot)
    print(f"  {'leg':<4} {'hip x y z [m]':>26}   {'foot x y z [m]':>26}")
    for leg, hip, foot in zip(robot.leg_names, hips, feet):
        print(
            f"  {leg:<4} {hip[0]:8.4f} {hip[1]:8.4f} {hip[2]:8.4f}   "
            f"{foot[0]:8.4f} {foot[1]:8.4f} {foot[2]:8.4f}"
        )
    print()
