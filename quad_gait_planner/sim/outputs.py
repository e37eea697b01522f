"""What the plant simulator hands out: a snapshot of its state (``PlantState``), the outcome
of one step (``PlantStep``) and the record of a run of steps (``PlantReport``).

Frames and units: world frame (REP 103, z up); q and v in pinocchio's order (base position
[m], base quaternion x y z w, 12 joint angles [rad]; base linear and angular velocity in the
base frame, 12 joint rates [rad/s]); forces [N] in world axes, acting on the robot; torques
[N m]; time [s].  Legs in ``LEG_NAMES`` order (lf, rf, lh, rh).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .events import EventKind, PlantEvent


@dataclass(frozen=True, eq=False)
class PlantState:
    """The simulator's whole state (a snapshot; arrays are copies).

    time [s]; q (nq), v (nv): configuration and velocity; contact (4 bool): feet held by a
    contact; anchor [m] (4 x 3, world): each contact's point on the ground (nan for free
    feet); slipping (4 bool): contacts outside the friction cone at the last step (a slip is
    reported at its onset only); fallen: a fall has been detected.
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
    """The outcome of one step from ``time`` - time_step to ``time`` [s].

    q (nq), v (nv): the state at ``time``.  torque [N m] (12, joint order): the joint torque
    that acted over the step (PD at the step's end + feed-forward, clipped to the effort
    limit).  contact_force [N] (4 x 3, world axes, ground on robot): each foot's constraint
    force over the step (zero for feet not in contact then: free feet, a foot released in
    the step, a foot touching down at its end).  contact (4 bool): feet in contact at
    ``time``.  foot_position [m] (4 x 3, world) at ``time``.  cop [m] (2): the centre of
    pressure of the contact forces, sum f_z p / sum f_z over the contact points (nan, nan
    without contact force).  events: what happened in the step.  status: "ok", "fell" (a
    fall was detected, now or before) or "diverged" (the state became non-finite).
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
    """A run: one row per step (K steps; PlantStep's fields stacked: time K, q K x nq, v K x nv,
    torque K x 12, contact_force K x 4 x 3, contact K x 4, foot_position K x 4 x 3, cop K x 2),
    the initial state (initial_time [s], initial_q, initial_v, after ``reset``'s contact
    projection), all events in time order, the final status ("ok", "fell", "diverged") with
    a reason, and wall_time [s], the wall-clock time the steps took."""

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

    def events_of(self, *kinds: str | EventKind) -> tuple[PlantEvent, ...]:
        """The events of the given kinds."""
        return tuple(event for event in self.events if event.kind in kinds)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        simulated = float(self.time[-1] - self.initial_time) if len(self.time) else 0.0
        return simulated / self.wall_time if self.wall_time > 0.0 else math.inf
