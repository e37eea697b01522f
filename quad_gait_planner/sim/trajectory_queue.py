"""The plant's queue, ROS-free: validated trajectories waiting to run one after another, and the
gait plans they wait for (a trajectory runs against the plan whose execution_start is its
header.stamp; the planner publishes the plan just after the trajectory).

The ``plant`` node's subscriptions add to it and its worker thread takes from it: every method
takes the queue's lock, and the waiting ones are woken by whatever changes what they wait for.
"""

from __future__ import annotations

import math
import threading
import time
from collections import OrderedDict, deque
from dataclasses import dataclass
from typing import Optional, Union

from .execution import PlanSchedule, QueuedTrajectory


@dataclass(frozen=True)
class BadPlan:
    """A gait plan that failed validation, kept in its place: its trajectory is rejected with
    ``reason`` (which starts with the plan's field) rather than run without it."""

    reason: str


def _plan_key(queued: QueuedTrajectory) -> tuple[int, int]:
    """The (sec, nanosec) of a trajectory's header.stamp: the execution_start of its plan."""
    return (queued.stamp_msg.sec, queued.stamp_msg.nanosec)


class TrajectoryQueue:
    """At most ``length`` trajectories waiting, in order of arrival, and the latest
    4 x ``length`` successful plans by execution_start; a trajectory waits up to
    ``plan_timeout`` [s] (monotonic clock, from its arrival) for its plan.

    ended: why every trajectory is rejected from now on (after a fall), or None.
    """

    def __init__(self, length: int, plan_timeout: float):
        self.length, self.plan_timeout = length, plan_timeout
        self.ended: Optional[str] = None
        self._waiting: deque = deque()
        self._plans: OrderedDict = OrderedDict()
        self._condition = threading.Condition()
        self._stopping = False

    def __len__(self) -> int:
        """The trajectories waiting."""
        return len(self._waiting)

    def add_plan(
        self, execution_start: tuple[int, int], plan: Union[PlanSchedule, BadPlan]
    ) -> None:
        """Keep a plan (or why it is bad) by its execution_start (sec, nanosec), dropping the
        oldest beyond 4 x length."""
        with self._condition:
            self._plans[execution_start] = plan
            self._plans.move_to_end(execution_start)
            while len(self._plans) > 4 * self.length:
                self._plans.popitem(last=False)
            self._condition.notify_all()

    def add(self, queued: QueuedTrajectory) -> Optional[str]:
        """Queue a trajectory; the reason it is rejected instead (the run has ended, the queue
        is full), or None."""
        with self._condition:
            reason = self.ended
            if reason is None and len(self._waiting) >= self.length:
                reason = f"queue: full ({self.length} trajectories waiting); nothing executed"
            if reason is None:
                self._waiting.append(queued)
                self._condition.notify_all()
        return reason

    def plan_for(
        self, queued: QueuedTrajectory
    ) -> tuple[Optional[Union[PlanSchedule, BadPlan]], str]:
        """The plan of a trajectory (a ``BadPlan`` when it failed validation, or None) and a
        note on why there is none."""
        with self._condition:
            plan = self._plans.get(_plan_key(queued))
        if plan is not None:
            return plan, ""
        return None, (
            f"no gait_plan with execution_start {queued.stamp:.9f} s arrived within "
            f"{self.plan_timeout:.1f} s: no contact schedule, tips not checked"
        )

    def _plan_settled(self, queued: QueuedTrajectory) -> bool:
        """Its plan is here, or waiting for it longer is pointless (called holding the lock)."""
        return (
            _plan_key(queued) in self._plans
            or time.monotonic() - queued.received >= self.plan_timeout
        )

    def next_settled(self) -> Optional[QueuedTrajectory]:
        """Wait for the first trajectory and for its plan to settle, and take it; None once
        ``stop`` is called."""
        with self._condition:
            while not self._stopping and not self._waiting:
                self._condition.wait()
            if self._stopping:
                return None
            queued = self._waiting[0]
            while not self._stopping and not self._plan_settled(queued):
                self._condition.wait(
                    timeout=max(1e-3, queued.received + self.plan_timeout - time.monotonic())
                )
            if self._stopping:
                return None
            return self._waiting.popleft()

    def pop_due(self, now: float) -> Optional[QueuedTrajectory]:
        """Take the first trajectory if its stamp [s] is not after ``now`` and its plan has
        settled; else None."""
        with self._condition:
            if not self._waiting:
                return None
            queued = self._waiting[0]
            if queued.stamp > now or not self._plan_settled(queued):
                return None
            return self._waiting.popleft()

    def next_stamp(self) -> float:
        """The first trajectory's stamp [s] (inf when none waits)."""
        with self._condition:
            return self._waiting[0].stamp if self._waiting else math.inf

    def end(self, reason: str) -> list[QueuedTrajectory]:
        """Reject every trajectory from now on with ``reason``; returns those that were
        waiting."""
        with self._condition:
            self.ended = reason
            rejected, self._waiting = list(self._waiting), deque()
        return rejected

    @property
    def stopping(self) -> bool:
        """Whether ``stop`` has been called."""
        return self._stopping

    def stop(self) -> None:
        """Wake and end every wait (the node is stopping)."""
        with self._condition:
            self._stopping = True
            self._condition.notify_all()

    def wait_stopped(self, timeout: float) -> bool:
        """Wait up to ``timeout`` [s] for ``stop``; whether it has been called."""
        with self._condition:
            return self._condition.wait_for(lambda: self._stopping, timeout=timeout)
