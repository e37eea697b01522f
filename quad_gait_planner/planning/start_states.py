"""Where the next cycle starts: the chain of planned cycles, corrected by what the robot measured.

ROS-free.  A measurement is the base pose (position [m], unit quaternion x, y, z, w), the base
velocity in the world frame [m/s] and the 12 joint angles [rad] in the robot's joint order;
``measured_gait_state`` turns it into a ``GaitState`` (feet by forward kinematics).

``CycleChain`` decides the start of every cycle (``start``) and says which it used:
- ``nominal``: the standing pattern (at the origin before the first cycle; after the chain
  ended without a fresh measurement, under the last planned base);
- ``chained``: the previous plan's end state;
- ``measured``: the robot's measured state, when it is further than ``tolerance`` from the
  planned end state (or its base velocity differs by more than tolerance / VELOCITY_TIME) while
  at rest (every planned cycle executed) or after the chain was ended
  (a fault, a plant restart, a reset); or the chained end state moved on the ground by the
  drift measured at the end of an executed cycle, when the robot is still walking.  Within
  tolerance the planned state is kept: it is exact, the measurement is not.  Moving a cycle on
  the ground changes none of its joint motion (margins and kinematics are relative), only where
  its footholds and ZMP are planned.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np
import pinocchio as pin

from ..gait.crawl import GaitState
from ..gait.motion import quaternion_yaw
from ..model.robot_model import RobotModel

NOMINAL, CHAINED, MEASURED = "nominal", "chained", "measured"
"""GaitPlan.start_state's values."""
VELOCITY_TIME = 1.0
"""[s] a base velocity differs beyond tolerance when it differs by more than the position
tolerance per this time (a robot that stopped at the end of a cycle planned to go on)."""
KEPT_CYCLES = 32
"""Published cycles remembered for the drift measured at their end."""


def measured_gait_state(
    robot: RobotModel,
    position,
    quaternion,
    velocity,
    joints,
    time: float = 0.0,
) -> GaitState:
    """The GaitState of a measured robot: its base position, world-frame velocity and heading
    (the yaw of its orientation), and its feet (forward kinematics of the measured joints, put
    on the ground: z = foot_radius)."""
    quaternion = np.asarray(quaternion, dtype=float)
    norm = np.linalg.norm(quaternion)
    if not np.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"orientation: not a rotation ({quaternion.tolist()})")
    q = robot.q_standing.copy()
    q[:3] = position
    q[3:7] = quaternion / norm
    q[robot.joint_q_indices()] = joints
    if not np.all(np.isfinite(q)) or not np.all(np.isfinite(velocity)):
        raise ValueError("measured state: not finite")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    feet[:, 2] = robot.foot_radius
    return GaitState(
        body_position=np.array(position, dtype=float),
        body_velocity=np.array(velocity, dtype=float),
        body_acceleration=np.zeros(3),
        feet=feet,
        time=time,
        yaw=quaternion_yaw(*q[3:7]),
    )


def deviation(a: GaitState, b: GaitState) -> float:
    """The largest horizontal distance between two states' bases and between their feet [m]."""
    body = np.linalg.norm(np.asarray(a.body_position[:2]) - np.asarray(b.body_position[:2]))
    feet = np.linalg.norm(np.asarray(a.feet)[:, :2] - np.asarray(b.feet)[:, :2], axis=1)
    return float(max(body, feet.max()))


def velocity_deviation(a: GaitState, b: GaitState) -> float:
    """The difference of two states' base velocities [m/s]."""
    return float(np.linalg.norm(np.asarray(a.body_velocity) - np.asarray(b.body_velocity)))


def moved(state: GaitState, shift) -> GaitState:
    """``state`` moved on the ground by ``shift`` (x, y) [m]."""
    on_ground = np.array([shift[0], shift[1], 0.0])
    return replace(
        state,
        body_position=np.asarray(state.body_position) + on_ground,
        feet=np.asarray(state.feet) + on_ground,
    )


@dataclass(frozen=True)
class Start:
    """Where a cycle starts: the state, which start it is (NOMINAL, CHAINED, MEASURED), the plan
    it continues (Planner.plan's ``previous``; None from a measured state) and the shift on the
    ground applied to the chained end state [m] (None: not moved)."""

    state: GaitState
    source: str
    previous: object = None
    shift: Optional[np.ndarray] = None


@dataclass
class _Cycle:
    end: GaitState  # the planned end state as published
    applied: np.ndarray  # the chain's total shift on the ground up to this cycle [m]


class CycleChain:
    """The chain of planned cycles of one planner (not thread-safe: its owner serialises)."""

    def __init__(self, robot: RobotModel, tolerance: float):
        self.robot, self.tolerance = robot, tolerance
        self.state = GaitState.standing(robot)
        self.previous = None  # the last plan
        self.ended: Optional[str] = "not started"  # why the chain has ended, None: it goes on
        self._cycles: OrderedDict = OrderedDict()
        self._applied = np.zeros(2)
        self._correction: Optional[np.ndarray] = None

    def end(self, reason: str) -> None:
        """Start the next cycle from the measured state (a fault, a restart, a reset)."""
        self.ended = reason
        self._correction = None

    def start(self, measured: Optional[GaitState], at_rest: bool) -> Start:
        """The next cycle's start, from the fresh measured state (None: none) and whether the
        robot is at rest (every planned cycle executed)."""
        if measured is not None and (self.ended is not None or at_rest):
            if (
                deviation(measured, self.state) > self.tolerance
                or velocity_deviation(measured, self.state) > self.tolerance / VELOCITY_TIME
            ):
                return Start(self.anchored(measured), MEASURED)
        if self.ended is not None:
            if self.previous is None:
                return Start(self.state, NOMINAL)
            if measured is None:  # where the robot is is unknown: the standing pattern
                return Start(self.standing_under(self.state), NOMINAL)
            return Start(self.state, CHAINED, self.previous)
        if self._correction is not None:
            correction = self._correction
            return Start(moved(self.state, correction), MEASURED, self.previous, correction)
        return Start(self.state, CHAINED, self.previous)

    def anchored(self, measured: GaitState) -> GaitState:
        """A measured state as a cycle's start: where the robot is on the ground, at the
        planned body height (a tracking robot sags under its load; planning from the sagged
        height would take away the joint error that carries it) and the chain's time."""
        body = np.asarray(measured.body_position, dtype=float).copy()
        body[2] = self.state.body_position[2]
        return replace(measured, body_position=body, time=self.state.time)

    def standing_under(self, state: GaitState) -> GaitState:
        """The robot's standing pattern with its base over ``state``'s, at ``state``'s time."""
        standing = GaitState.standing(self.robot)
        shift = np.asarray(state.body_position[:2]) - np.asarray(standing.body_position[:2])
        return replace(moved(standing, shift), time=state.time)

    def published(self, key, plan, start: Start) -> None:
        """A plan from ``start`` was published; its trajectory is known by ``key``."""
        if start.source != CHAINED and start.shift is None:  # a new anchor on the ground
            self._cycles.clear()
            self._applied = np.zeros(2)
        elif start.shift is not None:
            self._applied = self._applied + start.shift
        self._correction = None
        self.state, self.previous, self.ended = plan.end_state, plan, None
        self._cycles[key] = _Cycle(plan.end_state, self._applied.copy())
        while len(self._cycles) > KEPT_CYCLES:
            self._cycles.popitem(last=False)

    def executed(self, key, measured: GaitState) -> Optional[float]:
        """The robot measured at the end of cycle ``key``: the chain is to be moved by the drift
        not yet applied, when that is over tolerance.  The drift [m]; None for an unknown
        cycle."""
        cycle = self._cycles.get(key)
        if cycle is None or self.ended is not None:
            return None
        drift = np.asarray(measured.body_position[:2]) - np.asarray(cycle.end.body_position[:2])
        correction = drift - (self._applied - cycle.applied)
        self._correction = correction if np.linalg.norm(correction) > self.tolerance else None
        return float(np.linalg.norm(drift))
