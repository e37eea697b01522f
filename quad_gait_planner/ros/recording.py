"""Record ROS topics into an MCAP file (ROS 2 profile: CDR messages, ``ros2msg`` schemas), which
Foxglove Studio and ``ros2 bag`` open.

``McapRecorder(node, path, topics)`` subscribes an existing node to each (topic, type) pair and
writes every message it receives, as received (serialized CDR, ``raw=True``), with the wall-clock
receive time as log_time.  The ``recorder`` executable (``ros.nodes.recorder``) records
DEFAULT_TOPICS on its own.

The planner and plant nodes record their own published topics the same way when their parameter
``mcap_path`` (MCAP_PATH_PARAMETER) is set: ``record_published``.
"""

from __future__ import annotations

import errno
import importlib
import os
import sys
import threading
import time
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from geometry_msgs.msg import PointStamped
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, Writer
from nav_msgs.msg import Odometry, Path as PathMsg
from quad_gait_msgs.msg import ContactState, GaitPlan, PlantStatus, StepCommand
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from rosidl_parser.definition import AbstractNestedType, NamespacedType
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from .parameters import ParameterSpec

DEMO_TOPICS = [
    ("step_command", StepCommand),
    ("gait_plan", GaitPlan),
    ("joint_trajectory", JointTrajectory),
    ("zmp_markers", MarkerArray),
    ("planned_path", PathMsg),
    ("joint_states", JointState),
    ("odom", Odometry),
    ("contact_state", ContactState),
    ("measured_zmp", PointStamped),
    ("plant_status", PlantStatus),
    ("robot_description", String),
    ("/tf_static", TFMessage),
    ("/tf", TFMessage),
]
"""The topics of a demo run (planner in and out, the plant's measurements, and what Foxglove
draws the robot from)."""

LATCHED_TOPICS = ("robot_description", "/tf_static")
"""Topics published once, transient local (ROS's convention): McapRecorder subscribes to them
transient local too, so that it records their message whenever it starts."""

DEFAULT_TOPICS = DEMO_TOPICS + [("measured_zmp_markers", MarkerArray), ("clock", Clock)]
"""Every topic of the planner and plant nodes."""

SEPARATOR = "=" * 80

MCAP_PATH_PARAMETER = ParameterSpec(
    "mcap_path",
    "",
    "record the topics this node publishes into this MCAP file (Foxglove opens it; "
    "a relative path is from the node's working directory, an existing file is "
    "overwritten); empty: no recording",
)


def type_name(message_type) -> str:
    """'pkg/msg/Type' of a generated message class."""
    package, interface = message_type.__module__.split(".")[:2]
    return f"{package}/{interface}/{message_type.__name__}"


def _msg_text(package: str, name: str) -> str:
    path = Path(get_package_share_directory(package)) / "msg" / f"{name}.msg"
    if not path.is_file():
        raise FileNotFoundError(f"no message definition {path} for {package}/{name}")
    return path.read_text()


def _dependencies(message_type) -> list:
    """The message classes the fields of message_type refer to, in field order."""
    found = []
    for slot in message_type.SLOT_TYPES:
        while isinstance(slot, AbstractNestedType):
            slot = slot.value_type
        if isinstance(slot, NamespacedType):
            module = importlib.import_module(".".join(slot.namespaces))
            found.append(getattr(module, slot.name))
    return found


def message_definition(message_type) -> str:
    """The concatenated ``ros2msg`` definition of message_type (rosbag2's layout): its own .msg
    text, then every type it depends on, recursively and once each, as
    ``====...====\\nMSG: pkg/Type\\n<text>``."""
    package, _, name = type_name(message_type).split("/")
    parts, seen = [_msg_text(package, name)], {message_type}

    def add(current) -> None:
        for dependency in _dependencies(current):
            if dependency in seen:
                continue
            seen.add(dependency)
            dep_package, _, dep_name = type_name(dependency).split("/")
            parts.append(
                f"{SEPARATOR}\nMSG: {dep_package}/{dep_name}\n{_msg_text(dep_package, dep_name)}"
            )
            add(dependency)

    add(message_type)
    return "\n".join(part.rstrip("\n") for part in parts) + "\n"


def _make_parents(path: Path) -> None:
    """Create path's missing parent directories; an existing ancestor that is not a directory
    raises NotADirectoryError naming it (mkdir would say 'File exists')."""
    ancestor = path.parent
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if ancestor.exists() and not ancestor.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(ancestor))
    path.parent.mkdir(parents=True, exist_ok=True)


def _reason(error: BaseException) -> str:
    """An OSError's own words ('No space left on device'), else its text."""
    return getattr(error, "strerror", None) or str(error) or type(error).__name__


class McapRecorder:
    """Subscribes ``node`` to each (topic, type) and writes what arrives to the MCAP file ``path``.

    The node must be spun by its owner; ``close()`` unsubscribes and finishes the file.
    Subscriptions are reliable and volatile, except to LATCHED_TOPICS: transient local.

    Recording is best effort: the constructor raises OSError when the file cannot be created or
    its first bytes cannot be written (a test write and flush: ``/dev/full`` fails here); a later
    write failure (an OSError while writing a message or finishing: a full disk, say) never
    reaches the node's callback: it stops the recording with one error log line
    ``recording: stopped: <reason>``, closes the file as far as it got, removes the subscriptions
    and calls ``on_stopped(reason)`` if given.  ``stopped`` is then that reason (else None).
    """

    def __init__(self, node, path, topics, depth: int = 1000, on_stopped=None):
        self.node = node
        self.path = Path(path)
        self.count = 0
        self.stopped: str | None = None
        self.on_stopped = on_stopped
        self._lock = threading.RLock()
        self._subscriptions: list = []
        if self.path.is_dir():
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(self.path))
        _make_parents(self.path)
        self._stream = open(self.path, "wb")
        try:
            self._writer = Writer(self._stream, compression=CompressionType.ZSTD)
            self._writer.start(profile="ros2", library="quad_gait_planner recorder")
            schemas, channels = {}, []
            for topic, message_type in topics:
                name = type_name(message_type)
                if name not in schemas:
                    schemas[name] = self._writer.register_schema(
                        name, SchemaEncoding.ROS2, message_definition(message_type).encode()
                    )
                channels.append(
                    self._writer.register_channel(
                        node.resolve_topic_name(topic), MessageEncoding.CDR, schemas[name]
                    )
                )
            self._stream.flush()  # the test write: a full device fails here, at start-up
        except OSError:
            _close_quietly(self._stream)
            raise
        qos = QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE)
        latched = QoSProfile(
            depth=depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        for (topic, message_type), channel in zip(topics, channels):
            self._subscriptions.append(
                node.create_subscription(
                    message_type,
                    topic,
                    self._writer_for(channel),
                    latched if topic in LATCHED_TOPICS else qos,
                    raw=True,
                )
            )

    def _writer_for(self, channel: int):
        sequence = [0]

        def write(data: bytes) -> None:
            with self._lock:
                if self._writer is None:
                    return
                now = time.time_ns()
                try:
                    self._writer.add_message(
                        channel, log_time=now, data=data, publish_time=now, sequence=sequence[0]
                    )
                except OSError as error:
                    self._stop(_reason(error))
                    return
                sequence[0] += 1
                self.count += 1

        return write

    def _report(self, line: str, closing: bool) -> None:
        if closing:
            # after SIGINT the context may be gone and rosout would complain: print
            print(f"[ERROR] [{self.node.get_name()}]: {line}", file=sys.stderr, flush=True)
            return
        try:
            self.node.get_logger().error(line)
        except Exception:  # noqa: BLE001 - a logger that cannot log must not stop the node
            print(f"[ERROR] [{self.node.get_name()}]: {line}", file=sys.stderr, flush=True)

    def _stop(self, reason: str, closing: bool = False) -> None:
        """A write failed: close the file as far as it got, unsubscribe, say so once."""
        self._writer = None
        self.stopped = reason
        _close_quietly(self._stream)
        self._report(f"recording: stopped: {reason}", closing)
        self._unsubscribe()
        if self.on_stopped is not None:
            self.on_stopped(reason)

    def _unsubscribe(self) -> None:
        subscriptions, self._subscriptions = self._subscriptions, []
        for subscription in subscriptions:
            try:
                self.node.destroy_subscription(subscription)
            except Exception:  # noqa: BLE001 - the node's context may be gone at shutdown
                pass

    def close(self) -> None:
        """Stop recording and finish the file (idempotent; a failure is the stop line)."""
        with self._lock:
            if self._writer is None:
                return
            # The file is finished first: a node shutting down may have lost its context
            # already, and then destroying the subscriptions can fail; the file must be complete
            # all the same.
            writer, self._writer = self._writer, None
            try:
                writer.finish()
                self._stream.flush()
                removed = os.fstat(self._stream.fileno()).st_nlink == 0
                self._stream.close()
            except OSError as error:
                self._stop(_reason(error), closing=True)
                return
            if removed:
                self._stop(f"{self.path} was removed while recording", closing=True)
                return
        self._unsubscribe()


def _close_quietly(stream) -> None:
    """Close a file whose buffered bytes may not be writable (the descriptor is released)."""
    try:
        stream.close()
    except OSError:
        pass


def record_published(node, path: str, topics, on_stopped=None) -> McapRecorder | None:
    """A recorder of ``node``'s own published (topic, type) pairs into the MCAP file ``path``, or
    None when path is empty (parameter mcap_path).  The node's executor delivers its own messages
    to these subscriptions; the node closes the recorder when it stops.

    Raises ValueError ``parameter mcap_path: cannot write '<path>': <reason>`` (the system's
    reason: 'Not a directory', 'No such file or directory', 'No space left on device', ...)
    when the file cannot be created or written; a later failure stops only the recording
    (McapRecorder; ``on_stopped(reason)``).
    """
    if not path:
        return None
    try:
        recorder = McapRecorder(
            node, os.path.abspath(os.path.expanduser(path)), topics, on_stopped=on_stopped
        )
    except OSError as error:
        raise ValueError(f"parameter mcap_path: cannot write {path!r}: {_reason(error)}") from None
    node.get_logger().info(f"recording {len(topics)} published topics to {recorder.path}")
    return recorder


def close_recording(node, recorder: McapRecorder | None) -> None:
    """Finish a node's recording (None: none) and say how much it holds."""
    if recorder is not None:
        recorder.close()
        # print, not the node's logger: after SIGINT the context is gone and rosout would complain
        stopped = "" if recorder.stopped is None else f" (stopped: {recorder.stopped})"
        print(
            f"[{node.get_name()}] wrote {recorder.count} messages to {recorder.path}{stopped}",
            flush=True,
        )
