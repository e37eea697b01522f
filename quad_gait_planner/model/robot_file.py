"""Robot files: one YAML file describes one robot; read and validate it into frozen values.

The shipped robots are ``config/robots/<name>.yaml`` (the name is the file's stem); any other
robot file is loaded by its path.  Everything is checked before anything is built, and every
error is a RobotSpecError of one line naming the file and the field, e.g.
``solo12.yaml: legs.lf.knee: no joint 'FL_KNE' in the URDF (joints: FL_HAA, FL_HFE, ...)``.
Unknown keys are refused (with a "did you mean"), numbers must be numbers (``true`` is not),
and so are duplicate keys.  A file is at most 1 MB (MAX_FILE_BYTES) of UTF-8 text with at most
64 aliases (``*name``) and, aliases expanded, 20,000 values nested at most 32 deep (MAX_ALIASES,
MAX_VALUES, MAX_DEPTH): anchors such as the default robot's ``&leg`` are fine, alias bombs not.

Physical bounds (a value outside them is refused, naming the field): every mass (body, links)
in [1e-3, 1e4] kg; every |coordinate| of a COM, a mount's xyz and a DH row's d and a at most
10 m; the thigh and shank (DH rows 1 and 2) at least 1e-3 m long (sqrt(d^2 + a^2)); every
inertia symmetric, positive definite, its principal moments in [1e-9, 1e6] kg m^2 and obeying
the triangle inequality; foot_radius in [0, 1] m; min_foot_load in [0, 0.25].

Fields of every robot file::

    kind:         dh | urdf
    name:         the robot's name (non-empty string)
    description:  free text (optional)
    foot_radius:  radius [m] of the contact sphere centred on each foot frame; 0 for point feet
                  (optional, default 0).  The standing pose is put on the ground with the lowest
                  foot frame at this height.
    command:      {length [m], height [m], speed [m/s]}: the robot's default step command, one
                  the planner accepts (optional; default_command scales one from the standing
                  height otherwise).  The CLI, the demo, the analyses and the benches use it.
    min_foot_load: the smallest share of the vertical contact force every stance foot must be
                  able to carry, in [0, 0.25], when the planner is not given one (optional,
                  default 0: no load rows; ``planning.nlp.NlpOptions.min_foot_load``)
    templates:    anything, ignored: a place for YAML anchors (&name) that other fields reuse

Leg values (joint angles and limits) are three numbers per leg in the order hip abduction
(haa), hip flexion (hfe), knee (kfe), given as one triple for all legs, as
``{front: [..], hind: [..]}`` or as ``{lf: [..], rf: [..], lh: [..], rh: [..]}``.  Legs are
always lf, rf, lh, rh (left-front, right-front, left-hind, right-hind).

``kind: dh`` -- built in code from Denavit-Hartenberg rows (paper eq. 1-2)::

    body:          {mass [kg], com [m], inertia [kg m^2]: 3x3 about the COM}, body frame
    legs:          lf, rf, lh, rh, each with
      mount:       {xyz [m], rpy [rad]}: DH frame 0 in the body frame
      dh:          3 rows [theta_offset rad, d m, a m, alpha rad]
      links:       3 x {mass, com, inertia}, each in DH frame i
      standing, lower_limit, upper_limit [rad], effort_limit [N m], velocity_limit [rad/s]:
                   3 numbers each

``kind: urdf`` -- a URDF model under a free-flyer root, with 12 one-DOF leg joints, each leg an
abduction joint about body x and two flexion joints about body y (either direction).  The URDF
may keep its legs in q in any order (ANYmal's is lf, lh, rf, rh): the model is then rebuilt with
its joints in the order lf, rf, lh, rh, the order of q and v for every robot::

    model:         {example_robot_data: <robot name>}
                   or {urdf: <file>, package_root: <folder>, srdf: <file>} (package_root, the
                   folder package:// URIs resolve in, and srdf are optional; relative paths are
                   resolved from the robot file's folder).  The planner uses only kinematics
                   and inertias: a urdf file's meshes are not loaded (package_root is kept in the
                   spec for tools that draw them).
    leg_prefixes:  {lf: FL, rf: FR, lh: HL, rh: HR}: the URDF's leg name prefixes (optional;
                   LF/RF/LH/RH, FL/FR/HL/HR and FL/FR/RL/RR are tried in turn)
    legs:          lf, rf, lh, rh (each optional), each with (each optional)
                   {hip_abduction, hip_flexion, knee: joint names, foot: frame name}.  The foot
                   defaults to the frame named <prefix>_foot (any case), the joints to the
                   three joints between the base and the foot; given names must be exactly those.
    standing:      {reference: <SRDF reference configuration name>} or {joints: leg values [rad]}
                   (joints: the base level at x = y = 0); either way put on the ground: the base
                   height set so that the lowest foot frame is at z = foot_radius, and every other
                   foot frame must then be there too (within 1e-6 m), below the base.
    lower_limit, upper_limit [rad], effort_limit [N m], velocity_limit [rad/s]: leg values, each
                   optional: where omitted the URDF's limits are kept.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Optional, Union

import numpy as np
import yaml

from .spec_fields import (
    RobotSpecError,
    bounded,
    mapping,
    number,
    positive,
    require,
    shown,
    text,
    vector,
    within,
)

LEG_NAMES: tuple[str, ...] = ("lf", "rf", "lh", "rh")
"""Leg order used everywhere (crocoddyl / ANYmal convention): left-front, right-front, left-hind,
right-hind."""

JOINT_KINDS: tuple[str, ...] = ("haa", "hfe", "kfe")
"""Per-leg joint order: hip abduction/adduction, hip flexion/extension, knee flexion/extension."""

URDF_JOINT_FIELDS: tuple[str, ...] = ("hip_abduction", "hip_flexion", "knee")
"""The URDF robot file's names for the JOINT_KINDS, in the same order."""

LIMIT_FIELDS: tuple[str, ...] = ("lower_limit", "upper_limit", "effort_limit", "velocity_limit")

_COMMON_FIELDS = (
    "kind",
    "name",
    "description",
    "foot_radius",
    "command",
    "min_foot_load",
    "templates",
)
COMMAND_FIELDS = ("length", "height", "speed")
_DH_FIELDS = _COMMON_FIELDS + ("body", "legs")
_URDF_FIELDS = _COMMON_FIELDS + ("model", "leg_prefixes", "legs", "standing") + LIMIT_FIELDS
_KINDS = ("dh", "urdf")

MASS_BOUNDS = (1e-3, 1e4)
"""[kg]: the mass of the body and of every link of a DH robot."""

MAX_LENGTH = 10.0
"""[m]: every |coordinate| of a COM, a mount, a DH row's d and a, and the foot radius' bound."""

MIN_LINK_LENGTH = 1e-3
"""[m]: the thigh and shank (DH rows 1 and 2: sqrt(d^2 + a^2)) are at least this long."""

INERTIA_BOUNDS = (1e-9, 1e6)
"""[kg m^2]: the principal moments (eigenvalues) of every inertia; |entries| at most the top."""

MAX_FOOT_RADIUS = 1.0
"""[m]: the largest foot radius."""

MAX_MIN_FOOT_LOAD = 0.25
"""[-]: the largest min_foot_load, a quarter of the weight on each of four stance feet."""


def _find_config_dir(module_file: Path = Path(__file__)) -> Path:
    """The config folder: the source tree's (develop install), else the installed package's
    share."""
    source = module_file.resolve().parents[2] / "config"
    if (source / "robots").is_dir():
        return source
    try:
        from ament_index_python.packages import get_package_share_directory

        return Path(get_package_share_directory("quad_gait_planner")) / "config"
    except (ImportError, LookupError, ValueError):
        # Neither exists: keep the source path so that a load names where it looked.
        return source


CONFIG_DIR: Path = _find_config_dir()
ROBOTS_DIR: Path = CONFIG_DIR / "robots"


def shipped_robot_names() -> tuple[str, ...]:
    """Names of the robot files in ROBOTS_DIR (their stems), sorted."""
    return tuple(sorted(path.stem for path in ROBOTS_DIR.glob("*.yaml")))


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
    """A whole DH robot: the body (floating base) and four legs in the order LEG_NAMES.

    foot_radius [m]: contact sphere radius at each foot (0: point feet).  command: the default
    step command (length [m], height [m], speed [m/s]) or None.  min_foot_load [-]: the
    planner's default smallest foot load share.
    """

    name: str
    description: str
    body: LinkInertia
    legs: tuple[LegSpec, ...]
    foot_radius: float = 0.0
    command: Optional[tuple[float, float, float]] = None
    min_foot_load: float = 0.0


@dataclass(frozen=True)
class UrdfSource:
    """Where a URDF robot's model comes from: an example-robot-data name, or files (absolute)."""

    example_robot_data: Optional[str] = None
    urdf: Optional[Path] = None
    package_root: Optional[Path] = None
    srdf: Optional[Path] = None


@dataclass(frozen=True)
class UrdfLegNames:
    """One leg's joint names (haa, hfe, kfe) and foot frame in the URDF; None: found from it."""

    hip_abduction: Optional[str] = None
    hip_flexion: Optional[str] = None
    knee: Optional[str] = None
    foot: Optional[str] = None


@dataclass(frozen=True)
class UrdfRobotSpec:
    """A URDF robot file, validated but not yet checked against its URDF.

    file: the robot file's name, for error messages.  legs: in LEG_NAMES order.  Exactly one of
    standing_reference and standing_joints (12 angles [rad], LEG_NAMES x JOINT_KINDS) is set.
    The limits (12 values each; [rad], [N m], [rad/s]) are None where the URDF's are kept.
    foot_radius [m]: contact sphere radius at each foot frame (0: point feet).  command: the
    default step command (length [m], height [m], speed [m/s]) or None.  min_foot_load [-]: the
    planner's default smallest foot load share.
    """

    name: str
    description: str
    file: str
    source: UrdfSource
    leg_prefixes: Optional[Mapping[str, str]]
    legs: tuple[UrdfLegNames, ...]
    standing_reference: Optional[str]
    standing_joints: Optional[np.ndarray]
    lower_limit: Optional[np.ndarray]
    upper_limit: Optional[np.ndarray]
    effort_limit: Optional[np.ndarray]
    velocity_limit: Optional[np.ndarray]
    foot_radius: float = 0.0
    command: Optional[tuple[float, float, float]] = None
    min_foot_load: float = 0.0


RobotSpec = Union[DHRobotSpec, UrdfRobotSpec]


def _foot_radius(raw: Mapping[str, Any]) -> float:
    radius = number(raw.get("foot_radius", 0.0), "foot_radius")
    if radius < 0.0:
        raise RobotSpecError(f"foot_radius: must be 0 (point feet) or positive, got {radius}")
    return within(radius, 0.0, MAX_FOOT_RADIUS, "foot_radius", "m")


def _min_foot_load(raw: Mapping[str, Any]) -> float:
    share = number(raw.get("min_foot_load", 0.0), "min_foot_load")
    return within(share, 0.0, MAX_MIN_FOOT_LOAD, "min_foot_load", "(a share of the weight)")


def _command(raw: Mapping[str, Any]) -> Optional[tuple[float, float, float]]:
    if "command" not in raw:
        return None
    given = mapping(raw["command"], "command", COMMAND_FIELDS)
    values = []
    for key, unit in zip(COMMAND_FIELDS, ("m", "m", "m/s")):
        where = f"command.{key}"
        value = positive(number(require(given, key, "command"), where), where)
        values.append(within(value, 0.0, MAX_LENGTH, where, unit))
    return tuple(values)


def _leg_values(value: Any, where: str) -> np.ndarray:
    """Leg values (a triple, {front, hind} or {lf, rf, lh, rh}) as 12 numbers, LEG_NAMES order."""
    if not isinstance(value, Mapping):
        return np.tile(vector(value, 3, where), len(LEG_NAMES))
    if set(value) == {"front", "hind"}:
        front, hind = (vector(value[k], 3, f"{where}.{k}") for k in ("front", "hind"))
        return np.concatenate([front, front, hind, hind])
    keys = ("front", "hind") if set(value) & {"front", "hind"} else LEG_NAMES
    mapping(value, where, keys)
    for key in keys:
        require(value, key, where)
    return np.concatenate([vector(value[leg], 3, f"{where}.{leg}") for leg in LEG_NAMES])


def joint_label(index: int) -> str:
    """'lf.haa' for joint 0 of the 12 (LEG_NAMES x JOINT_KINDS)."""
    return f"{LEG_NAMES[index // 3]}.{JOINT_KINDS[index % 3]}"


def check_limits(
    lower: np.ndarray,
    upper: np.ndarray,
    effort: np.ndarray,
    velocity: np.ndarray,
    standing: np.ndarray,
    where: str = "",
) -> None:
    """Refuse lower >= upper, a standing angle outside them, and non-positive effort/velocity.

    where: prefix of the field names (e.g. "legs.lf."); index i of each array is joint i, named
    by joint_label when the arrays hold all 12 joints.
    """

    def name(i: int) -> str:
        return joint_label(i) if len(lower) == 12 else JOINT_KINDS[i]

    for i in np.flatnonzero(lower >= upper)[:1]:
        raise RobotSpecError(
            f"{where}lower_limit: must be below upper_limit, {name(i)} has "
            f"{lower[i]} >= {upper[i]}"
        )
    for i in np.flatnonzero((standing < lower) | (standing > upper))[:1]:
        raise RobotSpecError(
            f"{where}standing: {name(i)} = {standing[i]} is outside the joint limits "
            f"[{lower[i]}, {upper[i]}]"
        )
    for key, values in (("effort_limit", effort), ("velocity_limit", velocity)):
        for i in np.flatnonzero(values <= 0.0)[:1]:
            raise RobotSpecError(f"{where}{key}: must be positive, {name(i)} has {values[i]}")


# --- kind: dh ---------------------------------------------------------------------------------


def _link(raw: Any, where: str) -> LinkInertia:
    raw = mapping(raw, where, ("mass", "com", "inertia"))
    mass = within(
        number(require(raw, "mass", where), f"{where}.mass"), *MASS_BOUNDS, f"{where}.mass", "kg"
    )
    com = bounded(
        vector(require(raw, "com", where), 3, f"{where}.com"), MAX_LENGTH, f"{where}.com", "m"
    )
    rows = require(raw, "inertia", where)
    if not isinstance(rows, list) or len(rows) != 3:
        raise RobotSpecError(f"{where}.inertia: expected a 3x3 matrix, got {shown(rows)}")
    inertia = np.array(
        [
            bounded(
                vector(row, 3, f"{where}.inertia[{i}]"),
                INERTIA_BOUNDS[1],
                f"{where}.inertia[{i}]",
                "kg m^2",
            )
            for i, row in enumerate(rows)
        ]
    )
    if not np.allclose(inertia, inertia.T, atol=1e-12):
        raise RobotSpecError(f"{where}.inertia: must be symmetric")
    # Symmetric within that tolerance, and exactly so for pinocchio (which refuses the rest).
    inertia = 0.5 * (inertia + inertia.T)
    eigenvalues = np.linalg.eigvalsh(inertia)
    if eigenvalues.min() <= 0.0:
        raise RobotSpecError(
            f"{where}.inertia: must be positive definite, smallest eigenvalue "
            f"{eigenvalues.min():.3g}"
        )
    low, high = INERTIA_BOUNDS
    if eigenvalues.min() < low or eigenvalues.max() > high:
        raise RobotSpecError(
            f"{where}.inertia: principal moments must be within [{low:g}, {high:g}] kg m^2, "
            f"got {eigenvalues.min():.3g} .. {eigenvalues.max():.3g}"
        )
    # A physical inertia also obeys the triangle inequality of its principal moments.
    if eigenvalues[0] + eigenvalues[1] < eigenvalues[2] * (1.0 - 1e-9):
        raise RobotSpecError(f"{where}.inertia: principal moments violate the triangle inequality")
    return LinkInertia(mass=mass, com=com, inertia=inertia)


def _rows(raw: Mapping[str, Any], key: str, where: str) -> list:
    rows = require(raw, key, where)
    if not isinstance(rows, list) or len(rows) != len(JOINT_KINDS):
        raise RobotSpecError(
            f"{where}.{key}: expected {len(JOINT_KINDS)} entries, got {shown(rows)}"
        )
    return rows


def _dh_row(raw: Any, index: int, where: str) -> DHRow:
    row = DHRow(*vector(raw, 4, where))
    for key in ("d", "a"):
        within(getattr(row, key), -MAX_LENGTH, MAX_LENGTH, f"{where}.{key}", "m")
    length = float(np.hypot(row.d, row.a))
    if index > 0 and length < MIN_LINK_LENGTH:
        kind = ("thigh", "shank")[index - 1]
        raise RobotSpecError(
            f"{where}: the {kind} length sqrt(d^2 + a^2) must be at least {MIN_LINK_LENGTH:g} m, "
            f"got {length:g} m"
        )
    return row


def _dh_leg(name: str, raw: Any) -> LegSpec:
    where = f"legs.{name}"
    raw = mapping(raw, where, ("mount", "dh", "links", "standing") + LIMIT_FIELDS)
    mount = mapping(require(raw, "mount", where), f"{where}.mount", ("xyz", "rpy"))
    dh = tuple(
        _dh_row(row, i, f"{where}.dh[{i}]") for i, row in enumerate(_rows(raw, "dh", where))
    )
    links = tuple(
        _link(link, f"{where}.links[{i}]") for i, link in enumerate(_rows(raw, "links", where))
    )
    values = {
        key: vector(require(raw, key, where), 3, f"{where}.{key}")
        for key in ("standing",) + LIMIT_FIELDS
    }
    check_limits(
        values["lower_limit"],
        values["upper_limit"],
        values["effort_limit"],
        values["velocity_limit"],
        values["standing"],
        f"{where}.",
    )
    return LegSpec(
        name=name,
        mount_xyz=bounded(
            vector(require(mount, "xyz", f"{where}.mount"), 3, f"{where}.mount.xyz"),
            MAX_LENGTH,
            f"{where}.mount.xyz",
            "m",
        ),
        mount_rpy=vector(require(mount, "rpy", f"{where}.mount"), 3, f"{where}.mount.rpy"),
        dh=dh,
        links=links,
        **values,
    )


def _top_level(raw: Any, allowed: tuple[str, ...], kind: str) -> Mapping[str, Any]:
    if not isinstance(raw, Mapping):
        raise RobotSpecError(f"expected a mapping of robot fields, got {shown(raw)}")
    raw = mapping(raw, "", allowed)
    if raw.get("kind", kind) != kind:
        raise RobotSpecError(f"kind: expected {kind!r}, got {shown(raw.get('kind'))}")
    return raw


def _legs(raw: Mapping[str, Any], required: bool) -> Mapping[str, Any]:
    legs = require(raw, "legs", "") if required else raw.get("legs", {})
    legs = mapping(legs, "legs", LEG_NAMES)
    missing = [leg for leg in LEG_NAMES if leg not in legs]
    if required and missing:
        raise RobotSpecError(
            f"legs: expected exactly the legs {list(LEG_NAMES)}, got {sorted(legs)}"
        )
    return legs


def parse_dh_robot(raw: Any) -> DHRobotSpec:
    """Validate a parsed DH robot file (a mapping) into a DHRobotSpec; raise RobotSpecError."""
    raw = _top_level(raw, _DH_FIELDS, "dh")
    name = text(require(raw, "name", ""), "name")
    legs = _legs(raw, required=True)
    return DHRobotSpec(
        name=name,
        description=str(raw.get("description", "")),
        body=_link(require(raw, "body", ""), "body"),
        legs=tuple(_dh_leg(leg, legs[leg]) for leg in LEG_NAMES),
        foot_radius=_foot_radius(raw),
        command=_command(raw),
        min_foot_load=_min_foot_load(raw),
    )


# --- kind: urdf -------------------------------------------------------------------------------


def _path(value: Any, where: str, folder: Path, is_dir: bool = False) -> Path:
    path = Path(text(value, where))
    path = path if path.is_absolute() else (folder / path)
    if not (path.is_dir() if is_dir else path.is_file()):
        raise RobotSpecError(f"{where}: no {'folder' if is_dir else 'file'} {str(path)!r}")
    return path.resolve()


def _source(raw: Any, folder: Path) -> UrdfSource:
    raw = mapping(raw, "model", ("example_robot_data", "urdf", "package_root", "srdf"))
    if ("example_robot_data" in raw) == ("urdf" in raw):
        raise RobotSpecError(
            "model: give exactly one of example_robot_data (a robot name) and " "urdf (a file)"
        )
    if "example_robot_data" in raw:
        for key in ("package_root", "srdf"):
            if key in raw:
                raise RobotSpecError(
                    f"model.{key}: only with model.urdf (example-robot-data " "brings its own)"
                )
        return UrdfSource(
            example_robot_data=text(raw["example_robot_data"], "model.example_robot_data")
        )
    return UrdfSource(
        urdf=_path(raw["urdf"], "model.urdf", folder),
        package_root=(
            _path(raw["package_root"], "model.package_root", folder, is_dir=True)
            if "package_root" in raw
            else None
        ),
        srdf=_path(raw["srdf"], "model.srdf", folder) if "srdf" in raw else None,
    )


def _urdf_leg(raw: Any, leg: str) -> UrdfLegNames:
    where = f"legs.{leg}"
    raw = mapping(raw, where, URDF_JOINT_FIELDS + ("foot",))
    return UrdfLegNames(**{key: text(value, f"{where}.{key}") for key, value in raw.items()})


def _standing(raw: Any) -> tuple[Optional[str], Optional[np.ndarray]]:
    raw = mapping(raw, "standing", ("reference", "joints"))
    if len(raw) != 1:
        raise RobotSpecError(
            "standing: give exactly one of reference (an SRDF reference "
            "configuration name) and joints (leg values [rad])"
        )
    if "reference" in raw:
        return text(raw["reference"], "standing.reference"), None
    return None, _leg_values(raw["joints"], "standing.joints")


def parse_urdf_robot(raw: Any, folder: Path = Path("."), file: str = "") -> UrdfRobotSpec:
    """Validate a parsed URDF robot file (a mapping) into a UrdfRobotSpec; raise RobotSpecError.

    folder: where relative paths are resolved from (the robot file's folder); file: its name.
    """
    raw = _top_level(raw, _URDF_FIELDS, "urdf")
    name = text(require(raw, "name", ""), "name")
    prefixes = None
    if "leg_prefixes" in raw:
        given = mapping(raw["leg_prefixes"], "leg_prefixes", LEG_NAMES)
        prefixes = {
            leg: text(require(given, leg, "leg_prefixes"), f"leg_prefixes.{leg}")
            for leg in LEG_NAMES
        }
    legs = _legs(raw, required=False)
    reference, joints = _standing(require(raw, "standing", ""))
    limits = {key: _leg_values(raw[key], key) if key in raw else None for key in LIMIT_FIELDS}
    return UrdfRobotSpec(
        name=name,
        description=str(raw.get("description", "")),
        file=file,
        source=_source(require(raw, "model", ""), folder),
        leg_prefixes=prefixes,
        legs=tuple(_urdf_leg(legs.get(leg, {}), leg) for leg in LEG_NAMES),
        standing_reference=reference,
        standing_joints=joints,
        foot_radius=_foot_radius(raw),
        command=_command(raw),
        min_foot_load=_min_foot_load(raw),
        **limits,
    )


# --- files ------------------------------------------------------------------------------------


MAX_FILE_BYTES = 1_000_000
"""A robot file larger than this [bytes] is refused unread."""

MAX_ALIASES = 64
"""At most this many YAML aliases (``*name``; the default robot file has 12)."""

MAX_VALUES = 20_000
"""At most this many values (scalars, lists, mappings) with every alias expanded."""

MAX_DEPTH = 32
"""At most this many levels of nested lists and mappings, aliases expanded."""


class _Refused(yaml.MarkedYAMLError):
    """A YAML document the bounded loader will not build (too big, recursive, duplicate key)."""


def _children(node: yaml.Node) -> list:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [item for pair in node.value for item in pair]
    return []


def _check_expanded(root: yaml.Node) -> None:
    """Refuse a node graph that is recursive, or that expands (aliases followed) to more than
    MAX_VALUES values or MAX_DEPTH levels; iterative, so a deep graph cannot exhaust the stack."""
    size: dict = {}
    depth: dict = {}
    on_path: set = set()
    stack = [(root, False)]
    while stack:
        node, finished = stack.pop()
        key = id(node)
        if finished:
            on_path.discard(key)
            children = _children(node)
            size[key] = 1 + sum(size[id(child)] for child in children)
            depth[key] = 1 + max((depth[id(child)] for child in children), default=0)
            if size[key] > MAX_VALUES:
                raise _Refused(
                    None,
                    None,
                    f"expands to more than {MAX_VALUES} values (aliases followed)",
                    node.start_mark,
                )
            if depth[key] > MAX_DEPTH:
                raise _Refused(
                    None, None, f"nested deeper than {MAX_DEPTH} levels", node.start_mark
                )
            continue
        if key in size:
            continue
        if key in on_path:
            raise _Refused(None, None, "recursive alias", node.start_mark)
        on_path.add(key)
        stack.append((node, True))
        stack.extend((child, False) for child in _children(node) if id(child) not in size)


class _BoundedLoader(yaml.SafeLoader):
    """yaml.SafeLoader bounded against hostile files: at most MAX_ALIASES aliases, MAX_VALUES
    values and MAX_DEPTH levels once expanded, no recursion, no duplicate keys."""

    def __init__(self, stream):
        super().__init__(stream)
        self._aliases = 0
        self._depth = 0
        self._values = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                mark = self.peek_event().start_mark
                raise _Refused(None, None, f"more than {MAX_ALIASES} aliases (*name)", mark)
        else:
            self._values += 1  # counted as composed: a long list stops early
            if self._values > MAX_VALUES:
                mark = self.peek_event().start_mark
                raise _Refused(None, None, f"more than {MAX_VALUES} values", mark)
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _Refused(None, None, f"nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_document(self, node):
        _check_expanded(node)
        return super().construct_document(node)

    def construct_mapping(self, node, deep=False):
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                    continue
                key = (key_node.tag, key_node.value)
                if key in seen:
                    raise _Refused(
                        None, None, f"duplicate key {key_node.value!r}", key_node.start_mark
                    )
                seen.add(key)
        return super().construct_mapping(node, deep=deep)


def read_yaml(path: Path) -> Any:
    """Read a YAML robot file, turning every failure into a one-line RobotSpecError naming the
    file: unreadable, larger than MAX_FILE_BYTES, not UTF-8 text, a syntax error, a duplicate
    key, too many aliases or values once expanded (MAX_ALIASES, MAX_VALUES, MAX_DEPTH)."""
    path = Path(path)
    try:
        with open(path, "rb") as stream:
            data = stream.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise RobotSpecError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise RobotSpecError(
            f"{path.name}: larger than {MAX_FILE_BYTES // 1000} kB; not a robot file"
        )
    try:
        content = data.decode("utf-8")
    except UnicodeDecodeError:
        raise RobotSpecError(f"robot file {path.name}: not a UTF-8 text file") from None
    try:
        return yaml.load(content, Loader=_BoundedLoader)
    except _Refused as exc:
        mark = exc.problem_mark
        raise RobotSpecError(
            f"{path.name}: {exc.problem} at line {mark.line + 1}, column {mark.column + 1}"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or " ".join(str(exc).split())
        raise RobotSpecError(f"{path.name}: not valid YAML{at}: {problem}") from None
    except RecursionError:
        raise RobotSpecError(f"{path.name}: nested too deeply") from None


def load_robot_file(path: Path) -> RobotSpec:
    """Read and validate a robot file of either kind; errors are prefixed with the file's name."""
    path = Path(path)
    raw = read_yaml(path)
    try:
        kind = require(raw, "kind", "") if isinstance(raw, Mapping) else "dh"
        if kind == "dh":
            return parse_dh_robot(raw)
        if kind == "urdf":
            return parse_urdf_robot(raw, path.resolve().parent, path.name)
        guess = difflib.get_close_matches(str(kind), _KINDS, n=1)
        hint = f"; did you mean {guess[0]!r}?" if guess else ""
        raise RobotSpecError(f"kind: expected one of {list(_KINDS)}, got {shown(kind)}{hint}")
    except RobotSpecError as exc:
        raise RobotSpecError(f"{path.name}: {exc}") from None


def load_dh_robot(path: Path) -> DHRobotSpec:
    """Read and validate a DH robot file."""
    spec = load_robot_file(path)
    if not isinstance(spec, DHRobotSpec):
        raise RobotSpecError(f"{Path(path).name}: kind: expected 'dh', got 'urdf'")
    return spec
