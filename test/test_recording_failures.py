"""Recording is best effort: an MCAP file that cannot be written is refused at start-up with one
line naming mcap_path and the system's reason, and a write that fails later (a full device, a
directory removed) stops only the recording, with one error line, while the node keeps serving.

The failures are real ones: the recorder's file descriptor is replaced by one of ``/dev/full``
(every write: ENOSPC) in the middle of a recording."""

from __future__ import annotations

import os
import random
import shutil

import pytest
from mcap.reader import make_reader
from quad_gait_msgs.msg import StepCommand
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from quad_gait_planner.ros.recording import McapRecorder, record_published
from ros_harness import close_client, domain_id, make_client

pytestmark = pytest.mark.ros  # an rclpy context on a private domain (no node processes)

QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
TOPICS = [("joint_states", JointState), ("step_command", StepCommand)]


@pytest.fixture
def client():
    client = make_client(domain_id(43), "recording_failures")
    yield client
    close_client(client)


def _noise(count: int) -> JointState:
    """A message of ~8 count bytes that zstd cannot shrink (random doubles)."""
    return JointState(name=["j"], position=[random.random() for _ in range(count)])


def _start(client, path, stopped: list) -> tuple[McapRecorder, object]:
    recorder = McapRecorder(client.node, path, TOPICS, on_stopped=stopped.append)
    publisher = client.node.create_publisher(JointState, "joint_states", QOS)
    client.wait_for(lambda: publisher.get_subscription_count() > 0, 10.0, "the recorder")
    return recorder, publisher


def _fill_device(recorder: McapRecorder) -> None:
    """From now on every write of the recorder's file fails with ENOSPC."""
    full = os.open("/dev/full", os.O_WRONLY)
    try:
        os.dup2(full, recorder._stream.fileno())
    finally:
        os.close(full)


def _still_serving(client) -> None:
    """The node's callbacks still run: a message of its own comes back on another topic."""
    received = client.collect(StepCommand, "serving")
    publisher = client.node.create_publisher(StepCommand, "serving", QOS)
    client.wait_for(lambda: publisher.get_subscription_count() > 0, 10.0, "the subscriber")
    publisher.publish(StepCommand(length=0.2, height=0.05, speed=0.05))
    client.wait_for(lambda: len(received) == 1, 10.0, "a message after the stop")


def test_a_full_device_stops_the_recording_with_one_line(client, tmp_path, capfd):
    stopped: list = []
    recorder, publisher = _start(client, tmp_path / "run.mcap", stopped)
    publisher.publish(_noise(10))
    client.wait_for(lambda: recorder.count == 1, 10.0, "the first message")
    _fill_device(recorder)
    for _ in range(30):  # ~2.4 MB: more than a chunk (1 MB) and the stream's buffer
        publisher.publish(_noise(10_000))
    client.wait_for(lambda: stopped, 20.0, "the recording to stop")
    assert stopped == ["No space left on device"] and recorder.stopped == stopped[0]
    client.wait_for(lambda: publisher.get_subscription_count() == 0, 10.0, "no subscription")
    for _ in range(5):
        publisher.publish(_noise(10_000))
    client.spin_for(0.3)
    _still_serving(client)
    recorder.close()  # nothing more to finish
    assert recorder._stream.closed
    lines = [line for line in capfd.readouterr().err.splitlines() if "recording" in line]
    assert len(lines) == 1 and lines[0].endswith("recording: stopped: No space left on device")


def test_a_full_device_when_finishing_is_the_stop_line(client, tmp_path, capfd):
    stopped: list = []
    recorder, publisher = _start(client, tmp_path / "run.mcap", stopped)
    for _ in range(3):
        publisher.publish(_noise(10))
    client.wait_for(lambda: recorder.count == 3, 10.0, "three messages")
    _fill_device(recorder)
    recorder.close()
    recorder.close()  # idempotent
    assert stopped == ["No space left on device"]
    lines = [line for line in capfd.readouterr().err.splitlines() if "recording" in line]
    assert len(lines) == 1 and lines[0].endswith("recording: stopped: No space left on device")
    _still_serving(client)


def test_a_directory_removed_while_recording_is_reported_once(client, tmp_path, capfd):
    stopped: list = []
    directory = tmp_path / "runs"
    recorder, publisher = _start(client, directory / "run.mcap", stopped)
    publisher.publish(_noise(10))
    client.wait_for(lambda: recorder.count == 1, 10.0, "the first message")
    shutil.rmtree(directory)
    for _ in range(3):
        publisher.publish(_noise(10))
    client.wait_for(lambda: recorder.count == 4, 10.0, "the later messages")
    recorder.close()
    assert len(stopped) == 1 and "was removed while recording" in stopped[0]
    lines = [line for line in capfd.readouterr().err.splitlines() if "recording" in line]
    assert len(lines) == 1 and "recording: stopped: " in lines[0]
    _still_serving(client)


def test_a_recording_that_works_is_finished(client, tmp_path):
    stopped: list = []
    recorder, publisher = _start(client, tmp_path / "new" / "run.mcap", stopped)
    publisher.publish(_noise(10))
    client.wait_for(lambda: recorder.count == 1, 10.0, "the message")
    recorder.close()
    assert stopped == [] and recorder.stopped is None
    with open(tmp_path / "new" / "run.mcap", "rb") as stream:
        assert make_reader(stream).get_summary().statistics.message_count == 1


@pytest.mark.parametrize(
    "path, reason",
    [
        ("/etc/passwd/x.mcap", "Not a directory"),
        ("/etc/passwd/deeper/x.mcap", "Not a directory"),
        ("/proc/no_such_directory/x.mcap", "No such file or directory"),
        ("/dev/full", "No space left on device"),
        ("/tmp", "Is a directory"),
    ],
)
def test_an_unwritable_path_is_one_line_naming_the_parameter(path, reason):
    with pytest.raises(ValueError) as raised:
        record_published(None, path, [])  # no topics: the node is not needed before the file
    assert str(raised.value) == f"parameter mcap_path: cannot write {path!r}: {reason}"
    assert raised.value.__cause__ is None and raised.value.__suppress_context__
