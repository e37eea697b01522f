"""Hostile inputs shared by the hostile-input tests: trajectories and gait plans that break the
plant's rules (CASES), and command lines that the ``quad-gait`` CLI must refuse in one line
(``bad_invocations``).  Used by test_hostile.py (installed executables), test_plant_input_checks.py
and test_cli.py (in-process)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Duration, Time
from quad_gait_msgs.msg import GaitPlan
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from quad_gait_planner.model.robot_file import LEG_NAMES
from quad_gait_planner.model.robot_model import load_robot

BIG = 2**31 - 1
ROBOT = load_robot("default")
STANDING = ROBOT.q_standing[ROBOT.joint_q_indices()].tolist()
HOLD_TIMES = [0.1 * k for k in range(5)]


def hold_trajectory(stamp: Time) -> JointTrajectory:
    """A valid trajectory: hold the standing joint angles for 0.4 s (5 points)."""
    message = JointTrajectory(joint_names=list(ROBOT.joint_names))
    message.header.stamp = stamp
    message.points = [
        JointTrajectoryPoint(
            positions=STANDING,
            velocities=[0.0] * 12,
            accelerations=[0.0] * 12,
            time_from_start=Duration(sec=0, nanosec=k * 100_000_000),
        )
        for k in range(5)
    ]
    return message


def hold_plan(stamp: Time) -> GaitPlan:
    """The valid GaitPlan of ``hold_trajectory``: the standing base, four feet down."""
    base = ROBOT.q_standing[:7]
    return GaitPlan(
        execution_start=stamp,
        success=True,
        reason="ok",
        time=HOLD_TIMES,
        base_positions=np.tile(base[:3], len(HOLD_TIMES)).tolist(),
        base_orientations=np.tile(base[3:7], len(HOLD_TIMES)).tolist(),
        contact_mask=[15] * len(HOLD_TIMES),
        leg_names=list(LEG_NAMES),
    )


def _nan_base_position(plan):
    positions = list(plan.base_positions)
    positions[4] = math.nan
    plan.base_positions = positions


def _inf_quaternion(plan):
    orientations = list(plan.base_orientations)
    orientations[11] = math.inf
    plan.base_orientations = orientations


def _repeated_time(plan):
    times = list(plan.time)
    times[2] = times[1]
    plan.time = times


def _huge_time_from_start(message):
    message.points[-1].time_from_start = Duration(sec=BIG)


def _huge_stamp(message):
    message.header.stamp = Time(sec=BIG)


_MANY_POINTS: list = []


def _many_points(message):
    if not _MANY_POINTS:  # built once for both plants (a few seconds)
        _MANY_POINTS.extend(
            JointTrajectoryPoint(
                positions=STANDING,
                velocities=[0.0] * 12,
                time_from_start=Duration(sec=k // 1000, nanosec=(k % 1000) * 1_000_000),
            )
            for k in range(100_000)
        )
    message.points = _MANY_POINTS


def _overflowing_positions(message):
    message.points[2].positions = [1e308] * 12  # finite, but its interpolation overflows


def _stamp_nanosec(message):
    message.header.stamp = Time(sec=message.header.stamp.sec, nanosec=3_000_000_000)


def _point_nanosec(message):
    message.points[2].time_from_start = Duration(sec=0, nanosec=3_000_000_000)


# (name, spoil the plan, spoil the trajectory, the rejection's field; None: it is "aborted")
CASES = [
    ("nan_base_position", _nan_base_position, None, "gait_plan.base_positions:"),
    ("inf_quaternion", _inf_quaternion, None, "gait_plan.base_orientations:"),
    ("repeated_time", _repeated_time, None, "gait_plan.time:"),
    ("huge_time_from_start", None, _huge_time_from_start, "points[4].time_from_start:"),
    ("huge_stamp", None, _huge_stamp, "header.stamp:"),
    ("100000_points", None, _many_points, "points:"),
    ("stamp_nanosec_3e9", None, _stamp_nanosec, "header.stamp.nanosec:"),
    ("point_nanosec_3e9", None, _point_nanosec, "points[2].time_from_start.nanosec:"),
    ("overflowing_positions", None, _overflowing_positions, None),
]


# --- command lines the CLI refuses: one line on stderr, exit status 2, before any solve -------

GOOD = ["plan", "--length", "0.2", "--height", "0.05", "--speed", "0.05"]


def alias_bomb(directory: Path) -> Path:
    path = directory / "bomb.yaml"
    lines = ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    for level in range(1, 9):
        name, previous = chr(97 + level), chr(96 + level)
        lines.append(f"{name}: &{name} [{', '.join(['*' + previous] * 9)}]")
    path.write_text("\n".join(lines))
    return path


def bad_invocations(directory: Path) -> list:
    binary = directory / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    return [
        (GOOD + ["--cycles", "0"], "--cycles: must be in [1, 1000], got 0"),
        (GOOD + ["--cycles", "-3"], "--cycles: must be in [1, 1000], got -3"),
        (GOOD + ["--cycles", "200000"], "--cycles: must be in [1, 1000], got 200000"),
        (GOOD + ["--margin", "inf"], "--margin: must be a finite margin in [0, 0.2] m, got inf"),
        (GOOD + ["--margin", "nan"], "--margin: must be a finite margin in [0, 0.2] m, got nan"),
        (GOOD + ["--margin", "10"], "--margin: must be a finite margin in [0, 0.2] m, got 10.0"),
        (GOOD + ["--margin", "-0.01"], "--margin: must be a finite margin"),
        (GOOD + ["--json", "/etc/passwd/x.json"], "--json: cannot write '/etc/passwd/x.json': "),
        (GOOD + ["--plot", "/proc/x/plan.png"], "--plot: cannot write '/proc/x/plan.png': "),
        (GOOD + ["--json", str(directory)], f"--json: {str(directory)!r} is a directory"),
        (GOOD + ["--robot", "nosuch"], "--robot: unknown robot name 'nosuch'"),
        (GOOD + ["--robot", str(binary)], "--robot: robot file binary.yaml: not a UTF-8 text"),
        (GOOD + ["--robot", str(alias_bomb(directory))], "--robot: bomb.yaml: more than 64"),
        (["analyze", "--out", "/proc/x"], "--out: cannot write '/proc/x': "),
        (["analyze", "--out", "/etc/passwd"], "--out: cannot write '/etc/passwd': "),
        (["analyze", "--rate", "1e9"], "--rate: must be in [20, 1000] Hz"),
    ]
