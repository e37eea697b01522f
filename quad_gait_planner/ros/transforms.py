"""The robot's TF tree, as robot_state_publisher would publish it from its URDF: what RViz and
Foxglove need (with ``robot_description``) to draw the robot.

``RobotTransforms(urdf, joint_names, frame_id, base_frame, frame_prefix)`` reads a URDF
(``robot_urdf`` of a loaded robot: its root link is the floating base), its link frames named
with ``frame_prefix`` in front (robot_state_publisher's frame_prefix: several robots in one TF
tree), and gives

- ``static_transforms(stamp)`` / ``static_message(stamp)``: for every fixed URDF joint, parent
  link -> child link at the joint's origin (``/tf_static``: all of them in one TFMessage); and
  first, when ``base_frame`` is not the URDF's root link, ``base_frame`` -> root link at the
  identity, so that the tree hangs below odom's child frame;
- ``transforms(sec, nanosec, pose, positions)``: ``frame_id`` -> ``base_frame`` at the base pose
  (position [m] and unit quaternion x y z w in ``frame_id``: odom's pose), then for every moving
  (revolute, continuous or prismatic) URDF joint, in URDF order, parent link -> child link at
  its position [rad or m] (``/tf``).  ``positions`` are in the order of ``joint_names``
  (joint_states').  The TFMessage returned (``message``) and its TransformStamped objects are
  reused, their headers sharing one Time object: a publisher serializes a message when it
  publishes it, so the next call may refill them;
- ``serialized(sec, nanosec, pose, positions)``: the same /tf message as CDR bytes (what
  ``Publisher.publish`` takes in place of a message), written into a template serialized once:
  only the stamps and numbers change between samples, so a sample costs a few numpy operations
  (about 13 us with its publication here, against 85 us for filling and publishing the
  message's 13 or more nested messages).

A joint's transform is its origin (xyz, then rpy read as pinocchio and robot_state_publisher
read it: R = Rz(yaw) Ry(pitch) Rx(roll)) composed with the joint's motion: the rotation by the
joint angle about its axis (normalized), or the translation by the position along it.  Rotations
are unit quaternions (x, y, z, w).  The URDF's moving joints are checked against pinocchio's
parse of it (``pin.buildModelFromXML`` with a free-flyer root) and against ``joint_names``: a
joint missing on either side, or a joint type other than fixed, revolute, continuous and
prismatic, raises ValueError.
"""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from typing import Sequence

import numpy as np
import pinocchio as pin
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from rclpy.serialization import serialize_message
from tf2_msgs.msg import TFMessage

MOVING_TYPES = ("revolute", "continuous", "prismatic")
"""URDF joint types whose transform depends on a joint position."""


def _numbers(element: ET.Element | None, attribute: str, default: tuple) -> np.ndarray:
    text = None if element is None else element.get(attribute)
    return np.array([float(v) for v in text.split()] if text else default, dtype=float)


def _origin(joint: ET.Element) -> pin.SE3:
    """The placement of a URDF joint's ``<origin xyz rpy>`` (identity when absent)."""
    origin = joint.find("origin")
    rpy = _numbers(origin, "rpy", (0.0, 0.0, 0.0))
    return pin.SE3(pin.rpy.rpyToMatrix(*rpy), _numbers(origin, "xyz", (0.0, 0.0, 0.0)))


def _quaternion(rotation: np.ndarray) -> np.ndarray:
    """(x, y, z, w) of a rotation matrix, w >= 0."""
    q = pin.Quaternion(rotation).normalized().coeffs()
    return -q if q[3] < 0.0 else q


def _transform(parent: str, child: str, placement: pin.SE3, stamp: Time) -> TransformStamped:
    message = TransformStamped()
    message.header.frame_id = parent
    message.header.stamp = stamp
    message.child_frame_id = child
    t, q = message.transform.translation, message.transform.rotation
    t.x, t.y, t.z = placement.translation.tolist()
    q.x, q.y, q.z, q.w = _quaternion(placement.rotation).tolist()
    return message


def left_product_matrices(quaternions: np.ndarray) -> np.ndarray:
    """(n, 4, 4) matrices L with L[k] @ t = quaternions[k] * t (Hamilton product, x y z w)."""
    x, y, z, w = np.asarray(quaternions, dtype=float).reshape(-1, 4).T
    return np.stack(
        (
            np.stack((w, -z, y, x), axis=-1),
            np.stack((z, w, -x, y), axis=-1),
            np.stack((-y, x, w, z), axis=-1),
            np.stack((-x, -y, -z, w), axis=-1),
        ),
        axis=1,
    )


class RobotTransforms:
    """The static and moving transforms of a URDF robot (see the module docstring)."""

    def __init__(
        self,
        urdf: str,
        joint_names: Sequence[str],
        frame_id: str = "odom",
        base_frame: str = "base_link",
        frame_prefix: str = "",
    ):
        tree = ET.fromstring(urdf)
        joints = tree.findall("joint")
        children = {joint.find("child").get("link") for joint in joints}
        roots = [link.get("name") for link in tree.findall("link")]
        roots = [name for name in roots if name not in children]
        if len(roots) != 1:
            raise ValueError(f"the URDF has root links {roots}; it must have exactly one")
        self.root_link = frame_prefix + roots[0]
        self.frame_id, self.base_frame = frame_id, base_frame
        self.joint_names = list(joint_names)

        fixed, moving = [], []
        for joint in joints:
            name, kind = joint.get("name"), joint.get("type")
            link = tuple(frame_prefix + joint.find(end).get("link") for end in ("parent", "child"))
            if kind == "fixed":
                fixed.append((*link, _origin(joint)))
            elif kind in MOVING_TYPES:
                axis = _numbers(joint.find("axis"), "xyz", (1.0, 0.0, 0.0))
                norm = float(np.linalg.norm(axis))
                if not norm > 0.0:
                    raise ValueError(f"joint {name!r}: its axis is zero")
                moving.append((name, kind, *link, _origin(joint), axis / norm))
            else:
                raise ValueError(f"joint {name!r}: type {kind!r} is not supported")
        self._check(urdf, [m[0] for m in moving])

        self.fixed = fixed
        if base_frame != self.root_link:
            self.fixed = [(base_frame, self.root_link, pin.SE3.Identity())] + fixed
        self.moving_names = [m[0] for m in moving]
        """The moving joints, in the order of ``message.transforms[1:]``."""
        index = {name: k for k, name in enumerate(self.joint_names)}
        self._columns = np.array([index[name] for name in self.moving_names], dtype=int)
        revolute = np.array([kind != "prismatic" for _, kind, *_ in moving], dtype=bool)
        axes = np.array([m[5] for m in moving], dtype=float).reshape(-1, 3)
        # origin * (axis sin(angle / 2), cos(angle / 2)) = sines * sin(angle / 2) + cosines *
        # cos(angle / 2), the product being linear in its right factor; a prismatic joint's
        # angle is 0 (its half-angle factor is 0, not 0.5).
        origins = np.array([_quaternion(m[4].rotation) for m in moving], dtype=float)
        products = left_product_matrices(origins)
        self._half = 0.5 * revolute.astype(float)
        self._sines = np.einsum("kij,kj->ki", products[:, :, :3], axes).reshape(-1, 4)
        self._cosines = origins.reshape(-1, 4)
        self._origin_translations = np.array([m[4].translation for m in moving]).reshape(-1, 3)
        slides = np.array([m[4].rotation @ m[5] for m in moving], dtype=float).reshape(-1, 3)
        self._slides = slides * (~revolute)[:, None]  # the parent-frame direction of a slide
        self._prismatic = bool((~revolute).any())

        self.stamp = Time()
        """The stamp every transform of ``message`` holds (the same object)."""
        self.message = TFMessage(
            transforms=[_transform(frame_id, base_frame, pin.SE3.Identity(), self.stamp)]
            + [_transform(parent, child, at, self.stamp) for _, _, parent, child, at, _ in moving]
        )
        self._base = self.message.transforms[0].transform
        parts = [t.transform for t in self.message.transforms[1:]]
        self._rotations = [part.rotation for part in parts]
        self._translations = [part.translation for part in parts]
        try:
            self._template: _Template | None = _Template(self.message)
            self._template.values[1:, :3] = self._origin_translations
        except ValueError:  # another serialization: serialized() converts the message instead
            self._template = None

    def _check(self, urdf: str, moving: list[str]) -> None:
        """The URDF's moving joints are pinocchio's (one-axis) joints and joint_names."""
        model = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
        read = {model.names[j] for j in range(2, model.njoints) if model.joints[j].nv == 1}
        if set(moving) != read or model.njoints - 2 != len(moving):
            raise ValueError(
                f"pinocchio reads the URDF's moving joints as {sorted(read)}, the URDF has "
                f"{sorted(moving)}"
            )
        if sorted(moving) != sorted(self.joint_names):
            raise ValueError(
                f"the joint names {sorted(self.joint_names)} are not the URDF's moving joints "
                f"{sorted(moving)}"
            )

    def static_transforms(self, stamp: Time) -> list[TransformStamped]:
        """Every fixed joint's transform parent -> child (first base_frame -> root link when
        they differ), stamped ``stamp``."""
        return [_transform(parent, child, at, stamp) for parent, child, at in self.fixed]

    def static_message(self, stamp: Time) -> TFMessage:
        """``static_transforms`` as one TFMessage (``/tf_static``)."""
        return TFMessage(transforms=self.static_transforms(stamp))

    def joint_rotations(self, positions) -> np.ndarray:
        """(n, 4) quaternions (x, y, z, w) of the moving joints' transforms (``moving_names``'
        order) at ``positions`` (``joint_names``' order)."""
        half = np.asarray(positions, dtype=float)[self._columns] * self._half
        return self._sines * np.sin(half)[:, None] + self._cosines * np.cos(half)[:, None]

    def transforms(
        self, sec: int, nanosec: int, pose: Sequence[float], positions: Sequence[float]
    ) -> TFMessage:
        """The reused /tf message at stamp (sec, nanosec): frame_id -> base_frame at ``pose``
        (x y z qx qy qz qw) and every moving joint at ``positions`` (joint_names' order)."""
        self.stamp.sec, self.stamp.nanosec = sec, nanosec
        base = self._base
        t, r = base.translation, base.rotation
        t.x, t.y, t.z, r.x, r.y, r.z, r.w = pose
        for rotation, (x, y, z, w) in zip(
            self._rotations, self.joint_rotations(positions).tolist()
        ):
            rotation.x, rotation.y, rotation.z, rotation.w = x, y, z, w
        if self._prismatic:
            q = np.asarray(positions, dtype=float)[self._columns]
            moved = self._origin_translations + self._slides * q[:, None]
            for translation, (x, y, z) in zip(self._translations, moved.tolist()):
                translation.x, translation.y, translation.z = x, y, z
        return self.message

    def serialized(
        self, sec: int, nanosec: int, pose: Sequence[float], positions: Sequence[float]
    ) -> bytes:
        """``transforms(sec, nanosec, pose, positions)`` serialized (CDR): the message
        ``rclpy.serialization.serialize_message`` gives (its padding bytes aside)."""
        if self._template is None:
            return serialize_message(self.transforms(sec, nanosec, pose, positions))
        values = self._template.values
        values[0] = pose
        values[1:, 3:] = self.joint_rotations(positions)
        if self._prismatic:
            q = np.asarray(positions, dtype=float)[self._columns]
            values[1:, :3] = self._origin_translations + self._slides * q[:, None]
        return self._template.write(sec, nanosec)


class _Template:
    """A serialized TFMessage whose stamps and transform numbers are rewritten in place.

    The offsets of the fields are found by serializing the message once with distinct marker
    values (each must occur exactly once; the stamp, shared by all headers, once per
    transform).  CDR aligns a field to its size from the end of the 4-byte encapsulation
    header, so the doubles are elements of one float64 view of the buffer and the stamps'
    fields elements of one uint32 view; a layout that is not so raises ValueError."""

    def __init__(self, message: TFMessage):
        count = len(message.transforms)
        markers = np.arange(count * 7, dtype=float).reshape(count, 7) * 1.0009765625 + 0.1234567
        stamp = message.transforms[0].header.stamp
        saved = [_numbers_of(t.transform) for t in message.transforms], (stamp.sec, stamp.nanosec)
        for transform, row in zip(message.transforms, markers.tolist()):
            _set_numbers(transform.transform, row)
        stamp.sec, stamp.nanosec = 0x5A3C1E07, 0x2B4D6F19
        data = serialize_message(message)
        for transform, row in zip(message.transforms, saved[0]):
            _set_numbers(transform.transform, row)
        stamp.sec, stamp.nanosec = saved[1]
        if data[:2] != b"\x00\x01":
            raise ValueError("the TFMessage does not serialize as little-endian CDR")
        numbers = np.array([_offsets(data, struct.pack("<d", v), 1)[0] for v in markers.flat])
        stamps = np.array(_offsets(data, struct.pack("<iI", 0x5A3C1E07, 0x2B4D6F19), count))
        if np.any((numbers - 4) % 8) or np.any(stamps % 4):
            raise ValueError("the serialized TFMessage's numbers are not aligned")
        self.buffer = bytearray(data)
        self._doubles = np.frombuffer(
            self.buffer, dtype="<f8", offset=4, count=(len(data) - 4) // 8
        )
        self._words = np.frombuffer(self.buffer, dtype="<u4", count=len(data) // 4)
        self._number_index = (numbers - 4) // 8
        self._sec_index, self._nanosec_index = stamps // 4, stamps // 4 + 1
        self.values = np.zeros((count, 7), dtype="<f8")
        """The numbers to write: per transform translation x y z, rotation x y z w."""
        self._flat = self.values.reshape(-1)

    def write(self, sec: int, nanosec: int) -> bytes:
        """The message with ``values`` and stamp (sec, nanosec) in every header."""
        self._doubles[self._number_index] = self._flat
        self._words[self._sec_index] = sec & 0xFFFFFFFF  # int32 two's complement
        self._words[self._nanosec_index] = nanosec
        return bytes(self.buffer)


def _numbers_of(transform) -> list:
    t, r = transform.translation, transform.rotation
    return [t.x, t.y, t.z, r.x, r.y, r.z, r.w]


def _set_numbers(transform, values: list) -> None:
    t, r = transform.translation, transform.rotation
    t.x, t.y, t.z, r.x, r.y, r.z, r.w = values


def _offsets(data: bytes, pattern: bytes, expected: int) -> list[int]:
    """Where pattern occurs in data; ValueError unless exactly ``expected`` times."""
    found, at = [], data.find(pattern)
    while at >= 0:
        found.append(at)
        at = data.find(pattern, at + 1)
    if len(found) != expected:
        raise ValueError(f"a marker occurs {len(found)} times in the serialized TFMessage")
    return found
