"""The quadruped's equation of motion with its stuck feet held by point-contact constraints.

    D(q) q'' + C(q, q') q' + g(q) = S^T tau + J_c(q)^T lambda,   J_c q'' + J_c' q' = 0

(the paper's eq. 10-11): pinocchio's ``constraintDynamics`` eliminates the contact forces
lambda (the force of the ground on each foot, world axes), with Baumgarte stabilisation
pulling a contact that the discrete integration lets drift back to its anchor.  On top of
it ``ConstrainedDynamics.solve`` adds what makes contacts unilateral and motors real: the
linearly implicit PD, torque saturation and the active-set release of contacts that would
pull; ``impact`` is the inelastic impact (restitution 0) of feet touching down.

Frames and units: q and v in pinocchio's order (free-flyer first: base linear and angular
velocity in the base frame); anchors [m] and forces [N] in world axes (REP 103, z up);
torques [N m] (12, robot joint order); impulses [N s].  Legs are indices into ``LEG_NAMES``;
a set of legs is a bitmask (bit i: leg i).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass
class _ContactSet:
    """pinocchio's constraint models and data for one set of contact feet."""

    legs: tuple[int, ...]
    models: Any
    datas: Any
    data: pin.Data


class ConstrainedDynamics:
    """Constrained forward dynamics and impacts of one robot, with its contact anchors.

    robot: the kinematics (feet, joints) and, unless ``plant_model`` is given, the inertias.
    plant_model (optional): the pinocchio model whose dynamics are integrated instead (same
    joints and joint placements as ``robot.model``, other inertial parameters).
    kp [N m/rad], kd [N m s/rad] (12): the PD gains, made linearly implicit over a step of
    ``time_step`` [s]: tau = kp (q* - q - dt v+) + kd (v* - v+) + ff moves dt kd + dt^2 kp
    onto each unsaturated joint's diagonal of D (pinocchio's armature, on a private copy of
    the model), which keeps stiff gains stable at 1 kHz on light swing legs (as MuJoCo
    treats joint damping).  effort_limit [N m] (12): the saturation of the applied torque.
    baumgarte_kp [1/s^2], baumgarte_kd [1/s]: the contact corrector (the contact acceleration
    is driven to -kp e - kd e' instead of 0).  work_data: a pinocchio Data of ``robot.model``
    that the unconstrained solve may overwrite.

    ``anchors`` (4 x 3 lists, world [m]) are where each contact foot is held; pinocchio's
    constraint models are cached per set of contact legs, so anchors change only through
    ``set_anchor`` (and ``clear_anchors``).
    """

    def __init__(
        self,
        robot: RobotModel,
        plant_model: Optional[pin.Model],
        kp: np.ndarray,
        kd: np.ndarray,
        time_step: float,
        effort_limit: np.ndarray,
        baumgarte_kp: float,
        baumgarte_kd: float,
        work_data: pin.Data,
    ):
        if plant_model is not None:
            _check_same_structure(robot.model, plant_model)
        self.model = pin.Model(robot.model if plant_model is None else plant_model)
        self.effort_limit = effort_limit
        self._data = work_data
        self._implicit = time_step * kd + time_step * time_step * kp
        self._bare_armature = np.array(robot.model.armature, dtype=float)
        self._pd_armature = self._bare_armature.copy()
        self._pd_armature[6:] += self._implicit
        self._armature = None  # the armature array last set on the model (set only on change)
        self._tau = np.zeros(self.model.nv)  # generalized force buffer of solve (no base force)
        frames = [robot.model.frames[f] for f in robot.foot_frame_ids]
        self._foot_joint = tuple(frame.parentJoint for frame in frames)
        self._foot_placement = tuple(frame.placement.copy() for frame in frames)
        self._corrector = (baumgarte_kp, baumgarte_kd)
        self._sets: dict[int, _ContactSet] = {}
        self._prox = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)
        self.anchors: list[list[float]] = []
        self.clear_anchors()

    def clear_anchors(self) -> None:
        """Put every anchor at the origin (the cached constraint models keep theirs until
        ``set_anchor``: a leg's anchor matters only while it is a contact, which sets it)."""
        self.anchors = [[0.0, 0.0, 0.0] for _ in range(4)]

    def set_anchor(self, leg: int, point: list[float]) -> None:
        """Hold ``leg`` at ``point`` [m] (world) whenever it is among the contacts."""
        self.anchors[leg] = point
        # Cached contact sets holding this leg must see its new anchor.
        for mask, entry in self._sets.items():
            if mask >> leg & 1:
                entry.models[entry.legs.index(leg)].joint2_placement = pin.SE3(
                    np.eye(3), np.array(point)
                )

    def _contact_set(self, mask: int) -> _ContactSet:
        """The constraint models and data of the contact legs in ``mask`` (built on first use)."""
        entry = self._sets.get(mask)
        if entry is None:
            legs = tuple(leg for leg in range(4) if mask >> leg & 1)
            models = pin.StdVec_RigidConstraintModel()
            datas = pin.StdVec_RigidConstraintData()
            corrector = pin.BaumgarteCorrectorParameters(*self._corrector)
            for leg in legs:
                constraint = pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_3D,
                    self.model,
                    self._foot_joint[leg],
                    self._foot_placement[leg],
                    0,
                    pin.SE3(np.eye(3), np.array(self.anchors[leg])),
                    _LWA,
                )
                constraint.setBaumgarteCorrectorParameters(corrector)
                models.append(constraint)
            for constraint in models:
                datas.append(constraint.createData())
            data = self.model.createData()
            pin.initConstraintDynamics(self.model, data, models, datas)
            entry = _ContactSet(legs, models, datas, data)
            self._sets[mask] = entry
        return entry

    def solve(
        self,
        q: np.ndarray,
        v: np.ndarray,
        explicit: np.ndarray,
        mask: int,
        base_force: Optional[np.ndarray] = None,
    ) -> tuple:
        """Constrained forward dynamics with the implicit PD, torque saturation and the
        active-set release of pulling contacts (the most negative normal force first, until
        every normal force is >= 0).

        explicit [N m] (12): the joint torque without its implicit part, kp (q* - q - dt v)
        + kd (v* - v) + ff.  mask: the contact legs.  base_force [N] (3, world axes,
        optional): an external force on the base at its root-joint origin.  Returns (q''
        (nv), the mask of the contact legs solved with, their forces [N] as a flat list (3
        per leg, world axes, legs in ascending order), released [(leg, the normal force [N]
        it would have had)], applied joint torque [N m] (12)).
        """
        model = self.model
        released: list[tuple[int, float]] = []
        implicit = self._implicit
        armature = self._pd_armature
        joint_torque = explicit
        tau = self._tau if base_force is None else np.zeros(model.nv)  # (its base rows stay zero)
        tau[6:] = joint_torque
        if base_force is not None:
            # The free-flyer's linear velocity is in the base frame: f (world) does work
            # (R^T f) . dv_lin.
            tau[:3] = pin.XYZQUATToSE3(q[:7]).rotation.T @ base_force
        while True:
            if self._armature is not armature:  # setting it copies 18 numbers into the model
                model.armature = self._armature = armature
            if mask:
                entry = self._contact_set(mask)
                acceleration = pin.constraintDynamics(
                    model, entry.data, q, v, tau, entry.models, entry.datas
                )
                lam = (
                    entry.data.lambda_c
                )  # a view of pinocchio's buffer: read it before the next solve
                flat = lam.tolist()
                # Python's min of 4 floats is cheap; numpy's argmin (which stops at a nan) decides.
                if min(flat[2::3]) < 0.0:
                    normals = lam[2::3]
                    worst = int(normals.argmin())
                    if normals[worst] < 0.0:
                        leg = entry.legs[worst]
                        released.append((leg, float(normals[worst])))
                        mask &= ~(1 << leg)
                        continue
            else:
                acceleration = pin.aba(model, self._data, q, v, tau)
                flat = []
            applied = joint_torque - implicit * acceleration[6:]
            over = np.abs(applied) > self.effort_limit
            if any(over.tolist()):  # (a list of 12 bools: cheaper than ndarray.any)
                # Hold saturated joints at their limit (no implicit PD on them) and re-solve.
                implicit = np.where(over, 0.0, implicit)
                armature = self._bare_armature.copy()
                armature[6:] += implicit
                joint_torque = np.where(over, np.sign(applied) * self.effort_limit, joint_torque)
                tau[6:] = joint_torque
                continue
            return acceleration, mask, flat, released, applied

    def impact(
        self, q: np.ndarray, v: np.ndarray, mask: int, landing: int
    ) -> tuple[np.ndarray, list[tuple[int, float]]]:
        """Inelastic impact on the contacts of ``mask``: every contact's velocity becomes zero.

        Only the feet of ``landing`` (a bitmask within ``mask``) may be dropped: one whose
        normal impulse would pull is not landing after all, and the impact is solved again
        without it.  Feet already in contact stay (a pulling impulse on them is a rounding-
        level effect of the landing foot; whether they stay loaded is the next step's force
        check).  Returns (v after (nv), dropped [(leg, impulse [N s])]).
        """
        model = self.model
        model.armature = self._armature = (
            self._bare_armature
        )  # an impact meets the bare inertia: no PD term
        dropped: list[tuple[int, float]] = []
        while mask:
            entry = self._contact_set(mask)
            after = pin.impulseDynamics(
                model, entry.data, q, v, entry.models, entry.datas, 0.0, self._prox
            )
            impulse = entry.data.impulse_c[2::3]
            candidates = [i for i, leg in enumerate(entry.legs) if landing >> leg & 1]
            worst = min(candidates, key=lambda i: impulse[i]) if candidates else None
            if worst is not None and impulse[worst] < 0.0:
                leg = entry.legs[worst]
                dropped.append((leg, float(impulse[worst])))
                mask &= ~(1 << leg)
                landing &= ~(1 << leg)
                continue
            return np.array(after), dropped
        return v, dropped


def _check_same_structure(nominal: pin.Model, plant: pin.Model) -> None:
    """Raise ValueError (field plant_model) unless ``plant`` has ``nominal``'s joints and
    joint placements: only inertial parameters may differ."""
    if (plant.nq, plant.nv, plant.njoints) != (nominal.nq, nominal.nv, nominal.njoints):
        raise ValueError(
            f"plant_model: expected nq, nv, njoints = {nominal.nq}, {nominal.nv}, "
            f"{nominal.njoints}, got {plant.nq}, {plant.nv}, {plant.njoints}"
        )
    for joint in range(1, nominal.njoints):
        if (
            plant.names[joint] != nominal.names[joint]
            or plant.parents[joint] != nominal.parents[joint]
            or not plant.jointPlacements[joint].isApprox(nominal.jointPlacements[joint], 1e-12)
        ):
            raise ValueError(
                f"plant_model: joint {nominal.names[joint]!r} differs from the "
                "robot's (name, parent or placement)"
            )
