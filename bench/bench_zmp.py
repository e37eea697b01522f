"""Benchmark zmp_trajectory on a realistic whole-body motion, for both robots and all methods.

The motion comes from motion.whole_body_motion: the body sways sideways and drifts forward at
its standing height while the front-left foot swings forward, over 2 s.  Each (robot, method)
is timed ``--repeats`` times and the median is reported.

    scripts/with_env.sh python bench/bench_zmp.py [--samples 1000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from quad_gait_planner.gait.motion import WholeBodyMotion, whole_body_motion
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.model.kinematics import leg_geometries
from quad_gait_planner.evaluation.command_streams import COMMANDS
from quad_gait_planner.model.robot_model import RobotModel, load_robot

METHODS = ("centroidal", "link_sum", "cart_table")
DURATION = 2.0  # [s]


def realistic_motion(robot: RobotModel, samples: int) -> WholeBodyMotion:
    """Body sway (y = A sin(2 pi t / T)) and forward drift, front-left foot swinging forward."""
    time_s = np.linspace(0.0, DURATION, samples)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    height = float(robot.q_standing[2])
    sway, drift, lift, step = 0.08 * height, 0.05 * height, 0.2 * height, 0.2 * height
    w_sway, w_half = 2.0 * np.pi / DURATION, np.pi / DURATION
    s, c = np.sin(w_half * time_s), np.cos(w_half * time_s)

    base_p = np.tile(robot.q_standing[:3], (samples, 1))
    base_v, base_a = np.zeros((samples, 3)), np.zeros((samples, 3))
    base_p[:, 0] += drift * (1 - c) / 2
    base_v[:, 0] = drift * w_half * s / 2
    base_a[:, 0] = drift * w_half**2 * c / 2
    base_p[:, 1] += sway * np.sin(w_sway * time_s)
    base_v[:, 1] = sway * w_sway * np.cos(w_sway * time_s)
    base_a[:, 1] = -sway * w_sway**2 * np.sin(w_sway * time_s)

    foot_p = np.tile(feet, (samples, 1, 1))
    foot_v, foot_a = np.zeros((samples, 4, 3)), np.zeros((samples, 4, 3))
    foot_p[:, 0, 0] += step * (1 - c) / 2
    foot_v[:, 0, 0] = step * w_half * s / 2
    foot_a[:, 0, 0] = step * w_half**2 * c / 2
    foot_p[:, 0, 2] += lift * s**2
    foot_v[:, 0, 2] = lift * w_half * np.sin(2 * w_half * time_s)
    foot_a[:, 0, 2] = 2 * lift * w_half**2 * np.cos(2 * w_half * time_s)
    return whole_body_motion(
        robot, leg_geometries(robot), time_s, base_p, base_v, base_a, foot_p, foot_v, foot_a
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--samples", type=int, default=1000, help="samples of the motion (default 1000)"
    )
    parser.add_argument(
        "--repeats", type=int, default=5, help="timed repeats, median kept (default 5)"
    )
    args = parser.parse_args(argv)
    if args.samples < 1 or args.repeats < 1:
        parser.error("--samples and --repeats must be >= 1")

    print(f"zmp_trajectory, {DURATION:.0f} s motion, median of {args.repeats} repeats")
    header = f"{'robot':<8} {'method':<11} {'samples':>8} {'total ms':>10} {'us/sample':>10}"
    print(header)
    print("-" * len(header))
    for name in COMMANDS:  # the robots with a typical command
        robot = load_robot(name)
        motion = realistic_motion(robot, args.samples)
        for method in METHODS:
            zmp_trajectory(robot, motion.q[:2], motion.v[:2], motion.a[:2], method)  # warm-up
            times = []
            for _ in range(args.repeats):
                start = time.perf_counter()
                zmp_trajectory(robot, motion.q, motion.v, motion.a, method)
                times.append(time.perf_counter() - start)
            total = statistics.median(times)
            print(
                f"{name:<8} {method:<11} {args.samples:>8d} {total * 1e3:>10.2f} "
                f"{total * 1e6 / args.samples:>10.1f}"
            )


if __name__ == "__main__":
    main()
