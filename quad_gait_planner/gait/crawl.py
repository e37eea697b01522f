"""The crawl gait: three phases per leg step, key points on quintic Bezier curves (paper 3, 4-3).

A gait cycle is four leg steps, one per leg in the order of a sequence (fig. 7).  Each step
lasts T = length / (4 speed) [s] and has three phases:

1. (duration per T) all four feet on the ground; the body moves forward by xh1 and sideways to
   the lateral target of the coming swing (away from the swing leg's side, by yh);
2. ((1 - per) T / 2) the swing leg lifts and moves forward to the apex (half the stride ahead,
   ``height`` up);
3. ((1 - per) T / 2) it comes down and lands with zero velocity and acceleration (the paper's
   no-impact assumption).

During phases 2 and 3 the body keeps moving forward with no lateral motion.  Body and feet
follow quintic Bezier segments whose boundary positions, velocities and accelerations are shared
by neighbouring segments, so everything is C2 across every phase boundary and across the seam
between consecutive cycles.

The construction is written in plain arithmetic on (per, yh, T), so the same code gives numbers
for a plan and CasADi expressions for the NLP.  World frame (REP 103), SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pinocchio as pin

from .bezier import quintic_control_points, quintic_eval
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES
from .support_polygon import SupportPolygon

SEQUENCES: dict[str, tuple[str, ...]] = {
    "A": ("lf", "rf", "lh", "rh"),
    "B": ("lh", "lf", "rh", "rf"),  # the paper's choice: one lateral shift per same-side pair
    "C": ("lh", "rf", "rh", "lf"),
}
"""Swing order of each sequence of the paper's fig. 7, legs named as in LEG_NAMES."""

PHASES_PER_STEP = 3


def leg_side(leg_name: str) -> float:
    """+1 for a left leg (y > 0), -1 for a right leg."""
    return 1.0 if leg_name[0] == "l" else -1.0


@dataclass(frozen=True)
class StepCommand:
    """What the operator asks for: stride ``length`` [m] (each foot and the body advance this much
    per cycle), swing apex ``height`` [m] above the ground, mean forward body ``speed`` [m/s]."""

    length: float
    height: float
    speed: float

    @property
    def step_duration(self) -> float:
        """T [s]: one leg step; a cycle is four."""
        return self.length / (4.0 * self.speed)


@dataclass(frozen=True)
class GaitParameters:
    """The paper's table 2, for one leg step (body frame quantities along x and y).

    step_duration T [s]; per: fraction of T with all four feet down; xh [m]: body advance per
    step; xh1 [m]: body advance in phase 1; xdh1 [m/s] and xdd1 [m/s^2]: body velocity and
    acceleration at the end of phase 1; yh1, yh2, yh3 [m]: lateral body motion in phases 1-3
    (yh2 = yh3 = 0: no lateral motion while a leg swings); xal [m]: forward travel of the swing
    foot; zal [m]: its lift.  yh is the lateral offset of the body from the feet's mid-line
    during a swing; yh1 is the travel to get there (2 yh between opposite sides, yh from rest).
    """

    step_duration: float
    per: float
    xh: float
    xh1: float
    xdh1: float
    xdd1: float
    yh1: float
    yh2: float
    yh3: float
    xal: float
    zal: float


@dataclass(frozen=True)
class GaitState:
    """Where a cycle starts (and the previous one ended): world frame, level body.

    body_position [m], body_velocity [m/s], body_acceleration [m/s^2] (3 each); feet [m] (4 x 3,
    LEG_NAMES order: the foot frames, standing on the ground at z = the robot's foot_radius, the
    centre of a spherical foot); time [s].
    """

    body_position: np.ndarray
    body_velocity: np.ndarray
    body_acceleration: np.ndarray
    feet: np.ndarray
    time: float = 0.0

    @staticmethod
    def standing(robot: RobotModel) -> "GaitState":
        """At rest in the robot's standing configuration, body over the origin."""
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.q_standing)
        feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
        feet[:, 2] = robot.foot_radius
        return GaitState(
            body_position=robot.q_standing[:3].copy(),
            body_velocity=np.zeros(3),
            body_acceleration=np.zeros(3),
            feet=feet,
        )


@dataclass(frozen=True)
class Segment:
    """One phase of one step: the key-point curves over a duration (symbolic or numeric).

    body_x, body_y: quintic control points (6 each); body_z [m]: constant height; swing_leg:
    index into LEG_NAMES or None (phase 1); swing_x, swing_z: control points of the swing foot,
    swing_y [m] constant; feet: the stance foot positions (4 x 3, the swing leg's entry is its
    lift-off point; nested lists); step, phase: 0-based step index in the cycle and 1-based phase
    number; start [s] and duration [s] relative to the cycle start; body_u0, body_du: this phase's
    part of the body's x curve (phases 2 and 3 share one body segment).
    """

    step: int
    phase: int
    start: Any
    duration: Any
    body_x: list
    body_x_duration: Any
    body_u0: float
    body_du: float
    body_y: list
    body_z: float
    swing_leg: int | None
    swing_x: list | None
    swing_y: Any
    swing_z: list | None
    feet: list

    def stance_legs(self) -> tuple[int, ...]:
        """Indices of the legs on the ground during this phase."""
        return tuple(leg for leg in range(len(LEG_NAMES)) if leg != self.swing_leg)

    def keypoints(self, u: float) -> tuple[list, list, list, list, list, list]:
        """Key points at phase fraction u in [0, 1]: body p, v, a (3 each); feet p, v, a (4 x 3).

        Plain lists of numbers or CasADi expressions.
        """
        ub = self.body_u0 + u * self.body_du
        x, vx, ax = quintic_eval(self.body_x, ub, self.body_x_duration)
        if self.phase == 1:
            y, vy, ay = quintic_eval(self.body_y, u, self.duration)
        else:
            y, vy, ay = self.body_y[-1], 0.0, 0.0
        body = ([x, y, self.body_z], [vx, vy, 0.0], [ax, ay, 0.0])
        feet_p = [list(foot) for foot in self.feet]
        feet_v = [[0.0, 0.0, 0.0] for _ in self.feet]
        feet_a = [[0.0, 0.0, 0.0] for _ in self.feet]
        if self.swing_leg is not None:
            fx, fvx, fax = quintic_eval(self.swing_x, u, self.duration)
            fz, fvz, faz = quintic_eval(self.swing_z, u, self.duration)
            feet_p[self.swing_leg] = [fx, self.swing_y, fz]
            feet_v[self.swing_leg] = [fvx, 0.0, fvz]
            feet_a[self.swing_leg] = [fax, 0.0, faz]
        return body[0], body[1], body[2], feet_p, feet_v, feet_a


_BEZIER_TO_POWER = np.array(
    [
        [
            math.comb(5, i) * math.comb(5 - i, j - i) * (-1) ** (j - i) if j >= i else 0
            for i in range(6)
        ]
        for j in range(6)
    ],
    dtype=float,
)
"""Quintic Bezier control points -> coefficients of u^0..u^5 (B_i^5 expanded)."""


def cycle_keypoints_batch(
    segments: Sequence[Segment], index: np.ndarray, u: np.ndarray
) -> tuple[np.ndarray, ...]:
    """``Segment.keypoints`` for samples of many numeric segments at once: sample k is segment
    ``index[k]`` at phase fraction ``u[k]``.  Returns body p, v, a (m x 3) and feet p, v, a
    (m x 4 x 3).

    In the power basis, by Horner's rule: the planner's checks evaluate whole cycles many times
    per plan, and the validated Bernstein evaluation costs ~10x more.  Every segment's curves
    are stacked and each sample picks its segment's row, so a whole cycle costs a few numpy
    calls instead of a few per segment.  A phase without a y curve or without a swing foot gets
    a constant curve (its rates come out as exact zeros).
    """
    index, u = np.asarray(index, dtype=int), np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    curves = np.array(
        [
            [
                s.body_x,
                s.body_y if s.phase == 1 else [0.0] * 6,
                *([s.swing_x, s.swing_z] if s.swing_leg is not None else [[0.0] * 6] * 2),
            ]
            for s in segments
        ],
        dtype=float,
    )  # segments x 4 x 6
    coefficients = curves @ _BEZIER_TO_POWER.T  # in powers of u
    # A constant y is set in the power basis itself: converted, its rates would be round-off,
    # not the exact zeros of a body that does not move sideways while a leg swings.
    for k, segment in enumerate(segments):
        if segment.phase != 1:
            coefficients[k, 1, 0] = float(segment.body_y[-1])
    durations = np.array([[float(s.body_x_duration)] + [float(s.duration)] * 3 for s in segments])
    body_u0 = np.array([float(s.body_u0) for s in segments])
    body_du = np.array([float(s.body_du) for s in segments])
    # Per sample: the body x curve's own fraction, then the phase's fraction for y, swing x, z.
    fractions = np.stack([np.clip(body_u0[index] + u * body_du[index], 0.0, 1.0), u, u, u], axis=1)
    # Horner's rule on the position's, velocity's and acceleration's polynomials (no powers), in
    # place, on coefficients gathered power-major (each power's m x 4 block contiguous).
    results = []
    power_major = np.ascontiguousarray(coefficients.transpose(2, 0, 1))  # 6 x segments x 4
    for order, scale in enumerate((1.0, durations, durations**2)):
        factors = np.array([math.perm(i, order) for i in range(order, 6)], dtype=float)
        chosen = np.take(
            power_major[order:] * factors[:, None, None], index, axis=1
        )  # (6 - order) x m x 4
        value = chosen[-1].copy()
        for i in range(chosen.shape[0] - 2, -1, -1):
            value *= fractions
            value += chosen[i]
        results.append(value / np.take(scale, index, axis=0) if order else value)
    position, velocity, acceleration = results
    m = len(u)
    body = np.zeros((3, m, 3))
    for k, values in enumerate((position, velocity, acceleration)):
        body[k, :, :2] = values[:, :2]
    body[0, :, 2] = np.array([float(s.body_z) for s in segments])[index]
    feet = np.zeros((3, m, len(LEG_NAMES), 3))
    feet[0] = np.take(np.array([s.feet for s in segments], dtype=float), index, axis=0)
    swing_leg = np.array([-1 if s.swing_leg is None else s.swing_leg for s in segments])[index]
    swing_y = np.array([float(s.swing_y) if s.swing_leg is not None else 0.0 for s in segments])[
        index
    ]
    rows = np.flatnonzero(swing_leg >= 0)
    legs = swing_leg[rows]
    for k, values in enumerate((position, velocity, acceleration)):
        feet[k, rows, legs, 0] = values[rows, 2]
        feet[k, rows, legs, 2] = values[rows, 3]
    feet[0, rows, legs, 1] = swing_y[rows]
    return body[0], body[1], body[2], feet[0], feet[1], feet[2]


def keypoint_columns(
    body_p: np.ndarray,
    body_v: np.ndarray,
    body_a: np.ndarray,
    feet_p: np.ndarray,
    feet_v: np.ndarray,
    feet_a: np.ndarray,
) -> list[np.ndarray]:
    """Key points of m samples (body m x 3, feet m x 4 x 3) as the symbolic model's six inputs,
    one sample per column (3 x m for the body, 12 x m for the feet)."""
    count = len(body_p)
    return [
        body_p.T,
        body_v.T,
        body_a.T,
        feet_p.reshape(count, 12).T,
        feet_v.reshape(count, 12).T,
        feet_a.reshape(count, 12).T,
    ]


def gait_parameters(
    command: StepCommand, per: float, yh: float, previous_yh: float
) -> GaitParameters:
    """The table-2 values of the first step of a cycle for given free parameters (numbers)."""
    step_duration = command.step_duration
    xh = command.length / 4.0
    return GaitParameters(
        step_duration=step_duration,
        per=per,
        xh=xh,
        xh1=per * xh,
        xdh1=xh / step_duration,
        xdd1=0.0,
        yh1=yh + previous_yh,
        yh2=0.0,
        yh3=0.0,
        xal=command.length,
        zal=command.height,
    )


def cycle_segments(
    command: StepCommand,
    state: GaitState,
    sequence: str,
    per: Any,
    yh: Any,
    step_duration: Any = None,
) -> list[Segment]:
    """The 12 phase segments of one gait cycle from ``state``, for free parameters per and yh [m].

    Plain arithmetic on every input, so per, yh, step_duration [s] (default: the command's T),
    the command's fields and the state's entries may all be CasADi symbols.  The body advances
    length / 4 per step at the mean speed: xh1 = per xh, and its forward velocity at every phase
    boundary is xh / T with zero acceleration, except where the cycle starts (the previous
    state's velocity and acceleration carry over, so the seam is C2).
    """
    if sequence not in SEQUENCES:
        raise ValueError(
            f"sequence: unknown sequence {sequence!r}; expected one of {list(SEQUENCES)}"
        )
    T = command.step_duration if step_duration is None else step_duration
    length, height = command.length, command.height
    xh = length / 4.0
    speed = xh / T
    feet = [[state.feet[leg][k] for k in range(3)] for leg in range(len(LEG_NAMES))]
    x, vx, ax = state.body_position[0], state.body_velocity[0], state.body_acceleration[0]
    y, vy, ay = state.body_position[1], state.body_velocity[1], state.body_acceleration[1]
    y_mid = sum(foot[1] for foot in feet) / len(feet)
    body_z = state.body_position[2]
    segments: list[Segment] = []
    for step, leg_name in enumerate(SEQUENCES[sequence]):
        leg = LEG_NAMES.index(leg_name)
        start = step * T
        d1, d_swing = per * T, (1.0 - per) * T
        # Phase 1: forward by per * xh and sideways, away from the swing leg's side.
        y_target = y_mid - leg_side(leg_name) * yh
        body_x1 = quintic_control_points(x, vx, ax, x + per * xh, speed, 0.0, d1)
        body_y1 = quintic_control_points(y, vy, ay, y_target, 0.0, 0.0, d1)
        body_x23 = quintic_control_points(x + per * xh, speed, 0.0, x + xh, speed, 0.0, d_swing)
        segments.append(
            Segment(
                step,
                1,
                start,
                d1,
                body_x1,
                d1,
                0.0,
                1.0,
                body_y1,
                body_z,
                None,
                None,
                None,
                None,
                [list(f) for f in feet],
            )
        )
        # Phases 2 and 3: the swing foot follows a minimum-jerk forward motion and a lift whose
        # apex acceleration (-24 h / T_swing^2) is that of the smooth bump 64 h s^3 (1 - s)^3,
        # from and back to its stance height (flat ground).
        lift_x, lift_y, ground_z = feet[leg][0], feet[leg][1], feet[leg][2]
        half = d_swing / 2.0
        apex_vx = 1.875 * length / d_swing
        apex_az = -24.0 * height / (d_swing * d_swing)
        apex_x = lift_x + length / 2.0
        swing_x2 = quintic_control_points(lift_x, 0.0, 0.0, apex_x, apex_vx, 0.0, half)
        swing_z2 = quintic_control_points(
            ground_z, 0.0, 0.0, ground_z + height, 0.0, apex_az, half
        )
        swing_x3 = quintic_control_points(apex_x, apex_vx, 0.0, lift_x + length, 0.0, 0.0, half)
        swing_z3 = quintic_control_points(
            ground_z + height, 0.0, apex_az, ground_z, 0.0, 0.0, half
        )
        flat_y = [y_target] * 6
        for phase, sx, sz, u0 in ((2, swing_x2, swing_z2, 0.0), (3, swing_x3, swing_z3, 0.5)):
            segments.append(
                Segment(
                    step,
                    phase,
                    start + d1 + (phase - 2) * half,
                    half,
                    body_x23,
                    d_swing,
                    u0,
                    0.5,
                    flat_y,
                    body_z,
                    leg,
                    sx,
                    lift_y,
                    sz,
                    [list(f) for f in feet],
                )
            )
        feet[leg][0] = feet[leg][0] + length
        x, vx, ax, y, vy, ay = x + xh, speed, 0.0, y_target, 0.0, 0.0
    return segments


def end_state(
    command: StepCommand, state: GaitState, sequence: str, per: float, yh: float
) -> GaitState:
    """The state after one cycle with numeric parameters (the next cycle's start)."""
    body_p, body_v, body_a, _, _, _ = cycle_segments(command, state, sequence, per, yh)[
        -1
    ].keypoints(1.0)
    feet = np.array(state.feet, dtype=float)
    feet[:, 0] += command.length
    return GaitState(
        body_position=np.array(body_p, dtype=float),
        body_velocity=np.array(body_v, dtype=float),
        body_acceleration=np.array(body_a, dtype=float),
        feet=feet,
        time=state.time + 4.0 * command.step_duration,
    )


def sample_fractions(duration_bound: float, rate: float) -> np.ndarray:
    """Phase fractions u in [0, 1) giving at least ``rate`` samples per second for any phase
    duration up to ``duration_bound`` [s]."""
    count = max(2, int(math.ceil(duration_bound * rate)))
    return np.arange(count) / count


@dataclass(frozen=True)
class SampledCycle:
    """A cycle evaluated at sample times: time [s] (absolute), body p/v/a (N x 3),
    feet p/v/a (N x 4 x 3), stance (N x 4 bool, LEG_NAMES order), step and phase per sample."""

    time: np.ndarray
    body_position: np.ndarray
    body_velocity: np.ndarray
    body_acceleration: np.ndarray
    foot_position: np.ndarray
    foot_velocity: np.ndarray
    foot_acceleration: np.ndarray
    stance: np.ndarray
    step: np.ndarray
    phase: np.ndarray

    def support_polygon(self, k: int) -> SupportPolygon:
        """The support polygon (ground plane) of the feet in stance at sample k."""
        return SupportPolygon.from_points(self.foot_position[k][self.stance[k]][:, :2])


def sample_cycle(
    segments: Sequence[Segment], start_time: float, rate: float, include_end: bool = True
) -> SampledCycle:
    """Evaluate numeric segments at ``rate`` [Hz] on a uniform time grid, plus the cycle's end.

    A sample exactly on a phase boundary belongs to the later phase; the end belongs to the
    last phase, with the swing foot landed (in stance).
    """
    total = float(sum(float(s.duration) for s in segments))
    times = np.arange(int(np.floor(total * rate + 1e-9)) + 1) / rate
    times = times[times < total - 1e-9]
    if include_end:
        times = np.append(times, total)
    starts = np.array([float(s.start) for s in segments])
    durations = np.array([float(s.duration) for s in segments])
    owner = np.minimum(np.searchsorted(starts, times + 1e-12, side="right") - 1, len(segments) - 1)
    u = np.clip((times - starts[owner]) / durations[owner], 0.0, 1.0)
    keys = cycle_keypoints_batch(segments, owner, u)
    stance_of = np.zeros((len(segments), len(LEG_NAMES)), dtype=bool)
    for index, segment in enumerate(segments):
        stance_of[index, list(segment.stance_legs())] = True
    stance = stance_of[owner]
    phase = np.array([segment.phase for segment in segments])[owner]
    swing_leg = np.array([-1 if s.swing_leg is None else s.swing_leg for s in segments])[owner]
    landed = np.flatnonzero((phase == PHASES_PER_STEP) & (u >= 1.0 - 1e-9) & (swing_leg >= 0))
    stance[landed, swing_leg[landed]] = True  # the swing foot is down again at the phase's end
    columns = [*keys, stance, np.array([segment.step for segment in segments])[owner], phase]
    return SampledCycle(start_time + times, *columns)
