"""Shared pieces of the rclpy integration tests: private domains, node processes, bounded waits.

Each test module gets its own ROS_DOMAIN_ID (from the pid and the module) and localhost-only
discovery, starts the nodes through their installed executables (the path ``ros2 run``
resolves through the ament index), and waits only with deadlines.
"""

from __future__ import annotations

import os
import subprocess
import time
from dataclasses import dataclass, field

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from quad_gait_planner.ros.node_processes import executable, start_node, stop_node  # noqa: F401


def domain_id(salt: int) -> int:
    """A private ROS domain id in 1..200 for this process and test module."""
    return (os.getpid() * 7 + salt) % 200 + 1


@dataclass
class Client:
    """An rclpy context, node and executor of the test process, with collected messages."""

    context: rclpy.context.Context
    node: rclpy.node.Node
    executor: SingleThreadedExecutor
    received: dict = field(default_factory=dict)

    def collect(self, message_type, topic: str, depth: int = 1000) -> list:
        """Subscribe to a topic and return the list its messages are appended to."""
        bucket = self.received.setdefault(topic, [])
        self.node.create_subscription(message_type, topic, bucket.append, depth)
        return bucket

    def wait_for(
        self, predicate, timeout: float, what: str, process: subprocess.Popen | None = None
    ) -> None:
        """Spin until predicate() holds; fail with ``what`` after ``timeout`` seconds."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if process is not None and process.poll() is not None:
                pytest.fail(
                    f"node exited with {process.returncode} while waiting for {what}:\n"
                    f"{stop_node(process)}"
                )
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                log = "" if process is None else "\nnode output:\n" + stop_node(process)[-4000:]
                pytest.fail(f"timed out after {timeout:.0f} s waiting for {what}{log}")
            self.executor.spin_once(timeout_sec=min(0.05, remaining))

    def spin_for(self, seconds: float) -> None:
        """Spin for a fixed time (to see that something does NOT arrive)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)


def make_client(domain: int, name: str) -> Client:
    context = rclpy.context.Context()
    rclpy.init(context=context, domain_id=domain)
    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    return Client(context, node, executor)


def close_client(client: Client) -> None:
    client.executor.remove_node(client.node)
    client.node.destroy_node()
    client.executor.shutdown()
    rclpy.shutdown(context=client.context)


def wait_for_planner(client: Client, commands, process, timeout: float = 120.0) -> None:
    """Until the planner ``process`` takes ``commands`` (a step_command publisher of the client)
    and publishes gait_plan; the first start on a machine compiles its C code."""
    client.wait_for(
        lambda: commands.get_subscription_count() > 0
        and client.node.count_publishers("gait_plan") > 0,
        timeout,
        "the planner node",
        process,
    )
