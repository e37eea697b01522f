"""A node's health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``), the topic that
ROS's diagnostic tools (rqt_robot_monitor, diagnostic_aggregator, Foxglove's diagnostics panel)
read.

``Health(node, report)`` publishes ``report()`` (a list of ``Status``) every ``PERIOD`` seconds
and at once on ``publish()`` (e.g. when a recording stops).  Each status is named
``<node's fully qualified name>: <part>``, so that nodes under several namespaces stay apart on
the one absolute topic.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import QoSProfile, ReliabilityPolicy

PERIOD = 1.0
"""[s] how often every node publishes its statuses."""
TOPIC = "/diagnostics"

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


class Status(NamedTuple):
    """One part of a node's health: its level (OK, WARN, ERROR), a one-line message and values
    (rendered with ``str``; floats with 6 significant digits)."""

    part: str
    level: bytes
    message: str
    values: dict


def _text(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def recording_status(recorder) -> Status:
    """The state of a node's MCAP recording (``ros.recording.McapRecorder`` or None)."""
    if recorder is None:
        return Status("recording", OK, "off (parameter mcap_path is empty)", {})
    values = {"path": str(recorder.path), "messages": recorder.count}
    if recorder.stopped is not None:
        return Status("recording", ERROR, f"recording: stopped: {recorder.stopped}", values)
    return Status("recording", OK, f"recording to {recorder.path}", values)


class Health:
    """Publishes a node's statuses on /diagnostics, periodically and on demand."""

    def __init__(self, node, report: Callable[[], list]):
        self.node = node
        self.report = report
        self.publisher = node.create_publisher(
            DiagnosticArray, TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        )
        self.prefix = node.get_fully_qualified_name()
        node.create_timer(PERIOD, self.publish)

    def message(self) -> DiagnosticArray:
        array = DiagnosticArray()
        array.header.stamp = self.node.get_clock().now().to_msg()
        array.status = [
            DiagnosticStatus(
                level=status.level,
                name=f"{self.prefix}: {status.part}",
                message=status.message,
                hardware_id=self.node.get_name(),
                values=[KeyValue(key=k, value=_text(v)) for k, v in status.values.items()],
            )
            for status in self.report()
        ]
        return array

    def publish(self) -> None:
        try:
            self.publisher.publish(self.message())
        except (
            Exception
        ):  # noqa: BLE001 - at shutdown the context may be gone; health is best effort
            pass
