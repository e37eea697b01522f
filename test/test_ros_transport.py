"""Cross-process smoke test: a quad_gait_msgs/StepCommand crosses Fast DDS.

A subprocess publishes StepCommand repeatedly; this process subscribes with
rclpy on a private context. Both use a private ROS_DOMAIN_ID and
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST so parallel runs do not cross-talk.
Every wait is bounded by a deadline and driven by spin_once.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import textwrap
import time

import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.executors import SingleThreadedExecutor  # noqa: E402

pytestmark = pytest.mark.ros

DISCOVERY_DEADLINE_S = 20.0  # first discovery takes ~3 s on loopback
DOMAIN_ID = os.getpid() % 100 + 1  # 1..100
TOPIC = f"qgp_transport_test_{os.getpid()}"

PUBLISHER = textwrap.dedent("""
    import sys, time
    import rclpy
    from quad_gait_msgs.msg import StepCommand

    topic, lifetime = sys.argv[1], float(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("qgp_test_step_publisher")
    try:
        pub = node.create_publisher(StepCommand, topic, 10)
        msg = StepCommand()
        msg.header.frame_id = "base_link"
        msg.length, msg.height, msg.speed = 0.15, 0.05, 0.1
        end = time.monotonic() + lifetime
        while time.monotonic() < end:
            msg.header.stamp = node.get_clock().now().to_msg()
            pub.publish(msg)
            time.sleep(0.1)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    """)


def wait_for(executor, predicate, timeout_s: float, what: str, on_timeout=lambda: "") -> None:
    """Spin ``executor`` until ``predicate()`` holds; fail after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while not predicate():
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            pytest.fail(f"timed out after {timeout_s:.1f} s waiting for {what}{on_timeout()}")
        executor.spin_once(timeout_sec=min(0.1, remaining))


@pytest.fixture
def ros_env(monkeypatch):
    """Environment shared by this process and the publisher subprocess."""
    monkeypatch.setenv("ROS_DOMAIN_ID", str(DOMAIN_ID))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
    return dict(os.environ)


@pytest.fixture
def context(ros_env):
    """A private rclpy context, initialised and shut down around each test."""
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    try:
        yield ctx
    finally:
        if ctx.ok():
            rclpy.shutdown(context=ctx)


@pytest.fixture
def node(context):
    n = rclpy.create_node("qgp_test_step_subscriber", context=context)
    try:
        yield n
    finally:
        n.destroy_node()


@pytest.fixture
def executor(context, node):
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(node)
    try:
        yield ex
    finally:
        ex.shutdown(timeout_sec=1.0)


@pytest.fixture
def publisher_process(ros_env):
    with tempfile.TemporaryFile(mode="w+") as err:
        proc = subprocess.Popen(
            [sys.executable, "-c", PUBLISHER, TOPIC, str(DISCOVERY_DEADLINE_S + 10.0)],
            env=ros_env,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )

        def describe() -> str:
            if proc.poll() is None:
                return " (publisher still running)"
            err.seek(0)
            return f" (publisher exited with {proc.returncode}; stderr:\n{err.read()[-4000:]})"

        proc.describe = describe
        try:
            yield proc
        finally:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(timeout=10)


def test_step_command_crosses_processes(node, executor, publisher_process):
    from quad_gait_msgs.msg import StepCommand

    received: list[StepCommand] = []
    node.create_subscription(StepCommand, TOPIC, received.append, 10)

    wait_for(
        executor,
        lambda: bool(received) or publisher_process.poll() not in (None, 0),
        DISCOVERY_DEADLINE_S,
        f"a StepCommand on '{TOPIC}' (ROS_DOMAIN_ID={DOMAIN_ID})",
        publisher_process.describe,
    )
    assert received, f"no StepCommand received{publisher_process.describe()}"
    msg = received[0]
    assert msg.header.frame_id == "base_link"
    assert (msg.length, msg.height, msg.speed) == (0.15, 0.05, 0.1)
    assert msg.header.stamp.sec > 0


def test_wait_without_publisher_times_out(node, executor):
    from quad_gait_msgs.msg import StepCommand

    received: list[StepCommand] = []
    node.create_subscription(StepCommand, TOPIC + "_silent", received.append, 10)
    start = time.monotonic()
    with pytest.raises(pytest.fail.Exception, match="timed out after 0.5 s"):
        wait_for(executor, lambda: bool(received), 0.5, "nothing")
    assert time.monotonic() - start < 5.0
    assert not received
