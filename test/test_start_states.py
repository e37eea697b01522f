"""planning.start_states: the measured GaitState against pinocchio, and CycleChain's choice of
start (nominal, chained, measured) with the drift it moves the chain by."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.gait.crawl import GaitState
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.start_states import (
    CHAINED,
    MEASURED,
    NOMINAL,
    CycleChain,
    deviation,
    measured_gait_state,
    moved,
)

ROBOT = load_robot("default")
TOLERANCE = 0.01


def standing_measurement(shift=(0.0, 0.0), joints_delta=0.0):
    q = ROBOT.q_standing.copy()
    joints = q[ROBOT.joint_q_indices()] + joints_delta
    position = q[:3] + [shift[0], shift[1], 0.0]
    return measured_gait_state(ROBOT, position, q[3:7], np.zeros(3), joints)


def test_the_measured_standing_robot_is_the_standing_state():
    measured, standing = standing_measurement(), GaitState.standing(ROBOT)
    np.testing.assert_allclose(measured.feet, standing.feet, atol=1e-12)
    np.testing.assert_allclose(measured.body_position, standing.body_position, atol=1e-12)


def test_measured_feet_follow_the_base_pose_and_joints():
    rng = np.random.default_rng(3)
    q = ROBOT.q_standing.copy()
    q[ROBOT.joint_q_indices()] += rng.uniform(-0.1, 0.1, 12)
    yaw = pin.Quaternion(pin.rpy.rpyToMatrix(0.0, 0.0, 0.3)).coeffs()  # x, y, z, w
    q[:3] += [1.0, -2.0, 0.01]
    q[3:7] = yaw
    state = measured_gait_state(ROBOT, q[:3], q[3:7], [0.1, 0, 0], q[ROBOT.joint_q_indices()])
    data = ROBOT.model.createData()
    pin.framesForwardKinematics(ROBOT.model, data, q)
    for leg, frame in enumerate(ROBOT.foot_frame_ids):
        np.testing.assert_allclose(
            state.feet[leg, :2], data.oMf[frame].translation[:2], atol=1e-12
        )
    assert np.all(state.feet[:, 2] == 0.0)


@pytest.mark.parametrize(
    "field, value", [("orientation", [0, 0, 0, 0]), ("position", [np.nan, 0, 0])]
)
def test_a_bad_measurement_is_refused(field, value):
    q = ROBOT.q_standing
    position, quaternion = (value, q[3:7]) if field == "position" else (q[:3], value)
    with pytest.raises(ValueError):
        measured_gait_state(ROBOT, position, quaternion, np.zeros(3), q[ROBOT.joint_q_indices()])


def plan_ending_at(state: GaitState):
    return SimpleNamespace(end_state=state)


def test_the_chain_starts_nominal_then_chains():
    chain = CycleChain(ROBOT, TOLERANCE)
    first = chain.start(None, at_rest=True)
    assert first.source == NOMINAL and first.previous is None
    end = moved(first.state, (0.2, 0.0))
    plan = plan_ending_at(end)
    chain.published("k1", plan, first)
    second = chain.start(None, at_rest=False)
    assert second.source == CHAINED and second.state is end and second.previous is plan


def test_a_robot_at_rest_away_from_the_plan_starts_from_its_measured_state():
    chain = CycleChain(ROBOT, TOLERANCE)
    chain.published("k1", plan_ending_at(GaitState.standing(ROBOT)), chain.start(None, True))
    near, far = standing_measurement((0.005, 0.0)), standing_measurement((0.05, 0.0))
    assert chain.start(near, at_rest=True).source == CHAINED  # within tolerance: the plan's
    assert chain.start(far, at_rest=False).source == CHAINED  # walking: not compared
    start = chain.start(far, at_rest=True)
    assert start.source == MEASURED and start.previous is None
    assert deviation(start.state, far) == 0.0


def test_an_ended_chain_starts_from_the_measured_state_or_the_standing_pattern():
    chain = CycleChain(ROBOT, TOLERANCE)
    walked = moved(GaitState.standing(ROBOT), (1.0, 0.3))
    chain.published("k1", plan_ending_at(walked), chain.start(None, True))
    chain.end("the plant restarted")
    at_origin = standing_measurement()
    start = chain.start(at_origin, at_rest=False)
    assert start.source == MEASURED and deviation(start.state, at_origin) == 0.0
    unknown = chain.start(None, at_rest=False)
    assert unknown.source == NOMINAL and unknown.previous is None
    assert deviation(unknown.state, walked) < 1e-12  # standing, under the last planned base


def test_a_drift_measured_at_a_cycle_end_moves_the_chain_once():
    chain = CycleChain(ROBOT, TOLERANCE)
    ends = [moved(GaitState.standing(ROBOT), (0.2 * k, 0.0)) for k in (1, 2, 3)]
    for key, end in zip(("k1", "k2"), ends):
        chain.published(key, plan_ending_at(end), chain.start(None, False))
    # the robot walked 3 cm further than cycle 1 planned
    assert chain.executed("k1", moved(ends[0], (0.03, 0.0))) == pytest.approx(0.03)
    start = chain.start(None, at_rest=False)
    assert start.source == MEASURED and start.shift == pytest.approx([0.03, 0.0])
    np.testing.assert_allclose(start.state.body_position[:2], [0.43, 0.0], atol=1e-12)
    chain.published("k3", plan_ending_at(moved(ends[2], (0.03, 0.0))), start)
    # cycle 2 (planned before the shift) ends 3 cm on too: already applied, no new shift
    chain.executed("k2", moved(ends[1], (0.03, 0.0)))
    assert chain.start(None, at_rest=False).source == CHAINED
    # cycle 3 ends a further 2 cm on: the chain moves by those 2 cm
    chain.executed("k3", moved(ends[2], (0.05, 0.0)))
    assert chain.start(None, at_rest=False).shift == pytest.approx([0.02, 0.0])
    assert chain.executed("unknown", ends[0]) is None


def test_a_robot_that_stopped_at_rest_starts_from_its_measured_state():
    chain = CycleChain(ROBOT, TOLERANCE)
    walking = replace(GaitState.standing(ROBOT), body_velocity=np.array([0.05, 0.0, 0.0]))
    chain.published("k1", plan_ending_at(walking), chain.start(None, True))
    stopped = standing_measurement()  # where the plan ends, but at rest
    assert chain.start(stopped, at_rest=False).source == CHAINED
    assert chain.start(stopped, at_rest=True).source == MEASURED
