"""The plant: the quadruped's rigid-body dynamics under joint PD control, with point-foot contacts.

This is the paper's simulation model (section 3-1, eq. 10-11, and 3-2): the equation of motion

    D(q) q'' + C(q, q') q' + g(q) = S^T tau + J_c(q)^T lambda

with the feet that touch the ground held by 3D point-contact constraints J_c q'' + J_c' q' = 0
(the constraint forces lambda are eliminated, as in eq. 11, by pinocchio's ``constraintDynamics``)
and the joint torques tau from a PD controller on the planned joint trajectory (section 3-2),
plus an inverse-dynamics feed-forward torque.

Contacts follow the physics, not the plan (an active-set model of unilateral contacts):

- a foot in contact is held at its anchor point on the ground (a sticking contact; Baumgarte
  stabilisation pulls it back when the discrete integration lets it drift);
- a contact whose normal force would be negative is released, and the step is solved again
  without it (the most negative one first, until every normal force is >= 0);
- a free foot that reaches the ground while moving down becomes a contact (its anchor is the
  touchdown point on the ground) and an inelastic impact (``impulseDynamics``, restitution 0)
  sets its velocity to zero; contacts whose impulse would pull are released and the impact is
  solved again.

Friction is not enforced: a contact sticks whatever its tangential force, and a tangential
force beyond the friction cone (|f_t| > mu f_n) is reported as a ``slip`` event.

Integration is semi-implicit Euler: v+ = v + dt q'', q+ = integrate(q, dt v+) on the
configuration manifold (the free-flyer's quaternion), at ``PlantConfig.time_step``.

Frames and units: world frame (REP 103, z up, ground plane z = ``ground_height``); q and v
in pinocchio's order (base position [m], base quaternion x y z w, 12 joint angles [rad];
base linear and angular velocity in the base frame, 12 joint rates [rad/s]); forces [N] in
world axes, acting on the robot; torques [N m]; time [s].  Legs in ``LEG_NAMES`` order
(lf, rf, lh, rh).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass, field, replace
from enum import Enum
from typing import Any, Optional, Sequence

import numpy as np
import pinocchio as pin

from .robot_model import RobotModel
from .robot_spec import LEG_NAMES

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

STATUS_OK = "ok"
STATUS_FELL = "fell"
STATUS_DIVERGED = "diverged"


# --- events --------------------------------------------------------------------------------

class EventKind(str, Enum):
    """What happened.  A str enum, so ``event.kind == "tip"`` works."""

    TIP = "tip"              # a foot left the ground while the plan has it in stance
    SLIP = "slip"            # a contact's tangential force left the friction cone (onset)
    FALL = "fall"            # base height or tilt past the limit; ends a run
    LIFTOFF = "liftoff"      # a contact was released (normal force or impulse would pull)
    TOUCHDOWN = "touchdown"  # a free foot reached the ground and became a contact


@dataclass(frozen=True)
class PlantEvent:
    """One event: its kind, time [s] (the end of the step in which it happened), the leg
    (index into LEG_NAMES, None for whole-robot events such as a fall) and a human-readable
    detail with the numbers that triggered it."""

    kind: EventKind
    time: float
    leg: Optional[int]
    detail: str

    @property
    def leg_name(self) -> Optional[str]:
        """The leg's name (lf, rf, lh, rh), or None."""
        return None if self.leg is None else LEG_NAMES[self.leg]


# --- configuration -------------------------------------------------------------------------

@dataclass(frozen=True)
class PlantConfig:
    """Settings of the plant simulator.

    time_step [s]: integration step (1 kHz by default).
    kp [N m/rad], kd [N m s/rad]: joint PD gains, one number for all joints or 12 (in the
    robot's joint order).  None: scaled to the robot (see ``default_gains``): kp = 4 m g h with
    m the total mass, g gravity and h the standing base height (the torque of the robot's
    weight acting at its standing height, 4x per radian); kd per joint critically damps the
    joint's own inertia (the inverse of the joint's diagonal entry of D^-1 when standing):
    kd_j = 2 sqrt(kp I_j).
    feedforward: add the inverse-dynamics torque of the target motion (contact-consistent,
    see ``PlantSimulator.feedforward_torque``) to the PD torque.
    mu [-]: friction coefficient, for slip detection.
    slip_tolerance [-]: a contact slips when |f_t| > mu f_n + slip_tolerance m g (the
    tolerance keeps a foot being unloaded, whose tiny forces have any ratio, from counting).
    fall_height_fraction [-]: a fall is the base (root joint origin) lower above the ground
    than this fraction of its standing height; fall_tilt [rad]: or the base z axis tilted
    more than this from the vertical.
    baumgarte_kp [1/s^2], baumgarte_kd [1/s]: contact position and velocity corrector gains
    (the contact acceleration is driven to -kp e - kd e' instead of 0).
    ground_height [m]: height of the flat ground.
    contact_tolerance [m]: at ``reset``, feet lower than ground_height + this are contacts.
    interpolation: "hermite" (cubic Hermite on positions and velocities; accelerations
    linear) or "linear" (everything linear) between trajectory samples in ``run``.
    """

    time_step: float = 0.001
    kp: Optional[float | Sequence[float]] = None
    kd: Optional[float | Sequence[float]] = None
    feedforward: bool = True
    mu: float = 0.8
    slip_tolerance: float = 0.01
    fall_height_fraction: float = 0.5
    fall_tilt: float = 0.5
    baumgarte_kp: float = 2500.0
    baumgarte_kd: float = 100.0
    ground_height: float = 0.0
    contact_tolerance: float = 1e-4
    interpolation: str = "hermite"

    def __post_init__(self) -> None:
        positive = ("time_step", "fall_height_fraction", "fall_tilt")
        non_negative = ("mu", "slip_tolerance", "baumgarte_kp", "baumgarte_kd", "contact_tolerance")
        for name in positive + non_negative + ("ground_height",):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name}: must be a finite number, got {value!r}")
            if name in positive and value <= 0.0:
                raise ValueError(f"{name}: must be positive, got {value}")
            if name in non_negative and value < 0.0:
                raise ValueError(f"{name}: must be >= 0, got {value}")
        if self.fall_height_fraction >= 1.0:
            raise ValueError(f"fall_height_fraction: must be below 1, got {self.fall_height_fraction}")
        if self.interpolation not in ("hermite", "linear"):
            raise ValueError(f"interpolation: expected 'hermite' or 'linear', got {self.interpolation!r}")
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if value is None:
                continue
            gains = np.atleast_1d(np.asarray(value, dtype=float))
            if gains.shape not in ((1,), (12,)) or not np.all(np.isfinite(gains)) or np.any(gains < 0):
                raise ValueError(f"{name}: expected one or 12 finite numbers >= 0, got {value!r}")


def joint_own_inertia(robot: RobotModel) -> np.ndarray:
    """Each joint's own inertia [kg m^2] (12) when standing: 1 / (D^-1)_jj, the inertia a
    torque on joint j alone meets when everything else (base included) is free."""
    model = robot.model
    inertia_matrix = pin.crba(model, model.createData(), robot.q_standing)
    inertia_matrix = np.triu(inertia_matrix) + np.triu(inertia_matrix, 1).T
    joint_v = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
    return 1.0 / np.diag(np.linalg.inv(inertia_matrix))[joint_v]


def default_gains(robot: RobotModel, kp: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
    """(kp [N m/rad], kd [N m s/rad]) per joint (12), scaled to the robot (see PlantConfig);
    kd for a given kp when kp is passed."""
    if kp is None:
        gravity = float(np.linalg.norm(robot.model.gravity.linear))
        kp = np.full(12, 4.0 * robot.total_mass * gravity * float(robot.q_standing[2]))
    return kp, 2.0 * np.sqrt(kp * joint_own_inertia(robot))


# --- inputs --------------------------------------------------------------------------------

def _float_array(value: Any, name: str, shape: tuple[Optional[int], ...]) -> np.ndarray:
    """``value`` as a finite float array of the given shape (None: any length); else ValueError."""
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name}: must be numeric ({error})") from None
    if array.ndim != len(shape) or any(want is not None and got != want
                                       for got, want in zip(array.shape, shape)):
        expected = " x ".join("N" if s is None else str(s) for s in shape)
        raise ValueError(f"{name}: expected shape {expected}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name}: must contain only finite values")
    array.flags.writeable = False
    return array


def _sample_times(value: Any, name: str) -> np.ndarray:
    times = _float_array(value, name, (None,))
    if times.shape[0] < 2:
        raise ValueError(f"{name}: need at least 2 samples, got {times.shape[0]}")
    if np.any(np.diff(times) <= 0.0):
        first = int(np.argmax(np.diff(times) <= 0.0))
        raise ValueError(f"{name}: must be strictly increasing; sample {first + 1} "
                         f"({times[first + 1]}) follows {times[first]}")
    return times


@dataclass(frozen=True, eq=False)
class JointTrajectoryTarget:
    """A sampled joint trajectory to track.

    time [s] (N, strictly increasing); joint_names (J unique names); positions [rad],
    velocities [rad/s], accelerations [rad/s^2] (N x J, columns in joint_names order).
    All finite; read-only once built.  ``for_robot`` reorders the columns by name into a
    robot's joint order.  eq=False: numpy fields have no field-wise equality.
    """

    time: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray

    def __post_init__(self) -> None:
        times = _sample_times(self.time, "time")
        names = self.joint_names
        if isinstance(names, str) or not all(isinstance(n, str) for n in names):
            raise ValueError(f"joint_names: expected a sequence of strings, got {names!r}")
        names = tuple(names)
        if len(set(names)) != len(names):
            raise ValueError(f"joint_names: repeated names in {list(names)}")
        count = times.shape[0]
        object.__setattr__(self, "time", times)
        object.__setattr__(self, "joint_names", names)
        for name in ("positions", "velocities", "accelerations"):
            object.__setattr__(self, name, _float_array(getattr(self, name), name, (count, len(names))))

    def for_robot(self, robot: RobotModel) -> "JointTrajectoryTarget":
        """The same trajectory with its columns in ``robot.joint_names`` order.

        Raises ValueError (field joint_names) unless the names are the robot's, as a set.
        """
        wanted = tuple(robot.joint_names)
        if set(self.joint_names) != set(wanted):
            missing = sorted(set(wanted) - set(self.joint_names))
            unknown = sorted(set(self.joint_names) - set(wanted))
            raise ValueError(f"joint_names: must be the joints of robot {robot.name!r}; "
                             f"missing {missing}, unknown {unknown}")
        order = [self.joint_names.index(name) for name in wanted]
        return JointTrajectoryTarget(self.time, wanted, self.positions[:, order],
                                     self.velocities[:, order], self.accelerations[:, order])

    @classmethod
    def from_motion(cls, robot: RobotModel, motion: Any) -> "JointTrajectoryTarget":
        """The joint part of a ``motion.WholeBodyMotion`` (time, q N x nq, v and a N x nv)."""
        iq = robot.joint_q_indices()
        iv = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
        return cls(np.asarray(motion.time), tuple(robot.joint_names), np.asarray(motion.q)[:, iq],
                   np.asarray(motion.v)[:, iv], np.asarray(motion.a)[:, iv])

    def sample(self, times: np.ndarray, method: str = "hermite") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(positions, velocities, accelerations) at ``times`` [s] (M x J each), clamped to the
        trajectory's time span.  "hermite": cubic Hermite through positions and velocities
        (velocity = its derivative), accelerations linear; "linear": all linear."""
        t = np.clip(np.asarray(times, dtype=float), self.time[0], self.time[-1])
        index = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 2)
        t0, t1 = self.time[index], self.time[index + 1]
        h = (t1 - t0)[:, None]
        s = ((t - t0) / (t1 - t0))[:, None]
        p0, p1 = self.positions[index], self.positions[index + 1]
        v0, v1 = self.velocities[index], self.velocities[index + 1]
        a0, a1 = self.accelerations[index], self.accelerations[index + 1]
        accelerations = a0 + s * (a1 - a0)
        if method == "linear":
            return p0 + s * (p1 - p0), v0 + s * (v1 - v0), accelerations
        s2, s3 = s * s, s * s * s
        positions = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0
                     + (3 * s2 - 2 * s3) * p1 + (s3 - s2) * h * v1)
        velocities = (((6 * s2 - 6 * s) * p0 + (6 * s - 6 * s2) * p1) / h
                      + (3 * s2 - 4 * s + 1) * v0 + (3 * s2 - 2 * s) * v1)
        return positions, velocities, accelerations


@dataclass(frozen=True, eq=False)
class ContactSchedule:
    """The planned stance of each foot: time [s] (N, strictly increasing) and stance (N x 4
    bool, LEG_NAMES order), e.g. a plan's ``samples.time`` and ``samples.stance``.

    Between samples a foot counts as planned stance only when both neighbouring samples say
    so: a transition interval counts as swing, so a foot released anywhere inside the interval
    of a planned liftoff (whose exact time the samples do not hold) is not a tip.  Before the
    first sample the first row holds, after the last the last row.
    """

    time: np.ndarray
    stance: np.ndarray

    def __post_init__(self) -> None:
        times = _sample_times(self.time, "time")
        stance = np.array(self.stance)
        if stance.shape != (times.shape[0], 4):
            raise ValueError(f"stance: expected shape {times.shape[0]} x 4, got {stance.shape}")
        if stance.dtype != bool:
            if not np.all(np.isin(stance, (0, 1))):
                raise ValueError("stance: must be booleans (or 0/1)")
            stance = stance.astype(bool)
        stance.flags.writeable = False
        object.__setattr__(self, "time", times)
        object.__setattr__(self, "stance", stance)

    @classmethod
    def from_samples(cls, samples: Any) -> "ContactSchedule":
        """From a ``gait.SampledCycle`` (or anything with .time and .stance)."""
        return cls(np.asarray(samples.time), np.asarray(samples.stance))

    def stance_at(self, times: np.ndarray) -> np.ndarray:
        """Planned stance (M x 4 bool) at ``times`` [s] (M)."""
        t = np.asarray(times, dtype=float)
        after = np.searchsorted(self.time, t, side="left")      # first sample at or after t
        before = np.searchsorted(self.time, t, side="right") - 1  # last sample at or before t
        last = len(self.time) - 1
        return self.stance[np.clip(before, 0, last)] & self.stance[np.clip(after, 0, last)]


# --- state and outputs ---------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class PlantState:
    """The simulator's whole state (a snapshot; arrays are copies).

    time [s]; q (nq), v (nv): configuration and velocity; contact (4 bool): feet held by a
    contact; anchor [m] (4 x 3, world): each contact's point on the ground (nan for free
    feet); slipping (4 bool): contacts currently outside the friction cone (so a slip is
    reported once, at its onset); fallen: a fall has been detected.
    """

    time: float
    q: np.ndarray
    v: np.ndarray
    contact: np.ndarray
    anchor: np.ndarray
    slipping: np.ndarray
    fallen: bool


@dataclass(frozen=True, eq=False)
class PlantStep:
    """The outcome of one step from time - time_step to ``time`` [s].

    q (nq), v (nv): state at ``time``.  torque [N m] (12, joint order): the applied (clipped)
    joint torque over the step.  contact_force [N] (4 x 3, world axes, on the robot): each
    foot's constraint force over the step (zero for feet not in contact then, including a
    foot released in the step or touching down at its end).  contact (4 bool): feet in contact
    at ``time``.  foot_position [m] (4 x 3, world) at ``time``.  cop [m] (2): centre of
    pressure of the contact forces, sum f_z p / sum f_z over the loaded contact points
    (nan, nan without contact force).  events: what happened in the step.  status: "ok",
    "fell" (a fall was detected, now or before) or "diverged" (the state became non-finite).
    """

    time: float
    q: np.ndarray
    v: np.ndarray
    torque: np.ndarray
    contact_force: np.ndarray
    contact: np.ndarray
    foot_position: np.ndarray
    cop: np.ndarray
    events: tuple[PlantEvent, ...]
    status: str


@dataclass(frozen=True, eq=False)
class PlantReport:
    """A run: one row per step (K steps; the fields of PlantStep stacked: time K, q K x nq,
    v K x nv, torque K x 12, contact_force K x 4 x 3, contact K x 4, foot_position K x 4 x 3,
    cop K x 2), the initial state (initial_time [s], initial_q, initial_v, after the reset's
    contact projection), all events in time order, the final status ("ok", "fell",
    "diverged") with a reason, and the wall-clock time [s] the steps took."""

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    torque: np.ndarray
    contact_force: np.ndarray
    contact: np.ndarray
    foot_position: np.ndarray
    cop: np.ndarray
    events: tuple[PlantEvent, ...]
    status: str
    reason: str
    initial_time: float
    initial_q: np.ndarray
    initial_v: np.ndarray
    wall_time: float = 0.0

    def events_of(self, kind: str | EventKind) -> tuple[PlantEvent, ...]:
        """The events of one kind."""
        return tuple(e for e in self.events if e.kind == kind)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        simulated = float(self.time[-1] - self.initial_time) if len(self.time) else 0.0
        return simulated / self.wall_time if self.wall_time > 0 else math.inf


# --- the simulator -------------------------------------------------------------------------

@dataclass
class _ContactSet:
    """pinocchio's constraint models and data for one set of contact feet (a bitmask)."""

    legs: tuple[int, ...]
    models: Any
    datas: Any
    data: pin.Data


class PlantSimulator:
    """Integrates the quadruped's dynamics under joint PD (+ feed-forward) control.

    The simulator holds state because it integrates an ODE with a hybrid part: each step
    advances (time, q, v) from the previous values, and the contact set with its anchor
    points (where each stuck foot was put down) depends on the whole history.  That state is
    explicit: ``state`` returns it, ``reset`` sets it, and nothing else persists between
    steps.  pinocchio work buffers (Data objects, one per contact set met) are caches only.
    """

    def __init__(self, robot: RobotModel, config: PlantConfig = PlantConfig(),
                 q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None,
                 time: float = 0.0):
        self.robot = robot
        self.config = config
        self.model = robot.model
        self._data = self.model.createData()
        kp = None if config.kp is None else np.broadcast_to(
            np.asarray(config.kp, dtype=float), (12,)).copy()
        self.kp, self.kd = default_gains(robot, kp)
        if config.kd is not None:
            self.kd = np.broadcast_to(np.asarray(config.kd, dtype=float), (12,)).copy()
        self.effort_limit = np.asarray(robot.effort_limit, dtype=float).copy()
        self.mass = robot.total_mass
        self.gravity = float(np.linalg.norm(self.model.gravity.linear))
        self._iq = robot.joint_q_indices()
        self._iv = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
        if not np.array_equal(self._iv, np.arange(6, 18)):
            raise ValueError("robot: expected the 12 joints right after the free-flyer (v 6..17)")
        self._feet_ids = tuple(robot.foot_frame_ids)
        self._foot_joint = tuple(self.model.frames[f].parentJoint for f in self._feet_ids)
        self._foot_placement = tuple(self.model.frames[f].placement.copy() for f in self._feet_ids)
        self._sets: dict[int, _ContactSet] = {}
        self._prox = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)
        # q_standing has its feet on z = 0: its base z is the standing height above ground.
        self._standing_height = float(robot.q_standing[2])
        self._slip_force = config.slip_tolerance * self.mass * self.gravity
        self.reset(q, v, time)

    # --- state -----------------------------------------------------------------------------
    @property
    def state(self) -> PlantState:
        """A snapshot of the simulator's state."""
        return PlantState(time=self._time, q=self._q.copy(), v=self._v.copy(),
                          contact=self._contact.copy(), anchor=self._anchor.copy(),
                          slipping=self._slipping.copy(), fallen=self._fallen)

    def reset(self, q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None,
              time: float = 0.0) -> PlantState:
        """Start from (q, v) at ``time`` [s] (default: standing at rest).

        Feet within ``contact_tolerance`` of the ground (or below it) become contacts anchored
        at their ground projection; v is then projected onto those contacts by an inelastic
        impact, so that a v which moves a contact foot does not start the run with a violated
        constraint.  Raises ValueError naming q, v or time for bad input.
        """
        model = self.model
        q = self.robot.q_standing.copy() if q is None else _float_array(q, "q", (model.nq,)).copy()
        v = np.zeros(model.nv) if v is None else _float_array(v, "v", (model.nv,)).copy()
        if not math.isfinite(time):
            raise ValueError(f"time: must be finite, got {time}")
        norm = np.linalg.norm(q[3:7])
        if abs(norm - 1.0) > 1e-6:
            raise ValueError(f"q: the base quaternion q[3:7] must have unit norm, got {norm}")
        q[3:7] /= norm
        self._q, self._v, self._time = q, v, float(time)
        self._fallen = False
        self._slipping = np.zeros(4, dtype=bool)
        self._contact = np.zeros(4, dtype=bool)
        self._anchor = np.full((4, 3), np.nan)
        feet = self._foot_positions(q)
        ground = self.config.ground_height
        for leg in range(4):
            if feet[leg, 2] <= ground + self.config.contact_tolerance:
                self._add_contact(leg, feet[leg])
        if self._contact.any():
            self._v, _, _ = self._impact(self._q, self._v, self._mask(), 0)
        self._feet = self._foot_positions(self._q)
        return self.state

    # --- contact bookkeeping ---------------------------------------------------------------
    def _mask(self, contact: Optional[np.ndarray] = None) -> int:
        contact = self._contact if contact is None else contact
        return int(sum(1 << leg for leg in range(4) if contact[leg]))

    def _contact_set(self, mask: int) -> _ContactSet:
        entry = self._sets.get(mask)
        if entry is None:
            legs = tuple(leg for leg in range(4) if mask >> leg & 1)
            models = pin.StdVec_RigidConstraintModel()
            datas = pin.StdVec_RigidConstraintData()
            corrector = pin.BaumgarteCorrectorParameters(self.config.baumgarte_kp,
                                                         self.config.baumgarte_kd)
            for leg in legs:
                anchor = pin.SE3(np.eye(3), self._anchor[leg].copy())
                constraint = pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_3D, self.model, self._foot_joint[leg],
                    self._foot_placement[leg], 0, anchor, _LWA)
                constraint.setBaumgarteCorrectorParameters(corrector)
                models.append(constraint)
            for constraint in models:
                datas.append(constraint.createData())
            data = self.model.createData()
            pin.initConstraintDynamics(self.model, data, models, datas)
            entry = _ContactSet(legs, models, datas, data)
            self._sets[mask] = entry
        return entry

    def _add_contact(self, leg: int, foot: np.ndarray) -> None:
        point = np.array([foot[0], foot[1], self.config.ground_height])
        self._contact[leg] = True
        self._anchor[leg] = point
        # Cached sets that hold this leg must see the new anchor.
        for mask, entry in self._sets.items():
            if mask >> leg & 1:
                entry.models[entry.legs.index(leg)].joint2_placement = pin.SE3(np.eye(3), point.copy())

    def _release(self, leg: int) -> None:
        self._contact[leg] = False
        self._anchor[leg] = np.nan
        self._slipping[leg] = False

    def _foot_positions(self, q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(self.model, self._data, q)
        return np.array([self._data.oMf[f].translation for f in self._feet_ids])

    # --- dynamics pieces -------------------------------------------------------------------
    def _solve(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray,
               mask: int) -> tuple[np.ndarray, np.ndarray, int, list[tuple[int, float]]]:
        """Constrained forward dynamics with the active-set release of pulling contacts.

        Returns (q'', forces 4 x 3, final mask, released [(leg, normal force it would have)]).
        """
        released: list[tuple[int, float]] = []
        forces = np.zeros((4, 3))
        while True:
            if mask == 0:
                return pin.aba(self.model, self._data, q, v, tau), forces, mask, released
            entry = self._contact_set(mask)
            acceleration = pin.constraintDynamics(self.model, entry.data, q, v, tau,
                                                  entry.models, entry.datas)
            lam = entry.data.lambda_c.reshape(-1, 3)
            worst = int(np.argmin(lam[:, 2]))
            if lam[worst, 2] < 0.0:
                leg = entry.legs[worst]
                released.append((leg, float(lam[worst, 2])))
                mask &= ~(1 << leg)
                continue
            forces[list(entry.legs)] = lam
            return acceleration, forces, mask, released

    def _impact(self, q: np.ndarray, v: np.ndarray, mask: int,
                landing: int) -> tuple[np.ndarray, int, list[tuple[int, float]]]:
        """Inelastic impact on the contacts of ``mask``: every contact's velocity becomes zero.

        Only the feet of ``landing`` (a bitmask within ``mask``) may be dropped: one whose
        normal impulse would pull is not landing after all, and the impact is solved again
        without it.  Feet already in contact stay (a pulling impulse on them is a rounding-
        level effect of the landing foot; whether they stay loaded is the next step's force
        check).  Returns (v after, final mask, dropped [(leg, impulse N s)]).
        """
        dropped: list[tuple[int, float]] = []
        while mask:
            entry = self._contact_set(mask)
            after = pin.impulseDynamics(self.model, entry.data, q, v, entry.models, entry.datas,
                                        0.0, self._prox)
            impulse = entry.data.impulse_c.reshape(-1, 3)[:, 2]
            candidates = [i for i, leg in enumerate(entry.legs) if landing >> leg & 1]
            if candidates:
                worst = min(candidates, key=lambda i: impulse[i])
                if impulse[worst] < 0.0:
                    leg = entry.legs[worst]
                    dropped.append((leg, float(impulse[worst])))
                    mask &= ~(1 << leg)
                    landing &= ~(1 << leg)
                    continue
            return np.array(after), mask, dropped
        return v, mask, dropped

    def feedforward_torque(self, q: np.ndarray, v: np.ndarray, joint_acceleration: np.ndarray,
                           stance: np.ndarray) -> np.ndarray:
        """Joint torques [N m] (12) that produce ``joint_acceleration`` at (q, v) with the
        ``stance`` feet (4 bool) fixed on the ground: contact-consistent inverse dynamics.

        The base acceleration is the one the fixed feet imply (least squares of
        J_b a_b = -(J_j a_j + J' v) over the stance feet), tau_full = RNEA(q, v, a), the contact
        forces are the smallest (2-norm) ones that balance the unactuated base rows
        (J_b^T f = tau_full_base), and the joint torques are tau_full_joints - J_j^T f.
        With no stance foot the base acceleration is taken as zero.
        """
        model, data = self.model, self._data
        acceleration = np.zeros(model.nv)
        acceleration[6:] = joint_acceleration
        legs = [leg for leg in range(4) if stance[leg]]
        if not legs:
            return pin.rnea(model, data, q, v, acceleration)[6:].copy()
        pin.computeJointJacobians(model, data, q)
        jacobian = np.vstack([pin.getFrameJacobian(model, data, self._feet_ids[leg], _LWA)[:3]
                              for leg in legs])
        pin.forwardKinematics(model, data, q, v, np.zeros(model.nv))
        drift = np.concatenate([pin.getFrameClassicalAcceleration(model, data, self._feet_ids[leg], _LWA).linear
                                for leg in legs])
        base, joints = jacobian[:, :6], jacobian[:, 6:]
        rhs = -(joints @ joint_acceleration + drift)
        if len(legs) >= 2:
            acceleration[:6] = np.linalg.solve(base.T @ base, base.T @ rhs)
        else:
            acceleration[:6] = np.linalg.lstsq(base, rhs, rcond=None)[0]
        tau_full = pin.rnea(model, data, q, v, acceleration)
        if len(legs) >= 2:
            forces = base @ np.linalg.solve(base.T @ base, tau_full[:6])
        else:
            forces = np.linalg.lstsq(base.T, tau_full[:6], rcond=None)[0]
        return tau_full[6:] - joints.T @ forces

    def _fall_check(self, q: np.ndarray) -> Optional[str]:
        height = float(q[2]) - self.config.ground_height
        limit = self.config.fall_height_fraction * self._standing_height
        if height < limit:
            return f"base height {height:.4f} m below {limit:.4f} m"
        x, y, z, w = q[3:7]
        # The base z axis's world z component: R[2, 2] of the unit quaternion.
        tilt = math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))
        if tilt > self.config.fall_tilt:
            return f"base tilt {tilt:.3f} rad above {self.config.fall_tilt:.3f} rad"
        return None

    # --- stepping --------------------------------------------------------------------------
    def _advance(self, target_q: np.ndarray, target_v: np.ndarray, target_a: np.ndarray,
                 planned: Optional[np.ndarray]) -> tuple:
        """One step; returns the raw fields of a PlantStep (arrays owned by the caller)."""
        config, model = self.config, self.model
        dt = config.time_step
        q, v = self._q, self._v
        t_end = self._time + dt
        events: list[PlantEvent] = []
        anchor = self._anchor.copy()  # the contact points the step's forces act at

        # Torque: PD on the joint targets plus the feed-forward, clipped to the effort limit.
        torque = self.kp * (target_q - q[7:]) + self.kd * (target_v - v[6:])
        if config.feedforward:
            stance = self._contact if planned is None else planned
            torque += self.feedforward_torque(q, v, target_a, stance)
        np.clip(torque, -self.effort_limit, self.effort_limit, out=torque)
        tau = np.zeros(model.nv)
        tau[6:] = torque

        # Dynamics with the current contacts; pulling contacts are released.
        acceleration, forces, mask, released = self._solve(q, v, tau, self._mask())
        for leg, normal in released:
            self._release(leg)
            events.append(PlantEvent(EventKind.LIFTOFF, t_end, leg,
                                     f"normal force would be {normal:.4g} N"))
            if planned is not None and planned[leg]:
                events.append(PlantEvent(EventKind.TIP, t_end, leg,
                                         f"released (normal force would be {normal:.4g} N) while "
                                         "the plan has it in stance"))

        # Friction-cone check on the contacts that carried force.
        tangential = np.hypot(forces[:, 0], forces[:, 1])
        outside = self._contact & (tangential > config.mu * forces[:, 2] + self._slip_force)
        for leg in np.flatnonzero(outside & ~self._slipping):
            events.append(PlantEvent(EventKind.SLIP, t_end, int(leg),
                                     f"|f_t| = {tangential[leg]:.4g} N > mu f_n = "
                                     f"{config.mu * forces[leg, 2]:.4g} N"))
        self._slipping = outside

        # Semi-implicit Euler on the manifold.
        v_next = v + dt * acceleration
        q_next = pin.integrate(model, q, dt * v_next)

        # Touchdown: a free foot that crosses the ground moving down (or sinks more than the
        # contact tolerance into it) becomes a contact; an impact stops it.  Requiring the
        # crossing keeps a foot just released at ground level from landing again at once.
        feet = self._foot_positions(q_next)
        ground = config.ground_height
        landing = [leg for leg in range(4) if not self._contact[leg] and feet[leg, 2] <= ground
                   and (self._feet[leg, 2] > ground
                        or feet[leg, 2] < ground - config.contact_tolerance)]
        if landing:
            pin.forwardKinematics(model, self._data, q_next, v_next)
            down = []
            for leg in landing:
                velocity = pin.getFrameVelocity(model, self._data, self._feet_ids[leg], _LWA).linear
                if velocity[2] < 0.0:
                    down.append((leg, float(velocity[2])))
            if down:
                for leg, _ in down:
                    self._add_contact(leg, feet[leg])
                v_next, _, dropped = self._impact(q_next, v_next, self._mask(),
                                                  self._mask(np.isin(np.arange(4), [l for l, _ in down])))
                dropped_legs = {leg for leg, _ in dropped}
                for leg in dropped_legs:
                    self._release(leg)
                for leg, speed in down:
                    if leg not in dropped_legs:
                        events.append(PlantEvent(EventKind.TOUCHDOWN, t_end, leg,
                                                 f"at {np.round(feet[leg], 4).tolist()} m, "
                                                 f"vertical speed {speed:.4g} m/s"))
        self._feet = feet

        self._q, self._v, self._time = q_next, v_next, t_end

        # Centre of pressure of the forces over the step, at the contact points that bore them.
        normal = forces[:, 2]
        total = float(normal.sum())
        if total > 0.0:
            loaded = normal > 0.0
            points = np.where(loaded[:, None], np.nan_to_num(anchor), 0.0)
            cop = (normal @ points[:, :2]) / total
        else:
            cop = np.array([np.nan, np.nan])

        if not (np.all(np.isfinite(q_next)) and np.all(np.isfinite(v_next))):
            status = STATUS_DIVERGED
        else:
            if not self._fallen:
                why = self._fall_check(q_next)
                if why is not None:
                    self._fallen = True
                    events.append(PlantEvent(EventKind.FALL, t_end, None, why))
            status = STATUS_FELL if self._fallen else STATUS_OK
        return (t_end, q_next, v_next, torque, forces, self._contact.copy(), feet, cop,
                tuple(events), status)

    def step(self, target_joint_q: np.ndarray, target_joint_v: np.ndarray,
             target_joint_a: np.ndarray, planned_stance: Optional[np.ndarray] = None) -> PlantStep:
        """Advance one time step tracking the joint targets (12 each, robot joint order:
        [rad], [rad/s], [rad/s^2]).

        planned_stance (4 bool, optional): the plan's stance at this time.  When given, the
        feed-forward distributes the load over these feet (else over the current contacts)
        and a planned-stance foot that leaves the ground is reported as a tip.
        """
        target_q = _float_array(target_joint_q, "target_joint_q", (12,))
        target_v = _float_array(target_joint_v, "target_joint_v", (12,))
        target_a = _float_array(target_joint_a, "target_joint_a", (12,))
        planned = None
        if planned_stance is not None:
            planned = np.asarray(planned_stance, dtype=bool)
            if planned.shape != (4,):
                raise ValueError(f"planned_stance: expected 4 booleans, got shape {planned.shape}")
        fields = self._advance(target_q, target_v, target_a, planned)
        return PlantStep(*fields)

    def run(self, trajectory: JointTrajectoryTarget, schedule: Optional[ContactSchedule] = None,
            initial_q: Optional[np.ndarray] = None,
            initial_v: Optional[np.ndarray] = None) -> PlantReport:
        """Track ``trajectory`` from its first to its last sample time (or until a fall).

        The trajectory is reordered into the robot's joint order by name and interpolated
        (``config.interpolation``) at the start of every step.  Initial state: ``initial_q``
        (default: the standing base pose with the trajectory's first joint angles, lowered
        or raised so that the lowest foot touches the ground) and ``initial_v`` (default: the
        base at rest, the trajectory's first joint rates), then ``reset``'s contact projection.
        schedule: the plan's stance, for the feed-forward's load distribution and tip events.
        """
        trajectory = trajectory.for_robot(self.robot)
        dt = self.config.time_step
        t0, t1 = float(trajectory.time[0]), float(trajectory.time[-1])
        if initial_q is None:
            initial_q = self.robot.q_standing.copy()
            initial_q[self._iq] = trajectory.positions[0]
            feet = self._foot_positions(initial_q)
            initial_q[2] -= feet[:, 2].min() - self.config.ground_height
        if initial_v is None:
            initial_v = np.zeros(self.model.nv)
            initial_v[6:] = trajectory.velocities[0]
        self.reset(initial_q, initial_v, t0)
        start = self.state

        count = int(math.floor((t1 - t0) / dt + 1e-9))
        times = t0 + dt * np.arange(count)
        target_q, target_v, target_a = trajectory.sample(times, self.config.interpolation)
        planned = None if schedule is None else schedule.stance_at(times)

        nq, nv = self.model.nq, self.model.nv
        out_time = np.empty(count)
        out_q, out_v = np.empty((count, nq)), np.empty((count, nv))
        out_torque = np.empty((count, 12))
        out_force = np.empty((count, 4, 3))
        out_contact = np.empty((count, 4), dtype=bool)
        out_feet = np.empty((count, 4, 3))
        out_cop = np.empty((count, 2))
        events: list[PlantEvent] = []
        status, reason, done = STATUS_OK, "ran to the end of the trajectory", count
        wall = _time.perf_counter()
        for k in range(count):
            (out_time[k], out_q[k], out_v[k], out_torque[k], out_force[k], out_contact[k],
             out_feet[k], out_cop[k], step_events, step_status) = self._advance(
                target_q[k], target_v[k], target_a[k], None if planned is None else planned[k])
            events.extend(step_events)
            if step_status != STATUS_OK:
                status, done = step_status, k + 1
                reason = (next((e.detail for e in step_events if e.kind == EventKind.FALL), "")
                          if step_status == STATUS_FELL else
                          f"the state became non-finite at t = {out_time[k]:.4f} s")
                reason = f"{step_status} at t = {out_time[k]:.4f} s: {reason}" \
                    if step_status == STATUS_FELL else reason
                break
        wall = _time.perf_counter() - wall
        return PlantReport(
            time=out_time[:done], q=out_q[:done], v=out_v[:done], torque=out_torque[:done],
            contact_force=out_force[:done], contact=out_contact[:done],
            foot_position=out_feet[:done], cop=out_cop[:done], events=tuple(events),
            status=status, reason=reason, initial_time=t0, initial_q=start.q,
            initial_v=start.v, wall_time=wall)
