"""A quadruped's pinocchio model plus what a gait planner needs of it, loaded from a robot file.

Robot files (``config/robots/<name>.yaml``, format in robot_file.py) are of two kinds: ``dh``,
built in code from DH rows (dh_robot.py; the paper's ``default`` robot), and ``urdf``, a URDF
model with the limits it lacks (urdf_robot.py; solo12, go1, go2, a1, b1, laikago, anymal,
anymal_c and hyq from example-robot-data).

Every robot has a free-flyer root joint (q = [x, y, z, qx, qy, qz, qw, 12 joints], v of size
18) and the 12 actuated joints in q and v in the order lf, rf, lh, rh x haa, hfe, kfe (a URDF
that keeps its legs in another order is rebuilt into this one).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import pinocchio as pin

from .robot_file import (
    LEG_NAMES,
    ROBOTS_DIR,
    DHRobotSpec,
    RobotSpec,
    RobotSpecError,
    load_robot_file,
    shipped_robot_names,
)

ROBOT_NAMES: tuple[str, ...] = shipped_robot_names()
"""The shipped robots: the stems of config/robots/*.yaml, sorted."""


@dataclass(frozen=True)
class RobotModel:
    """A quadruped's pinocchio model and its leg bookkeeping.

    joint_names: the 12 actuated joints, leg-major in LEG_NAMES order (lf rf lh rh), which is
    also their order in q and v.
    foot_frame_ids: pinocchio frame id of each foot, in LEG_NAMES order.
    leg_joint_ids: pinocchio joint ids (haa, hfe, kfe) of each leg.
    q_standing: standing configuration (nq), on flat ground at z = 0: the lowest foot frame at
    z = foot_radius.
    lower_limit, upper_limit [rad], effort_limit [N m], velocity_limit [rad/s]: per joint (12).
    foot_radius [m]: contact sphere radius centred on each foot frame (0: point feet).
    spec: the validated robot file the model was built from (None when built otherwise).
    """

    name: str
    model: pin.Model
    joint_names: tuple[str, ...]
    foot_frame_ids: tuple[int, ...]
    leg_joint_ids: tuple[tuple[int, int, int], ...]
    q_standing: np.ndarray
    lower_limit: np.ndarray
    upper_limit: np.ndarray
    effort_limit: np.ndarray
    velocity_limit: np.ndarray
    foot_radius: float = 0.0
    spec: Optional[RobotSpec] = None

    leg_names: tuple[str, ...] = LEG_NAMES

    @property
    def dh_spec(self) -> Optional[DHRobotSpec]:
        """The DH description, for robots defined by one (None for URDF robots)."""
        return self.spec if isinstance(self.spec, DHRobotSpec) else None

    @property
    def default_command(self) -> tuple[float, float, float]:
        """The robot's default step command (length [m], height [m], speed [m/s]): its robot
        file's ``command``, else one scaled from the standing base height h (the default
        robot's 0.2 m / 0.05 m at h = 0.29 m, with a step of sqrt(h / 0.29 m) s: the same
        Froude number).  A scaled one is a first guess, not a feasibility promise."""
        if self.spec is not None and self.spec.command is not None:
            return self.spec.command
        height = float(self.q_standing[2])
        length = round(0.2 * height / 0.29, 3)
        return (
            length,
            round(0.05 * height / 0.29, 3),
            round(length / (4 * (height / 0.29) ** 0.5), 4),
        )

    @property
    def min_foot_load(self) -> float:
        """The planner's default smallest share of the vertical contact force on every stance
        foot [-]: its robot file's ``min_foot_load`` (0 when it has none)."""
        return self.spec.min_foot_load if self.spec is not None else 0.0

    @property
    def total_mass(self) -> float:
        """Total mass [kg]."""
        return float(sum(inertia.mass for inertia in self.model.inertias))

    def leg_q_indices(self, leg: int) -> np.ndarray:
        """Indices into q (nq) of a leg's three joints."""
        return np.array([self.model.idx_qs[j] for j in self.leg_joint_ids[leg]])

    def leg_v_indices(self, leg: int) -> np.ndarray:
        """Indices into v (nv) of a leg's three joints."""
        return np.array([self.model.idx_vs[j] for j in self.leg_joint_ids[leg]])

    def joint_q_indices(self) -> np.ndarray:
        """Indices into q of the 12 actuated joints, in joint_names order."""
        return np.concatenate([self.leg_q_indices(leg) for leg in range(len(self.leg_names))])

    def joint_v_indices(self) -> np.ndarray:
        """Indices into v of the 12 actuated joints, in joint_names order."""
        return np.concatenate([self.leg_v_indices(leg) for leg in range(len(self.leg_names))])

    def standing_com_height(self) -> float:
        """Height [m] of the whole-robot COM above the ground in the standing configuration."""
        data = self.model.createData()
        return float(pin.centerOfMass(self.model, data, self.q_standing)[2])


def place_on_ground(
    model: pin.Model, q: np.ndarray, foot_frame_ids: tuple[int, ...], foot_radius: float = 0.0
) -> np.ndarray:
    """q with the base height shifted so that the lowest foot frame is at z = foot_radius [m]."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    lowest = min(data.oMf[f].translation[2] for f in foot_frame_ids)
    placed = q.copy()
    placed[2] -= lowest - foot_radius
    return placed


def robot_file_path(name_or_path: str) -> Path:
    """The robot file of a shipped robot's name, or the given path to a .yaml/.yml file."""
    if name_or_path in ROBOT_NAMES:
        return ROBOTS_DIR / f"{name_or_path}.yaml"
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") and path.is_file():
        return path
    raise RobotSpecError(
        f"robot: unknown robot name {name_or_path!r}; expected one of "
        f"{list(ROBOT_NAMES)} (files in {ROBOTS_DIR}) or a path to a robot .yaml file"
    )


def build_robot(spec: RobotSpec) -> RobotModel:
    """Build a validated robot file of either kind."""
    # Imported here: the builders import RobotModel from this module.
    from .dh_robot import build_dh_robot
    from .urdf_robot import build_urdf_robot

    return build_dh_robot(spec) if isinstance(spec, DHRobotSpec) else build_urdf_robot(spec)


def load_robot(name_or_path: str) -> RobotModel:
    """Load a shipped robot by name (ROBOT_NAMES: "default", "solo12", ...) or a robot file by
    path."""
    return build_robot(load_robot_file(robot_file_path(str(name_or_path))))
