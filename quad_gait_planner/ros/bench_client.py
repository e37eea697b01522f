"""The benchmarks' rclpy client: publishes step commands and collects the nodes' answers.

One node on its own rclpy context (so it can run beside other contexts in one process) on a
given ROS domain.  It keeps, with the monotonic time of their receipt where a latency needs it,
what the planner and the plant publish: GaitPlans (as ``PlanSummary``), JointTrajectories and
PlantStatus messages.  Used by ``bench/bench_latency.py`` and the soak (``ros.soak``).
"""

from __future__ import annotations

import subprocess
import time
from collections import deque
from typing import Callable, NamedTuple, Sequence

import rclpy
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory


class PlanSummary(NamedTuple):
    """What the benchmarks read of a GaitPlan."""

    success: bool
    reason: str
    solve_time: float  # [s] the planner's own NLP time (GaitPlan.solve_time)
    stamp: float  # [s] header.stamp: when the planner had the plan, before publishing anything
    command_stamp: Time  # the echoed command's header.stamp (the soak tags its commands by it)
    execution_start: Time  # its trajectory's header.stamp


class BenchClient:
    """A command publisher (``step_command``) and time-stamped receipts of ``joint_trajectory``,
    ``gait_plan`` and ``plant_status``, all reliable with a history of 1,000."""

    def __init__(
        self, domain: int, processes: Sequence[subprocess.Popen], name: str = "bench_client"
    ):
        """``processes``: the node processes under test; a wait fails as soon as one exits."""
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.processes = list(processes)
        reliable = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.trajectories: list[float] = []  # [s] monotonic receipt time of each JointTrajectory
        # Only the last two messages are kept whole (a replay needs the last one), of the others
        # what is read: every message held would lengthen this process's full garbage
        # collections, whose pauses of the callbacks count as latency.
        self.messages: deque[JointTrajectory] = deque(maxlen=2)
        self.plans: list[PlanSummary] = []
        self.last_plans: deque[GaitPlan] = deque(maxlen=2)
        self.status: list[PlantStatus] = []
        self.node.create_subscription(
            JointTrajectory, "joint_trajectory", self.on_trajectory, reliable
        )
        self.node.create_subscription(GaitPlan, "gait_plan", self.on_plan, reliable)
        self.node.create_subscription(PlantStatus, "plant_status", self.status.append, reliable)
        self.publisher = self.node.create_publisher(StepCommand, "step_command", reliable)

    def on_trajectory(self, message: JointTrajectory) -> None:
        self.trajectories.append(time.monotonic())
        self.messages.append(message)

    def on_plan(self, message: GaitPlan) -> None:
        stamp = message.header.stamp
        self.plans.append(
            PlanSummary(
                message.success,
                message.reason,
                message.solve_time,
                stamp.sec + 1e-9 * stamp.nanosec,
                message.command.header.stamp,
                message.execution_start,
            )
        )
        self.last_plans.append(message)

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        """Spin until predicate() holds: TimeoutError after ``timeout`` [s], RuntimeError as soon
        as one of the processes has exited."""
        deadline = time.monotonic() + timeout
        while not predicate():
            if any(p.poll() is not None for p in self.processes):
                raise RuntimeError(f"a node exited while waiting for {what}")
            if time.monotonic() > deadline:
                raise TimeoutError(f"timed out after {timeout:.0f} s waiting for {what}")
            self.executor.spin_once(timeout_sec=0.01)

    def send(self, command: tuple[float, float, float]) -> float:
        """Publish (length [m], height [m], speed [m/s]) unstamped; its monotonic send time [s]."""
        length, height, speed = command
        sent = time.monotonic()
        self.publisher.publish(StepCommand(length=length, height=height, speed=speed))
        return sent

    def close(self) -> None:
        self.executor.remove_node(self.node)
        self.node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)
