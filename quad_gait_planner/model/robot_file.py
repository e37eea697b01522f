"""Robot description files: load and validate them into frozen values.

A DH robot file (``config/default_robot.yaml``) describes the body and, per leg, the hip mount,
the DH rows (paper eq. 1-2), the link inertias and the joint limits.  Everything is checked
before anything is built, so a bad file fails at load with a message naming the field, and
nothing is half-loaded.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

LEG_NAMES: tuple[str, ...] = ("lf", "rf", "lh", "rh")
"""Leg order used everywhere (crocoddyl / ANYmal convention): left-front, right-front, left-hind,
right-hind."""

JOINT_KINDS: tuple[str, ...] = ("haa", "hfe", "kfe")
"""Per-leg joint order: hip abduction/adduction, hip flexion/extension, knee flexion/extension."""

CONFIG_DIR = Path(__file__).resolve().parents[2] / "config"


class RobotSpecError(ValueError):
    """A robot description is missing a field or has an invalid value; the message names it."""


@dataclass(frozen=True)
class LinkInertia:
    """Rigid-body inertia of one link.

    mass [kg]; com [m] and inertia [kg m^2] (about the COM) expressed in the link's own frame.
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


@dataclass(frozen=True)
class DHRow:
    """One Denavit-Hartenberg row: A = Rz(q + theta_offset) Tz(d) Tx(a) Rx(alpha).

    theta_offset [rad], d [m], a [m], alpha [rad].
    """

    theta_offset: float
    d: float
    a: float
    alpha: float


@dataclass(frozen=True)
class LegSpec:
    """One 3-DOF leg (haa, hfe, kfe) of a DH robot.

    mount_xyz [m] and mount_rpy [rad] place DH frame 0 in the body frame; dh and links hold one
    entry per joint; standing, lower_limit, upper_limit [rad], effort_limit [N m] and
    velocity_limit [rad/s] hold one value per joint.
    """

    name: str
    mount_xyz: np.ndarray
    mount_rpy: np.ndarray
    dh: tuple[DHRow, ...]
    links: tuple[LinkInertia, ...]
    standing: np.ndarray
    lower_limit: np.ndarray
    upper_limit: np.ndarray
    effort_limit: np.ndarray
    velocity_limit: np.ndarray


@dataclass(frozen=True)
class DHRobotSpec:
    """A whole DH robot: the body (floating base) and four legs in the order LEG_NAMES."""

    name: str
    description: str
    body: LinkInertia
    legs: tuple[LegSpec, ...]


def _require(mapping: Mapping[str, Any], key: str, where: str) -> Any:
    if not isinstance(mapping, Mapping):
        raise RobotSpecError(f"{where}: expected a mapping, got {type(mapping).__name__}")
    if key not in mapping:
        raise RobotSpecError(f"{where}.{key}: missing field")
    return mapping[key]


def _vector(value: Any, length: int, where: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise RobotSpecError(f"{where}: expected {length} numbers ({exc})") from None
    if array.shape != (length,):
        raise RobotSpecError(f"{where}: expected {length} numbers, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise RobotSpecError(f"{where}: values must be finite, got {array.tolist()}")
    return array


def _link(raw: Any, where: str) -> LinkInertia:
    mass = float(_vector([_require(raw, "mass", where)], 1, f"{where}.mass")[0])
    if mass <= 0.0:
        raise RobotSpecError(f"{where}.mass: must be positive, got {mass}")
    com = _vector(_require(raw, "com", where), 3, f"{where}.com")
    try:
        inertia = np.array(_require(raw, "inertia", where), dtype=float)
    except (TypeError, ValueError) as exc:
        raise RobotSpecError(f"{where}.inertia: expected a 3x3 matrix ({exc})") from None
    if inertia.shape != (3, 3) or not np.all(np.isfinite(inertia)):
        raise RobotSpecError(f"{where}.inertia: expected a finite 3x3 matrix, got shape {inertia.shape}")
    if not np.allclose(inertia, inertia.T, atol=1e-12):
        raise RobotSpecError(f"{where}.inertia: must be symmetric")
    eigenvalues = np.linalg.eigvalsh(inertia)
    if eigenvalues.min() <= 0.0:
        raise RobotSpecError(
            f"{where}.inertia: must be positive definite, smallest eigenvalue {eigenvalues.min():.3g}")
    # A physical inertia also obeys the triangle inequality of its principal moments.
    if eigenvalues[0] + eigenvalues[1] < eigenvalues[2] * (1.0 - 1e-9):
        raise RobotSpecError(f"{where}.inertia: principal moments violate the triangle inequality")
    return LinkInertia(mass=mass, com=com, inertia=inertia)


def _leg(name: str, raw: Any) -> LegSpec:
    where = f"legs.{name}"
    mount = _require(raw, "mount", where)
    dh_raw = _require(raw, "dh", where)
    if not isinstance(dh_raw, list) or len(dh_raw) != len(JOINT_KINDS):
        raise RobotSpecError(f"{where}.dh: expected {len(JOINT_KINDS)} rows")
    dh = tuple(DHRow(*_vector(row, 4, f"{where}.dh[{i}]")) for i, row in enumerate(dh_raw))
    links_raw = _require(raw, "links", where)
    if not isinstance(links_raw, list) or len(links_raw) != len(JOINT_KINDS):
        raise RobotSpecError(f"{where}.links: expected {len(JOINT_KINDS)} links")
    links = tuple(_link(link, f"{where}.links[{i}]") for i, link in enumerate(links_raw))
    limits = {key: _vector(_require(raw, key, where), 3, f"{where}.{key}")
              for key in ("standing", "lower_limit", "upper_limit", "effort_limit", "velocity_limit")}
    if np.any(limits["lower_limit"] >= limits["upper_limit"]):
        raise RobotSpecError(f"{where}.lower_limit: must be below upper_limit")
    if np.any(limits["standing"] < limits["lower_limit"]) or np.any(limits["standing"] > limits["upper_limit"]):
        raise RobotSpecError(f"{where}.standing: outside the joint limits")
    for key in ("effort_limit", "velocity_limit"):
        if np.any(limits[key] <= 0.0):
            raise RobotSpecError(f"{where}.{key}: must be positive")
    return LegSpec(
        name=name,
        mount_xyz=_vector(_require(mount, "xyz", f"{where}.mount"), 3, f"{where}.mount.xyz"),
        mount_rpy=_vector(_require(mount, "rpy", f"{where}.mount"), 3, f"{where}.mount.rpy"),
        dh=dh, links=links, **limits)


def parse_dh_robot(raw: Any) -> DHRobotSpec:
    """Validate a parsed robot file (a mapping) into a DHRobotSpec; raise RobotSpecError."""
    name = _require(raw, "name", "robot")
    if not isinstance(name, str) or not name:
        raise RobotSpecError("robot.name: must be a non-empty string")
    legs_raw = _require(raw, "legs", "robot")
    if not isinstance(legs_raw, Mapping) or set(legs_raw) != set(LEG_NAMES):
        found = sorted(legs_raw) if isinstance(legs_raw, Mapping) else type(legs_raw).__name__
        raise RobotSpecError(f"robot.legs: expected exactly the legs {list(LEG_NAMES)}, got {found}")
    return DHRobotSpec(
        name=name,
        description=str(raw.get("description", "")),
        body=_link(_require(raw, "body", "robot"), "body"),
        legs=tuple(_leg(leg, legs_raw[leg]) for leg in LEG_NAMES))


def read_yaml(path: Path) -> Any:
    """Read a YAML file, turning a syntax error into a RobotSpecError naming the file."""
    try:
        return yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as exc:
        raise RobotSpecError(f"{path}: not valid YAML ({exc})") from None


def load_dh_robot(path: Path) -> DHRobotSpec:
    """Load and validate a DH robot file."""
    return parse_dh_robot(read_yaml(path))

