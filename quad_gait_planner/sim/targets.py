"""The joint trajectory the plant tracks (``JointTrajectoryTarget``, the content of a
trajectory_msgs/JointTrajectory) and its interpolation between samples.

Units: time [s]; positions [rad], velocities [rad/s], accelerations [rad/s^2], efforts [N m];
columns in the trajectory's own joint order until ``for_robot`` puts them in the robot's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from ..gait import quintic
from ..model.robot_model import RobotModel
from .feedforward import motion_feedforward
from .validation import float_array, sample_times

INTERPOLATIONS = ("quintic", "hermite", "linear")
"""``JointTrajectoryTarget.sample``'s methods between trajectory samples."""


@dataclass(frozen=True, eq=False)
class JointTrajectoryTarget:
    """A sampled joint trajectory to track (the content of a trajectory_msgs/JointTrajectory).

    time [s] (N, strictly increasing); joint_names (J unique names); positions [rad],
    velocities [rad/s], accelerations [rad/s^2] (N x J, columns in joint_names order);
    efforts [N m] (N x J, optional): feed-forward torques, e.g. ``motion_feedforward`` of a
    plan.  All finite; read-only once built.  ``for_robot`` reorders the columns by name into
    a robot's joint order.  eq=False: numpy fields have no field-wise equality.
    """

    time: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    efforts: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        times = sample_times(self.time, "time")
        names = self.joint_names
        if isinstance(names, str) or not all(isinstance(name, str) for name in names):
            raise ValueError(f"joint_names: expected a sequence of strings, got {names!r}")
        names = tuple(names)
        if len(set(names)) != len(names):
            raise ValueError(f"joint_names: repeated names in {list(names)}")
        shape = (times.shape[0], len(names))
        object.__setattr__(self, "time", times)
        object.__setattr__(self, "joint_names", names)
        for field_name in ("positions", "velocities", "accelerations", "efforts"):
            value = getattr(self, field_name)
            if value is not None or field_name != "efforts":
                object.__setattr__(self, field_name, float_array(value, field_name, shape))

    def for_robot(self, robot: RobotModel) -> "JointTrajectoryTarget":
        """The same trajectory with its columns in ``robot.joint_names`` order.

        Raises ValueError (field joint_names) unless the names are the robot's, as a set.
        """
        wanted = tuple(robot.joint_names)
        if set(self.joint_names) != set(wanted) or len(self.joint_names) != len(wanted):
            missing = sorted(set(wanted) - set(self.joint_names))
            unknown = sorted(set(self.joint_names) - set(wanted))
            raise ValueError(
                f"joint_names: must be the joints of robot {robot.name!r}; "
                f"missing {missing}, unknown {unknown}"
            )
        order = [self.joint_names.index(name) for name in wanted]
        return JointTrajectoryTarget(
            self.time,
            wanted,
            self.positions[:, order],
            self.velocities[:, order],
            self.accelerations[:, order],
            None if self.efforts is None else self.efforts[:, order],
        )

    @classmethod
    def from_motion(
        cls,
        robot: RobotModel,
        motion: Any,
        stance: Optional[np.ndarray] = None,
        ground_height: float = 0.0,
    ) -> "JointTrajectoryTarget":
        """The joint part of a ``motion.WholeBodyMotion`` (time, q N x nq, v and a N x nv);
        with ``stance`` (N x 4 bool, e.g. a plan's ``samples.stance``) also its feed-forward
        efforts (``motion_feedforward``): a foot carries load only at samples where it and both
        neighbours are in stance, so the (linearly interpolated) load is shed over the sample
        interval before a liftoff and taken up over the one after a touchdown."""
        iq = robot.joint_q_indices()
        iv = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
        q, v, a = np.asarray(motion.q), np.asarray(motion.v), np.asarray(motion.a)
        efforts = None
        if stance is not None:
            stance = np.asarray(stance, dtype=bool)
            if stance.shape != (len(q), 4):
                raise ValueError(f"stance: expected shape {len(q)} x 4, got {stance.shape}")
            # Never load a foot about to leave or not yet down (see the docstring).
            loaded = stance.copy()
            loaded[1:] &= stance[:-1]
            loaded[:-1] &= stance[1:]
            efforts = motion_feedforward(robot, q, v, a, loaded, ground_height)
        return cls(
            np.asarray(motion.time),
            tuple(robot.joint_names),
            q[:, iq],
            v[:, iv],
            a[:, iv],
            efforts,
        )

    def sample(self, times: np.ndarray, method: str = "quintic") -> tuple[np.ndarray, ...]:
        """(positions, velocities, accelerations, efforts or None) at ``times`` [s] (M x J
        each), clamped to the trajectory's time span.  "quintic": per interval the quintic
        through both ends' positions, velocities and accelerations (velocity and acceleration
        are its derivatives); "hermite": cubic Hermite through positions and velocities
        (velocity = its derivative), accelerations linear; "linear": all linear.  Efforts are
        always linear."""
        t = np.clip(np.asarray(times, dtype=float), self.time[0], self.time[-1])
        index = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 2)
        t0, t1 = self.time[index], self.time[index + 1]
        h = (t1 - t0)[:, None]
        s = ((t - t0) / (t1 - t0))[:, None]

        def linear(values: np.ndarray) -> np.ndarray:
            return values[index] + s * (values[index + 1] - values[index])

        efforts = None if self.efforts is None else linear(self.efforts)
        if method == "linear":
            return (
                linear(self.positions),
                linear(self.velocities),
                linear(self.accelerations),
                efforts,
            )
        if method == "quintic":
            # Coefficients per interval, then gathered per sample (about 10 samples an interval).
            p, v, a, lengths = (
                self.positions,
                self.velocities,
                self.accelerations,
                np.diff(self.time)[:, None],
            )
            c = quintic.coefficients(lengths, p[:-1], v[:-1], a[:-1], p[1:], v[1:], a[1:])
            return (*quintic.evaluate(p[index], tuple(k[index] for k in c), h, s), efforts)
        p0, p1 = self.positions[index], self.positions[index + 1]
        v0, v1 = self.velocities[index], self.velocities[index + 1]
        s2, s3 = s * s, s * s * s
        positions = (
            (2 * s3 - 3 * s2 + 1) * p0
            + (s3 - 2 * s2 + s) * h * v0
            + (3 * s2 - 2 * s3) * p1
            + (s3 - s2) * h * v1
        )
        velocities = (
            ((6 * s2 - 6 * s) * p0 + (6 * s - 6 * s2) * p1) / h
            + (3 * s2 - 4 * s + 1) * v0
            + (3 * s2 - 2 * s) * v1
        )
        return positions, velocities, linear(self.accelerations), efforts
