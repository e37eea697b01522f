"""The plant: the quadruped's rigid-body dynamics under joint PD control, with point-foot contacts.

This is the paper's simulation model (section 3-1, eq. 10-11, and 3-2): the equation of motion

    D(q) q'' + C(q, q') q' + g(q) = S^T tau + J_c(q)^T lambda

with the feet that touch the ground held by 3D point-contact constraints J_c q'' + J_c' q' = 0
(the constraint forces lambda are eliminated, as in eq. 11, by pinocchio's
``constraintDynamics``; lambda is the force of the ground on each foot, world axes) and the
joint torques tau from a PD controller on the planned joint trajectory (section 3-2) plus an
inverse-dynamics feed-forward torque.

Contacts follow the physics, not the plan (an active-set model of unilateral contacts):

- a foot in contact is held at its anchor point on the ground (a sticking contact; Baumgarte
  stabilisation pulls it back when the discrete integration lets it drift);
- a contact whose normal force would be negative is released, and the step is solved again
  without it (the most negative one first, until every normal force is >= 0);
- a free foot that crosses the ground while moving down becomes a contact (its anchor is the
  touchdown point on the ground) and an inelastic impact (``impulseDynamics``, restitution 0)
  sets its velocity to zero.

Friction is not enforced: a contact sticks whatever its tangential force, and a tangential
force beyond the friction cone (|f_t| > mu f_n) is reported as a ``slip`` event.

The feed-forward torque is contact-consistent inverse dynamics: RNEA of the target motion
minus J^T f, with ground forces f that carry the needed wrench through its centre of pressure
(``distribute_wrench``).  It is either precomputed along a plan's whole-body motion and
handed in as the trajectory's ``efforts`` (``JointTrajectoryTarget.from_motion(..., stance)``,
the fast path) or recomputed online at every step from the state and the joint targets.

Integration is semi-implicit Euler, v+ = v + dt q'', q+ = integrate(q, dt v+) on the
configuration manifold (the free-flyer's quaternion), at ``PlantConfig.time_step``; the PD
part of the torque is linearly implicit (see ``PlantSimulator``).

Frames and units: world frame (REP 103, z up, flat ground at z = ``ground_height``); q and v
in pinocchio's order (base position [m], base quaternion x y z w, 12 joint angles [rad];
base linear and angular velocity in the base frame, 12 joint rates [rad/s]); forces [N] in
world axes, acting on the robot; torques [N m]; time [s].  Legs in ``LEG_NAMES`` order
(lf, rf, lh, rh).
"""
from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from enum import Enum
from typing import Any, Callable, Optional, Sequence

import numpy as np
import pinocchio as pin

from ..gait import quintic
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED

_LIFTING_MISFIT = 2.0
"""[m/s^2] A stance foot whose target joint motion accelerates it this much (about 0.2 g)
relative to the rigid-body motion the other stance feet imply is treated by the online
feed-forward as lifting: a consistent plan misfits by far less (tracking error only)."""

STATUS_OK = "ok"
STATUS_FELL = "fell"
STATUS_DIVERGED = "diverged"

INTERPOLATIONS = ("quintic", "hermite", "linear")
"""``JointTrajectoryTarget.sample``'s methods between trajectory samples."""


# --- events --------------------------------------------------------------------------------

class EventKind(str, Enum):
    """What happened.  A str enum, so ``event.kind == "tip"`` works."""

    TIP = "tip"              # a foot left the ground while the plan has it in stance
    SLIP = "slip"            # a contact's tangential force left the friction cone (onset)
    FALL = "fall"            # base height or tilt past the limit; ends a run
    LIFTOFF = "liftoff"      # a contact was released (its normal force would pull)
    TOUCHDOWN = "touchdown"  # a free foot reached the ground and became a contact


@dataclass(frozen=True)
class PlantEvent:
    """One event: its kind, time [s] (the end of the step in which it happened), the leg
    (index into LEG_NAMES; None for whole-robot events such as a fall), a readable detail and
    the number that triggered it: for liftoff and tip the normal force [N] the foot would
    have had (negative), for slip the friction ratio |f_t| / f_n [-], for touchdown the
    foot's vertical speed [m/s] (negative), for a fall the base height above the ground [m]
    or its tilt [rad] (the detail says which)."""

    kind: EventKind
    time: float
    leg: Optional[int]
    detail: str
    value: float = math.nan

    @property
    def leg_name(self) -> Optional[str]:
        """The leg's name (lf, rf, lh, rh), or None."""
        return None if self.leg is None else LEG_NAMES[self.leg]


# --- configuration -------------------------------------------------------------------------

@dataclass(frozen=True)
class PlantConfig:
    """Settings of the plant simulator.

    time_step [s]: integration step (1 kHz by default).
    kp [N m/rad], kd [N m s/rad]: joint PD gains, one number for all joints or 12 (robot joint
    order).  None: scaled to the robot (``default_gains``): kp = 4 m g h, with m the total
    mass, g gravity and h the standing base height (the moment of the robot's weight at its
    standing height, four times per radian: 342 N m/rad for the default robot, 21 for
    Solo-12); kd per joint critically damps the joint's own inertia I_j (``joint_own_inertia``),
    kd_j = 2 sqrt(kp I_j).
    feedforward: add an inverse-dynamics torque: the trajectory's ``efforts`` when it has
    them, else the contact-consistent inverse dynamics of the target computed at every step
    (``PlantSimulator.feedforward_torque``).
    feedforward_min_share [-]: the feed-forward gives each of four stance feet at least this
    share of the vertical load when the centre of pressure allows it (``support_weights``).
    mu [-]: friction coefficient, for slip detection.
    tip_grace [s]: in ``run``, a planned-stance foot released less than this before its
    planned liftoff is an early liftoff, not a tip (a schedule sampled at 100 Hz does not
    hold the liftoff instant, and a feed-forward that sheds the load just before it lets the
    foot go a few milliseconds early).
    slip_tolerance [-]: a contact slips when |f_t| > mu f_n + slip_tolerance m g (the
    tolerance keeps a foot being unloaded, whose tiny forces have any ratio, from counting).
    fall_height_fraction [-]: a fall is the base (root joint origin) lower above the ground
    than this fraction of its standing height; fall_tilt [rad]: or the base z axis tilted
    more than this from the vertical.
    baumgarte_kp [1/s^2], baumgarte_kd [1/s]: contact position and velocity corrector gains
    (the contact acceleration is driven to -kp e - kd e' instead of 0).
    ground_height [m]: height of the flat ground.
    contact_tolerance [m]: at ``reset``, feet lower than ground_height + this are contacts; a
    free foot sinking more than this below the ground lands even without crossing it.
    interpolation: between trajectory samples in ``run`` (``JointTrajectoryTarget.sample``):
    "quintic" (through positions, velocities and accelerations, as ros2_control's joint
    trajectory controller does when all three are given), "hermite" (cubic, through positions
    and velocities) or "linear".
    """

    time_step: float = 0.001
    kp: Optional[float | Sequence[float]] = None
    kd: Optional[float | Sequence[float]] = None
    feedforward: bool = True
    feedforward_min_share: float = 0.05
    mu: float = 0.8
    tip_grace: float = 0.02
    slip_tolerance: float = 0.01
    fall_height_fraction: float = 0.5
    fall_tilt: float = 0.5
    baumgarte_kp: float = 2500.0
    baumgarte_kd: float = 100.0
    ground_height: float = 0.0
    contact_tolerance: float = 1e-4
    interpolation: str = "quintic"

    def __post_init__(self) -> None:
        positive = ("time_step", "fall_height_fraction", "fall_tilt")
        non_negative = ("feedforward_min_share", "mu", "tip_grace", "slip_tolerance", "baumgarte_kp",
                        "baumgarte_kd", "contact_tolerance")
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
        if self.feedforward_min_share > 0.25:
            raise ValueError(f"feedforward_min_share: must be at most 0.25 (a quarter of the load "
                             f"per foot), got {self.feedforward_min_share}")
        if self.interpolation not in INTERPOLATIONS:
            raise ValueError(f"interpolation: expected one of {INTERPOLATIONS}, got {self.interpolation!r}")
        if not isinstance(self.feedforward, bool):
            raise ValueError(f"feedforward: expected a bool, got {self.feedforward!r}")
        for name in ("kp", "kd"):
            value = getattr(self, name)
            if value is None:
                continue
            try:
                gains = np.atleast_1d(np.asarray(value, dtype=float))
            except (TypeError, ValueError):
                raise ValueError(f"{name}: expected one or 12 numbers, got {value!r}") from None
            if gains.shape not in ((1,), (12,)) or not np.all(np.isfinite(gains)) or np.any(gains < 0):
                raise ValueError(f"{name}: expected one or 12 finite numbers >= 0, got {value!r}")


def joint_own_inertia(robot: RobotModel) -> np.ndarray:
    """Each joint's own inertia [kg m^2] (12) when standing: 1 / (D^-1)_jj, the inertia that
    a torque on joint j alone meets when everything else, the base included, is free."""
    model = robot.model
    inertia_matrix = pin.crba(model, model.createData(), robot.q_standing)
    inertia_matrix = np.triu(inertia_matrix) + np.triu(inertia_matrix, 1).T
    joint_v = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
    return 1.0 / np.diag(np.linalg.inv(inertia_matrix))[joint_v]


def default_gains(robot: RobotModel, kp: Optional[np.ndarray] = None) -> tuple[np.ndarray, np.ndarray]:
    """(kp [N m/rad], kd [N m s/rad]) per joint (12) scaled to the robot (see PlantConfig);
    with ``kp`` given, that kp and its critically damping kd."""
    if kp is None:
        gravity = float(np.linalg.norm(robot.model.gravity.linear))
        kp = np.full(12, 4.0 * robot.total_mass * gravity * float(robot.q_standing[2]))
    kp = np.broadcast_to(np.asarray(kp, dtype=float).ravel(), (12,)).copy()
    return kp, 2.0 * np.sqrt(kp * joint_own_inertia(robot))


# --- the feed-forward's force distribution -------------------------------------------------

def _barycentric(a: Sequence[float], b: Sequence[float], c: Sequence[float],
                 p: Sequence[float]) -> tuple[float, float, float]:
    """Barycentric coordinates of p in the triangle (a, b, c) (2D points)."""
    abx, aby, acx, acy = b[0] - a[0], b[1] - a[1], c[0] - a[0], c[1] - a[1]
    apx, apy = p[0] - a[0], p[1] - a[1]
    det = abx * acy - acx * aby
    wb = (apx * acy - acx * apy) / det
    wc = (abx * apy - apx * aby) / det
    return 1.0 - wb - wc, wb, wc


def _triangle_det(a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])


def support_weights(points: Sequence[Sequence[float]], target: Sequence[float],
                    floor: float = 0.05) -> list[float]:
    """Weights w_i >= 0 summing to 1 with sum w_i points_i = target: how a vertical load whose
    centre of pressure is ``target`` (x, y) [m] spreads over ground points (n x 2, n <= 4).

    Three points: the barycentric coordinates.  Four (a one-parameter family): the smallest
    (2-norm) weights, moved along the family just enough to give every point at least
    ``floor`` of the load (a stance foot kept lightly loaded is not released by the smallest
    disturbance), or if the target does not allow that, the weights whose smallest entry is
    largest.  Two: the target projected onto the segment; one: 1.  A target outside the
    points' hull gets the nearest weights clipped to >= 0: the load cannot be carried as asked.
    """
    n = len(points)
    if n == 1:
        return [1.0]
    if n == 2:
        (ax, ay), (bx, by) = points[0][:2], points[1][:2]
        ex, ey = bx - ax, by - ay
        length = ex * ex + ey * ey
        t = 0.0 if length <= 0.0 else ((target[0] - ax) * ex + (target[1] - ay) * ey) / length
        t = min(1.0, max(0.0, t))
        return [1.0 - t, t]
    if n == 3:
        if abs(_triangle_det(*points)) < 1e-12:
            weights = [1.0 / 3.0] * 3
        else:
            weights = list(_barycentric(points[0], points[1], points[2], target))
    else:
        # A particular solution in the best-conditioned triangle (weight 0 on the fourth
        # point k) plus s times the family's direction: the fourth point's own barycentric
        # coordinates with -1 at k (sum beta_i p_i - p_k = 0, sum beta_i - 1 = 0).
        triangles = [[i for i in range(4) if i != k] for k in range(4)]
        dets = [abs(_triangle_det(*(points[i] for i in t))) for t in triangles]
        k = max(range(4), key=dets.__getitem__)
        if dets[k] < 1e-12:
            return [0.25] * 4
        i, j, l = triangles[k]
        base = [0.0] * 4
        base[i], base[j], base[l] = _barycentric(points[i], points[j], points[l], target)
        direction = [0.0] * 4
        direction[i], direction[j], direction[l] = _barycentric(points[i], points[j], points[l], points[k])
        direction[k] = -1.0
        # min over i of w_i(s) is concave and piecewise linear: its maximum is at a crossing
        # of a rising and a falling w_i (or the family has no falling entry, which -1 rules out).
        best_s, best = 0.0, -math.inf
        for r in range(4):
            if direction[r] <= 0.0:
                continue
            for f in range(4):
                if direction[f] >= 0.0:
                    continue
                s = (base[f] - base[r]) / (direction[r] - direction[f])
                value = min(base[m] + s * direction[m] for m in range(4))
                if value > best:
                    best_s, best = s, value
        if best <= floor:
            s = best_s
        else:
            low, high = -math.inf, math.inf
            for m in range(4):
                if direction[m] > 0.0:
                    low = max(low, (floor - base[m]) / direction[m])
                elif direction[m] < 0.0:
                    high = min(high, (floor - base[m]) / direction[m])
            norm = sum(d * d for d in direction)
            s = min(max(-sum(b * d for b, d in zip(base, direction)) / norm, low), high)
        weights = [base[m] + s * direction[m] for m in range(4)]
    if min(weights) < 0.0:
        weights = [max(w, 0.0) for w in weights]
        total = sum(weights)
        weights = [w / total for w in weights]
    return weights


def distribute_wrench(force: Sequence[float], moment: Sequence[float], origin: Sequence[float],
                      points: Sequence[Sequence[float]], ground_height: float = 0.0,
                      floor: float = 0.05) -> list[list[float]]:
    """Contact forces f_i [N] (n x 3, world) at ``points`` (n x 3) [m] with sum f_i = ``force``
    [N] and sum (p_i - origin) x f_i = ``moment`` [N m] (world axes, about ``origin``).

    The wrench is put through its centre of pressure on the ground (the point about which it
    has no horizontal moment); ``support_weights`` (with ``floor``) splits it over the feet,
    every foot taking the same share of the tangential force as of the normal one, so all
    feet use the same friction ratio |F_t| / F_z, the smallest that can carry the wrench.
    The remaining moment about the vertical is added as the tangential forces of least norm
    that make it, f_i += m_z z x (p_i - p_mean) / sum |p_i - p_mean|^2 (their sum is zero).
    With no upward force to spread (the robot does not press on the ground) the force is
    split evenly and the moment is not balanced.
    """
    fx, fy, fz = force
    mx, my, mz = moment
    ox, oy, oz = origin
    n = len(points)
    if fz <= 1e-9 * (abs(fx) + abs(fy) + 1.0):
        return [[fx / n, fy / n, fz / n] for _ in range(n)]
    lever_z = oz - ground_height
    target = (ox - (my + lever_z * fx) / fz, oy - (lever_z * fy - mx) / fz)
    weights = support_weights([p[:2] for p in points], target, floor)
    forces = [[w * fx, w * fy, w * fz] for w in weights]
    cx = sum(w * p[0] for w, p in zip(weights, points))
    cy = sum(w * p[1] for w, p in zip(weights, points))
    yaw_residual = mz - ((cx - ox) * fy - (cy - oy) * fx)
    if n >= 2:
        mean_x = sum(p[0] for p in points) / n
        mean_y = sum(p[1] for p in points) / n
        spread = sum((p[0] - mean_x) ** 2 + (p[1] - mean_y) ** 2 for p in points)
        if spread > 0.0:
            rate = yaw_residual / spread
            for f, p in zip(forces, points):
                f[0] -= rate * (p[1] - mean_y)
                f[1] += rate * (p[0] - mean_x)
    return forces


def motion_feedforward(robot: RobotModel, q: np.ndarray, v: np.ndarray, a: np.ndarray,
                       stance: np.ndarray, ground_height: float = 0.0,
                       floor: float = 0.05) -> np.ndarray:
    """Joint torques [N m] (N x 12, robot joint order) that realise a whole-body motion (q N x
    nq, v and a N x nv, e.g. a plan's ``motion``) with the ``stance`` feet (N x 4 bool) on the
    ground: tau = RNEA(q, v, a)_joints - J_joints^T f, the ground forces f spread over the
    stance feet by ``distribute_wrench``.  Suitable as a trajectory's ``efforts``."""
    model, data = robot.model, robot.model.createData()
    feet = robot.foot_frame_ids
    torques = np.empty((len(q), 12))
    for q_k, v_k, a_k, stance_k, torque in zip(q, v, a, np.asarray(stance, dtype=bool).tolist(), torques):
        tau_full = pin.rnea(model, data, q_k, v_k, a_k)
        torque[:] = tau_full[6:]
        legs = [leg for leg in range(4) if stance_k[leg]]
        if not legs:
            continue
        pin.computeJointJacobians(model, data, q_k)
        placement = data.oMi[1]
        rotation = placement.rotation
        jacobians = [pin.getFrameJacobian(model, data, feet[leg], _LWA)[:3, 6:] for leg in legs]
        # getFrameJacobian has placed the feet's frames; updateFramePlacement returns one for less
        # than data.oMf[frame] costs.
        points = [pin.updateFramePlacement(model, data, feet[leg]).translation.tolist() for leg in legs]
        forces = distribute_wrench((rotation @ tau_full[:3]).tolist(),
                                   (rotation @ tau_full[3:6]).tolist(),
                                   placement.translation.tolist(), points, ground_height, floor)
        for jacobian, force in zip(jacobians, forces):
            torque -= jacobian.T @ np.asarray(force)
    return torques


# --- inputs --------------------------------------------------------------------------------

def _float_array(value: Any, name: str, shape: tuple[Optional[int], ...]) -> np.ndarray:
    """``value`` as a finite, read-only float array of the given shape (None: any length)."""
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
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        first = int(np.argmax(steps <= 0.0))
        raise ValueError(f"{name}: must be strictly increasing; sample {first + 1} "
                         f"({times[first + 1]}) follows {times[first]}")
    return times


@dataclass(frozen=True, eq=False)
class JointTrajectoryTarget:
    """A sampled joint trajectory to track (the content of a trajectory_msgs/JointTrajectory).

    time [s] (N, strictly increasing); joint_names (J unique names); positions [rad],
    velocities [rad/s], accelerations [rad/s^2] (N x J, columns in joint_names order);
    efforts [N m] (N x J, optional): feed-forward torques, e.g. ``motion_feedforward`` of a
    plan.  All finite; read-only once built.  ``for_robot`` reorders the columns by name into
    a robot's joint order.  eq=False: numpy fields have no field-wise equality.
    """

    time: np.ndarray
    joint_names: tuple[str, ...]
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    efforts: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        times = _sample_times(self.time, "time")
        names = self.joint_names
        if isinstance(names, str) or not all(isinstance(name, str) for name in names):
            raise ValueError(f"joint_names: expected a sequence of strings, got {names!r}")
        names = tuple(names)
        if len(set(names)) != len(names):
            raise ValueError(f"joint_names: repeated names in {list(names)}")
        shape = (times.shape[0], len(names))
        object.__setattr__(self, "time", times)
        object.__setattr__(self, "joint_names", names)
        for field_name in ("positions", "velocities", "accelerations", "efforts"):
            value = getattr(self, field_name)
            if value is not None or field_name != "efforts":
                object.__setattr__(self, field_name, _float_array(value, field_name, shape))

    def for_robot(self, robot: RobotModel) -> "JointTrajectoryTarget":
        """The same trajectory with its columns in ``robot.joint_names`` order.

        Raises ValueError (field joint_names) unless the names are the robot's, as a set.
        """
        wanted = tuple(robot.joint_names)
        if set(self.joint_names) != set(wanted) or len(self.joint_names) != len(wanted):
            missing = sorted(set(wanted) - set(self.joint_names))
            unknown = sorted(set(self.joint_names) - set(wanted))
            raise ValueError(f"joint_names: must be the joints of robot {robot.name!r}; "
                             f"missing {missing}, unknown {unknown}")
        order = [self.joint_names.index(name) for name in wanted]
        return JointTrajectoryTarget(
            self.time, wanted, self.positions[:, order], self.velocities[:, order],
            self.accelerations[:, order], None if self.efforts is None else self.efforts[:, order])

    @classmethod
    def from_motion(cls, robot: RobotModel, motion: Any, stance: Optional[np.ndarray] = None,
                    ground_height: float = 0.0) -> "JointTrajectoryTarget":
        """The joint part of a ``motion.WholeBodyMotion`` (time, q N x nq, v and a N x nv);
        with ``stance`` (N x 4 bool, e.g. a plan's ``samples.stance``) also its feed-forward
        efforts (``motion_feedforward``; see the comment below for the load at transitions)."""
        iq = robot.joint_q_indices()
        iv = np.concatenate([robot.leg_v_indices(leg) for leg in range(4)])
        q, v, a = np.asarray(motion.q), np.asarray(motion.v), np.asarray(motion.a)
        efforts = None
        if stance is not None:
            stance = np.asarray(stance, dtype=bool)
            if stance.shape != (len(q), 4):
                raise ValueError(f"stance: expected shape {len(q)} x 4, got {stance.shape}")
            # A foot carries feed-forward load only at samples where it and both neighbours are
            # in stance: the (linearly interpolated) load is shed over the sample interval
            # before a liftoff and taken up over the one after a touchdown, never pressed on a
            # foot that is about to leave or not yet down.
            loaded = stance.copy()
            loaded[1:] &= stance[:-1]
            loaded[:-1] &= stance[1:]
            efforts = motion_feedforward(robot, q, v, a, loaded, ground_height)
        return cls(np.asarray(motion.time), tuple(robot.joint_names), q[:, iq], v[:, iv],
                   a[:, iv], efforts)

    def sample(self, times: np.ndarray, method: str = "quintic") -> tuple[np.ndarray, ...]:
        """(positions, velocities, accelerations, efforts or None) at ``times`` [s] (M x J
        each), clamped to the trajectory's time span.  "quintic": per interval the quintic
        through both ends' positions, velocities and accelerations (velocity and acceleration
        are its derivatives); "hermite": cubic Hermite through positions and velocities
        (velocity = its derivative), accelerations linear; "linear": all linear.  Efforts are
        always linear."""
        t = np.clip(np.asarray(times, dtype=float), self.time[0], self.time[-1])
        index = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, len(self.time) - 2)
        t0, t1 = self.time[index], self.time[index + 1]
        h = (t1 - t0)[:, None]
        s = ((t - t0) / (t1 - t0))[:, None]

        def linear(values: np.ndarray) -> np.ndarray:
            return values[index] + s * (values[index + 1] - values[index])

        efforts = None if self.efforts is None else linear(self.efforts)
        if method == "linear":
            return linear(self.positions), linear(self.velocities), linear(self.accelerations), efforts
        if method == "quintic":
            # Coefficients per interval, then gathered per sample (about 10 samples an interval).
            p, v, a, lengths = self.positions, self.velocities, self.accelerations, np.diff(self.time)[:, None]
            c = quintic.coefficients(lengths, p[:-1], v[:-1], a[:-1], p[1:], v[1:], a[1:])
            return (*quintic.evaluate(p[index], tuple(k[index] for k in c), h, s), efforts)
        p0, p1 = self.positions[index], self.positions[index + 1]
        v0, v1 = self.velocities[index], self.velocities[index + 1]
        s2, s3 = s * s, s * s * s
        positions = ((2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * h * v0
                     + (3 * s2 - 2 * s3) * p1 + (s3 - s2) * h * v1)
        velocities = (((6 * s2 - 6 * s) * p0 + (6 * s - 6 * s2) * p1) / h
                      + (3 * s2 - 4 * s + 1) * v0 + (3 * s2 - 2 * s) * v1)
        return positions, velocities, linear(self.accelerations), efforts


@dataclass(frozen=True, eq=False)
class ContactSchedule:
    """The planned stance of each foot: time [s] (N, strictly increasing) and stance (N x 4
    bool, LEG_NAMES order), e.g. a plan's ``samples.time`` and ``samples.stance``.

    Between samples a foot counts as planned stance only when both neighbouring samples say
    so: a transition interval counts as swing, so a foot released anywhere inside the
    interval of a planned liftoff (whose exact time the samples do not hold) is not a tip.
    Before the first sample the first row holds, after the last the last row.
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
        last = len(self.time) - 1
        after = np.clip(np.searchsorted(self.time, t, side="left"), 0, last)
        before = np.clip(np.searchsorted(self.time, t, side="right") - 1, 0, last)
        return self.stance[before] & self.stance[after]


# --- state and outputs ---------------------------------------------------------------------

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


# --- the simulator -------------------------------------------------------------------------

@dataclass
class _ContactSet:
    """pinocchio's constraint models and data for one set of contact feet."""

    legs: tuple[int, ...]
    models: Any
    datas: Any
    data: pin.Data


class PlantSimulator:
    """Integrates the quadruped's dynamics under joint PD (+ feed-forward) control.

    The simulator holds state because it integrates an ODE with a hybrid part: each step
    advances (time, q, v) from the previous values, and the contact set with its anchor
    points (where each stuck foot was put down) depends on the whole history.  That state is
    explicit: ``state`` returns it, ``reset`` sets it, and nothing else carries over between
    steps (pinocchio Data objects, one per contact set met, are work buffers).

    The PD torque is linearly implicit (as MuJoCo treats joint damping): it acts on the
    state at the end of the step, tau = kp (q* - q - dt v+) + kd (v* - v+) + ff, which moves
    dt kd + dt^2 kp onto each unsaturated joint's diagonal of D (pinocchio's armature, on a
    private copy of the model) and keeps stiff gains stable at 1 kHz on light swing legs.

    plant_model (optional): the pinocchio model whose dynamics are integrated, when the real
    robot is not the one the controller knows (a robustness study's model error: other masses,
    inertias, centres of mass).  It must have ``robot.model``'s joints and joint placements;
    the kinematics, the gains, the feed-forward and the slip and fall thresholds stay
    ``robot``'s, as a controller's would.  Default: ``robot.model``.
    """

    def __init__(self, robot: RobotModel, config: PlantConfig = PlantConfig(),
                 q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None,
                 time: float = 0.0, plant_model: Optional[pin.Model] = None):
        self.robot = robot
        self.config = config
        self.model = robot.model                  # kinematics and the feed-forward
        if plant_model is not None:
            _check_same_structure(robot.model, plant_model)
        # dynamics: a private copy, whose armature carries the implicit PD
        self._sim_model = pin.Model(robot.model if plant_model is None else plant_model)
        self._data = self.model.createData()
        if self.model.nv != 18 or not np.array_equal(
                np.concatenate([robot.leg_v_indices(leg) for leg in range(4)]), np.arange(6, 18)):
            raise ValueError("robot: expected a free-flyer followed by the 12 joints (nv = 18)")
        self.kp, self.kd = default_gains(robot, None if config.kp is None else config.kp)
        if config.kd is not None:
            self.kd = np.broadcast_to(np.asarray(config.kd, dtype=float).ravel(), (12,)).copy()
        self.effort_limit = np.asarray(robot.effort_limit, dtype=float).copy()
        self.mass = robot.total_mass
        self.gravity = float(np.linalg.norm(self.model.gravity.linear))
        dt = config.time_step
        self._dt = dt
        self._implicit = dt * self.kd + dt * dt * self.kp
        self._bare_armature = np.array(robot.model.armature, dtype=float)
        self._pd_armature = self._bare_armature.copy()
        self._pd_armature[6:] += self._implicit
        self._armature = None  # the armature array last set on _sim_model (set only on change)
        self._tau = np.zeros(self.model.nv)  # generalized force buffer of _solve (no base force)
        self._iq = robot.joint_q_indices()
        self._feet_ids = tuple(robot.foot_frame_ids)
        self._foot_joint = tuple(self.model.frames[f].parentJoint for f in self._feet_ids)
        self._foot_placement = tuple(self.model.frames[f].placement.copy() for f in self._feet_ids)
        self._sets: dict[int, _ContactSet] = {}
        self._prox = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)
        self._zero_v = np.zeros(self.model.nv)
        # q_standing has its feet on z = 0: its base z is the standing height above ground.
        self._standing_height = float(robot.q_standing[2])
        self._fall_height = config.ground_height + config.fall_height_fraction * self._standing_height
        self._fall_cos = math.cos(config.fall_tilt)
        self._slip_force = config.slip_tolerance * self.mass * self.gravity
        self.reset(q, v, time)

    # --- state -----------------------------------------------------------------------------
    @property
    def state(self) -> PlantState:
        """A snapshot of the simulator's state."""
        anchor = np.array(self._anchor)
        anchor[~np.array(self._contact)] = np.nan
        return PlantState(time=self._time, q=self._q.copy(), v=self._v.copy(),
                          contact=np.array(self._contact), anchor=anchor,
                          slipping=np.array(self._slipping), fallen=self._fallen)

    def reset(self, q: Optional[np.ndarray] = None, v: Optional[np.ndarray] = None,
              time: float = 0.0) -> PlantState:
        """Start from (q, v) at ``time`` [s] (default: standing at rest at 0 s).

        Feet within ``contact_tolerance`` of the ground (or below it) become contacts
        anchored at their ground projection; v is then projected onto those contacts by an
        inelastic impact, so a v that moves a contact foot does not start with a violated
        constraint.  Raises ValueError naming q, v or time for bad input.
        """
        model = self.model
        q = self.robot.q_standing.copy() if q is None else np.array(_float_array(q, "q", (model.nq,)))
        v = np.zeros(model.nv) if v is None else np.array(_float_array(v, "v", (model.nv,)))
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
        self._contact_mask = 0      # self._contact as a bitmask (bit i: leg i), kept in step with it
        self._anchor = [[0.0, 0.0, 0.0] for _ in range(4)]
        self._anchor_epoch = 0      # counts anchor changes (run() snapshots the anchors per epoch)
        feet = self._foot_positions(q)
        for leg in range(4):
            if feet[leg][2] <= self.config.ground_height + self.config.contact_tolerance:
                self._add_contact(leg, feet[leg])
        if any(self._contact):
            self._v, _ = self._impact(self._q, self._v, self._contact_mask, 0)
        self._feet = feet           # foot positions at the current state (touchdown: the crossing)
        return self.state

    # --- contact bookkeeping ---------------------------------------------------------------
    def _contact_set(self, mask: int) -> _ContactSet:
        entry = self._sets.get(mask)
        if entry is None:
            legs = tuple(leg for leg in range(4) if mask >> leg & 1)
            models = pin.StdVec_RigidConstraintModel()
            datas = pin.StdVec_RigidConstraintData()
            corrector = pin.BaumgarteCorrectorParameters(self.config.baumgarte_kp,
                                                         self.config.baumgarte_kd)
            for leg in legs:
                constraint = pin.RigidConstraintModel(
                    pin.ContactType.CONTACT_3D, self._sim_model, self._foot_joint[leg],
                    self._foot_placement[leg], 0, pin.SE3(np.eye(3), np.array(self._anchor[leg])),
                    _LWA)
                constraint.setBaumgarteCorrectorParameters(corrector)
                models.append(constraint)
            for constraint in models:
                datas.append(constraint.createData())
            data = self._sim_model.createData()
            pin.initConstraintDynamics(self._sim_model, data, models, datas)
            entry = _ContactSet(legs, models, datas, data)
            self._sets[mask] = entry
        return entry

    def _add_contact(self, leg: int, foot: Sequence[float]) -> None:
        point = [float(foot[0]), float(foot[1]), self.config.ground_height]
        self._contact[leg] = True
        self._contact_mask |= 1 << leg
        self._anchor[leg] = point
        self._anchor_epoch += 1
        # Cached contact sets holding this leg must see its new anchor.
        for mask, entry in self._sets.items():
            if mask >> leg & 1:
                entry.models[entry.legs.index(leg)].joint2_placement = pin.SE3(np.eye(3), np.array(point))

    def _release(self, leg: int) -> None:
        self._contact[leg] = False
        self._contact_mask &= ~(1 << leg)
        self._slipping[leg] = False

    def _foot_positions(self, q: np.ndarray) -> list[list[float]]:
        # Only the feet's placements (framesForwardKinematics would place every frame of the model).
        model, data = self.model, self._data
        pin.forwardKinematics(model, data, q)
        return [pin.updateFramePlacement(model, data, f).translation.tolist() for f in self._feet_ids]

    # --- dynamics pieces -------------------------------------------------------------------
    def _solve(self, q: np.ndarray, v: np.ndarray, explicit: np.ndarray, mask: int,
               base_force: Optional[np.ndarray] = None) -> tuple:
        """Constrained forward dynamics with the implicit PD, torque saturation and the
        active-set release of pulling contacts.

        explicit: the joint torque without its implicit part, kp (q* - q - dt v) + kd (v* - v)
        + ff.  base_force [N] (3, world axes, optional): an external force on the base at its
        root-joint origin.  Returns (q'', the mask of the contact legs solved with, their forces
        as a flat list (3 per leg, legs in ascending order), released [(leg, the normal force it
        would have had)], applied joint torque).
        """
        model = self._sim_model
        released: list[tuple[int, float]] = []
        implicit = self._implicit
        armature = self._pd_armature
        joint_torque = explicit
        tau = self._tau if base_force is None else np.zeros(model.nv)  # (its base rows stay zero)
        tau[6:] = joint_torque
        if base_force is not None:
            # A force f (world) at the root-joint origin does virtual work f . dp = (R^T f) . dv_lin
            # (the free-flyer's linear velocity is in the base frame) and no moment there.
            tau[:3] = pin.XYZQUATToSE3(q[:7]).rotation.T @ base_force
        while True:
            if self._armature is not armature:  # setting it copies 18 numbers into the model
                model.armature = self._armature = armature
            if mask:
                entry = self._contact_set(mask)
                acceleration = pin.constraintDynamics(model, entry.data, q, v, tau,
                                                      entry.models, entry.datas)
                lam = entry.data.lambda_c  # a view of pinocchio's buffer: read it before the next solve
                flat = lam.tolist()
                # Python's min of 4 floats is cheaper than numpy's; it is below zero whenever
                # numpy's argmin (which stops at a nan) would release, so numpy decides then.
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

    def _impact(self, q: np.ndarray, v: np.ndarray, mask: int,
                landing: int) -> tuple[np.ndarray, list[tuple[int, float]]]:
        """Inelastic impact on the contacts of ``mask``: every contact's velocity becomes zero.

        Only the feet of ``landing`` (a bitmask within ``mask``) may be dropped: one whose
        normal impulse would pull is not landing after all, and the impact is solved again
        without it.  Feet already in contact stay (a pulling impulse on them is a rounding-
        level effect of the landing foot; whether they stay loaded is the next step's force
        check).  Returns (v after, dropped [(leg, impulse N s)]).
        """
        model = self._sim_model
        model.armature = self._armature = self._bare_armature  # an impact meets the bare inertia: no PD term
        dropped: list[tuple[int, float]] = []
        while mask:
            entry = self._contact_set(mask)
            after = pin.impulseDynamics(model, entry.data, q, v, entry.models, entry.datas,
                                        0.0, self._prox)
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

    def feedforward_torque(self, q: np.ndarray, v: np.ndarray, joint_acceleration: np.ndarray,
                           stance: Sequence[bool]) -> np.ndarray:
        """Joint torques [N m] (12) that produce ``joint_acceleration`` at (q, v) with the
        ``stance`` feet (4 bool) fixed on the ground: contact-consistent inverse dynamics.

        The base acceleration is the one the fixed feet imply: the rigid-body acceleration
        field (A + B x r, world axes) that best fits (least squares) the foot accelerations
        -(J_j a_j + J' v) the joints alone would give (a foot misfitting by more than
        ``_LIFTING_MISFIT``, which the target moves like a swing foot, is left out of the fit
        and of the load); tau_full = RNEA(q, v, a); its base rows
        are the wrench the ground must supply, spread over the stance feet as forces f by
        ``distribute_wrench``; the joint torques are tau_full_joints - J_j^T f.  With no
        stance foot the base acceleration is taken as zero (no ground to push on).
        """
        model, data = self.model, self._data
        acceleration = np.zeros(model.nv)
        acceleration[6:] = joint_acceleration
        legs = [leg for leg in range(4) if stance[leg]]
        if not legs:
            return pin.rnea(model, data, q, v, acceleration)[6:].copy()
        pin.forwardKinematics(model, data, q, v, self._zero_v)
        pin.computeJointJacobians(model, data)
        placement = data.oMi[1]
        rotation, origin = placement.rotation, placement.translation.tolist()
        blocks, points, targets = [], [], []
        for leg in legs:
            frame = self._feet_ids[leg]
            block = pin.getFrameJacobian(model, data, frame, _LWA)[:3, 6 + 3 * leg:9 + 3 * leg]
            drift = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear
            blocks.append(block)
            points.append(pin.updateFramePlacement(model, data, frame).translation.tolist())
            targets.append((-(block @ joint_acceleration[3 * leg:3 * leg + 3] + drift)).tolist())
        levers = [[p[i] - origin[i] for i in range(3)] for p in points]
        linear, angular = _rigid_fit(levers, targets)
        # A stance foot that the target motion moves away from the others (its joints are
        # commanded as for a swing) has no consistent base motion: treat it as lifting,
        # leave it out of the fit and out of the load, and fit again.
        while len(legs) >= 3:
            misfit = [_norm3([d[i] - linear[i] - (angular[(i + 1) % 3] * r[(i + 2) % 3]
                                                  - angular[(i + 2) % 3] * r[(i + 1) % 3])
                              for i in range(3)]) for r, d in zip(levers, targets)]
            worst = max(range(len(legs)), key=misfit.__getitem__)
            if misfit[worst] <= _LIFTING_MISFIT:
                break
            for items in (legs, blocks, points, targets, levers):
                del items[worst]
            linear, angular = _rigid_fit(levers, targets)
        acceleration[:3] = rotation.T @ np.array(linear)
        acceleration[3:6] = rotation.T @ np.array(angular)
        tau_full = pin.rnea(model, data, q, v, acceleration)
        forces = distribute_wrench((rotation @ tau_full[:3]).tolist(),
                                   (rotation @ tau_full[3:6]).tolist(), origin, points,
                                   self.config.ground_height, self.config.feedforward_min_share)
        torque = tau_full[6:].copy()
        for leg, block, force in zip(legs, blocks, forces):
            torque[3 * leg:3 * leg + 3] -= block.T @ np.array(force)
        return torque

    # --- stepping --------------------------------------------------------------------------
    # A step is split in two so that ``run`` stays cheap per step (about 4000 steps per
    # simulated second at 1 kHz, where every Python-level operation counts): ``_advance``
    # does what the next step depends on (dynamics, contact releases and touchdowns,
    # integration, the fall check) and returns the solved contact forces raw;
    # ``_contact_outputs`` turns the forces of any number of steps into their 4 x 3 layout,
    # the centre of pressure and the slip events (nothing the dynamics reads), for all of
    # a run's steps at once.  ``_run_steps`` calls the first per step and the second once.
    def _advance(self, target_q: np.ndarray, target_v: np.ndarray, target_a: np.ndarray,
                 planned: Optional[Sequence[bool]], effort: Optional[np.ndarray],
                 tip_planned: Optional[Sequence[bool]] = None,
                 base_force: Optional[np.ndarray] = None) -> tuple:
        """One step without its contact outputs.  Returns (time, q, v, torque (fresh arrays),
        the mask of the contact legs solved with, their forces (flat list, 3 per leg in
        ascending leg order), foot positions (4 x 3 lists), the events before the step's slip
        events (liftoffs and tips), those after them (touchdowns, a fall), status); see
        ``_contact_outputs`` for the rest of a PlantStep.

        planned: the plan's stance (feed-forward load); tip_planned: the stance a release is
        a tip against (default: planned); base_force [N] (3, world, optional): an external
        force on the base over the step."""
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
                explicit += self.feedforward_torque(q, v, target_a,
                                                    self._contact if planned is None else planned)

        # Dynamics with the current contacts; pulling contacts are released.
        acceleration, solved, flat, released, torque = self._solve(q, v, explicit, self._contact_mask,
                                                                   base_force)
        for leg, normal in released:
            self._release(leg)
            early.append(PlantEvent(EventKind.LIFTOFF, t_end, leg,
                                    f"normal force would be {normal:.4g} N", normal))
            if tip_planned is not None and tip_planned[leg]:
                early.append(PlantEvent(EventKind.TIP, t_end, leg,
                                        f"released (normal force would be {normal:.4g} N) while "
                                        "the plan has it in stance", normal))

        # Semi-implicit Euler on the manifold.
        v_next = v + dt * acceleration
        q_next = pin.integrate(self.model, q, dt * v_next)

        # Touchdown: a free foot that crosses the ground moving down (or sinks more than the
        # contact tolerance into it) becomes a contact, and an impact stops it.  Requiring the
        # crossing keeps a foot just released at ground level from landing again at once.
        feet = self._foot_positions(q_next)
        if self._contact_mask != 15:  # (with four contacts no foot is free)
            ground, tolerance = config.ground_height, config.contact_tolerance
            before, contact = self._feet, self._contact
            landing = [leg for leg in range(4) if not contact[leg] and feet[leg][2] <= ground
                       and (before[leg][2] > ground or feet[leg][2] < ground - tolerance)]
            if landing:
                pin.forwardKinematics(self.model, self._data, q_next, v_next)
                down = [(leg, float(pin.getFrameVelocity(self.model, self._data, self._feet_ids[leg],
                                                         _LWA).linear[2])) for leg in landing]
                down = [(leg, speed) for leg, speed in down if speed < 0.0]
                if down:
                    landing_mask = 0
                    for leg, _ in down:
                        self._add_contact(leg, feet[leg])
                        landing_mask |= 1 << leg
                    v_next, dropped = self._impact(q_next, v_next, self._contact_mask, landing_mask)
                    dropped_legs = {leg for leg, _ in dropped}
                    for leg in dropped_legs:
                        self._release(leg)
                    for leg, speed in down:
                        if leg not in dropped_legs:
                            late.append(PlantEvent(EventKind.TOUCHDOWN, t_end, leg,
                                                   f"at ({feet[leg][0]:.4f}, {feet[leg][1]:.4f}) m, "
                                                   f"vertical speed {speed:.4g} m/s", speed))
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
        return t_end, q_next, v_next, torque, solved, flat, feet, early, late, status

    def _contact_outputs(self, times: Sequence[float], solved: Sequence[int], flat: Sequence[float],
                         anchors: np.ndarray) -> tuple:
        """The contact outputs of K consecutive steps that started from the current
        ``_slipping`` (and the slipping state after the last, which is stored).

        times (K) [s]: the steps' ends; solved (K): each step's mask of solved contact legs;
        flat: their forces, step after step (as ``_advance`` returns them, 3 per solved leg);
        anchors (K x 4 x 2) [m]: the contact anchors (x, y) during each step (a solved leg's
        anchor does not change within its step).  Returns (contact forces K x 4 x 3 [N], zero
        for legs not solved with; centre of pressure K x 2 [m], nan without normal force; slip
        events [(step index, event)] in step and then leg order).  The sums run leg by leg from
        0.0, as a loop over the contact legs would add them (the absent legs add exact zeros).
        """
        count = len(solved)
        masks = np.asarray(solved, dtype=np.int64).reshape(count)
        inset = ((masks[:, None] >> np.arange(4)) & 1) == 1
        values = np.asarray(flat, dtype=float)
        width = 3 * inset.sum(axis=1)
        first = np.cumsum(width) - width  # where each step's forces start in ``values``
        forces = np.zeros((count, 12))
        for mask in np.unique(masks).tolist():
            if mask:
                rows = np.flatnonzero(masks == mask)
                index = [3 * leg + i for leg in range(4) if mask >> leg & 1 for i in range(3)]
                forces[rows[:, None], index] = values[first[rows][:, None] + np.arange(len(index))]
        forces = forces.reshape(count, 4, 3)
        fx, fy, fz = forces[:, :, 0], forces[:, :, 1], forces[:, :, 2]
        anchors = np.asarray(anchors, dtype=float).reshape(count, 4, 2)
        total, moment_x, moment_y = np.zeros(count), np.zeros(count), np.zeros(count)
        for leg in range(4):
            total = total + fz[:, leg]
            moment_x = moment_x + fz[:, leg] * anchors[:, leg, 0]
            moment_y = moment_y + fz[:, leg] * anchors[:, leg, 1]
        cop = np.full((count, 2), math.nan)
        valid = (masks != 0) & (total > 0.0)
        cop[valid, 0] = moment_x[valid] / total[valid]
        cop[valid, 1] = moment_y[valid] / total[valid]

        # Friction cone, onset only.  A leg not solved with is free or was released in its
        # step, so it is not slipping after it.
        mu = self.config.mu
        bound = mu * fz + self._slip_force
        outside = inset & (fx * fx + fy * fy > bound * bound)
        before = np.vstack([np.array(self._slipping, dtype=bool)[None], outside[:-1]])
        slips = []
        for k, leg in zip(*(rows.tolist() for rows in np.nonzero(outside & ~before))):
            x, y, z = forces[k, leg].tolist()
            tangential = math.hypot(x, y)
            slips.append((k, PlantEvent(EventKind.SLIP, times[k], leg,
                                        f"|f_t| = {tangential:.4g} N > mu f_n = {mu * z:.4g} N",
                                        tangential / z if z > 0.0 else math.inf)))
        if count:
            self._slipping = outside[-1].tolist()
        return forces, cop, slips

    def _anchors_xy(self) -> list[list[float]]:
        """The current contact anchors' (x, y) [m] (4 x 2; stale values for free feet)."""
        return [anchor[:2] for anchor in self._anchor]

    def _fall_check(self, q: np.ndarray) -> Optional[tuple[str, float]]:
        """(detail, value) of a fall at q, or None."""
        height = float(q[2]) - self.config.ground_height
        if height < self._fall_height - self.config.ground_height:
            return (f"base height {height:.4f} m above the ground, below "
                    f"{self._fall_height - self.config.ground_height:.4f} m", height)
        x, y = float(q[3]), float(q[4])
        # cos(tilt) is the world z component of the base z axis, R[2, 2] = 1 - 2 (x^2 + y^2).
        cos_tilt = 1.0 - 2.0 * (x * x + y * y)
        if cos_tilt < self._fall_cos:
            tilt = math.acos(max(-1.0, cos_tilt))
            return f"base tilt {tilt:.3f} rad above {self.config.fall_tilt:.3f} rad", tilt
        return None

    def step(self, target_joint_q: np.ndarray, target_joint_v: np.ndarray,
             target_joint_a: np.ndarray, planned_stance: Optional[Sequence[bool]] = None,
             effort: Optional[np.ndarray] = None,
             base_force: Optional[np.ndarray] = None) -> PlantStep:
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
        target_q = _float_array(target_joint_q, "target_joint_q", (12,))
        if planned_stance is not None and np.shape(planned_stance) != (4,):
            raise ValueError(f"planned_stance: expected 4 booleans, got shape {np.shape(planned_stance)}")
        if base_force is not None:
            base_force = _float_array(base_force, "base_force", (3,))
        report = self.steps(target_q[None], np.asarray(target_joint_v, dtype=float)[None],
                            np.asarray(target_joint_a, dtype=float)[None],
                            None if planned_stance is None else [planned_stance],
                            None if effort is None else np.asarray(effort, dtype=float)[None],
                            None if base_force is None else base_force[None])
        return PlantStep(time=float(report.time[0]), q=report.q[0], v=report.v[0], torque=report.torque[0],
                         contact_force=report.contact_force[0], contact=report.contact[0],
                         foot_position=report.foot_position[0], cop=report.cop[0], events=report.events,
                         status=report.status)

    def steps(self, target_joint_q: np.ndarray, target_joint_v: np.ndarray, target_joint_a: np.ndarray,
              planned_stance: Optional[np.ndarray] = None, effort: Optional[np.ndarray] = None,
              base_force: Optional[np.ndarray] = None) -> PlantReport:
        """``step`` for K consecutive steps at once, from the current state: K x 12 targets,
        planned_stance K x 4, effort K x 12 and base_force K x 3 (each optional); the report of
        the steps taken (fewer than K after a fall).  A real-time loop that advances several
        steps per tick calls this: per step, ``step`` costs several times more."""
        target_q = _float_array(target_joint_q, "target_joint_q", (None, 12))
        count = len(target_q)
        target_v = _float_array(target_joint_v, "target_joint_v", (count, 12))
        target_a = _float_array(target_joint_a, "target_joint_a", (count, 12))
        planned = None
        if planned_stance is not None:
            stance = np.asarray(planned_stance)
            if stance.shape != (count, 4):
                raise ValueError(f"planned_stance: expected {count} x 4 booleans, got shape {stance.shape}")
            planned = stance.astype(bool).tolist()
        efforts = None if effort is None else list(_float_array(effort, "effort", (count, 12)))
        pushes = None
        if base_force is not None:
            pushes = list(_float_array(base_force, "base_force", (count, 3)))
        return self._run_steps(list(target_q), list(target_v), list(target_a), planned, efforts, planned,
                               pushes, self._time, self.state)

    def run(self, trajectory: JointTrajectoryTarget, schedule: Optional[ContactSchedule] = None,
            initial_q: Optional[np.ndarray] = None,
            initial_v: Optional[np.ndarray] = None,
            base_force: Optional[Callable[[float], Sequence[float]]] = None) -> PlantReport:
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
            raise ValueError(f"schedule: expected a ContactSchedule, got {type(schedule).__name__}")
        dt = self._dt
        t0, t1 = float(trajectory.time[0]), float(trajectory.time[-1])
        if initial_q is None:
            initial_q = self.robot.q_standing.copy()
            initial_q[self._iq] = trajectory.positions[0]
            lowest = min(foot[2] for foot in self._foot_positions(initial_q))
            initial_q[2] -= lowest - self.config.ground_height
        if initial_v is None:
            initial_v = np.zeros(self.model.nv)
            initial_v[6:] = trajectory.velocities[0]
        self.reset(initial_q, initial_v, t0)
        start = self.state

        count = int(math.floor((t1 - t0) / dt + 1e-9))
        ends = t0 + dt * np.arange(1, count + 1)
        # Per-step rows as a list of views: indexing a 2-D array at every step costs more.
        target_q, target_v, target_a, efforts = (None if values is None else list(values) for values in
                                                 trajectory.sample(ends, self.config.interpolation))
        planned = tip_planned = None
        if schedule is not None:
            middle = ends - 0.5 * dt
            stance = schedule.stance_at(middle)
            planned = stance.tolist()
            tip_planned = (stance & schedule.stance_at(middle + self.config.tip_grace)).tolist()
        pushes = None
        if base_force is not None:
            pushes = [_float_array(base_force(t), "base_force", (3,)) for t in ends - 0.5 * dt]
            # Steps without force run exactly as without the hook.
            pushes = [None if not force.any() else force for force in pushes]

        return self._run_steps(target_q, target_v, target_a, planned, efforts, tip_planned, pushes, t0, start)

    def _run_steps(self, target_q: list, target_v: list, target_a: list, planned: Optional[list],
                   efforts: Optional[list], tip_planned: Optional[list], pushes: Optional[list],
                   t0: float, start: PlantState) -> PlantReport:
        """The steps of ``run`` and ``steps``: per step one row of each list (None: not given)
        from the current state (``start``, at time t0); stops after a fall."""
        count = len(target_q)
        nq, nv = self.model.nq, self.model.nv
        none = [None] * count
        planned, efforts = none if planned is None else planned, none if efforts is None else efforts
        tip_planned, pushes = none if tip_planned is None else tip_planned, none if pushes is None else pushes
        # Per step, appended to lists and stacked once at the end (cheaper than writing rows into
        # arrays at every step).  Only numbers and arrays are kept, in a few flat lists: a list or
        # tuple kept per step would be one more object for the cyclic garbage collector to scan,
        # and 4000 of them per simulated second make its collections cost more than they save.
        times, qs, vs, torques, solved, contact = [], [], [], [], [], []
        forces_flat, feet_flat = [], []   # the solved contact forces and the foot positions, in step order
        # The contact anchors during each step: a snapshot per anchor change (touchdowns are rare).
        snapshots, snapshot_of_step, epoch = [], [], None
        events: list[tuple[int, list, list]] = []  # (step, its events before its slips, after them)
        status, reason, done = STATUS_OK, "ran to the end of the trajectory", count
        advance = self._advance
        wall = _time.perf_counter()
        for k in range(count):
            (t, q, v, torque, solved_k, flat, feet, early, late, step_status) = advance(
                target_q[k], target_v[k], target_a[k], planned[k], efforts[k], tip_planned[k], pushes[k])
            times.append(t)
            qs.append(q)
            vs.append(v)
            torques.append(torque)
            solved.append(solved_k)
            forces_flat += flat
            for foot in feet:
                feet_flat += foot
            contact.append(self._contact_mask)
            if self._anchor_epoch != epoch:
                epoch = self._anchor_epoch
                snapshots.append(self._anchors_xy())
            snapshot_of_step.append(len(snapshots) - 1)
            if early or late:
                events.append((k, early, late))
            if step_status != STATUS_OK:
                done, status = k + 1, step_status
                if step_status == STATUS_FELL:
                    why = next((e.detail for e in late if e.kind == EventKind.FALL), "")
                    reason = f"fell at t = {t:.4f} s: {why}"
                else:
                    reason = f"the state became non-finite at t = {t:.4f} s"
                break
        anchors = np.array(snapshots).reshape(-1, 4, 2)[snapshot_of_step]
        forces, cop, slips = self._contact_outputs(times, solved, forces_flat, anchors)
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
            time=np.array(times, dtype=float).reshape(done), q=np.array(qs).reshape(done, nq),
            v=np.array(vs).reshape(done, nv), torque=np.array(torques).reshape(done, 12),
            contact_force=forces, contact=((masks[:, None] >> np.arange(4)) & 1) == 1,
            foot_position=np.array(feet_flat, dtype=float).reshape(done, 4, 3), cop=cop, events=ordered,
            status=status, reason=reason, initial_time=t0, initial_q=start.q,
            initial_v=start.v, wall_time=_time.perf_counter() - wall)
        return report


def _check_same_structure(nominal: pin.Model, plant: pin.Model) -> None:
    """Raise ValueError (field plant_model) unless ``plant`` has ``nominal``'s joints and
    joint placements: only inertial parameters may differ."""
    if (plant.nq, plant.nv, plant.njoints) != (nominal.nq, nominal.nv, nominal.njoints):
        raise ValueError(f"plant_model: expected nq, nv, njoints = {nominal.nq}, {nominal.nv}, "
                         f"{nominal.njoints}, got {plant.nq}, {plant.nv}, {plant.njoints}")
    for joint in range(1, nominal.njoints):
        if (plant.names[joint] != nominal.names[joint] or plant.parents[joint] != nominal.parents[joint]
                or not plant.jointPlacements[joint].isApprox(nominal.jointPlacements[joint], 1e-12)):
            raise ValueError(f"plant_model: joint {nominal.names[joint]!r} differs from the "
                             "robot's (name, parent or placement)")


def _rigid_fit(points: Sequence[Sequence[float]],
               values: Sequence[Sequence[float]]) -> tuple[list[float], list[float]]:
    """The rigid-body acceleration field A + B x r (A, B: 3-vectors) that best fits (least
    squares) the values d_i (3-vectors) at the points r_i.  One point: B = 0.  Two: B has no
    component along the line through them (the minimum-norm solution)."""
    n = len(points)
    mean_p = [sum(p[i] for p in points) / n for i in range(3)]
    mean_d = [sum(d[i] for d in values) / n for i in range(3)]
    if n == 1:
        return list(values[0]), [0.0, 0.0, 0.0]
    # sum over i of [r]x^T [r]x B = sum r x (d - mean_d), r = p - mean_p:
    # S = sum (|r|^2 I - r r^T), rhs = sum r x d.
    s = [[0.0] * 3 for _ in range(3)]
    rhs = [0.0, 0.0, 0.0]
    for p, d in zip(points, values):
        r = [p[0] - mean_p[0], p[1] - mean_p[1], p[2] - mean_p[2]]
        e = [d[0] - mean_d[0], d[1] - mean_d[1], d[2] - mean_d[2]]
        rr = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
        for a in range(3):
            for b in range(3):
                s[a][b] += (rr if a == b else 0.0) - r[a] * r[b]
        rhs[0] += r[1] * e[2] - r[2] * e[1]
        rhs[1] += r[2] * e[0] - r[0] * e[2]
        rhs[2] += r[0] * e[1] - r[1] * e[0]
    angular = _solve_symmetric3(s, rhs)
    # A = mean_d - B x mean_p
    linear = [mean_d[0] - (angular[1] * mean_p[2] - angular[2] * mean_p[1]),
              mean_d[1] - (angular[2] * mean_p[0] - angular[0] * mean_p[2]),
              mean_d[2] - (angular[0] * mean_p[1] - angular[1] * mean_p[0])]
    return linear, angular


def _norm3(vector: Sequence[float]) -> float:
    return math.sqrt(vector[0] * vector[0] + vector[1] * vector[1] + vector[2] * vector[2])


def _solve_symmetric3(s: list[list[float]], rhs: list[float]) -> list[float]:
    """Solve the 3 x 3 symmetric positive semi-definite system s x = rhs (Cramer's rule;
    the minimum-norm least-squares solution when s is singular)."""
    (a, b, c), (_, d, e), (_, _, f) = s
    cof = [d * f - e * e, c * e - b * f, b * e - c * d,
           a * f - c * c, b * c - a * e, a * d - b * b]
    det = a * cof[0] + b * cof[1] + c * cof[2]
    scale = max(abs(a), abs(d), abs(f), 1e-300)
    if abs(det) > 1e-9 * scale ** 3:
        inverse = [[cof[0], cof[1], cof[2]], [cof[1], cof[3], cof[4]], [cof[2], cof[4], cof[5]]]
        return [sum(inverse[i][j] * rhs[j] for j in range(3)) / det for i in range(3)]
    return np.linalg.lstsq(np.array(s), np.array(rhs), rcond=None)[0].tolist()
