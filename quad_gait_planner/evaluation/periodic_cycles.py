"""Periodic crawl cycles of one planner and command, evaluated for the paper's analyses.

A *periodic* cycle (``periodic_state``) starts with the body at +yh from the feet's mid-line,
moving at the mean speed, so steps 1 and 3 both shift it by 2 yh, like the paper's "from yh1 to
-yh1".  ``CycleCache`` evaluates such cycles at (per, yh) with the exact multibody ZMP of
``Planner.evaluate`` (the cart-table ZMP of the same motion kept beside it) and memoises their
scalar summaries (``CycleEvaluation``: reach, joint limits, lateral ZMP peak, support margins);
``CycleCache.route`` gives a cycle's whole ZMP route with its support polygons (``ZmpRoute``,
fig. 14-16).  Every other analysis module takes a ``CycleCache``.

Units: metres, seconds, radians, Hz; world frame (REP 103, y to the left).  Leg names as
LEG_NAMES; the paper's leg numbers are not used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from ..model.kinematics import leg_reach_residuals
from ..planning.planner import Planner
from ..model.robot_model import RobotModel
from ..gait.support_polygon import SupportPolygon
from ..gait.zmp import zmp_trajectory


def periodic_state(robot: RobotModel, command: StepCommand, yh: float) -> GaitState:
    """The start of a steady-state cycle: the standing feet, the body at +yh [m] from the feet's
    mid-line (where the previous cycle's last step left it), moving forward at the mean speed
    length / (4 T) with no acceleration.  With sequence B the cycle's steps 1 and 3 (lh and rh)
    then each shift the body by 2 yh."""
    standing = GaitState.standing(robot)
    mid_line = float(np.mean(standing.feet[:, 1]))
    position = standing.body_position.copy()
    position[1] = mid_line + yh
    velocity = np.array([command.length / (4.0 * command.step_duration), 0.0, 0.0])
    return GaitState(
        body_position=position,
        body_velocity=velocity,
        body_acceleration=np.zeros(3),
        feet=standing.feet.copy(),
    )


def lateral_limit(state: GaitState) -> float:
    """Distance [m] from the feet's mid-line to the nearer lateral support edge (the line of the
    left or right feet): the paper's "y = 25" for its robot, 0.25 m for our default robot."""
    y = np.asarray(state.feet, dtype=float)[:, 1]
    mid_line = float(np.mean(y))
    return float(min(np.max(y) - mid_line, mid_line - np.min(y)))


@dataclass(frozen=True)
class CycleEvaluation:
    """One periodic cycle at (per [-], yh [m]).

    reachable: every foot within reach at every sample (if not, the numbers below are NaN);
    joint_excess [rad]: largest joint-limit violation (<= 0 when within limits);
    peak_lateral, peak_lateral_cart [m]: max |ZMP_y - mid-line| during phase 1 of the shifting
    steps, exact and cart-table; min_shift_margin [m]: smallest support-polygon margin there;
    min_swing_margin [m]: smallest margin during the swing phases 2-3 of all four steps;
    min_margin [m]: over the whole cycle.
    """

    per: float
    yh: float
    reachable: bool
    joint_excess: float = math.nan
    peak_lateral: float = math.nan
    peak_lateral_cart: float = math.nan
    min_shift_margin: float = math.nan
    min_swing_margin: float = math.nan
    min_margin: float = math.nan

    @property
    def kinematic_ok(self) -> bool:
        """Reachable and within the joint limits."""
        return self.reachable and self.joint_excess <= 1e-9


@dataclass(frozen=True)
class ZmpRoute:
    """A cycle's ZMP route with its support polygons (fig. 14-16).

    per [-], yh [m]; time [s] (N); zmp, zmp_cart (N x 2) [m]; body (N x 2) [m]: body x, y;
    margin (N) [m]; step (N, 0-based), phase (N, 1-3); mid_line [m]; limit [m];
    polygons: one (step, phase, vertices (k x 2) [m]) per phase, counter-clockwise.
    """

    per: float
    yh: float
    time: np.ndarray
    zmp: np.ndarray
    zmp_cart: np.ndarray
    body: np.ndarray
    margin: np.ndarray
    step: np.ndarray
    phase: np.ndarray
    mid_line: float
    limit: float
    polygons: tuple[tuple[int, int, np.ndarray], ...]


class CycleCache:
    """Evaluates periodic cycles of one planner, command and sample rate [Hz], memoised by
    (per, yh) (the memo only saves time: an entry never changes)."""

    def __init__(self, planner: Planner, command: StepCommand, rate: float):
        if not rate > 0.0:
            raise ValueError(f"rate: must be positive [Hz], got {rate}")
        self.planner = planner
        self.command = command
        self.rate = float(rate)
        self.limit = lateral_limit(periodic_state(planner.robot, command, 0.0))
        self._memo: dict[tuple[float, float], CycleEvaluation] = {}

    @property
    def evaluations(self) -> int:
        """How many distinct cycles have been evaluated."""
        return len(self._memo)

    def _sample(self, per: float, yh: float):
        state = periodic_state(self.planner.robot, self.command, yh)
        sampled = sample_cycle(
            cycle_segments(self.command, state, self.planner.config.sequence, per, yh),
            state.time,
            self.rate,
        )
        return state, sampled

    def _reachable(self, sampled) -> bool:
        relative = sampled.foot_position - sampled.body_position[:, None, :]
        for leg, geometry in enumerate(self.planner.geometries):
            residuals = leg_reach_residuals(geometry, relative[:, leg, :].T)
            if min(float(np.min(r)) for r in residuals) < 0.0:
                return False
        return True

    def _full(self, per: float, yh: float):
        """(state, sampled, motion, exact ZMP, margin) or None when a foot is out of reach."""
        state, sampled = self._sample(per, yh)
        # Checked first: beyond reach the compiled IK gives NaN and evaluate fails on the polygon.
        if not self._reachable(sampled):
            return None
        sampled, motion, zmp, margin = self.planner.evaluate(
            self.command, state, per, yh, self.rate
        )
        return state, sampled, motion, zmp, margin

    def evaluate(self, per: float, yh: float) -> CycleEvaluation:
        """The scalar summary of the periodic cycle at (per, yh [m])."""
        key = (round(float(per), 12), round(float(yh), 12))
        if key in self._memo:
            return self._memo[key]
        full = self._full(per, yh)
        if full is None:
            result = CycleEvaluation(per=per, yh=yh, reachable=False)
        else:
            state, sampled, motion, zmp, margin = full
            robot = self.planner.robot
            mid_line = float(np.mean(np.asarray(state.feet)[:, 1]))
            joints = motion.q[:, robot.joint_q_indices()]
            excess = float(
                np.max(np.maximum(robot.lower_limit - joints, joints - robot.upper_limit))
            )
            shifting = _shifting_mask(sampled)
            swing = sampled.phase >= 2
            cart = zmp_trajectory(
                robot,
                motion.q[shifting],
                motion.v[shifting],
                motion.a[shifting],
                method="cart_table",
            )
            result = CycleEvaluation(
                per=per,
                yh=yh,
                reachable=True,
                joint_excess=excess,
                peak_lateral=float(np.max(np.abs(zmp[shifting, 1] - mid_line))),
                peak_lateral_cart=float(np.max(np.abs(cart[:, 1] - mid_line))),
                min_shift_margin=float(np.min(margin[shifting])),
                min_swing_margin=float(np.min(margin[swing])),
                min_margin=float(np.min(margin)),
            )
        self._memo[key] = result
        return result

    def route(self, per: float, yh: float) -> ZmpRoute:
        """The full ZMP route of the periodic cycle at (per, yh [m]); ValueError if unreachable."""
        full = self._full(per, yh)
        if full is None:
            raise ValueError(f"yh: {yh:.4f} m at per {per:.2f} puts a foot out of reach")
        state, sampled, motion, zmp, margin = full
        cart = zmp_trajectory(
            self.planner.robot, motion.q, motion.v, motion.a, method="cart_table"
        )
        polygons = []
        for step, phase in sorted(set(zip(sampled.step.tolist(), sampled.phase.tolist()))):
            first = int(np.flatnonzero((sampled.step == step) & (sampled.phase == phase))[0])
            points = sampled.foot_position[first][sampled.stance[first]][:, :2]
            polygons.append((step, phase, SupportPolygon.from_points(points).vertices.copy()))
        return ZmpRoute(
            per=per,
            yh=yh,
            time=sampled.time,
            zmp=zmp,
            zmp_cart=cart,
            body=sampled.body_position[:, :2].copy(),
            margin=margin,
            step=sampled.step,
            phase=sampled.phase,
            mid_line=float(np.mean(np.asarray(state.feet)[:, 1])),
            limit=self.limit,
            polygons=tuple(polygons),
        )


def _shifting_mask(sampled) -> np.ndarray:
    """Samples of phase 1 in the steps whose phase 1 moves the body sideways."""
    mask = np.zeros(len(sampled.time), dtype=bool)
    for step in np.unique(sampled.step):
        chosen = (sampled.step == step) & (sampled.phase == 1)
        y = sampled.body_position[chosen, 1]
        if len(y) and float(np.max(y) - np.min(y)) > 1e-9:
            mask |= chosen
    if not mask.any():  # yh = 0: no shift, so the "shift" phases are all phase-1 samples
        mask = sampled.phase == 1
    return mask
