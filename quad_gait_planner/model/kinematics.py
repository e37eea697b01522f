"""Leg inverse kinematics: foot position in the body frame -> the leg's three joint angles.

Every robot has the same leg structure: an abduction joint (haa) about the body x axis (either
direction), then two parallel joints (hfe, kfe) about the body y axis, with fixed offsets
between them (hip offsets along y, thigh and shank vectors, the knee bending either way).  The
geometry, axes included, is read off the pinocchio model at q = 0 (``LegGeometry.from_model``),
so one closed form serves every robot of that structure; axes a URDF gives a little off the
body axes (rounded rpy angles) are used as they are, in a leg frame built on the haa axis:

1. haa: the component of the foot along the pitch axis, ``w``, is constant (the sum of the
   lateral offsets), so the abduction angle rotates (w, v_z) onto (p_y, p_z).
2. hfe, kfe: what is left is a planar two-link arm in the leg's sagittal plane.

The knee branch (and the side of the foot below the hip) is the one of the standing
configuration, for every target.  The same formulas are written against an ``ops`` namespace so
that the CasADi NLP can evaluate them symbolically (``leg_ik_expression``).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Optional

import numpy as np
import pinocchio as pin

from .robot_model import RobotModel


class UnreachableError(ValueError):
    """An IK target the leg cannot reach; the message names the leg, the target and why."""


NUMPY_OPS = SimpleNamespace(
    sqrt=np.sqrt,
    atan2=np.arctan2,
    acos=np.arccos,
    cos=np.cos,
    sin=np.sin,
    fmax=np.maximum,
    fmin=np.minimum,
)
"""Math functions used by the generic IK expression, numpy flavour (casadi has the same names)."""

ACOS_GUARD = 1e-12
"""How far inside [-1, 1] the knee's cos(gamma) is clamped (a fully stretched leg is
1e-6 rad off)."""


AXIS_ROUNDING = 1e-14
"""Joint axis components (unit vectors at q = 0, body frame) smaller than this are taken as 0:
rounding in a URDF's rpy, so that an axis along a body axis up to it gives the exact formulas."""

PARALLEL_TOLERANCE = 1e-12
"""|hfe axis x kfe axis| at most this: the pitch axes are parallel, as the closed form needs."""


@dataclass(frozen=True)
class LegGeometry:
    """The fixed geometry of one roll-pitch-pitch leg, in the body frame at q = 0.

    hip [m]: haa joint origin.  haa_sign, hfe_sign, kfe_sign: +1 or -1, the joint axis along
    +/- body x (haa) or +/- body y (hfe, kfe); with a leg frame (below) +1, +1 and the sign of the
    kfe axis relative to the hfe axis.  r1, r2, r3 [m]:
    haa->hfe, hfe->kfe and kfe->foot offsets.  foot_below: sign of the foot's height relative to
    the hip in the standing leg plane (-1 when the foot is below).  knee_branch: sign of the
    knee's interior-angle solution in the standing configuration.

    frame: None when the axes lie exactly along body x (haa) and y (hfe, kfe); otherwise the leg
    frame's axes as rows (e1 the haa axis, e2 the hfe axis' part normal to it, e3 = e1 x e2) and
    tilt = haa axis . hfe axis (0 for perpendicular axes): the IK is then written in that frame.
    """

    leg_name: str
    hip: np.ndarray
    haa_sign: float
    hfe_sign: float
    kfe_sign: float
    r1: np.ndarray
    r2: np.ndarray
    r3: np.ndarray
    foot_below: float
    knee_branch: float
    frame: Optional[np.ndarray] = None
    tilt: float = 0.0

    @property
    def lateral_offset(self) -> float:
        """w [m]: the foot's constant offset along the pitch axis in the haa-rotated frame."""
        if self.frame is None:
            return float(self.r1[1] + self.r2[1] + self.r3[1])
        offsets = [self.frame @ r for r in (self.r1, self.r2, self.r3)]
        total = offsets[0] + offsets[1] + offsets[2]
        return float(self.tilt * total[0] + np.sqrt(1.0 - self.tilt**2) * total[1])

    @staticmethod
    def from_model(robot: RobotModel, leg: int) -> "LegGeometry":
        """Read one leg's geometry from the pinocchio model; refuse other leg structures."""
        model = robot.model
        data = model.createData()
        q0 = pin.neutral(model)
        pin.forwardKinematics(model, data, q0)
        pin.updateFramePlacements(model, data)
        pin.computeJointJacobians(model, data, q0)
        haa, hfe, kfe = robot.leg_joint_ids[leg]
        points = [data.oMi[j].translation.copy() for j in (haa, hfe, kfe)]
        points.append(data.oMf[robot.foot_frame_ids[leg]].translation.copy())
        axes = []
        for joint in (haa, hfe, kfe):
            jacobian = pin.getJointJacobian(
                model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            axis = np.array(jacobian[3:, model.idx_vs[joint]])
            axis[np.abs(axis) < AXIS_ROUNDING] = 0.0
            axes.append(axis / np.linalg.norm(axis))
        where = f"{robot.name} leg {robot.leg_names[leg]}"
        for axis, index, kind in zip(axes, (0, 1, 1), ("haa", "hfe", "kfe")):
            if abs(axis[index]) < 0.9:
                raise ValueError(
                    f"{where}: {kind} axis {axis.round(6).tolist()} is not near body "
                    f"{'xyz'[index]}; no closed-form IK (use solve_leg_ik_numeric)"
                )
        if np.linalg.norm(np.cross(axes[1], axes[2])) > PARALLEL_TOLERANCE:
            raise ValueError(
                f"{where}: the hfe and kfe axes {axes[1].round(6).tolist()}, "
                f"{axes[2].round(6).tolist()} are not parallel; no closed-form IK "
                "(use solve_leg_ik_numeric)"
            )
        signs = [float(np.sign(axis[index])) for axis, index in zip(axes, (0, 1, 1))]
        aligned = all(
            np.array_equal(np.abs(axis), unit)
            for axis, unit in zip(axes, ([1.0, 0, 0], [0, 1.0, 0], [0, 1.0, 0]))
        )
        frame, tilt = None, 0.0
        if not aligned:
            tilt = float(axes[0] @ axes[1])
            normal = axes[1] - tilt * axes[0]
            e2 = normal / np.linalg.norm(normal)
            frame = np.array([axes[0], e2, np.cross(axes[0], e2)])
            # In the leg frame haa turns about +e1 and hfe about (tilt, s, 0): only the knee's
            # sign relative to hfe is left.
            signs = [1.0, 1.0, float(np.sign(axes[1] @ axes[2]))]
        r1, r2, r3 = (points[i + 1] - points[i] for i in range(3))
        # Fix both branches from the standing configuration, then keep them for every target.
        q_body = robot.q_standing.copy()
        q_body[:7] = q0[:7]
        pin.framesForwardKinematics(model, data, q_body)
        foot_standing = data.oMf[robot.foot_frame_ids[leg]].translation.copy()
        q_standing = q_body[robot.leg_q_indices(leg)]
        for foot_below in (-1.0, 1.0):
            for knee_branch in (1.0, -1.0):
                candidate = LegGeometry(
                    robot.leg_names[leg],
                    points[0],
                    *signs,
                    r1,
                    r2,
                    r3,
                    foot_below,
                    knee_branch,
                    frame,
                    tilt,
                )
                if np.allclose(solve_leg_ik(candidate, foot_standing), q_standing, atol=1e-9):
                    return candidate
        raise ValueError(f"{where}: the closed form does not reproduce the standing configuration")


def _leg_plane(g: LegGeometry, foot: Any, ops: Any) -> tuple[Any, ...]:
    """Foot in the haa-rotated leg plane: (py, pz, vz, sx, sz, cos_gamma, w), see the module doc.

    py, pz: the foot relative to the hip across the haa axis; w: its offset along the hfe axis
    after the haa rotation; vz: its height in the haa-rotated frame; sx, sz: hfe->foot in the
    pitch plane (x along the leg frame's x, z up), whose arm lengths come from r2 and r3.
    """
    px, py, pz = foot[0] - g.hip[0], foot[1] - g.hip[1], foot[2] - g.hip[2]
    if g.frame is None:
        w = g.lateral_offset
        r1, r2, r3 = g.r1, g.r2, g.r3
        x_of = None
    else:
        e = g.frame
        px, py, pz = (e[i, 0] * px + e[i, 1] * py + e[i, 2] * pz for i in range(3))
        r1, r2, r3 = _leg_frame_offsets(g)
        c, s = g.tilt, np.sqrt(1.0 - g.tilt**2)
        w = (g.lateral_offset - c * px) / s
        x_of = (c, s)
    # Clamped so that an out-of-reach target gives finite residuals (the lateral one negative).
    vz = g.foot_below * ops.sqrt(ops.fmax(py * py + pz * pz - w * w, 0.0))
    sx, sz = px - r1[0], vz - r1[2]
    if x_of is not None:
        # The pitch plane's x is normal to the hfe axis (c, s, 0): (s, -c, 0).
        sx = x_of[1] * sx - x_of[0] * (w - r1[1])
    l2, l3 = np.hypot(*_arm(g, r2)), np.hypot(*_arm(g, r3))
    cos_gamma = (sx * sx + sz * sz - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    return py, pz, vz, sx, sz, cos_gamma, w


def _leg_frame_offsets(g: LegGeometry) -> tuple[np.ndarray, ...]:
    """r1, r2, r3 in the leg frame (g.frame set)."""
    return tuple(g.frame @ r for r in (g.r1, g.r2, g.r3))


def _arm(g: LegGeometry, r: np.ndarray) -> tuple[float, float]:
    """(x, z) of an offset in the pitch plane (r given in the leg frame when g.frame is set)."""
    if g.frame is None:
        return float(r[0]), float(r[2])
    c, s = g.tilt, np.sqrt(1.0 - g.tilt**2)
    return float(s * r[0] - c * r[1]), float(r[2])


def leg_ik_expression(g: LegGeometry, foot: Any, ops: Any = NUMPY_OPS) -> tuple[Any, Any, Any]:
    """Closed-form (haa, hfe, kfe) [rad] for a foot position [m] in the body frame.

    Arithmetic and ``ops`` functions only, so ``foot`` may hold casadi symbols; no reachability
    check (see ``leg_reach_residuals``).  Angles come out in (-pi, pi] without wrapping because
    each is the atan2 of the cross and dot products of two vectors.
    """
    py, pz, vz, sx, sz, cos_gamma, w = _leg_plane(g, foot, ops)
    # haa turns the leg plane so that (w, vz) lands on (py, pz).
    q1 = ops.atan2(w * pz - vz * py, w * py + vz * pz)
    # What is left is a two-link arm in the (x, z) plane of the haa-rotated frame.
    if g.frame is None:
        r2, r3 = g.r2, g.r3
    else:
        _, r2, r3 = _leg_frame_offsets(g)
    (r2x, r2z), (r3x, r3z) = _arm(g, r2), _arm(g, r3)
    beta2, beta3 = np.arctan2(r2z, r2x), np.arctan2(r3z, r3x)
    # Clamped so that an unreachable target still gives finite angles (the nearest reachable
    # pose): the NLP may probe there, and its reach constraints then lead it back.  The clamp
    # stops just short of +-1, where acos' is infinite and would make the NLP's Jacobian NaN.
    clamped = ops.fmin(ops.fmax(cos_gamma, -1.0 + ACOS_GUARD), 1.0 - ACOS_GUARD)
    phi = g.knee_branch * ops.acos(clamped) - beta2 + beta3
    ex = r2x + r3x * ops.cos(phi) + r3z * ops.sin(phi)
    ez = r2z + r3z * ops.cos(phi) - r3x * ops.sin(phi)
    theta = ops.atan2(sx * ez - sz * ex, sx * ex + sz * ez)
    return g.haa_sign * q1, g.hfe_sign * theta, g.kfe_sign * phi


def leg_reach_residuals(g: LegGeometry, foot: Any, ops: Any = NUMPY_OPS) -> tuple[Any, Any, Any]:
    """Three quantities, all >= 0 exactly when a foot position [m] (body frame) is reachable.

    (p_y^2 + p_z^2 - w^2 [m^2]: clear of the abduction axis; 1 - cos(gamma): within the leg's
    length; 1 + cos(gamma): beyond its folded length).  Usable as NLP constraints.
    """
    py, pz, _, _, _, cos_gamma, w = _leg_plane(g, foot, ops)
    return py * py + pz * pz - w * w, 1.0 - cos_gamma, 1.0 + cos_gamma


_REACH_TOLERANCE = 1e-12


def solve_leg_ik(g: LegGeometry, foot: np.ndarray) -> np.ndarray:
    """Joint angles (haa, hfe, kfe) [rad] that put the foot at ``foot`` [m] (body frame).

    Raises UnreachableError, naming the leg, the target and the violated reach, when no
    solution exists on this leg's branch.
    """
    foot = np.asarray(foot, dtype=float)
    if foot.shape != (3,) or not np.all(np.isfinite(foot)):
        raise UnreachableError(
            f"leg {g.leg_name}: foot target must be 3 finite numbers, got {foot}"
        )
    lateral, outer, inner = leg_reach_residuals(g, foot, NUMPY_OPS)
    where = f"leg {g.leg_name}: target {np.round(foot, 4).tolist()} m"
    if lateral < -_REACH_TOLERANCE:
        raise UnreachableError(
            f"{where} is closer to the abduction axis than the leg's lateral "
            f"offset {abs(g.lateral_offset):.4f} m"
        )
    if outer < -_REACH_TOLERANCE:
        raise UnreachableError(f"{where} is beyond the leg's reach (fully stretched)")
    if inner < -_REACH_TOLERANCE:
        raise UnreachableError(f"{where} is inside the leg's folded reach")
    return np.array(leg_ik_expression(g, foot, NUMPY_OPS), dtype=float)


def solve_leg_ik_numeric(
    robot: RobotModel,
    leg: int,
    foot: np.ndarray,
    q_leg_guess: np.ndarray,
    tolerance: float = 1e-12,
    max_iterations: int = 100,
    damping: float = 1e-6,
) -> tuple[bool, np.ndarray, str]:
    """Damped least-squares IK for legs without a closed form (or to cross-check it).

    foot [m] in the body frame, base at the origin with identity orientation.  Returns
    (success, q_leg [rad], reason); a failure is a value, not an exception.
    """
    model, data = robot.model, robot.model.createData()
    q = robot.q_standing.copy()
    q[:7] = pin.neutral(model)[:7]
    iq, iv = robot.leg_q_indices(leg), robot.leg_v_indices(leg)
    q[iq] = q_leg_guess
    frame = robot.foot_frame_ids[leg]
    error = np.full(3, np.inf)
    for iteration in range(max_iterations):
        pin.framesForwardKinematics(model, data, q)
        error = np.asarray(foot, dtype=float) - data.oMf[frame].translation
        if np.linalg.norm(error) < tolerance:
            return True, q[iq].copy(), f"converged in {iteration} iterations"
        jacobian = pin.computeFrameJacobian(
            model, data, q, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        )[:3, iv]
        step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + damping * np.eye(3), error)
        q[iq] += step
    return False, q[iq].copy(), f"no convergence: residual {np.linalg.norm(error):.3g} m"


def leg_geometries(robot: RobotModel) -> tuple[LegGeometry, ...]:
    """The closed-form geometry of every leg, in LEG_NAMES order."""
    return tuple(LegGeometry.from_model(robot, leg) for leg in range(len(robot.leg_names)))
