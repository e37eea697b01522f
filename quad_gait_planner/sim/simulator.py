"""The plant simulator: the quadruped's rigid-body dynamics under joint PD control, with
point-foot contacts, stepped in time (the paper's simulation model, section 3-1 and 3-2).

The joint torques tau come from a PD controller on the planned joint trajectory (section 3-2)
plus an inverse-dynamics feed-forward torque (``feedforward``): either precomputed along a
plan's whole-body motion and handed in as the trajectory's ``efforts``
(``JointTrajectoryTarget.from_motion(..., stance)``, the fast path) or recomputed online at
every step from the state and the joint targets.  The equation of motion with the contact
constraints is solved by ``constrained_dynamics``.

Contacts follow the physics, not the plan (an active-set model of unilateral contacts):

- a foot in contact is held at its anchor point on the ground (a sticking contact);
- a contact whose normal force would be negative is released, and the step is solved again
  without it;
- a free foot that crosses the ground while moving down becomes a contact (its anchor is the
  touchdown point on the ground) and an inelastic impact sets its velocity to zero.

Friction is not enforced: a contact sticks whatever its tangential force, and a tangential
force beyond the friction cone (|f_t| > mu f_n) is reported as a ``slip`` event.

Integration is semi-implicit Euler, v+ = v + dt q'', q+ = integrate(q, dt v+) on the
configuration manifold (the free-flyer's quaternion), at ``PlantConfig.time_step``; the PD
part of the torque is linearly implicit (see ``ConstrainedDynamics``).

Frames and units: world frame (REP 103, z up, flat ground at z = ``ground_height``; a foot's
frame touches it at ``robot.foot_radius`` above, the centre of a spherical foot); q and v
in pinocchio's order (base position [m], base quaternion x y z w, 12 joint angles [rad];
base linear and angular velocity in the base frame, 12 joint rates [rad/s]); forces [N] in
world axes, acting on the robot; torques [N m]; time [s].  Legs in ``LEG_NAMES`` order
(lf, rf, lh, rh).

Over 500 lines as one concept: reset, the step (``_advance``) and the loops that drive it
(``step``, ``steps``, ``run``) all read and write the same hybrid state (time, q, v, the contact
set and its anchors); what needs none of it is in ``constrained_dynamics``, ``feedforward``,
``contact_outputs``, ``events``, ``outputs`` and ``targets``.
"""

from __future__ import annotations

import math
import time as _time
from typing import Callable, NamedTuple, Optional, Sequence

import numpy as np
import pinocchio as pin

from ..model.robot_model import RobotModel
from .config import PlantConfig, default_gains
from .constrained_dynamics import ConstrainedDynamics
from .contact_outputs import contact_outputs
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
from .outputs import PlantReport, PlantState, PlantStep
from .targets import JointTrajectoryTarget
from .validation import float_array

CANCEL_EVERY = 100
"""Steps between two questions to ``PlantSimulator.cancel`` (0.1 s at 1 kHz: tens of ms)."""

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class RawStep(NamedTuple):
    """One step as ``PlantSimulator._advance`` leaves it: the new state and the contact forces
    as solved, before ``contact_outputs`` turns a run's forces into PlantStep's contact fields.

    A NamedTuple: it is built at every step, and a tuple is the cheapest immutable record.
    """

    time: float
    """[s] the end of the step."""
    q: np.ndarray
    """(nq) configuration at ``time`` (a fresh array)."""
    v: np.ndarray
    """(nv) velocity at ``time`` [m/s, rad/s] (a fresh array)."""
    torque: np.ndarray
    """[N m] (12, joint order) the joint torque that acted over the step."""
    solved_legs: int
    """The contact legs the dynamics were solved with, as a bitmask (bit i: leg i)."""
    solved_forces: list[float]
    """[N] their constraint forces (world axes, ground on robot), 3 per leg in ascending leg
    order."""
    foot_positions: list[list[float]]
    """[m] (4 x 3, world) the feet at ``time``."""
    events_before_slips: list[PlantEvent]
    """The step's events that precede its slip events: liftoffs and tips."""
    events_after_slips: list[PlantEvent]
    """The step's events that follow its slip events: touchdowns, a fall."""
    status: str
    """STATUS_OK, STATUS_FELL (a fall now or before) or STATUS_DIVERGED (non-finite state)."""


class PlantSimulator:
    """Integrates the quadruped's dynamics under joint PD (+ feed-forward) control.

    The simulator holds state because it integrates an ODE with a hybrid part: each step
    advances (time, q, v) from the previous values, and the contact set with its anchor
    points (where each stuck foot was put down) depends on the whole history.  That state is
    explicit: ``state`` returns it, ``reset`` sets it, and nothing else carries over between
    steps (pinocchio Data objects, one per contact set met, are work buffers).

    plant_model (optional): the pinocchio model whose dynamics are integrated, when the real
    robot is not the one the controller knows (a robustness study's model error: other masses,
    inertias, centres of mass).  It must have ``robot.model``'s joints and joint placements;
    the kinematics, the gains, the feed-forward and the slip and fall thresholds stay
    ``robot``'s, as a controller's would.  Default: ``robot.model``.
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
        self.robot = robot
        self.config = config
        # Asked every CANCEL_EVERY steps of a run: true ends it (status "stopped"), so that a
        # node stopping need not wait for a long trajectory.
        self.cancel: Optional[Callable[[], bool]] = None
        self.model = robot.model  # kinematics and the feed-forward
        self._data = self.model.createData()
        if self.model.nv != 18 or not np.array_equal(
            np.concatenate([robot.leg_v_indices(leg) for leg in range(4)]), np.arange(6, 18)
        ):
            raise ValueError("robot: expected a free-flyer followed by the 12 joints (nv = 18)")
        self.kp, self.kd = default_gains(robot, None if config.kp is None else config.kp)
        if config.kd is not None:
            self.kd = np.broadcast_to(np.asarray(config.kd, dtype=float).ravel(), (12,)).copy()
        self.effort_limit = np.asarray(robot.effort_limit, dtype=float).copy()
        self.mass = robot.total_mass
        self.gravity = float(np.linalg.norm(self.model.gravity.linear))
        self._dt = config.time_step
        self._dynamics = ConstrainedDynamics(
            robot,
            plant_model,
            self.kp,
            self.kd,
            self._dt,
            self.effort_limit,
            config.baumgarte_kp,
            config.baumgarte_kd,
            self._data,
        )
        self._iq = robot.joint_q_indices()
        self._feet_ids = tuple(robot.foot_frame_ids)
        # q_standing has its feet on z = 0: its base z is the standing height above ground.
        self._standing_height = float(robot.q_standing[2])
        # A foot touches the ground with its frame this high (a spherical foot's centre).
        self._contact_height = config.ground_height + robot.foot_radius
        self._fall_height = (
            config.ground_height + config.fall_height_fraction * self._standing_height
        )
        self._fall_cos = math.cos(config.fall_tilt)
        self._slip_force = config.slip_tolerance * self.mass * self.gravity
        self.reset(q, v, time)

    # --- state -----------------------------------------------------------------------------
    @property
    def state(self) -> PlantState:
        """A snapshot of the simulator's state."""
        anchor = np.array(self._dynamics.anchors)
        anchor[~np.array(self._contact)] = np.nan
        return PlantState(
            time=self._time,
            q=self._q.copy(),
            v=self._v.copy(),
            contact=np.array(self._contact),
            anchor=anchor,
            slipping=np.array(self._slipping),
            fallen=self._fallen,
        )

    def reset(
        self, q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None, time: float = 0.0
    ) -> PlantState:
        """Start from (q, v) at ``time`` [s] (default: standing at rest at 0 s).

        Feet within ``contact_tolerance`` of the ground (or below it) become contacts
        anchored at their ground projection; v is then projected onto those contacts by an
        inelastic impact, so a v that moves a contact foot does not start with a violated
        constraint.  Raises ValueError naming q, v or time for bad input.
        """
        model = self.model
        q = (
            self.robot.q_standing.copy()
            if q is None
            else np.array(float_array(q, "q", (model.nq,)))
        )
        v = np.zeros(model.nv) if v is None else np.array(float_array(v, "v", (model.nv,)))
        if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time):
            raise ValueError(f"time: must be a finite number, got {time!r}")
        norm = float(np.linalg.norm(q[3:7]))
        if abs(norm - 1.0) > 1e-6:
            raise ValueError(f"q: the base quaternion q[3:7] must have unit norm, got {norm}")
        q[3:7] /= norm
        self._q, self._v, self._time = q, v, float(time)
        self._fallen = False
        self._slipping = [False] * 4
        self._contact = [False] * 4
        self._contact_mask = 0  # self._contact as a bitmask (bit i: leg i), kept in step with it
        self._dynamics.clear_anchors()
        self._anchor_epoch = 0  # counts anchor changes (run() snapshots the anchors per epoch)
        feet = self._foot_positions(q)
        for leg in range(4):
            if feet[leg][2] <= self._contact_height + self.config.contact_tolerance:
                self._add_contact(leg, feet[leg])
        if any(self._contact):
            self._v, _ = self._dynamics.impact(self._q, self._v, self._contact_mask, 0)
        self._feet = feet  # foot positions at the current state (touchdown: the crossing)
        return self.state

    # --- contact bookkeeping ---------------------------------------------------------------
    def _add_contact(self, leg: int, foot: Sequence[float]) -> None:
        """Make ``leg`` a contact, anchored at the ground below ``foot`` [m] (world)."""
        self._contact[leg] = True
        self._contact_mask |= 1 << leg
        self._dynamics.set_anchor(leg, [float(foot[0]), float(foot[1]), self._contact_height])
        self._anchor_epoch += 1

    def _release(self, leg: int) -> None:
        """Make ``leg`` a free foot."""
        self._contact[leg] = False
        self._contact_mask &= ~(1 << leg)
        self._slipping[leg] = False

    def _foot_positions(self, q: np.ndarray) -> list[list[float]]:
        """The feet's positions [m] (4 x 3 lists, world) at q."""
        # Only the feet's placements (framesForwardKinematics would place every frame of the
        # model).
        model, data = self.model, self._data
        pin.forwardKinematics(model, data, q)
        return [
            pin.updateFramePlacement(model, data, f).translation.tolist() for f in self._feet_ids
        ]

    def feedforward_torque(
        self, q: np.ndarray, v: np.ndarray, joint_acceleration: np.ndarray, stance: Sequence[bool]
    ) -> np.ndarray:
        """Joint torques [N m] (12) that produce ``joint_acceleration`` [rad/s^2] (12) at (q, v)
        with the ``stance`` feet (4 bool) fixed on the ground: ``feedforward.contact_feedforward``
        with this robot's feet and the config's ground height and ``feedforward_min_share``."""
        return contact_feedforward(
            self.model,
            self._data,
            self._feet_ids,
            q,
            v,
            joint_acceleration,
            stance,
            self._contact_height,
            self.config.feedforward_min_share,
        )

    # --- stepping --------------------------------------------------------------------------
    # A step is split in two so that ``run`` stays cheap per step (1000 steps per simulated
    # second at 1 kHz, where every Python-level operation counts): ``_advance`` does what the
    # next step depends on (dynamics, contact releases and touchdowns, integration, the fall
    # check) and returns the solved contact forces raw; ``contact_outputs`` turns the forces
    # of all of a run's steps at once into their 4 x 3 layout, the centre of pressure and the
    # slip events (nothing the dynamics reads).  ``_run_steps`` calls each.
    def _advance(
        self,
        target_q: np.ndarray,
        target_v: np.ndarray,
        target_a: np.ndarray,
        planned: Optional[Sequence[bool]],
        effort: Optional[np.ndarray],
        tip_planned: Optional[Sequence[bool]] = None,
        base_force: Optional[np.ndarray] = None,
    ) -> RawStep:
        """One step toward the joint targets (12 each: [rad], [rad/s], [rad/s^2]) without its
        contact outputs.

        planned: the plan's stance (feed-forward load); effort [N m] (12, optional): the
        feed-forward torque (else the online one); tip_planned: the stance a release is a tip
        against (default: planned); base_force [N] (3, world, optional): an external force on
        the base over the step."""
        if tip_planned is None:
            tip_planned = planned
        config = self.config
        dt = self._dt
        q, v = self._q, self._v
        t_end = self._time + dt
        early: list[PlantEvent] = []
        late: list[PlantEvent] = []

        # Torque: implicit PD toward the targets at the end of the step, plus feed-forward.
        joint_v = v[6:]
        explicit = self.kp * (target_q - q[7:] - dt * joint_v) + self.kd * (target_v - joint_v)
        if config.feedforward:
            if effort is not None:
                explicit += effort
            else:
                explicit += self.feedforward_torque(
                    q, v, target_a, self._contact if planned is None else planned
                )

        # Dynamics with the current contacts; pulling contacts are released.
        acceleration, solved, flat, released, torque = self._dynamics.solve(
            q, v, explicit, self._contact_mask, base_force
        )
        for leg, normal in released:
            self._release(leg)
            early.append(
                PlantEvent(
                    EventKind.LIFTOFF, t_end, leg, f"normal force would be {normal:.4g} N", normal
                )
            )
            if tip_planned is not None and tip_planned[leg]:
                early.append(
                    PlantEvent(
                        EventKind.TIP,
                        t_end,
                        leg,
                        f"released (normal force would be {normal:.4g} N) while "
                        "the plan has it in stance",
                        normal,
                    )
                )

        # Semi-implicit Euler on the manifold.
        v_next = v + dt * acceleration
        q_next = pin.integrate(self.model, q, dt * v_next)

        # Touchdown: a free foot crossing the ground moving down (or sinking more than the
        # contact tolerance into it) lands; requiring the crossing keeps a foot just released
        # at ground level from landing again at once.
        feet = self._foot_positions(q_next)
        if self._contact_mask != 15:  # (with four contacts no foot is free)
            ground, tolerance = self._contact_height, config.contact_tolerance
            before, contact = self._feet, self._contact
            landing = [
                leg
                for leg in range(4)
                if not contact[leg]
                and feet[leg][2] <= ground
                and (before[leg][2] > ground or feet[leg][2] < ground - tolerance)
            ]
            if landing:
                pin.forwardKinematics(self.model, self._data, q_next, v_next)
                down = [
                    (
                        leg,
                        float(
                            pin.getFrameVelocity(
                                self.model, self._data, self._feet_ids[leg], _LWA
                            ).linear[2]
                        ),
                    )
                    for leg in landing
                ]
                down = [(leg, speed) for leg, speed in down if speed < 0.0]
                if down:
                    landing_mask = 0
                    for leg, _ in down:
                        self._add_contact(leg, feet[leg])
                        landing_mask |= 1 << leg
                    v_next, dropped = self._dynamics.impact(
                        q_next, v_next, self._contact_mask, landing_mask
                    )
                    dropped_legs = {leg for leg, _ in dropped}
                    for leg in dropped_legs:
                        self._release(leg)
                    for leg, speed in down:
                        if leg not in dropped_legs:
                            late.append(
                                PlantEvent(
                                    EventKind.TOUCHDOWN,
                                    t_end,
                                    leg,
                                    f"at ({feet[leg][0]:.4f}, {feet[leg][1]:.4f}) m, "
                                    f"vertical speed {speed:.4g} m/s",
                                    speed,
                                )
                            )
        self._feet = feet
        self._q, self._v, self._time = q_next, v_next, t_end

        if not math.isfinite(v_next.sum()):
            status = STATUS_DIVERGED
        else:
            if not self._fallen:
                fall = self._fall_check(q_next)
                if fall is not None:
                    self._fallen = True
                    late.append(PlantEvent(EventKind.FALL, t_end, None, *fall))
            status = STATUS_FELL if self._fallen else STATUS_OK
        return RawStep(t_end, q_next, v_next, torque, solved, flat, feet, early, late, status)

    def _anchors_xy(self) -> list[list[float]]:
        """The current contact anchors' (x, y) [m] (4 x 2; stale values for free feet)."""
        return [anchor[:2] for anchor in self._dynamics.anchors]

    def _fall_check(self, q: np.ndarray) -> Optional[tuple[str, float]]:
        """(detail, value: base height [m] or tilt [rad]) of a fall at q, or None."""
        height = float(q[2]) - self.config.ground_height
        if height < self._fall_height - self.config.ground_height:
            return (
                f"base height {height:.4f} m above the ground, below "
                f"{self._fall_height - self.config.ground_height:.4f} m",
                height,
            )
        x, y = float(q[3]), float(q[4])
        # cos(tilt) is the world z component of the base z axis, R[2, 2] = 1 - 2 (x^2 + y^2).
        cos_tilt = 1.0 - 2.0 * (x * x + y * y)
        if cos_tilt < self._fall_cos:
            tilt = math.acos(max(-1.0, cos_tilt))
            return f"base tilt {tilt:.3f} rad above {self.config.fall_tilt:.3f} rad", tilt
        return None

    def step(
        self,
        target_joint_q: np.ndarray,
        target_joint_v: np.ndarray,
        target_joint_a: np.ndarray,
        planned_stance: Optional[Sequence[bool]] = None,
        effort: Optional[np.ndarray] = None,
        base_force: Optional[np.ndarray] = None,
    ) -> PlantStep:
        """Advance one time step toward the joint targets for the end of the step (12 each,
        robot joint order: [rad], [rad/s], [rad/s^2]).

        planned_stance (4 bool, optional): the plan's stance during this step.  When given,
        the online feed-forward puts the load on these feet (else on the current contacts)
        and a planned-stance foot that leaves the ground is reported as a tip.
        effort (12, [N m], optional): a feed-forward torque to use instead of the online one
        (either is applied only when ``config.feedforward``).
        base_force (3, [N], world axes, optional): an external force on the base at its
        root-joint origin, acting over this step (e.g. a push).
        """
        target_q = float_array(target_joint_q, "target_joint_q", (12,))
        if planned_stance is not None and np.shape(planned_stance) != (4,):
            raise ValueError(
                f"planned_stance: expected 4 booleans, got shape {np.shape(planned_stance)}"
            )
        if base_force is not None:
            base_force = float_array(base_force, "base_force", (3,))
        report = self.steps(
            target_q[None],
            np.asarray(target_joint_v, dtype=float)[None],
            np.asarray(target_joint_a, dtype=float)[None],
            None if planned_stance is None else [planned_stance],
            None if effort is None else np.asarray(effort, dtype=float)[None],
            None if base_force is None else base_force[None],
        )
        return PlantStep(
            time=float(report.time[0]),
            q=report.q[0],
            v=report.v[0],
            torque=report.torque[0],
            contact_force=report.contact_force[0],
            contact=report.contact[0],
            foot_position=report.foot_position[0],
            cop=report.cop[0],
            events=report.events,
            status=report.status,
        )

    def steps(
        self,
        target_joint_q: np.ndarray,
        target_joint_v: np.ndarray,
        target_joint_a: np.ndarray,
        planned_stance: Optional[np.ndarray] = None,
        effort: Optional[np.ndarray] = None,
        base_force: Optional[np.ndarray] = None,
    ) -> PlantReport:
        """``step`` for K consecutive steps at once, from the current state: K x 12 targets,
        planned_stance K x 4, effort K x 12 and base_force K x 3 (each optional); the report of
        the steps taken (fewer than K after a fall).  A real-time loop that advances several
        steps per tick calls this: per step, ``step`` costs several times more."""
        target_q = float_array(target_joint_q, "target_joint_q", (None, 12))
        count = len(target_q)
        target_v = float_array(target_joint_v, "target_joint_v", (count, 12))
        target_a = float_array(target_joint_a, "target_joint_a", (count, 12))
        planned = None
        if planned_stance is not None:
            stance = np.asarray(planned_stance)
            if stance.shape != (count, 4):
                raise ValueError(
                    f"planned_stance: expected {count} x 4 booleans, got shape {stance.shape}"
                )
            planned = stance.astype(bool).tolist()
        efforts = None if effort is None else list(float_array(effort, "effort", (count, 12)))
        pushes = None
        if base_force is not None:
            pushes = list(float_array(base_force, "base_force", (count, 3)))
        return self._run_steps(
            list(target_q),
            list(target_v),
            list(target_a),
            planned,
            efforts,
            planned,
            pushes,
            self._time,
            self.state,
        )

    def run(
        self,
        trajectory: JointTrajectoryTarget,
        schedule: Optional[ContactSchedule] = None,
        initial_q: Optional[np.ndarray] = None,
        initial_v: Optional[np.ndarray] = None,
        base_force: Optional[Callable[[float], Sequence[float]]] = None,
    ) -> PlantReport:
        """Track ``trajectory`` from its first to its last sample time (or until a fall).

        The trajectory is reordered into the robot's joint order by name and interpolated
        (``config.interpolation``) at the end of every step.  Initial state: ``initial_q``
        (default: the standing base pose with the trajectory's first joint angles, lowered or
        raised so that the lowest foot touches the ground) and ``initial_v`` (default: the
        base at rest, the trajectory's first joint rates), then ``reset``'s contact
        projection.  schedule: the plan's stance (sampled at the middle of each step), for
        the online feed-forward's load distribution and for tip events (with
        ``config.tip_grace``).  base_force (optional): the external force [N] (3, world axes)
        on the base at its root-joint origin as a function of time [s], e.g. a push; it is
        evaluated at the middle of each step and acts over that step.
        """
        trajectory = trajectory.for_robot(self.robot)
        if schedule is not None and not isinstance(schedule, ContactSchedule):
            raise ValueError(
                f"schedule: expected a ContactSchedule, got {type(schedule).__name__}"
            )
        dt = self._dt
        t0, t1 = float(trajectory.time[0]), float(trajectory.time[-1])
        if initial_q is None:
            initial_q = self.robot.q_standing.copy()
            initial_q[self._iq] = trajectory.positions[0]
            lowest = min(foot[2] for foot in self._foot_positions(initial_q))
            initial_q[2] -= lowest - self._contact_height
        if initial_v is None:
            initial_v = np.zeros(self.model.nv)
            initial_v[6:] = trajectory.velocities[0]
        self.reset(initial_q, initial_v, t0)
        start = self.state

        count = int(math.floor((t1 - t0) / dt + 1e-9))
        ends = t0 + dt * np.arange(1, count + 1)
        # Per-step rows as a list of views: indexing a 2-D array at every step costs more.
        target_q, target_v, target_a, efforts = (
            None if values is None else list(values)
            for values in trajectory.sample(ends, self.config.interpolation)
        )
        planned = tip_planned = None
        if schedule is not None:
            middle = ends - 0.5 * dt
            stance = schedule.stance_at(middle)
            planned = stance.tolist()
            tip_planned = (stance & schedule.stance_at(middle + self.config.tip_grace)).tolist()
        pushes = None
        if base_force is not None:
            pushes = [float_array(base_force(t), "base_force", (3,)) for t in ends - 0.5 * dt]
            # Steps without force run exactly as without the hook.
            pushes = [None if not force.any() else force for force in pushes]

        return self._run_steps(
            target_q, target_v, target_a, planned, efforts, tip_planned, pushes, t0, start
        )

    def _run_steps(
        self,
        target_q: list,
        target_v: list,
        target_a: list,
        planned: Optional[list],
        efforts: Optional[list],
        tip_planned: Optional[list],
        pushes: Optional[list],
        t0: float,
        start: PlantState,
    ) -> PlantReport:
        """The steps of ``run`` and ``steps``: per step one row of each list (None: not given)
        from the current state (``start``, at time t0); stops after a fall."""
        count = len(target_q)
        nq, nv = self.model.nq, self.model.nv
        none = [None] * count
        planned, efforts = none if planned is None else planned, (
            none if efforts is None else efforts
        )
        tip_planned, pushes = none if tip_planned is None else tip_planned, (
            none if pushes is None else pushes
        )
        # Per step, appended to lists and stacked once at the end (cheaper than writing rows into
        # arrays at every step).  Only numbers and arrays are kept, in a few flat lists: a list or
        # tuple kept per step would be one more object for the cyclic garbage collector to scan,
        # and 1000 of them per simulated second make its collections cost more than they save.
        times, qs, vs, torques, solved, contact = [], [], [], [], [], []
        forces_flat, feet_flat = (
            [],
            [],
        )  # the solved contact forces and the foot positions, in step order
        # The contact anchors during each step: a snapshot per anchor change (touchdowns are rare).
        snapshots, snapshot_of_step, epoch = [], [], None
        events: list[tuple[int, list, list]] = (
            []
        )  # (step, its events before its slips, after them)
        status, reason, done = STATUS_OK, "ran to the end of the trajectory", count
        advance, cancel = self._advance, self.cancel
        wall = _time.perf_counter()
        for k in range(count):
            step = advance(
                target_q[k],
                target_v[k],
                target_a[k],
                planned[k],
                efforts[k],
                tip_planned[k],
                pushes[k],
            )
            times.append(step.time)
            qs.append(step.q)
            vs.append(step.v)
            torques.append(step.torque)
            solved.append(step.solved_legs)
            forces_flat += step.solved_forces
            for foot in step.foot_positions:
                feet_flat += foot
            contact.append(self._contact_mask)
            if self._anchor_epoch != epoch:
                epoch = self._anchor_epoch
                snapshots.append(self._anchors_xy())
            snapshot_of_step.append(len(snapshots) - 1)
            if step.events_before_slips or step.events_after_slips:
                events.append((k, step.events_before_slips, step.events_after_slips))
            if step.status != STATUS_OK:
                done, status = k + 1, step.status
                if step.status == STATUS_FELL:
                    why = next(
                        (e.detail for e in step.events_after_slips if e.kind == EventKind.FALL), ""
                    )
                    reason = f"fell at t = {step.time:.4f} s: {why}"
                else:
                    reason = f"the state became non-finite at t = {step.time:.4f} s"
                break
            if cancel is not None and k % CANCEL_EVERY == CANCEL_EVERY - 1 and cancel():
                done, status = k + 1, STATUS_STOPPED
                reason = f"stopped at t = {step.time:.4f} s"
                break
        anchors = np.array(snapshots).reshape(-1, 4, 2)[snapshot_of_step]
        forces, cop, slips, self._slipping = contact_outputs(
            times, solved, forces_flat, anchors, self._slipping, self.config.mu, self._slip_force
        )
        # Events in time order, within a step as they happen: releases (liftoff, tip), slips,
        # touchdowns, a fall.
        by_step: dict[int, list] = {}
        for k, early, late in events:
            by_step[k] = [early, [], late]
        for k, slip in slips:
            by_step.setdefault(k, [[], [], []])[1].append(slip)
        ordered = tuple(event for k in sorted(by_step) for part in by_step[k] for event in part)
        masks = np.array(contact, dtype=np.int64).reshape(done)
        report = PlantReport(
            time=np.array(times, dtype=float).reshape(done),
            q=np.array(qs).reshape(done, nq),
            v=np.array(vs).reshape(done, nv),
            torque=np.array(torques).reshape(done, 12),
            contact_force=forces,
            contact=((masks[:, None] >> np.arange(4)) & 1) == 1,
            foot_position=np.array(feet_flat, dtype=float).reshape(done, 4, 3),
            cop=cop,
            events=ordered,
            status=status,
            reason=reason,
            initial_time=t0,
            initial_q=start.q,
            initial_v=start.v,
            wall_time=_time.perf_counter() - wall,
        )
        return report
