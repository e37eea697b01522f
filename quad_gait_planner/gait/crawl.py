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

A command with a sideways stride or a turn (or a start that still turns) is built by the
steering construction (``_steering_segments``): the feet's frame moves a quarter of the cycle's
rigid motion per step (``cycle_transform``), every foot lands where that motion takes it, and the
body's x, y and yaw follow quintics per phase, its sway yh in the body frame.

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
    per cycle, forward in the body frame), swing apex ``height`` [m] above the ground, ``speed``
    [m/s]: the feet's mean travel per cycle over the cycle's duration (for a straight stride, the
    body's mean speed); ``lateral`` [m]: the sideways stride per cycle (left positive); ``turn``
    [rad]: the body's yaw change per cycle (counter-clockwise positive); ``travel`` [m]: the
    feet's mean travel per cycle when the command turns (``CommandChecks.validate`` sets it from
    the robot's standing feet; without a turn it is the stride's length)."""

    length: float
    height: float
    speed: float
    lateral: float = 0.0
    turn: float = 0.0
    travel: float | None = None

    @property
    def steers(self) -> bool:
        """True when the command walks sideways or turns (the gait's steering construction)."""
        return self.lateral != 0.0 or self.turn != 0.0

    @property
    def foot_travel(self) -> float:
        """[m] How far a foot moves in a cycle, on average over the four feet."""
        if self.travel is not None:
            return self.travel
        return self.length if self.lateral == 0.0 else math.hypot(self.length, self.lateral)

    @property
    def step_duration(self) -> float:
        """T [s]: one leg step; a cycle is four."""
        return self.foot_travel / (4.0 * self.speed)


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
    centre of a spherical foot); time [s]; yaw [rad] of the level body about z (REP 103: 0
    faces x), yaw_rate [rad/s], yaw_acceleration [rad/s^2].
    """

    body_position: np.ndarray
    body_velocity: np.ndarray
    body_acceleration: np.ndarray
    feet: np.ndarray
    time: float = 0.0
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_acceleration: float = 0.0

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
    part of the body's x curve (phases 2 and 3 share one body segment).  A steering segment
    (``steering``) also has the body's yaw [rad] as a curve (body_yaw) and moves the body's y in
    phases 2 and 3 along the x curve's timing, and its swing foot's y is a curve too.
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
    steering: bool = False
    body_yaw: list | None = None

    def stance_legs(self) -> tuple[int, ...]:
        """Indices of the legs on the ground during this phase."""
        return tuple(leg for leg in range(len(LEG_NAMES)) if leg != self.swing_leg)

    def keypoints(self, u: float) -> tuple[list, list, list, list, list, list]:
        """Key points at phase fraction u in [0, 1]: body p, v, a (3 each); feet p, v, a (4 x 3).

        Plain lists of numbers or CasADi expressions.
        """
        ub = self.body_u0 + u * self.body_du
        x, vx, ax = quintic_eval(self.body_x, ub, self.body_x_duration)
        if self.steering:
            y, vy, ay = quintic_eval(self.body_y, ub, self.body_x_duration)
        elif self.phase == 1:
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
            if self.steering:
                fy, fvy, fay = quintic_eval(self.swing_y, u, self.duration)
            else:
                fy, fvy, fay = self.swing_y, 0.0, 0.0
            feet_p[self.swing_leg] = [fx, fy, fz]
            feet_v[self.swing_leg] = [fvx, fvy, fvz]
            feet_a[self.swing_leg] = [fax, fay, faz]
        return body[0], body[1], body[2], feet_p, feet_v, feet_a

    def yaw_keypoints(self, u: float) -> list:
        """The body's yaw [rad], yaw rate [rad/s] and yaw acceleration [rad/s^2] at phase
        fraction u (zeros for a segment that does not steer)."""
        if self.body_yaw is None:
            return [0.0, 0.0, 0.0]
        return list(
            quintic_eval(self.body_yaw, self.body_u0 + u * self.body_du, self.body_x_duration)
        )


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
    segments: Sequence[Segment], index: np.ndarray, u: np.ndarray, yaw: bool = False
) -> tuple[np.ndarray, ...]:
    """``Segment.keypoints`` for samples of many numeric segments at once: sample k is segment
    ``index[k]`` at phase fraction ``u[k]``.  Returns body p, v, a (m x 3) and feet p, v, a
    (m x 4 x 3), and with ``yaw`` the body's yaw, yaw rate and yaw acceleration (m x 3).

    In the power basis, by Horner's rule: the planner's checks evaluate whole cycles many times
    per plan, and the validated Bernstein evaluation costs ~10x more.  Every segment's curves
    are stacked and each sample picks its segment's row, so a whole cycle costs a few numpy
    calls instead of a few per segment.  A phase without a y curve or without a swing foot gets
    a constant curve (its rates come out as exact zeros).
    """
    index, u = np.asarray(index, dtype=int), np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    flat = [0.0] * 6
    curves = np.array(
        [
            [
                s.body_x,
                s.body_y if s.phase == 1 or s.steering else flat,
                *([s.swing_x, s.swing_z] if s.swing_leg is not None else [flat] * 2),
                s.swing_y if s.steering and s.swing_leg is not None else flat,
                s.body_yaw if s.body_yaw is not None else flat,
            ]
            for s in segments
        ],
        dtype=float,
    )  # segments x 6 x 6
    coefficients = curves @ _BEZIER_TO_POWER.T  # in powers of u
    # A constant y is set in the power basis itself: converted, its rates would be round-off,
    # not the exact zeros of a body that does not move sideways while a leg swings.
    for k, segment in enumerate(segments):
        if segment.phase != 1 and not segment.steering:
            coefficients[k, 1, 0] = float(segment.body_y[-1])
        if segment.swing_leg is not None and not segment.steering:
            coefficients[k, 4, 0] = float(segment.swing_y)
    steering = np.array([s.steering for s in segments])
    durations = np.array(
        [
            [float(s.body_x_duration)]
            + [float(s.body_x_duration if s.steering else s.duration)]
            + [float(s.duration)] * 3
            + [float(s.body_x_duration)]
            for s in segments
        ]
    )
    body_u0 = np.array([float(s.body_u0) for s in segments])
    body_du = np.array([float(s.body_du) for s in segments])
    # Per sample: the body x (and yaw) curve's own fraction; y's, the phase's fraction unless the
    # segment steers; then the phase's fraction for the swing foot's x, z and y.
    body_fraction = np.clip(body_u0[index] + u * body_du[index], 0.0, 1.0)
    y_fraction = np.where(steering[index], body_fraction, u)
    fractions = np.stack([body_fraction, y_fraction, u, u, u, body_fraction], axis=1)
    # Horner's rule on the position's, velocity's and acceleration's polynomials (no powers), in
    # place, on coefficients gathered power-major (each power's m x 6 block contiguous).
    results = []
    power_major = np.ascontiguousarray(coefficients.transpose(2, 0, 1))  # 6 x segments x 6
    for order, scale in enumerate((1.0, durations, durations**2)):
        factors = np.array([math.perm(i, order) for i in range(order, 6)], dtype=float)
        chosen = np.take(
            power_major[order:] * factors[:, None, None], index, axis=1
        )  # (6 - order) x m x 6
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
    rows = np.flatnonzero(swing_leg >= 0)
    legs = swing_leg[rows]
    for k, values in enumerate((position, velocity, acceleration)):
        feet[k, rows, legs, 0] = values[rows, 2]
        feet[k, rows, legs, 1] = values[rows, 4]
        feet[k, rows, legs, 2] = values[rows, 3]
    keys = (body[0], body[1], body[2], feet[0], feet[1], feet[2])
    if yaw:
        keys += (np.column_stack([position[:, 5], velocity[:, 5], acceleration[:, 5]]),)
    return keys


def keypoint_columns(
    body_p: np.ndarray,
    body_v: np.ndarray,
    body_a: np.ndarray,
    feet_p: np.ndarray,
    feet_v: np.ndarray,
    feet_a: np.ndarray,
    body_yaw: np.ndarray | None = None,
) -> list[np.ndarray]:
    """Key points of m samples (body m x 3, feet m x 4 x 3) as the symbolic model's six inputs,
    one sample per column (3 x m for the body, 12 x m for the feet); with ``body_yaw`` (m x 3:
    yaw, its rate and acceleration) the steering model's seventh."""
    count = len(body_p)
    columns = [
        body_p.T,
        body_v.T,
        body_a.T,
        feet_p.reshape(count, 12).T,
        feet_v.reshape(count, 12).T,
        feet_a.reshape(count, 12).T,
    ]
    return columns if body_yaw is None else columns + [np.asarray(body_yaw).T]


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
    if steers(command, state):
        return _steering_segments(command, state, sequence, per, yh, T)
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


def steers(command: Any, state: Any = None) -> bool:
    """Whether a cycle (numbers, or an NLP's symbols) needs the steering construction: the
    command's lateral stride or turn, or the start state's yaw rate or yaw acceleration (a cycle
    after a turn), is not a plain zero."""
    values = [getattr(command, "lateral", 0.0), getattr(command, "turn", 0.0)]
    if state is not None:
        values += [getattr(state, "yaw_rate", 0.0), getattr(state, "yaw_acceleration", 0.0)]
    return any(not (isinstance(value, (int, float)) and value == 0.0) for value in values)


def _cos_sin(angle: Any) -> tuple[Any, Any]:
    if isinstance(angle, (int, float, np.floating)):
        return math.cos(angle), math.sin(angle)
    import casadi as ca  # a symbolic angle: the NLP's

    return ca.cos(angle), ca.sin(angle)


def _rotated(cos_sin: tuple[Any, Any], x: Any, y: Any) -> tuple[Any, Any]:
    c, s = cos_sin
    return c * x - s * y, s * x + c * y


def cycle_transform(command: Any, state: GaitState) -> tuple[Any, Any, Any]:
    """The rigid motion of a steering cycle on the ground: the feet's centre at the start (x, y),
    where it ends (x, y), and the turn [rad].  The stride (length, lateral) is in the body frame:
    each of the four steps moves the centre by a quarter of it, turned by the yaw at the step's
    middle (a chord of the arc), and the yaw by a quarter of the turn.  Every foot lands where
    this motion takes its lift-off point."""
    feet = state.feet
    centre = [sum(feet[leg][k] for leg in range(len(LEG_NAMES))) / len(LEG_NAMES) for k in (0, 1)]
    end = list(centre)
    for step in range(4):
        dx, dy = _rotated(
            _cos_sin(state.yaw + (step + 0.5) * command.turn / 4.0),
            command.length / 4.0,
            command.lateral / 4.0,
        )
        end = [end[0] + dx, end[1] + dy]
    return centre, end, command.turn


def moved_foot(transform: tuple, foot: Sequence[Any]) -> list:
    """Where a cycle's rigid motion (``cycle_transform``) takes a foot (x, y, z)."""
    centre, end, turn = transform
    x, y = _rotated(_cos_sin(turn), foot[0] - centre[0], foot[1] - centre[1])
    return [end[0] + x, end[1] + y, foot[2]]


def _steering_segments(
    command: Any, state: GaitState, sequence: str, per: Any, yh: Any, T: Any
) -> list[Segment]:
    """``cycle_segments`` for a command with a lateral stride or a turn.

    The feet's frame (their centre, the body's yaw) moves by a quarter of the cycle's motion per
    step (``cycle_transform``); the body keeps its forward offset from the feet's centre at the
    start and, from phase 1 of each step on, its sway yh in the body frame, away from the swing
    leg's side; its x, y and yaw follow one quintic in phase 1 and one over phases 2 and 3, each
    ending at the moving frame's pose and rate.  The swing foot moves from its lift-off point to
    where the cycle's motion takes it, on minimum-jerk x and y through the mid-point and the
    lift of ``cycle_segments``.
    """
    length, lateral, turn, height = command.length, command.lateral, command.turn, command.height
    transform = cycle_transform(command, state)
    centre, _, _ = transform
    feet = [[state.feet[leg][k] for k in range(3)] for leg in range(len(LEG_NAMES))]
    p = [state.body_position[0], state.body_position[1], state.yaw]
    v = [state.body_velocity[0], state.body_velocity[1], state.yaw_rate]
    a = [state.body_acceleration[0], state.body_acceleration[1], state.yaw_acceleration]
    start_cos_sin = _cos_sin(state.yaw)
    # The body's forward offset from the feet's centre, in the body frame.
    offset_x = start_cos_sin[0] * (p[0] - centre[0]) + start_cos_sin[1] * (p[1] - centre[1])
    body_z = state.body_position[2]
    yaw_rate = turn / (4.0 * T)
    frame = list(centre)
    segments: list[Segment] = []

    def pose(frame_xy, chord, fraction, yaw, side):
        """The moving frame's body pose (x, y, yaw) and rates a fraction into a step."""
        cos_sin = _cos_sin(yaw)
        ox, oy = _rotated(cos_sin, offset_x, -side * yh)
        position = [
            frame_xy[0] + fraction * chord[0] + ox,
            frame_xy[1] + fraction * chord[1] + oy,
            yaw,
        ]
        rate = [chord[0] / T - yaw_rate * oy, chord[1] / T + yaw_rate * ox, yaw_rate]
        return position, rate

    for step, leg_name in enumerate(SEQUENCES[sequence]):
        leg = LEG_NAMES.index(leg_name)
        side = leg_side(leg_name)
        start = step * T
        d1, d_swing = per * T, (1.0 - per) * T
        yaw_k = state.yaw + step * turn / 4.0
        chord = _rotated(
            _cos_sin(state.yaw + (step + 0.5) * turn / 4.0), length / 4.0, lateral / 4.0
        )
        p1, v1 = pose(frame, chord, per, yaw_k + per * turn / 4.0, side)
        p3, v3 = pose(frame, chord, 1.0, yaw_k + turn / 4.0, side)
        phase1 = [
            quintic_control_points(p[k], v[k], a[k], p1[k], v1[k], 0.0, d1) for k in range(3)
        ]
        swing = [
            quintic_control_points(p1[k], v1[k], 0.0, p3[k], v3[k], 0.0, d_swing) for k in range(3)
        ]
        segments.append(
            Segment(
                step,
                1,
                start,
                d1,
                phase1[0],
                d1,
                0.0,
                1.0,
                phase1[1],
                body_z,
                None,
                None,
                None,
                None,
                [list(f) for f in feet],
                True,
                phase1[2],
            )
        )
        lift = feet[leg]
        landing = moved_foot(transform, lift)
        half = d_swing / 2.0
        apex_az = -24.0 * height / (d_swing * d_swing)
        curves = {}
        for k in (0, 1):
            travel = landing[k] - lift[k]
            apex = lift[k] + travel / 2.0
            apex_v = 1.875 * travel / d_swing
            curves[k] = (
                quintic_control_points(lift[k], 0.0, 0.0, apex, apex_v, 0.0, half),
                quintic_control_points(apex, apex_v, 0.0, landing[k], 0.0, 0.0, half),
            )
        ground_z = lift[2]
        lift_z = (
            quintic_control_points(ground_z, 0.0, 0.0, ground_z + height, 0.0, apex_az, half),
            quintic_control_points(ground_z + height, 0.0, apex_az, ground_z, 0.0, 0.0, half),
        )
        for phase, u0 in ((2, 0.0), (3, 0.5)):
            half_index = phase - 2
            segments.append(
                Segment(
                    step,
                    phase,
                    start + d1 + half_index * half,
                    half,
                    swing[0],
                    d_swing,
                    u0,
                    0.5,
                    swing[1],
                    body_z,
                    leg,
                    curves[0][half_index],
                    curves[1][half_index],
                    lift_z[half_index],
                    [list(f) for f in feet],
                    True,
                    swing[2],
                )
            )
        feet[leg] = landing
        frame = [frame[0] + chord[0], frame[1] + chord[1]]
        p, v, a = p3, v3, [0.0, 0.0, 0.0]
    return segments


def end_state(
    command: StepCommand, state: GaitState, sequence: str, per: float, yh: float
) -> GaitState:
    """The state after one cycle with numeric parameters (the next cycle's start)."""
    last = cycle_segments(command, state, sequence, per, yh)[-1]
    body_p, body_v, body_a, _, _, _ = last.keypoints(1.0)
    if steers(command, state):
        transform = cycle_transform(command, state)
        yaw, yaw_rate, yaw_acceleration = (float(value) for value in last.yaw_keypoints(1.0))
        return GaitState(
            body_position=np.array(body_p, dtype=float),
            body_velocity=np.array(body_v, dtype=float),
            body_acceleration=np.array(body_a, dtype=float),
            feet=np.array([moved_foot(transform, foot) for foot in state.feet], dtype=float),
            time=state.time + 4.0 * command.step_duration,
            yaw=yaw,
            yaw_rate=yaw_rate,
            yaw_acceleration=yaw_acceleration,
        )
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
    feet p/v/a (N x 4 x 3), stance (N x 4 bool, LEG_NAMES order), step and phase per sample,
    and the body's yaw [rad], yaw rate [rad/s] and yaw acceleration [rad/s^2] (N x 3; None: a
    level body facing x)."""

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
    body_yaw: np.ndarray | None = None

    def keypoints(self) -> tuple[np.ndarray, ...]:
        """Body p, v, a (N x 3) and feet p, v, a (N x 4 x 3): ``keypoint_columns``' arguments."""
        return (
            self.body_position,
            self.body_velocity,
            self.body_acceleration,
            self.foot_position,
            self.foot_velocity,
            self.foot_acceleration,
        )

    def yaw_columns(self) -> np.ndarray:
        """The body's yaw, yaw rate and yaw acceleration (N x 3), zeros for a level body."""
        if self.body_yaw is None:
            return np.zeros((len(self.time), 3))
        return self.body_yaw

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
    *keys, yaw = cycle_keypoints_batch(segments, owner, u, yaw=True)
    stance_of = np.zeros((len(segments), len(LEG_NAMES)), dtype=bool)
    for index, segment in enumerate(segments):
        stance_of[index, list(segment.stance_legs())] = True
    stance = stance_of[owner]
    phase = np.array([segment.phase for segment in segments])[owner]
    swing_leg = np.array([-1 if s.swing_leg is None else s.swing_leg for s in segments])[owner]
    landed = np.flatnonzero((phase == PHASES_PER_STEP) & (u >= 1.0 - 1e-9) & (swing_leg >= 0))
    stance[landed, swing_leg[landed]] = True  # the swing foot is down again at the phase's end
    columns = [*keys, stance, np.array([segment.step for segment in segments])[owner], phase]
    return SampledCycle(start_time + times, *columns, body_yaw=yaw)
