"""The plant's settings (``PlantConfig``) and its joint PD gains scaled to the robot
(``default_gains``).

Units: gains kp [N m/rad], kd [N m s/rad]; times [s]; lengths [m]; angles [rad].  Per-joint
arrays (12) are in the robot's joint order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel
from .targets import INTERPOLATIONS
from .wrench_distribution import LOAD_FLOOR


@dataclass(frozen=True)
class PlantConfig:
    """Settings of the plant simulator.

    time_step [s]: integration step (1 kHz by default).
    kp [N m/rad], kd [N m s/rad]: joint PD gains, one number for all joints or 12 (robot joint
    order).  None: scaled to the robot (``default_gains``): kp = 4 m g h, with m the total
    mass, g gravity and h the standing base height (the moment of the robot's weight at its
    standing height, four times per radian: 342 N m/rad for the default robot, 21 for
    Solo-12); kd per joint critically damps the joint's own inertia I_j (``joint_own_inertia``),
    kd_j = 2 sqrt(kp I_j).
    feedforward: add an inverse-dynamics torque: the trajectory's ``efforts`` when it has
    them, else the contact-consistent inverse dynamics of the target computed at every step
    (``PlantSimulator.feedforward_torque``).
    feedforward_min_share [-]: the feed-forward gives each of four stance feet at least this
    share of the vertical load when the centre of pressure allows it (``support_weights``).
    mu [-]: friction coefficient, for slip detection.
    tip_grace [s]: in ``run``, a planned-stance foot released less than this before its
    planned liftoff is an early liftoff, not a tip (a schedule sampled at 100 Hz does not
    hold the liftoff instant, and a feed-forward that sheds the load just before it lets the
    foot go a few milliseconds early).
    slip_tolerance [-]: a contact slips when |f_t| > mu f_n + slip_tolerance m g (the
    tolerance keeps a foot being unloaded, whose tiny forces have any ratio, from counting).
    fall_height_fraction [-]: a fall is the base (root joint origin) lower above the ground
    than this fraction of its standing height; fall_tilt [rad]: or the base z axis tilted
    more than this from the vertical.
    baumgarte_kp [1/s^2], baumgarte_kd [1/s]: contact position and velocity corrector gains
    (the contact acceleration is driven to -kp e - kd e' instead of 0).
    ground_height [m]: height of the flat ground.
    contact_tolerance [m]: at ``reset``, feet lower than ground_height + this are contacts; a
    free foot sinking more than this below the ground lands even without crossing it.
    interpolation: between trajectory samples in ``run`` (``JointTrajectoryTarget.sample``):
    "quintic" (through positions, velocities and accelerations, as ros2_control's joint
    trajectory controller does when all three are given), "hermite" (cubic, through positions
    and velocities) or "linear".
    """

    time_step: float = 0.001
    kp: Optional[float | Sequence[float]] = None
    kd: Optional[float | Sequence[float]] = None
    feedforward: bool = True
    feedforward_min_share: float = LOAD_FLOOR
    mu: float = 0.8
    tip_grace: float = 0.02
    slip_tolerance: float = 0.01
    fall_height_fraction: float = 0.5
    fall_tilt: float = 0.5
    baumgarte_kp: float = 2500.0
    baumgarte_kd: float = 100.0
    ground_height: float = 0.0
    contact_tolerance: float = 1e-4
    interpolation: str = "quintic"

    def __post_init__(self) -> None:
        positive = ("time_step", "fall_height_fraction", "fall_tilt")
        non_negative = (
            "feedforward_min_share",
            "mu",
            "tip_grace",
            "slip_tolerance",
            "baumgarte_kp",
            "baumgarte_kd",
            "contact_tolerance",
        )
        for name in positive + non_negative + ("ground_height",):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not math.isfinite(value)
            ):
                raise ValueError(f"{name}: must be a finite number, got {value!r}")
            if name in positive and value <= 0.0:
                raise ValueError(f"{name}: must be positive, got {value}")
            if name in non_negative and value < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {value}")
        if self.fall_height_fraction >= 1.0:
            raise ValueError(
                f"fall_height_fraction: must be below 1, got {self.fall_height_fraction}"
            )
        if self.feedforward_min_share > 0.25:
            raise ValueError(
                f"feedforward_min_share: must be at most 0.25 (a quarter of the load "
                f"per foot), got {self.feedforward_min_share}"
            )
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"interpolation: expected one of {INTERPOLATIONS}, got {self.interpolation!r}"
            )
        if not isinstance(self.feedforward, bool):
            raise ValueError(f"feedforward: expected a bool, got {self.feedforward!r}")
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if value is None:
                continue
            try:
                gains = np.atleast_1d(np.asarray(value, dtype=float))
            except (TypeError, ValueError):
                raise ValueError(f"{name}: expected one or 12 numbers, got {value!r}") from None
            if (
                gains.shape not in ((1,), (12,))
                or not np.all(np.isfinite(gains))
                or np.any(gains < 0)
            ):
                raise ValueError(f"{name}: expected one or 12 finite numbers >= 0, got {value!r}")


def joint_own_inertia(robot: RobotModel) -> np.ndarray:
    """Each joint's own inertia [kg m^2] (12) when standing: 1 / (D^-1)_jj, the inertia that
    a torque on joint j alone meets when everything else, the base included, is free."""
    model = robot.model
    inertia_matrix = pin.crba(model, model.createData(), robot.q_standing)
    inertia_matrix = np.triu(inertia_matrix) + np.triu(inertia_matrix, 1).T
    joint_v = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
    return 1.0 / np.diag(np.linalg.inv(inertia_matrix))[joint_v]


def default_gains(
    robot: RobotModel, kp: Optional[np.ndarray] = None
) -> tuple[np.ndarray, np.ndarray]:
    """(kp [N m/rad], kd [N m s/rad]) per joint (12) scaled to the robot (see PlantConfig);
    with ``kp`` given, that kp and its critically damping kd."""
    if kp is None:
        gravity = float(np.linalg.norm(robot.model.gravity.linear))
        kp = np.full(12, 4.0 * robot.total_mass * gravity * float(robot.q_standing[2]))
    kp = np.broadcast_to(np.asarray(kp, dtype=float).ravel(), (12,)).copy()
    return kp, 2.0 * np.sqrt(kp * joint_own_inertia(robot))
