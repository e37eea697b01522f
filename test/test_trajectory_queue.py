"""The plant's trajectory queue (ROS-free): rejection when full or ended, plans matched by
stamp, the plan timeout, due trajectories and stopping."""

from __future__ import annotations

import math
import threading
import time
from types import SimpleNamespace

from quad_gait_planner.sim.execution import QueuedTrajectory
from quad_gait_planner.sim.trajectory_queue import TrajectoryQueue


def queued(stamp: float, received: float | None = None) -> QueuedTrajectory:
    sec, nanosec = int(stamp), int(round((stamp % 1.0) * 1e9))
    return QueuedTrajectory(
        None,
        stamp,
        SimpleNamespace(sec=sec, nanosec=nanosec),
        time.monotonic() if received is None else received,
    )


def test_a_full_or_ended_queue_rejects_and_names_why() -> None:
    trajectories = TrajectoryQueue(2, 1.0)
    first, second = queued(1.0), queued(2.0)
    assert trajectories.add(first) is None and trajectories.add(second) is None
    assert trajectories.add(queued(3.0)) == (
        "queue: full (2 trajectories waiting); nothing executed"
    )
    assert len(trajectories) == 2 and trajectories.next_stamp() == 1.0
    assert trajectories.end("fell: at t = 1 s") == [first, second]
    assert not trajectories and trajectories.next_stamp() == math.inf
    assert trajectories.add(queued(4.0)) == "fell: at t = 1 s"


def test_a_trajectory_runs_against_the_plan_of_its_stamp() -> None:
    trajectories = TrajectoryQueue(1, 0.5)
    waiting = queued(1.5)
    plan, note = trajectories.plan_for(waiting)
    assert plan is None and "no gait_plan with execution_start 1.500000000 s" in note
    assert "within 0.5 s" in note
    trajectories.add_plan((1, 500_000_000), "the plan")
    assert trajectories.plan_for(waiting) == ("the plan", "")
    for k in range(5):  # at most 4 x length plans are kept, the oldest dropped first
        trajectories.add_plan((10 + k, 0), k)
    assert trajectories.plan_for(waiting)[0] is None


def test_a_due_trajectory_is_taken_once_its_plan_settles() -> None:
    trajectories = TrajectoryQueue(4, 60.0)
    trajectories.add(queued(1.0))
    assert trajectories.pop_due(0.5) is None  # not yet due
    assert trajectories.pop_due(1.0) is None  # due, its plan neither here nor timed out
    trajectories.add_plan((1, 0), "the plan")
    assert trajectories.pop_due(1.0).stamp == 1.0 and not trajectories
    trajectories.add(queued(2.0, received=time.monotonic() - 61.0))  # waited out its plan
    assert trajectories.pop_due(2.0).stamp == 2.0


def test_next_settled_waits_for_the_plan_and_stop_ends_every_wait() -> None:
    trajectories = TrajectoryQueue(4, 60.0)
    taken = []
    worker = threading.Thread(target=lambda: taken.append(trajectories.next_settled()))
    worker.start()
    trajectories.add(queued(1.0))
    time.sleep(0.05)
    assert not taken  # waiting for its plan
    trajectories.add_plan((1, 0), "the plan")
    worker.join(timeout=5.0)
    assert [t.stamp for t in taken] == [1.0]
    assert not trajectories.wait_stopped(0.0)
    worker = threading.Thread(target=lambda: taken.append(trajectories.next_settled()))
    worker.start()
    trajectories.stop()
    worker.join(timeout=5.0)
    assert taken[-1] is None and trajectories.wait_stopped(0.0)
