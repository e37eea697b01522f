"""The plant's checks of hostile input, without a node: a bad gait_plan and a trajectory over
the limits are named by their field, the queue keeps a bad plan in its place, a run can be cut
short, and the measured CoP markers stay within a fixed window of ids."""

from __future__ import annotations

import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time

from quad_gait_planner.ros.markers import MeasuredZmpMarkers, route_point
from quad_gait_planner.ros.plant_messages import (
    plan_schedule_from_msg,
    trajectory_limit_error,
    trajectory_target_from_msg,
)
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.events import STATUS_STOPPED
from quad_gait_planner.sim.execution import QueuedTrajectory
from quad_gait_planner.sim.simulator import CANCEL_EVERY, PlantSimulator
from quad_gait_planner.sim.trajectory_queue import BadPlan, TrajectoryQueue
from quad_gait_planner.sim.targets import JointTrajectoryTarget
from hostile_inputs import CASES, ROBOT, STANDING, _huge_stamp, hold_plan, hold_trajectory


@pytest.mark.parametrize(
    "spoil, field", [(case[1], case[3]) for case in CASES if case[1] is not None]
)
def test_a_bad_plan_is_named(spoil, field):
    plan = hold_plan(Time(sec=5))
    plan_schedule_from_msg(plan)  # valid as built
    spoil(plan)
    with pytest.raises(ValueError, match="^" + field.removeprefix("gait_plan.")):
        plan_schedule_from_msg(plan)


def test_a_drawn_out_quaternion_or_bad_execution_start_is_named():
    plan = hold_plan(Time(sec=5))
    plan.base_orientations = (np.array(plan.base_orientations) * 1.01).tolist()
    with pytest.raises(ValueError, match="^base_orientations: sample 0 has norm 1.01"):
        plan_schedule_from_msg(plan)
    plan = hold_plan(Time(sec=5, nanosec=1_000_000_000))
    with pytest.raises(ValueError, match="^execution_start.nanosec:"):
        plan_schedule_from_msg(plan)


@pytest.mark.parametrize(
    "spoil, field",
    [(case[2], case[3]) for case in CASES if case[2] not in (None, _huge_stamp) and case[3]],
)
def test_a_trajectory_over_the_limits_is_named(spoil, field):
    message = hold_trajectory(Time(sec=5))
    assert trajectory_limit_error(message, 10_000, 60.0) is None
    spoil(message)
    assert trajectory_limit_error(message, 10_000, 60.0).startswith(field)


def test_measured_zmp_marker_ids_stay_within_the_window():
    markers = MeasuredZmpMarkers("odom", window=50)
    route, ids = [route_point(0.0, 0.0), route_point(0.01, 0.0)], set()
    for piece in range(36_000):  # an hour at 10 Hz
        message = markers.message(0.1 * piece, route, piece, np.zeros((0, 2)))
        ids.update(m.id for m in message.markers if m.ns == "measured_zmp")
    assert ids == set(range(50))


def test_the_queue_keeps_a_bad_plan_in_its_place():
    queue = TrajectoryQueue(4, plan_timeout=10.0)
    target = JointTrajectoryTarget(
        [0.0, 0.4], tuple(ROBOT.joint_names), [STANDING] * 2, np.zeros((2, 12)), np.zeros((2, 12))
    )
    queued = QueuedTrajectory(target, 5.0, Time(sec=5), 0.0)
    queue.add_plan((5, 0), BadPlan("gait_plan.time: sample 2 ..."))
    assert queue.add(queued) is None
    assert queue.next_settled() is queued, "a bad plan settles its trajectory at once"
    assert queue.plan_for(queued) == (BadPlan("gait_plan.time: sample 2 ..."), "")


def test_a_run_is_cut_short_when_cancelled():
    simulator = PlantSimulator(ROBOT, PlantConfig())
    target = JointTrajectoryTarget(
        [0.0, 5.0], tuple(ROBOT.joint_names), [STANDING] * 2, np.zeros((2, 12)), np.zeros((2, 12))
    )
    asked = []
    simulator.cancel = lambda: asked.append(1) or len(asked) >= 2
    report = simulator.run(target)
    assert report.status == STATUS_STOPPED and len(report.time) == 2 * CANCEL_EVERY


def test_thousands_of_joint_names_are_answered_at_once_in_one_short_line():
    for names in (["x" * 1000] * 100_000, [f"joint_{k}" for k in range(100_000)]):
        message = hold_trajectory(Time(sec=5))
        message.joint_names = names
        start = time.monotonic()
        with pytest.raises(ValueError, match="^joint_names: ") as error:
            trajectory_target_from_msg(message, ROBOT)
        assert time.monotonic() - start < 1.0
        assert len(str(error.value)) < 1000 and "\n" not in str(error.value)


def test_a_plan_beyond_the_trajectory_limits_is_named():
    plan = hold_plan(Time(sec=5))
    with pytest.raises(ValueError, match="^time: 5 samples, more than the 4"):
        plan_schedule_from_msg(plan, max_samples=4)
    with pytest.raises(ValueError, match="^time: the plan lasts 0.4 s, beyond 0.3 s"):
        plan_schedule_from_msg(plan, max_duration=0.3)
    plan_schedule_from_msg(plan, max_samples=5, max_duration=0.4)
