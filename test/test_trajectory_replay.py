"""Replaying a shooting solution in the plant (trajectory_replay), on synthetic solutions.

No crocoddyl needed: a solution is built here with crocoddyl's conventions (symplectic Euler
knots with held controls, a zero-duration impulse knot at a touchdown) on the default robot.
"""

from __future__ import annotations

import numpy as np
import pytest

from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.evaluation.trajectory_replay import (
    ShootingSolution,
    hold_controls,
    knot_motion,
    replay_trajectory,
)

DT = 0.01
IMPULSE = 4  # knot index of the impulse
KNOTS = 9
ALPHA = np.linspace(-0.5, 0.6, 12)  # [rad/s^2] the joints' constant acceleration


@pytest.fixture(scope="module")
def robot():
    return load_robot("default")


def synthetic(robot, alpha=ALPHA):
    """Joints accelerating at ``alpha`` under symplectic Euler, base at rest, an impact at knot
    IMPULSE that halves the joint rates; u_k = k (every joint) marks which knot holds a torque."""
    model = robot.model
    nq = model.nq
    x = np.concatenate([robot.q_standing, np.zeros(model.nv)])
    xs, dt, impulse = [x.copy()], [], []
    for k in range(KNOTS):
        x = x.copy()
        if k == IMPULSE:
            x[nq + 6 :] *= 0.5
            dt.append(0.0)
            impulse.append(True)
        else:
            x[nq + 6 :] += DT * alpha
            x[7:nq] += DT * x[nq + 6 :]
            dt.append(DT)
            impulse.append(False)
        xs.append(x)
    us = np.repeat(np.arange(KNOTS, dtype=float)[:, None], 12, axis=1)
    us[IMPULSE] = np.nan
    contact = np.ones((KNOTS, 4), dtype=bool)
    contact[:IMPULSE, 3] = False  # rh swings until the impact
    return ShootingSolution(
        np.array(xs), us, np.array(dt), np.array(impulse), contact, np.ones(4, dtype=bool)
    )


def test_knot_motion_drops_the_pre_impact_state_and_recovers_the_acceleration(robot):
    solution = synthetic(robot)
    nq = robot.model.nq
    knots = knot_motion(solution, nq)
    motion = knots.motion
    assert len(motion.time) == KNOTS  # K + 1 states less the one pre-impact duplicate
    assert np.all(np.diff(motion.time) > 0)
    assert motion.time[-1] == pytest.approx(solution.duration)
    # At the impact's time the sample is the state after it (rates halved), not before.
    at_impact = int(np.flatnonzero(np.isclose(motion.time, IMPULSE * DT))[0])
    np.testing.assert_allclose(motion.v[at_impact], solution.xs[IMPULSE + 1, nq:])
    assert not np.allclose(motion.v[at_impact], solution.xs[IMPULSE, nq:])
    # Every timed knot, the one ending at the impact included, has the generating acceleration.
    np.testing.assert_allclose(motion.a[:, 6:], np.tile(ALPHA, (len(motion.time), 1)), atol=1e-9)
    np.testing.assert_allclose(motion.a[:, :6], 0.0, atol=1e-12)
    # Stance and controls follow the timed knots; the last sample repeats the last control.
    assert knots.stance[:IMPULSE, 3].tolist() == [False] * IMPULSE
    assert knots.stance[IMPULSE:].all()
    np.testing.assert_array_equal(knots.control[:, 0], [0, 1, 2, 3, 5, 6, 7, 8, 8])


def test_hold_controls_gives_each_plant_step_the_torque_of_its_knot():
    knot_time = np.array([0.0, 0.01, 0.02, 0.03])
    control = np.array([[1.0], [2.0], [3.0], [3.0]])
    step = 0.001
    ends = step * np.arange(1, 31)  # the plant's step ends
    held = hold_controls(knot_time, control, ends, step)[:, 0]
    # The step ending exactly at a knot boundary still belongs to the knot before it.
    expected = np.repeat([1.0, 2.0, 3.0], 10)
    np.testing.assert_array_equal(held, expected)


def test_replay_with_controls_hands_the_plant_the_held_torques(robot):
    solution = synthetic(robot)
    step = 0.001
    target, schedule, motion = replay_trajectory(robot, solution, "controls", step)
    assert np.allclose(np.diff(target.time), step)
    assert target.time[-1] == pytest.approx(solution.duration)
    # Sampled as PlantSimulator.run samples it: each step's effort is its knot's u (= k).
    ends = step * np.arange(1, len(target.time))
    _, _, _, efforts = target.sample(ends)
    knot_of_step = [k for k in range(KNOTS) if k != IMPULSE for _ in range(10)]
    np.testing.assert_allclose(efforts[:, 0], knot_of_step, atol=1e-9)
    # Positions pass through the knots (Hermite interpolation), in the robot's joint order.
    at_knots = np.searchsorted(target.time, motion.time - 1e-9)
    np.testing.assert_allclose(
        target.positions[at_knots], motion.q[:, robot.joint_q_indices()], atol=1e-12
    )
    assert schedule.stance_at(np.array([0.015]))[0].tolist() == [True, True, True, False]


def test_replay_with_inverse_dynamics_holds_a_standing_robot(robot):
    # A solution standing still: the plant node's inverse-dynamics feed-forward must carry the
    # weight, so the plant keeps its base where it is with all four feet down.
    model = robot.model
    x = np.concatenate([robot.q_standing, np.zeros(model.nv)])
    knots = 20
    solution = ShootingSolution(
        np.tile(x, (knots + 1, 1)),
        np.zeros((knots, 12)),
        np.full(knots, DT),
        np.zeros(knots, dtype=bool),
        np.ones((knots, 4), dtype=bool),
        np.ones(4, dtype=bool),
    )
    target, schedule, _ = replay_trajectory(robot, solution, "inverse_dynamics")
    assert target.efforts is not None and np.abs(target.efforts).max() > 0.1  # gravity is carried
    report = PlantSimulator(robot, PlantConfig()).run(target, schedule, initial_q=robot.q_standing)
    assert report.status == "ok"
    assert not report.events_of("tip", "slip", "fall")
    assert report.contact.all()
    assert np.abs(report.q[-1, :3] - robot.q_standing[:3]).max() < 1e-3


def test_bad_solutions_are_rejected_with_the_field_named(robot):
    good = synthetic(robot)
    dt = good.dt.copy()
    dt[IMPULSE] = DT  # an impulse knot that lasts
    with pytest.raises(ValueError, match="dt: knot 4"):
        ShootingSolution(good.xs, good.us, dt, good.impulse, good.contact, good.terminal_contact)
    with pytest.raises(ValueError, match="xs"):
        ShootingSolution(
            good.xs[:-1], good.us, good.dt, good.impulse, good.contact, good.terminal_contact
        )
    us = good.us.copy()
    us[0, 0] = np.nan
    with pytest.raises(ValueError, match="us"):
        ShootingSolution(good.xs, us, good.dt, good.impulse, good.contact, good.terminal_contact)
    with pytest.raises(ValueError, match="feedforward"):
        replay_trajectory(robot, good, "pd_only")
    wrong = ShootingSolution(
        good.xs[:, :-1], good.us, good.dt, good.impulse, good.contact, good.terminal_contact
    )
    with pytest.raises(ValueError, match="xs: 36 columns"):
        replay_trajectory(robot, wrong)
