"""Temporary demo of the planner's foundation (to be replaced by the full ROS demo).

Prints both robot models and the ZMP route of a default body motion of the default robot: the
body shifts from y = +0.06 m to y = -0.06 m and 0.05 m forward in 1.0 s (a rest-to-rest quintic
Bezier), all four feet on the ground, sampled at 100 Hz.  Writes a plot of the route over the
support polygon to ``--out`` (default ``out/demo``).

    python -m quad_gait_planner.demo [--out DIR]
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pinocchio as pin

from quad_gait_planner.bezier import quintic_from_boundary
from quad_gait_planner.kinematics import leg_geometries
from quad_gait_planner.motion import whole_body_motion
from quad_gait_planner.robot_model import ROBOT_NAMES, RobotModel, load_robot
from quad_gait_planner.support_polygon import SupportPolygon
from quad_gait_planner.zmp import zmp_trajectory

SHIFT_START = np.array([0.0, 0.06, 0.0])  # [m], relative to the standing base position
SHIFT_END = np.array([0.05, -0.06, 0.0])
DURATION = 1.0  # [s]
RATE = 100.0  # [Hz]


def standing_points(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """World positions [m] of the hips (haa joints) and feet in the standing configuration."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    hips = np.array([data.oMi[ids[0]].translation for ids in robot.leg_joint_ids])
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    return hips, feet


def print_summary(robot: RobotModel) -> None:
    model = robot.model
    body_mass = model.inertias[model.getJointId("root_joint")].mass
    print(f"robot {robot.name}: nq = {model.nq}, nv = {model.nv}, total mass {robot.total_mass:.3f} kg, "
          f"body {body_mass:.3f} kg, standing COM height {robot.standing_com_height():.4f} m")
    print(f"  {'joint':<8} {'lower':>7} {'upper':>7} {'stand':>7} {'effort':>7} {'vel':>6}   [rad, N m, rad/s]")
    standing = robot.q_standing[robot.joint_q_indices()]
    for i, name in enumerate(robot.joint_names):
        print(f"  {name:<8} {robot.lower_limit[i]:>7.3f} {robot.upper_limit[i]:>7.3f} {standing[i]:>7.3f} "
              f"{robot.effort_limit[i]:>7.1f} {robot.velocity_limit[i]:>6.1f}")
    hips, feet = standing_points(robot)
    print(f"  {'leg':<4} {'hip x y z [m]':>26}   {'foot x y z [m]':>26}")
    for leg, hip, foot in zip(robot.leg_names, hips, feet):
        print(f"  {leg:<4} {hip[0]:8.4f} {hip[1]:8.4f} {hip[2]:8.4f}   {foot[0]:8.4f} {foot[1]:8.4f} {foot[2]:8.4f}")
    print()


def body_shift_route(robot: RobotModel) -> dict[str, np.ndarray]:
    """COM, exact ZMP and cart-table ZMP [m] of the body-shift motion, with feet and time."""
    time = np.arange(int(round(DURATION * RATE)) + 1) / RATE
    base0 = robot.q_standing[:3]
    zero = np.zeros(3)
    curve = quintic_from_boundary(base0 + SHIFT_START, zero, zero, base0 + SHIFT_END, zero, zero, DURATION)
    _, feet = standing_points(robot)
    count = len(time)
    foot_p = np.tile(feet, (count, 1, 1))
    motion = whole_body_motion(robot, leg_geometries(robot), time, curve.position(time),
                               curve.velocity(time), curve.acceleration(time),
                               foot_p, np.zeros_like(foot_p), np.zeros_like(foot_p))
    data = robot.model.createData()
    com = np.array([pin.centerOfMass(robot.model, data, q)[:2] for q in motion.q])
    return {"time": time, "feet": feet, "com": com,
            "zmp": zmp_trajectory(robot, motion.q, motion.v, motion.a, "centroidal"),
            "cart": zmp_trajectory(robot, motion.q, motion.v, motion.a, "cart_table")}


def plot_route(route: dict[str, np.ndarray], polygon: SupportPolygon, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6, 6.6))
    outline = np.vstack([polygon.vertices, polygon.vertices[:1]])
    axes.fill(outline[:, 0], outline[:, 1], color="tab:blue", alpha=0.15, label="support polygon")
    axes.plot(outline[:, 0], outline[:, 1], color="tab:blue")
    axes.plot(route["feet"][:, 0], route["feet"][:, 1], "ks", label="feet")
    axes.plot(route["com"][:, 0], route["com"][:, 1], "k:", label="COM")
    axes.plot(route["zmp"][:, 0], route["zmp"][:, 1], color="tab:red", label="ZMP (exact)")
    axes.plot(route["cart"][:, 0], route["cart"][:, 1], "--", color="tab:orange", label="ZMP (cart-table)")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_aspect("equal")
    axes.set_title("Body shift y +0.06 -> -0.06 m, x +0.05 m in 1 s (default robot)")
    axes.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize="small")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Robot models and the ZMP of a body shift.")
    parser.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder (default out/demo)")
    args = parser.parse_args(argv)

    robots = {name: load_robot(name) for name in ROBOT_NAMES}
    for robot in robots.values():
        print_summary(robot)

    route = body_shift_route(robots["default"])
    polygon = SupportPolygon.from_points(route["feet"][:, :2])
    margin = polygon.signed_distance(route["zmp"])
    print("ZMP route, default robot, all feet down [m]; margin = exact ZMP's distance inside the support polygon")
    print(f"{'t [s]':>6} {'COM x':>8} {'COM y':>8} {'ZMP x':>8} {'ZMP y':>8} {'cart x':>8} {'cart y':>8} {'margin':>8}")
    for k in range(0, len(route["time"]), int(round(0.1 * RATE))):
        print(f"{route['time'][k]:6.2f} {route['com'][k, 0]:8.4f} {route['com'][k, 1]:8.4f} "
              f"{route['zmp'][k, 0]:8.4f} {route['zmp'][k, 1]:8.4f} {route['cart'][k, 0]:8.4f} "
              f"{route['cart'][k, 1]:8.4f} {margin[k]:8.4f}")
    print(f"smallest margin {margin.min():.4f} m at t = {route['time'][np.argmin(margin)]:.2f} s")

    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "zmp_route.png"
    plot_route(route, polygon, path)
    print(f"plot written to {path}")


if __name__ == "__main__":
    main()
