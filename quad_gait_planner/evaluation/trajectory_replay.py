"""Replay a multiple-shooting solution (a peer optimiser's, e.g. crocoddyl's) in the plant.

A shooting solution is what an optimal-control solver such as crocoddyl returns: states at its
knots and the controls held over each knot.  This module turns one into what
``plant_sim.PlantSimulator.run`` executes: a ``JointTrajectoryTarget`` and the planned
``ContactSchedule``.  It knows nothing about crocoddyl (the solution arrives as arrays), so it
runs and is tested in the project's environment.

Conventions of the solution (those of crocoddyl's ``IntegratedActionModelEuler`` with
zero-order controls and ``ActionModelImpulseFwdDynamics``):

- knot k lasts dt_k [s] and takes x_k to x_{k+1}, with the control u_k held over it;
  symplectic Euler: v_{k+1} = v_k + dt_k a_k, so a_k = (v_{k+1} - v_k) / dt_k;
- an impulse knot (a touchdown) lasts 0 s and has no control: x_{k+1} is x_k after the impact,
  at the same time, so x_k (the pre-impact state) is not a trajectory sample;
- x = (q, v) in pinocchio's order (q: nq, the free-flyer's quaternion x y z w; v: nv, base
  velocity in the base frame), the same model as the plant's robot.

Units SI; legs in ``LEG_NAMES`` order (lf, rf, lh, rh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gait.motion import WholeBodyMotion
from ..sim.contact_schedule import ContactSchedule
from ..sim.targets import JointTrajectoryTarget
from ..model.robot_model import RobotModel

FEEDFORWARD_MODES = ("controls", "inverse_dynamics")


@dataclass(frozen=True, eq=False)
class ShootingSolution:
    """A solved shooting problem with K knots.

    xs (K+1 x nq+nv): states; us (K x 12): joint torques [N m] held over each knot (rows of
    impulse knots are ignored: they may be nan); dt (K) [s]: knot durations, 0 exactly at
    impulse knots; impulse (K bool); contact (K x 4 bool): feet held on the ground during each
    knot; terminal_contact (4 bool): during the last state.  Checked on construction (ValueError
    naming the field)."""

    xs: np.ndarray
    us: np.ndarray
    dt: np.ndarray
    impulse: np.ndarray
    contact: np.ndarray
    terminal_contact: np.ndarray

    def __post_init__(self) -> None:
        xs = np.asarray(self.xs, dtype=float)
        us = np.asarray(self.us, dtype=float)
        dt = np.asarray(self.dt, dtype=float)
        impulse = np.asarray(self.impulse, dtype=bool)
        contact = np.asarray(self.contact, dtype=bool)
        terminal = np.asarray(self.terminal_contact, dtype=bool)
        knots = len(dt)
        if dt.ndim != 1 or knots < 1:
            raise ValueError(f"dt: expected K >= 1 durations, got shape {dt.shape}")
        if xs.ndim != 2 or xs.shape[0] != knots + 1 or not np.all(np.isfinite(xs)):
            raise ValueError(
                f"xs: expected {knots + 1} finite states (K + 1), got shape {xs.shape}"
            )
        if us.shape != (knots, 12):
            raise ValueError(f"us: expected shape {knots} x 12, got {us.shape}")
        if impulse.shape != (knots,) or contact.shape != (knots, 4) or terminal.shape != (4,):
            raise ValueError(
                f"impulse, contact, terminal_contact: expected shapes ({knots},), "
                f"({knots}, 4), (4,); got {impulse.shape}, {contact.shape}, {terminal.shape}"
            )
        if not np.all(np.isfinite(dt)) or np.any(dt < 0.0):
            raise ValueError("dt: durations must be finite and >= 0")
        if np.any((dt == 0.0) != impulse):
            k = int(np.argmax((dt == 0.0) != impulse))
            raise ValueError(
                f"dt: knot {k} lasts {dt[k]} s but impulse is {bool(impulse[k])}; "
                "exactly the impulse knots last 0 s"
            )
        if not np.all(np.isfinite(us[~impulse])):
            raise ValueError("us: the controls of non-impulse knots must be finite")
        for name, value in (
            ("xs", xs),
            ("us", us),
            ("dt", dt),
            ("impulse", impulse),
            ("contact", contact),
            ("terminal_contact", terminal),
        ):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.dt.sum())


@dataclass(frozen=True, eq=False)
class KnotMotion:
    """The solution at its knots, impact duplicates removed: motion (time N strictly
    increasing [s], q, v, a), stance (N x 4 bool) and control (N x 12 [N m]: the torque held
    from each sample to the next; the last row repeats the one before)."""

    motion: WholeBodyMotion
    stance: np.ndarray
    control: np.ndarray


def knot_motion(solution: ShootingSolution, nq: int) -> KnotMotion:
    """The knot samples of ``solution`` (a model with configuration size ``nq``).

    Kept: the state at the start of every timed knot (after any impact) and the final state.
    a_k = (v_{k+1} - v_k) / dt_k, the constant acceleration of symplectic Euler over knot k;
    the final sample repeats the last knot's acceleration and control."""
    xs, dt = solution.xs, solution.dt
    knots = len(dt)
    timed = np.flatnonzero(~solution.impulse)
    if len(timed) == 0:
        raise ValueError("dt: the solution has no timed knot")
    if xs.shape[1] <= nq:
        raise ValueError(f"xs: {xs.shape[1]} columns cannot hold nq = {nq} plus velocities")
    start = np.concatenate([[0.0], np.cumsum(dt)])
    keep = np.append(timed, knots)
    q, v = xs[keep, :nq], xs[keep, nq:]
    # v_{k+1} of a timed knot is the state right after it (before any impact that follows).
    a = (xs[timed + 1, nq:] - xs[timed, nq:]) / dt[timed, None]
    a = np.vstack([a, a[-1:]])
    stance = np.vstack([solution.contact[timed], solution.terminal_contact[None]])
    control = np.vstack([solution.us[timed], solution.us[timed[-1:]]])
    return KnotMotion(WholeBodyMotion(start[keep], q.copy(), v.copy(), a), stance, control)


def hold_controls(
    knot_time: np.ndarray, control: np.ndarray, times: np.ndarray, time_step: float
) -> np.ndarray:
    """Zero-order hold of ``control`` (N x J, held from knot_time[i] to knot_time[i+1]) read the
    way the plant reads a trajectory: the sample at time t is the torque of the plant step that
    ends at t, i.e. of the knot holding t - time_step / 2 (M x J)."""
    middle = np.asarray(times, dtype=float) - 0.5 * time_step
    index = np.clip(np.searchsorted(knot_time, middle, side="right") - 1, 0, len(knot_time) - 1)
    return np.asarray(control)[index]


def replay_trajectory(
    robot: RobotModel,
    solution: ShootingSolution,
    feedforward: str = "controls",
    time_step: float = 0.001,
) -> tuple[JointTrajectoryTarget, ContactSchedule, WholeBodyMotion]:
    """(trajectory, contact schedule, knot motion) for ``PlantSimulator.run``.

    feedforward "controls": the solution's own torques as the trajectory's efforts, on a grid
    of ``time_step`` [s] (the plant's), so that each plant step gets exactly the torque its knot
    holds (the plant interpolates efforts linearly, which would smear a zero-order hold across
    a knot at the knot rate); joint positions and velocities on that grid are the plant's own
    cubic Hermite through the knots.
    "inverse_dynamics": the knot samples with the efforts the plant node computes for a plan
    (``JointTrajectoryTarget.from_motion``: contact-consistent inverse dynamics of the whole-body
    motion over the solution's stance), the solver's torques unused.
    """
    if feedforward not in FEEDFORWARD_MODES:
        raise ValueError(f"feedforward: expected one of {FEEDFORWARD_MODES}, got {feedforward!r}")
    if not (isinstance(time_step, float) and math.isfinite(time_step) and time_step > 0.0):
        raise ValueError(f"time_step: must be a positive finite float, got {time_step!r}")
    model = robot.model
    if solution.xs.shape[1] != model.nq + model.nv:
        raise ValueError(
            f"xs: {solution.xs.shape[1]} columns, but robot {robot.name!r} has "
            f"nq + nv = {model.nq + model.nv}"
        )
    knots = knot_motion(solution, model.nq)
    motion = knots.motion
    schedule = ContactSchedule(motion.time, knots.stance)
    if feedforward == "inverse_dynamics":
        return JointTrajectoryTarget.from_motion(robot, motion, knots.stance), schedule, motion
    coarse = JointTrajectoryTarget.from_motion(robot, motion)
    count = int(round((motion.time[-1] - motion.time[0]) / time_step))
    fine = motion.time[0] + time_step * np.arange(count + 1)
    fine[-1] = motion.time[-1]  # the end exactly, whatever the rounding
    positions, velocities, accelerations, _ = coarse.sample(fine, "hermite")
    efforts = hold_controls(motion.time, knots.control, fine, time_step)
    target = JointTrajectoryTarget(
        fine, coarse.joint_names, positions, velocities, accelerations, efforts
    )
    return target, schedule, motion
