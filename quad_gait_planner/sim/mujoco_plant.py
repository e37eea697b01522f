"""MuJoCo as a second plant, behind ``PlantSimulator``'s interface (``state``, ``reset``, ``run``,
``steps``, ``feedforward_torque``, ``cancel``).

The MuJoCo model (``mujoco_model``) is compiled from ``urdf_export.robot_urdf(robot)``, the
URDF of exactly the pinocchio model (visual and collision elements stripped, ``fusestatic`` off
so the massless foot links survive, inertias from the URDF only): a free joint on
``base_link``, a ground plane with friction ``config.mu`` and one sphere per foot.  A spherical
foot (``robot.foot_radius`` > 0) is its sphere, centred on the foot frame.  A point foot gets a
POINT_FOOT_RADIUS sphere, also centred on the foot frame, and the plane is lowered by that
radius: the foot frame then touches the ground height exactly as the point foot does, whatever
the shank's orientation (a sphere raised by its radius in the foot body would move its contact
as the shank turns).

Controller: PlantSimulator's joint PD toward the interpolated targets plus the trajectory's
feed-forward efforts (without efforts, PlantSimulator's online feed-forward,
``feedforward.contact_feedforward`` on the robot's pinocchio model, loading the planned stance
or the current contacts), with the PD's velocity part implicit.  MuJoCo's implicitfast
integrator treats joint damping implicitly, so the damping is D = kd + dt kp (the end-of-step
PD of PlantSimulator, kp (q* - q - dt q'+) + kd (q'* - q'+)) and the applied joint force is the
clipped torque at the current rate plus D q': at q'+ = q' the net torque is the clipped one.
Measured on 3 chained cycles: the PD all explicit (no damping) made the default robot's joints
chatter (0.14 rad tracking error, tips, slips, a 31 mm slide; Solo-12 walked, environment.md
item 11 saw it diverge on longer strides); with D = kd, 0.004 rad and no event; the dt kp part
changes little (0.0042 rad) but keeps the controller PlantSimulator's.  ``torque`` reports what
acted, applied - D q'+.

Contacts are MuJoCo's (soft, pyramidal cone, condim 3), stiffened (CONTACT_SOLIMP,
CONTACT_TIME_CONSTANT_STEPS).  ``opt.noslip_iterations`` = NOSLIP_ITERATIONS: the noslip
post-solver removes most of the soft contacts' creep.  Measured on 3 chained cycles of each
robot's default command (test/test_mujoco_plant.py), the largest stance slide with 0 / 10
iterations: solo12 1.40 / 0.32 mm, default 3.17 / 0.79 mm, a1 3.60 / 3.70 mm (a1's slide
builds up over 0.25 s of its first cycle while its FR stance foot carries almost nothing, its
normal force touching 0 N, which noslip cannot hold); Solo-12 standing, pushed sideways at a
0.1 force ratio for 2 s: its feet slid 1.86 mm without, 0.03 mm with (these stiffened
contacts; environment.md item 11 saw 24.5 vs 0.1 mm with MuJoCo's default ones).
The noslip pass costs no measurable time: 0.19-0.20 s of wall time per simulated second for
each of the three robots with 10 iterations.

A foot comes into contact when MuJoCo's contact forces on its sphere over a step have a
normal component above CONTACT_FORCE of the weight, and leaves it when it has none and its
frame is higher than ``contact_tolerance`` above the ground.  Events: TOUCHDOWN / LIFTOFF on those
flags; TIP at a liftoff while the schedule has the foot in stance now and ``tip_grace`` later
(PlantSimulator's rule); SLIP when a stance foot's contact point has slid more than
SLIP_DISTANCE since its touchdown; FALL on PlantConfig's height and tilt limits.

``run`` tracks a whole trajectory; ``steps`` takes K steps from the current state (the
plant node's real-time loop), both through ``_run_steps``, so the same targets give the same
states either way; ``cancel`` cuts either short as in PlantSimulator.

Frames and units as ``simulator``: q, v in pinocchio's order and conventions (quaternion
x y z w; base velocity linear and angular in the base frame); MuJoCo's free joint holds the
quaternion w x y z and the linear velocity in world axes (angular in the body frame).
Forces [N] world axes, ground on robot; torques [N m]; time [s].
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import replace
from typing import Callable, Optional, Sequence

import mujoco
import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel
from .config import PlantConfig, default_gains
from .contact_schedule import ContactSchedule
from .events import (
    STATUS_DIVERGED,
    STATUS_FELL,
    STATUS_OK,
    STATUS_STOPPED,
    EventKind,
    PlantEvent,
)
from .feedforward import contact_feedforward
from .mujoco_model import (  # noqa: F401 - the model's constants, also read from here
    CONTACT_SOLIMP,
    CONTACT_TIME_CONSTANT_STEPS,
    NOSLIP_ITERATIONS,
    POINT_FOOT_RADIUS,
    mujoco_model,
)
from .outputs import PlantReport, PlantState
from .simulator import CANCEL_EVERY
from .targets import JointTrajectoryTarget
from .validation import float_array

SLIP_DISTANCE = 0.005
"""[m] a stance foot slips when its contact point has slid this far since its touchdown.
MuJoCo resolves friction (a tangential force beyond the cone slides the foot), so a slip is a
displacement, not PlantSimulator's force ratio; 5 mm is the issue's target for a stance foot's
slide, small beside a stride (0.14 m on Solo-12) and far above what the noslip solver leaves
(< 0.1 mm), so rolling noise never counts.  The slide integrates the velocity of the sphere's
material point at the contact (rolling moves the contact point without sliding it)."""

CONTACT_FORCE = 1e-4
"""[-] a foot is in contact when its normal force exceeds this fraction of the weight."""


class MujocoPlant:
    """Tracks joint trajectories in MuJoCo as ``PlantSimulator`` does in its own dynamics.

    Holds state (MuJoCo's MjData, the contact flags and each stance's slide); ``state`` returns
    it, ``reset`` sets it (the constructor: at q, v, time; default standing at rest at 0 s).
    ``run`` and ``steps`` share one step loop; ``cancel`` (a callable, optional) is asked every
    CANCEL_EVERY steps of either: True ends it with STATUS_STOPPED.  ``max_slide`` [m] (4):
    each foot's largest stance slide in the last ``run`` or ``steps``.

    plant_model (optional, PlantSimulator's): the pinocchio model whose dynamics MuJoCo
    integrates (model error: other masses, inertias, centres of mass, same joints and
    placements); the MuJoCo model is compiled from the URDF of ``robot`` with that model.  The
    kinematics, gains, feed-forward and thresholds (contact force, fall) stay ``robot``'s.
    """

    def __init__(
        self,
        robot: RobotModel,
        config: PlantConfig = PlantConfig(),
        q: Optional[np.ndarray] = None,
        v: Optional[np.ndarray] = None,
        time: float = 0.0,
        plant_model: Optional[pin.Model] = None,
    ):
        self.robot, self.config = robot, config
        self.cancel: Optional[Callable[[], bool]] = None
        plant = robot if plant_model is None else replace(robot, model=plant_model)
        self.model, self._names = mujoco_model(plant, config)
        self.data = mujoco.MjData(self.model)
        self.kp, self.kd = default_gains(robot, None if config.kp is None else config.kp)
        if config.kd is not None:
            self.kd = np.broadcast_to(np.asarray(config.kd, dtype=float).ravel(), (12,)).copy()
        self.effort_limit = np.asarray(robot.effort_limit, dtype=float).copy()
        m = self.model
        joints = [m.joint(name) for name in robot.joint_names]
        self._qadr = np.array([int(j.qposadr[0]) for j in joints])
        self._vadr = np.array([int(j.dofadr[0]) for j in joints])
        self._damping = self.kd + config.time_step * self.kp
        m.dof_damping[self._vadr] = self._damping
        m.dof_armature[self._vadr] = np.asarray(plant.model.armature)[6:]
        self._geoms = [m.geom(name).id for name in self._names]
        self._radius = float(m.geom_size[self._geoms[0], 0])
        self._iq = robot.joint_q_indices()
        # The robot's weight (the controller's thresholds), as PlantSimulator's slip force.
        self.weight = robot.total_mass * float(np.linalg.norm(m.opt.gravity))
        self._pin_data = robot.model.createData()  # the feed-forward's work buffer
        self._feet_ids = tuple(robot.foot_frame_ids)
        self._contact_height = config.ground_height + robot.foot_radius
        self._fall_height = config.fall_height_fraction * float(robot.q_standing[2])
        self._fall_cos = math.cos(config.fall_tilt)
        self.max_slide = np.zeros(4)
        self.reset(q, v, time)

    # --- conversions -----------------------------------------------------------------------
    def set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        """Write pinocchio's (q, v) into MuJoCo's qpos, qvel (and update the kinematics)."""
        d = self.data
        x, y, z, w = q[3:7]
        d.qpos[:3], d.qpos[3:7], d.qpos[self._qadr] = q[:3], (w, x, y, z), q[7:]
        rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
        d.qvel[:3], d.qvel[3:6], d.qvel[self._vadr] = rotation @ v[:3], v[3:6], v[6:]
        mujoco.mj_kinematics(self.model, d)

    def get_state(self) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo's qpos, qvel as pinocchio's (q, v)."""
        d = self.data
        w, x, y, z = d.qpos[3:7]
        q = np.concatenate([d.qpos[:3], (x, y, z, w), d.qpos[self._qadr]])
        rotation = pin.Quaternion(w, x, y, z).toRotationMatrix()
        v = np.concatenate([rotation.T @ d.qvel[:3], d.qvel[3:6], d.qvel[self._vadr]])
        return q, v

    def foot_positions(self) -> np.ndarray:
        """[m] (4 x 3, world) the foot frames (the spheres' centres) at the current kinematics."""
        return self.data.geom_xpos[self._geoms].copy()

    # --- state -----------------------------------------------------------------------------
    @property
    def state(self) -> PlantState:
        q, v = self.get_state()
        anchor = np.full((4, 3), np.nan)
        anchor[self._contact, :2] = self._anchor[self._contact]
        anchor[self._contact, 2] = self._contact_height
        return PlantState(
            time=float(self.data.time),
            q=q,
            v=v,
            contact=self._contact.copy(),
            anchor=anchor,
            slipping=self._slipped.copy(),
            fallen=self._fallen,
        )

    def reset(
        self, q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None, time: float = 0.0
    ) -> PlantState:
        """Start from (q, v) at ``time`` [s] (default: standing at rest at 0 s); feet within
        ``contact_tolerance`` of the ground are contacts.  No velocity projection: MuJoCo's
        soft contacts absorb a velocity into the ground."""
        nq, nv = self.robot.model.nq, self.robot.model.nv
        q = self.robot.q_standing.copy() if q is None else np.array(float_array(q, "q", (nq,)))
        v = np.zeros(nv) if v is None else np.array(float_array(v, "v", (nv,)))
        if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time):
            raise ValueError(f"time: must be a finite number, got {time!r}")
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-6:
            raise ValueError(f"q: the base quaternion q[3:7] must have unit norm, got {norm}")
        q[3:7] /= norm
        mujoco.mj_resetData(self.model, self.data)
        self.data.time = float(time)
        self.set_state(q, v)
        feet = self.foot_positions()
        self._contact = feet[:, 2] <= self._contact_height + self.config.contact_tolerance
        self._anchor = feet[:, :2].copy()
        self._slide = np.zeros((4, 2))
        self._slipped = np.zeros(4, dtype=bool)
        self._fallen = False
        return self.state

    # --- stepping --------------------------------------------------------------------------
    def _contacts(self) -> tuple[np.ndarray, np.ndarray]:
        """(forces [N] 4 x 3 world, ground on robot; contact-point slide velocity [m/s] 4 x 2)
        of the step just taken (MuJoCo's contacts at its start)."""
        m, d = self.model, self.data
        forces, slide = np.zeros((4, 3)), np.zeros((4, 2))
        result = np.zeros(6)
        for i in range(d.ncon):
            contact = d.contact[i]
            for sign, geom in ((-1.0, contact.geom1), (1.0, contact.geom2)):
                if geom in self._geoms:  # geom1 pushes geom2 along the normal
                    mujoco.mj_contactForce(m, d, i, result)
                    leg = self._geoms.index(geom)
                    forces[leg] += sign * (contact.frame.reshape(3, 3).T @ result[:3])
        for leg, geom in enumerate(self._geoms):
            if forces[leg, 2] > 0.0:
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, geom, result, 0)
                # material point at -r z: v + w x (-r z) = v + r (-w_y, w_x, 0)
                slide[leg] = result[3:5] + self._radius * np.array([-result[1], result[0]])
        return forces, slide

    def _fall_check(self, q: np.ndarray) -> Optional[tuple[str, float]]:
        """(detail, value) of a fall at q (PlantSimulator's limits), or None."""
        height = float(q[2]) - self.config.ground_height
        if height < self._fall_height:
            return f"base height {height:.4f} m, below {self._fall_height:.4f} m", height
        cos_tilt = 1.0 - 2.0 * (q[3] * q[3] + q[4] * q[4])
        if cos_tilt < self._fall_cos:
            tilt = math.acos(max(-1.0, cos_tilt))
            return f"base tilt {tilt:.3f} rad above {self.config.fall_tilt:.3f} rad", tilt
        return None

    def feedforward_torque(
        self, q: np.ndarray, v: np.ndarray, joint_acceleration: np.ndarray, stance: Sequence[bool]
    ) -> np.ndarray:
        """Joint torques [N m] (12) that produce ``joint_acceleration`` [rad/s^2] (12) at (q, v)
        with the ``stance`` feet (4 bool) fixed on the ground: ``PlantSimulator``'s, i.e.
        ``feedforward.contact_feedforward`` on the robot's (the controller's) pinocchio model."""
        return contact_feedforward(
            self.robot.model,
            self._pin_data,
            self._feet_ids,
            q,
            v,
            joint_acceleration,
            stance,
            self._contact_height,
            self.config.feedforward_min_share,
        )

    # --- stepping --------------------------------------------------------------------------
    def steps(
        self,
        target_joint_q: np.ndarray,
        target_joint_v: np.ndarray,
        target_joint_a: np.ndarray,
        planned_stance: Optional[np.ndarray] = None,
        effort: Optional[np.ndarray] = None,
        base_force: Optional[np.ndarray] = None,
    ) -> PlantReport:
        """``PlantSimulator.steps``: K consecutive steps from the current state toward the
        joint targets for the end of each step (K x 12 each: [rad], [rad/s], [rad/s^2]);
        planned_stance K x 4 (the online feed-forward's load and the stance a liftoff is a tip
        against), effort K x 12 [N m] (instead of the online feed-forward), base_force K x 3
        [N] (world, at the root-joint origin), each optional; the report of the steps taken
        (fewer than K after a fall, or when ``cancel`` stops them)."""
        target_q = float_array(target_joint_q, "target_joint_q", (None, 12))
        count = len(target_q)
        target_v = float_array(target_joint_v, "target_joint_v", (count, 12))
        target_a = float_array(target_joint_a, "target_joint_a", (count, 12))
        planned = None
        if planned_stance is not None:
            planned = np.asarray(planned_stance)
            if planned.shape != (count, 4):
                raise ValueError(
                    f"planned_stance: expected {count} x 4 booleans, got shape {planned.shape}"
                )
            planned = planned.astype(bool)
        efforts = None if effort is None else float_array(effort, "effort", (count, 12))
        pushes = None
        if base_force is not None:
            pushes = float_array(base_force, "base_force", (count, 3))
        t0 = float(self.data.time)
        ends = t0 + self.config.time_step * np.arange(1, count + 1)
        return self._run_steps(
            ends, target_q, target_v, target_a, efforts, planned, planned, pushes, self.state
        )

    def run(
        self,
        trajectory: JointTrajectoryTarget,
        schedule: Optional[ContactSchedule] = None,
        initial_q: Optional[np.ndarray] = None,
        initial_v: Optional[np.ndarray] = None,
        base_force: Optional[Callable[[float], Sequence[float]]] = None,
    ) -> PlantReport:
        """Track ``trajectory`` from its first to its last sample time (or until a fall, or
        until ``cancel`` stops it), with ``PlantSimulator.run``'s initial state,
        interpolation, schedule and base-force rules."""
        trajectory = trajectory.for_robot(self.robot)
        if schedule is not None and not isinstance(schedule, ContactSchedule):
            raise ValueError(
                f"schedule: expected a ContactSchedule, got {type(schedule).__name__}"
            )
        config, dt = self.config, self.config.time_step
        t0, t1 = float(trajectory.time[0]), float(trajectory.time[-1])
        if initial_q is None:
            initial_q = self.robot.q_standing.copy()
            initial_q[self._iq] = trajectory.positions[0]
            self.set_state(initial_q, np.zeros(self.robot.model.nv))
            initial_q[2] -= self.foot_positions()[:, 2].min() - self._contact_height
        if initial_v is None:
            initial_v = np.zeros(self.robot.model.nv)
            initial_v[6:] = trajectory.velocities[0]
        start = self.reset(initial_q, initial_v, t0)
        count = int(math.floor((t1 - t0) / dt + 1e-9))
        ends = t0 + dt * np.arange(1, count + 1)
        target_q, target_v, target_a, efforts = trajectory.sample(ends, config.interpolation)
        planned = tip_planned = None
        if schedule is not None:
            middle = ends - 0.5 * dt
            planned = schedule.stance_at(middle)
            tip_planned = planned & schedule.stance_at(middle + config.tip_grace)
        pushes = None
        if base_force is not None:
            pushes = np.array(
                [float_array(base_force(t), "base_force", (3,)) for t in ends - 0.5 * dt]
            ).reshape(count, 3)
        return self._run_steps(
            ends, target_q, target_v, target_a, efforts, planned, tip_planned, pushes, start
        )

    def _run_steps(
        self,
        ends: np.ndarray,
        target_q: np.ndarray,
        target_v: np.ndarray,
        target_a: np.ndarray,
        efforts: Optional[np.ndarray],
        planned: Optional[np.ndarray],
        tip_planned: Optional[np.ndarray],
        pushes: Optional[np.ndarray],
        start: PlantState,
    ) -> PlantReport:
        """The step loop of ``run`` and ``steps``: step k ends at ``ends[k]`` toward row k of
        the targets (K x 12), with row k of efforts (K x 12; None: the online feed-forward),
        planned (K x 4: its load; None: the current contacts), tip_planned (K x 4; None: no
        tips) and pushes (K x 3 [N]; None: no force), from the current state (``start``)."""
        config, dt = self.config, self.config.time_step
        count = len(ends)
        online = efforts is None and config.feedforward
        if efforts is None or not config.feedforward:
            efforts = np.zeros((count, 12))
        m, d = self.model, self.data
        kp, kd, damping, limit = self.kp, self.kd, self._damping, self.effort_limit
        qadr, vadr = self._qadr, self._vadr
        touching = self._contact_height + config.contact_tolerance
        rows: dict[str, list] = {key: [] for key in ("time", "q", "v", "torque", "f", "c", "p")}
        cops: list = []
        events: list[PlantEvent] = []
        self.max_slide = np.zeros(4)
        status, reason = STATUS_OK, "ran to the end of the trajectory"
        cancel = self.cancel
        q, v = start.q, start.v
        wall = _time.perf_counter()
        for k in range(count):
            joint_q, joint_v = d.qpos[qadr], d.qvel[vadr]
            torque = kp * (target_q[k] - joint_q - dt * joint_v) + kd * (target_v[k] - joint_v)
            if online:
                stance = self._contact if planned is None else planned[k]
                torque += self.feedforward_torque(q, v, target_a[k], stance)
            torque = np.clip(torque + efforts[k], -limit, limit)
            d.qfrc_applied[:] = 0.0
            d.qfrc_applied[vadr] = torque + damping * joint_v
            if pushes is not None:
                # A force at the root-joint origin: the free joint's world translation forces.
                d.qfrc_applied[:3] = pushes[k]
            mujoco.mj_step(m, d)
            forces, slide = self._contacts()
            mujoco.mj_kinematics(m, d)
            feet = self.foot_positions()
            t = float(ends[k])
            d.time = t
            # On: a contact force; off: none, with the foot above the ground (a foot resting
            # on the ground with no force yet, as at a reset, stays a contact).
            contact = (forces[:, 2] > CONTACT_FORCE * self.weight) | (
                self._contact & (feet[:, 2] <= touching)
            )
            for leg in range(4):
                if contact[leg] and not self._contact[leg]:
                    self._anchor[leg], self._slide[leg], self._slipped[leg] = feet[leg, :2], 0, 0
                    events.append(PlantEvent(EventKind.TOUCHDOWN, t, leg, "contact force on"))
                elif self._contact[leg] and not contact[leg]:
                    events.append(PlantEvent(EventKind.LIFTOFF, t, leg, "no contact force"))
                    if tip_planned is not None and tip_planned[k, leg]:
                        events.append(
                            PlantEvent(EventKind.TIP, t, leg, "lifted in planned stance", 0.0)
                        )
                if contact[leg]:
                    self._slide[leg] += dt * slide[leg]
                    distance = float(np.hypot(*self._slide[leg]))
                    self.max_slide[leg] = max(self.max_slide[leg], distance)
                    if distance > SLIP_DISTANCE and not self._slipped[leg]:
                        self._slipped[leg] = True
                        detail = f"slid {distance * 1e3:.2f} mm in stance"
                        events.append(PlantEvent(EventKind.SLIP, t, leg, detail, distance))
            self._contact = contact
            q, v = self.get_state()
            normal = np.maximum(forces[:, 2], 0.0)
            cop = np.full(2, np.nan)
            if normal.sum() > 0.0:
                cop = normal @ feet[:, :2] / normal.sum()
            acted = d.qfrc_applied[vadr] - damping * d.qvel[vadr]
            for key, value in zip(rows, (t, q, v, acted, forces, contact, feet)):
                rows[key].append(value)
            cops.append(cop)
            if not (np.isfinite(q).all() and np.isfinite(v).all()) or d.warning[
                mujoco.mjtWarning.mjWARN_BADQACC
            ].number:
                status, reason = STATUS_DIVERGED, f"the state became non-finite at t = {t:.4f} s"
                break
            fall = None if self._fallen else self._fall_check(q)
            if fall is not None:
                self._fallen = True
                events.append(PlantEvent(EventKind.FALL, t, None, *fall))
            if self._fallen:  # now, or before these steps (then one step, as PlantSimulator)
                detail = "" if fall is None else fall[0]
                status, reason = STATUS_FELL, f"fell at t = {t:.4f} s: {detail}"
                break
            if cancel is not None and k % CANCEL_EVERY == CANCEL_EVERY - 1 and cancel():
                status, reason = STATUS_STOPPED, f"stopped at t = {t:.4f} s"
                break
        done = len(rows["time"])
        return PlantReport(
            time=np.array(rows["time"], dtype=float).reshape(done),
            q=np.array(rows["q"]).reshape(done, -1),
            v=np.array(rows["v"]).reshape(done, -1),
            torque=np.array(rows["torque"]).reshape(done, 12),
            contact_force=np.array(rows["f"]).reshape(done, 4, 3),
            contact=np.array(rows["c"], dtype=bool).reshape(done, 4),
            foot_position=np.array(rows["p"]).reshape(done, 4, 3),
            cop=np.array(cops).reshape(done, 2),
            events=tuple(events),
            status=status,
            reason=reason,
            initial_time=float(start.time),
            initial_q=start.q,
            initial_v=start.v,
            wall_time=_time.perf_counter() - wall,
        )
