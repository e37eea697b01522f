"""planning.stopping: the stopping motion from a cycle's end comes to rest over the four feet
with its exact ZMP (recomputed here by the sum over links) inside their polygon by the margin,
and its joint motion keeps the feet where they are (forward kinematics)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from planning_fixtures import planner_for, reference_plan
from quad_gait_planner.gait.support_polygon import SupportPolygon
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.planning.stopping import plan_stop, resting_place


@pytest.mark.parametrize("robot", ["default", "solo12"])
def test_the_stop_comes_to_rest_over_the_feet_within_the_margin(robot):
    planner, plan = planner_for(robot), reference_plan(robot)
    start = plan.end_state
    stop = plan_stop(planner, start, plan.command)
    assert stop.success, stop.reason
    motion, samples = stop.motion, stop.samples
    np.testing.assert_allclose(motion.v[-1], 0.0, atol=1e-9)
    np.testing.assert_allclose(motion.a[-1][:3], 0.0, atol=1e-9)
    np.testing.assert_allclose(samples.body_velocity[0], start.body_velocity, atol=1e-12)
    np.testing.assert_allclose(
        stop.end_state.body_position[:2], resting_place(planner, start.feet), atol=1e-12
    )
    assert samples.stance.all()
    # the ZMP by another formula (the sum over links) equals the plan's (centroidal)
    polygon = SupportPolygon.from_points(np.asarray(start.feet)[:, :2])
    zmp = zmp_trajectory(planner.robot, motion.q, motion.v, motion.a, method="link_sum")
    np.testing.assert_allclose(zmp, stop.zmp, atol=1e-9)
    assert polygon.signed_distance(zmp).min() >= planner.config.nlp.zmp_margin - 1e-12
    assert stop.recheck_margin >= planner.config.nlp.zmp_margin
    # the feet do not move
    data = planner.robot.model.createData()
    for q in motion.q[:: max(1, len(motion.q) // 10)]:
        pin.framesForwardKinematics(planner.robot.model, data, q)
        feet = np.array([data.oMf[f].translation for f in planner.robot.foot_frame_ids])
        np.testing.assert_allclose(feet[:, :2], np.asarray(start.feet)[:, :2], atol=1e-9)


def test_a_stop_that_cannot_keep_the_margin_is_refused_with_the_amount():
    planner, plan = planner_for("default"), reference_plan("default")
    state = plan.end_state
    fast = type(state)(
        body_position=state.body_position,
        body_velocity=np.array([3.0, 0.0, 0.0]),  # far too fast to stop over these feet
        body_acceleration=state.body_acceleration,
        feet=state.feet,
        time=state.time,
    )
    stop = plan_stop(planner, fast, plan.command)
    assert not stop.success and stop.reason.startswith("stop: "), stop.reason
