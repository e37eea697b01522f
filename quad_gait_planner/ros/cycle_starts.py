"""Where the planner node's next cycle starts, over ROS: the chain of planned cycles
(``planning.start_states.CycleChain``) kept in step with the robot's measured state
(``measured_state.StateListener``) and the plant's answers.

``CycleStarts(node, robot, settings)`` subscribes ``plant_status`` (the plant's answers about
this planner's trajectories) and the state topics, and looks for a restarted plant every second
(its plant_status publisher's gid changed).  The executor only queues events; the planner's
worker calls ``next_start()`` before each command (it absorbs them: a trajectory rejected or
aborted, a fall, a restart or a reset end the chain; a "done" is measured at its end stamp for
the drift) and ``published(...)`` after each plan.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict, deque
from typing import Optional

import numpy as np
from quad_gait_msgs.msg import PlantStatus
from rclpy.qos import QoSProfile, ReliabilityPolicy

from ..model.robot_model import RobotModel
from ..planning.start_states import KEPT_CYCLES, MEASURED, CycleChain, Start, deviation
from .measured_state import STAMP_TOLERANCE, StateListener
from .stamps import seconds_of, time_msg

PLANT_EVENTS = 1000
"""plant_status answers (and restarts, resets) kept until the worker's next command."""
PLANT_CHECK_PERIOD = 1.0
"""[s] how often the plant_status publishers are compared (a restarted plant)."""


class CycleStarts:
    """The chain of one planner node and what ends or corrects it."""

    def __init__(self, node, robot: RobotModel, settings: dict):
        self.node, self.settings = node, settings
        self.chain = CycleChain(robot, settings["state_tolerance"])
        self.listener = StateListener(
            node, robot, settings["odom_topic"], settings["joint_states_topic"]
        )
        self.execution_end = 0.0  # [s] node clock: where the next trajectory may start
        self.outstanding: dict = {}  # trajectory stamps published and not yet answered, in order
        self.events: deque = deque(maxlen=PLANT_EVENTS)  # from the executor to the worker
        self.executed: deque = deque(maxlen=8)  # (trajectory stamp, end [s]) to measure at
        self.plant_gids: Optional[frozenset] = None
        self.last_end: Optional[float] = None  # [s] plant clock: its last executed cycle's end
        self.measured_stamp = math.nan  # [s] the stamp of the last measured state used
        self._answered: OrderedDict = OrderedDict()  # the plant's last terminal answers
        self._answered_changed = threading.Condition()
        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        node.create_subscription(PlantStatus, "plant_status", self.on_plant_status, reliable)
        node.create_timer(PLANT_CHECK_PERIOD, self.check_plant)

    # --- in the executor -----------------------------------------------------------------
    def on_plant_status(self, msg: PlantStatus) -> None:
        if msg.state in ("done", "rejected", "aborted", "fell"):
            self.events.append(msg)
        if msg.state in ("done", "rejected", "aborted"):
            with self._answered_changed:
                self._answered[(msg.trajectory_stamp.sec, msg.trajectory_stamp.nanosec)] = msg
                while len(self._answered) > KEPT_CYCLES:
                    self._answered.popitem(last=False)
                self._answered_changed.notify_all()

    def wait_answer(self, key: tuple, timeout: float) -> Optional[PlantStatus]:
        """The plant's terminal answer about the trajectory stamped ``key`` (sec, nanosec),
        waiting up to ``timeout`` [s] for it (any thread but the executor's)."""
        with self._answered_changed:
            self._answered_changed.wait_for(lambda: key in self._answered, timeout)
            return self._answered.get(key)

    def check_plant(self) -> None:
        """A plant_status publisher that goes away or appears (a plant restarted) ends the
        chain."""
        gids = frozenset(
            bytes(info.endpoint_gid)
            for info in self.node.get_publishers_info_by_topic("plant_status")
        )
        if self.plant_gids is not None and gids != self.plant_gids:
            self.events.append("the plant restarted (its plant_status publisher changed)")
        self.plant_gids = gids

    def reset(self, reason: str) -> None:
        """End the chain before the next command."""
        self.events.append(reason)

    # --- in the worker ---------------------------------------------------------------------
    def absorb(self) -> None:
        """The plant's answers and restarts, resets; the drift measured at the end of executed
        cycles."""
        while self.events:
            event = self.events.popleft()
            if isinstance(event, str):
                self.end(event)
                continue
            key = (event.trajectory_stamp.sec, event.trajectory_stamp.nanosec)
            if key not in self.outstanding:
                continue  # not one of this planner's trajectories
            if event.state in ("done", "rejected", "aborted"):
                self.outstanding.pop(key, None)
            if event.state in ("rejected", "aborted", "fell") or (
                event.state == "done" and event.falls > 0
            ):
                self.end(f"plant_status {event.state}: {event.reason}")
            elif event.state == "done":
                self.last_end = seconds_of(event.header.stamp)
                self.executed.append((key, self.last_end))
        for item in list(self.executed):
            measured = self.listener.at(item[1])
            if measured is not None:
                self.executed.remove(item)
                self.chain.executed(item[0], measured)

    def end(self, reason: str) -> None:
        self.chain.end(reason)
        self.outstanding.clear()
        self.executed.clear()
        self.execution_end = 0.0
        self.last_end = None
        self.node.get_logger().info(f"{reason}: the next cycle starts from the measured state")

    def next_start(self, now: float) -> Start:
        """Where the next cycle starts (``CycleChain.start``), at node clock ``now`` [s]."""
        self.absorb()
        timeout = self.settings["state_timeout"]
        latest = self.listener.fresh(now, timeout) if timeout > 0.0 else None
        measured = None
        if latest is not None:
            stamp, measured = latest
            self.measured_stamp = stamp
            if self.last_end is not None and stamp < self.last_end - STAMP_TOLERANCE:
                # the plant's last answer came before its last samples: take the end's
                measured = self.listener.at(self.last_end)
        at_rest = not self.outstanding or now >= self.execution_end
        if measured is None and self.chain.ended and self.chain.previous and timeout > 0.0:
            why = self.listener.problem or f"none received within {timeout:g} s"
            self.node.get_logger().warning(
                f"no measured state to start from ({why}): the cycle starts from the "
                f"standing pattern",
                throttle_duration_sec=10.0,
            )
        start = self.chain.start(measured, at_rest)
        if start.source == MEASURED:
            moved = "" if start.shift is None else f", the chain moved by {start.shift} m"
            self.node.get_logger().info(
                f"the cycle starts from the measured state: base at "
                f"{np.round(start.state.body_position, 4).tolist()}, "
                f"{deviation(start.state, self.chain.state):.4f} m from the planned end (measured "
                f"at {self.measured_stamp:.3f} s, now {now:.3f} s){moved}"
            )
        return start

    def published(self, plan, start: Start, now: float) -> float:
        """A feasible plan from ``start`` is being published at ``now``: its trajectory's start
        [s] (after the previous one, at least start_delay ahead), remembered by that stamp."""
        begin = max(now + self.settings["start_delay"], self.execution_end)
        self.execution_end = begin + float(plan.motion.time[-1] - plan.motion.time[0])
        stamp = time_msg(begin)
        key = (stamp.sec, stamp.nanosec)
        self.chain.published(key, plan, start)
        self.outstanding[key] = None
        while len(self.outstanding) > KEPT_CYCLES:  # no plant answers: the clock decides
            self.outstanding.pop(next(iter(self.outstanding)))
        return begin
