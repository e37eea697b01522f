"""PlantSimulator.steps (many steps per call, as the real-time node uses it) against
step and run."""

from __future__ import annotations

import numpy as np
import pytest

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.contact_schedule import ContactSchedule
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget

from planning_fixtures import planner_for

FIELDS = ("time", "q", "v", "torque", "contact_force", "contact", "foot_position", "cop")


@pytest.fixture(scope="module")
def walk():
    """A planned default-robot cycle as per-step targets (positions, rates, accelerations,
    efforts, tip stance), sampled as a fast-mode run samples them, and the run's report."""
    planner = planner_for("default")
    plan = planner.plan(StepCommand(0.2, 0.05, 0.05), GaitState.standing(planner.robot))
    assert plan.success, plan.reason
    robot = planner.robot
    target = JointTrajectoryTarget.from_motion(robot, plan.motion)
    schedule = ContactSchedule.from_samples(plan.samples)
    config = PlantConfig()
    ends = target.time[0] + config.time_step * np.arange(1, 1201)  # the first 1.2 s
    q, v, a, _ = target.sample(ends, config.interpolation)
    stance = schedule.stance_at(ends - 0.5 * config.time_step)
    return robot, config, target, q, v, a, stance


def test_steps_equal_the_same_steps_one_at_a_time(walk) -> None:
    """Bit for bit, events included, through a phase change (a swing foot lifts and lands)."""
    robot, config, target, q, v, a, stance = walk
    one, many = PlantSimulator(robot, config), PlantSimulator(robot, config)
    start = robot.q_standing.copy()
    start[robot.joint_q_indices()] = q[0]
    for sim in (one, many):
        sim.reset(start.copy())
    singles = [one.step(q[k], v[k], a[k], stance[k]) for k in range(len(q))]
    reports = [
        many.steps(q[k : k + 100], v[k : k + 100], a[k : k + 100], stance[k : k + 100])
        for k in range(0, len(q), 100)
    ]
    for name in FIELDS:
        np.testing.assert_array_equal(
            np.concatenate([getattr(r, name) for r in reports]),
            np.array([getattr(s, name) for s in singles]),
            err_msg=name,
        )
    events = [e for r in reports for e in r.events]
    assert events == [e for s in singles for e in s.events]
    assert {e.kind.value for e in events} >= {"liftoff", "touchdown"}


def test_steps_rejects_bad_shapes_naming_the_field(walk) -> None:
    robot, config, target, q, v, a, stance = walk
    sim = PlantSimulator(robot, config)
    sim.reset()
    with pytest.raises(ValueError, match="target_joint_v"):
        sim.steps(q[:5], v[:4], a[:5])
    with pytest.raises(ValueError, match="planned_stance"):
        sim.steps(q[:5], v[:5], a[:5], stance[:4])
    with pytest.raises(ValueError, match="effort"):
        sim.steps(q[:5], v[:5], a[:5], effort=np.zeros((5, 11)))
