"""Shared fixtures and helpers for the robot-model tests.

Robots are loaded once per session (Solo-12 takes about a second: example-robot-data parses its
URDF).  Tests must treat them as read-only.  The helpers below are exposed as fixtures so that
test modules do not import conftest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.model.kinematics import LegGeometry, leg_geometries
from quad_gait_planner.model.robot_model import RobotModel, load_robot

ROBOT_NAMES = ("default", "solo12")


@pytest.fixture(scope="session")
def default_robot() -> RobotModel:
    return load_robot("default")


@pytest.fixture(scope="session")
def solo12_robot() -> RobotModel:
    return load_robot("solo12")


@pytest.fixture(scope="session", params=ROBOT_NAMES)
def robots(request: pytest.FixtureRequest) -> RobotModel:
    """Each robot in turn (the test runs once per robot)."""
    return request.getfixturevalue(f"{request.param}_robot")


@pytest.fixture(scope="session")
def geometries_of():
    """geometries_of(robot) -> the closed-form leg geometries, cached per robot."""
    cache: dict[str, tuple[LegGeometry, ...]] = {}

    def get(robot: RobotModel) -> tuple[LegGeometry, ...]:
        if robot.name not in cache:
            cache[robot.name] = leg_geometries(robot)
        return cache[robot.name]

    return get


def random_configuration(robot: RobotModel, rng: np.random.Generator) -> np.ndarray:
    """pin.randomConfiguration with finite bounds: base position in [-1, 1] m, joints in limits.

    pinocchio draws from its own generator; it is seeded from ``rng`` so runs are repeatable.
    """
    model = robot.model
    lower = np.concatenate([-np.ones(7), np.zeros(model.nq - 7)])
    upper = np.concatenate([np.ones(7), np.zeros(model.nq - 7)])
    joints = robot.joint_q_indices()
    lower[joints], upper[joints] = robot.lower_limit, robot.upper_limit
    pin.seed(int(rng.integers(2**31 - 1)))
    q = pin.randomConfiguration(model, lower, upper)
    assert np.all(q[joints] >= robot.lower_limit) and np.all(q[joints] <= robot.upper_limit)
    assert abs(np.linalg.norm(q[3:7]) - 1.0) < 1e-12
    return q


@pytest.fixture(scope="session")
def random_q():
    """random_q(robot, rng) -> a random configuration (random base pose, joints within limits)."""
    return random_configuration


@dataclass(frozen=True)
class KeyPoints:
    """World-frame key-point trajectory: base (N x 3) and feet (N x 4 x 3), with derivatives."""

    time: np.ndarray
    base_position: np.ndarray
    base_velocity: np.ndarray
    base_acceleration: np.ndarray
    foot_position: np.ndarray
    foot_velocity: np.ndarray
    foot_acceleration: np.ndarray

    def arguments(self) -> tuple[np.ndarray, ...]:
        """The arguments of motion.whole_body_motion after (robot, geometries)."""
        return (
            self.time,
            self.base_position,
            self.base_velocity,
            self.base_acceleration,
            self.foot_position,
            self.foot_velocity,
            self.foot_acceleration,
        )


def sway_and_swing(
    robot: RobotModel, time: np.ndarray, duration: float = 1.0, swing_leg: int = 0
) -> KeyPoints:
    """A smooth key-point trajectory with analytic derivatives, scaled to the robot's size.

    The body sways sideways (y = A sin(2 pi t / T)) and drifts forward
    (x = B (1 - cos(pi t / T)) / 2) at the standing height; three feet stay at their standing
    positions and ``swing_leg`` lifts (z = H sin^2(pi t / T)) while stepping forward by
    L (1 - cos(pi t / T)) / 2.
    """
    time = np.asarray(time, dtype=float)
    count = len(time)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    height = float(robot.q_standing[2])
    amplitude, drift, lift, step = 0.08 * height, 0.05 * height, 0.2 * height, 0.2 * height
    w_sway, w_half = 2.0 * np.pi / duration, np.pi / duration

    base_p = np.tile(robot.q_standing[:3], (count, 1))
    base_v = np.zeros((count, 3))
    base_a = np.zeros((count, 3))
    base_p[:, 0] += drift * (1.0 - np.cos(w_half * time)) / 2.0
    base_v[:, 0] = drift * w_half * np.sin(w_half * time) / 2.0
    base_a[:, 0] = drift * w_half**2 * np.cos(w_half * time) / 2.0
    base_p[:, 1] += amplitude * np.sin(w_sway * time)
    base_v[:, 1] = amplitude * w_sway * np.cos(w_sway * time)
    base_a[:, 1] = -amplitude * w_sway**2 * np.sin(w_sway * time)

    foot_p = np.tile(feet, (count, 1, 1))
    foot_v = np.zeros((count, 4, 3))
    foot_a = np.zeros((count, 4, 3))
    foot_p[:, swing_leg, 0] += step * (1.0 - np.cos(w_half * time)) / 2.0
    foot_v[:, swing_leg, 0] = step * w_half * np.sin(w_half * time) / 2.0
    foot_a[:, swing_leg, 0] = step * w_half**2 * np.cos(w_half * time) / 2.0
    # sin^2(w t) = (1 - cos(2 w t)) / 2
    foot_p[:, swing_leg, 2] += lift * (1.0 - np.cos(2.0 * w_half * time)) / 2.0
    foot_v[:, swing_leg, 2] = lift * w_half * np.sin(2.0 * w_half * time)
    foot_a[:, swing_leg, 2] = 2.0 * lift * w_half**2 * np.cos(2.0 * w_half * time)
    return KeyPoints(time, base_p, base_v, base_a, foot_p, foot_v, foot_a)


@pytest.fixture(scope="session")
def key_points():
    """key_points(robot, time, duration=1.0, swing_leg=0) -> KeyPoints (body sway + one swing)."""
    return sway_and_swing
