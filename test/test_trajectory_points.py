"""The joint trajectory's points: the quintic through the kept samples, interpolated as the plant
does (``JointTrajectoryTarget.sample``), stays within the tolerance of every sample; and the
quintic's weights (``quintic.basis``) agree with its coefficients and with finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from quad_gait_planner.gait import quintic
from quad_gait_planner.sim.execution import Execution, PlanSchedule, QueuedTrajectory
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.sim.config import PlantConfig, default_gains
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.gait.trajectory_points import quintic_points

TOLERANCE = PlannerConfig().trajectory_tolerance
COMMANDS = {"default": StepCommand(0.2, 0.05, 0.05), "solo12": StepCommand(0.1, 0.03, 0.03)}


def misses(time, positions, velocities, accelerations, rows):
    """The largest miss (angle, rate, acceleration) at every sample of the plant's quintic
    through the samples ``rows``."""
    target = JointTrajectoryTarget(
        time[rows],
        tuple(f"j{k}" for k in range(positions.shape[1])),
        positions[rows],
        velocities[rows],
        accelerations[rows],
    )
    return tuple(
        float(np.abs(value - exact).max())
        for value, exact in zip(target.sample(time)[:3], (positions, velocities, accelerations))
    )


def test_basis_weights_are_the_quintics_values_and_derivatives() -> None:
    rng = np.random.default_rng(0)
    h = 0.037
    ends = rng.normal(size=(6, 3))  # p0, v0, a0, p1, v1, a1 of 3 joints
    c = quintic.coefficients(np.full((1, 1), h), *(row[None] for row in ends))
    s = np.linspace(0.0, 1.0, 11)[:, None]
    expected = quintic.evaluate(
        ends[0][None], tuple(np.repeat(k, 11, axis=0) for k in c), np.full((11, 1), h), s
    )
    conditions = np.stack(
        [ends[0], h * ends[1], h * h * ends[2], ends[3], h * ends[4], h * h * ends[5]]
    )
    value, first, second = quintic.basis(s[:, 0])
    for got, scale, want in zip((value, first, second), (1.0, h, h * h), expected):
        np.testing.assert_allclose(got @ conditions / scale, want, atol=1e-9)
    # The end conditions hold, and the derivatives are the value's (central differences in s).
    np.testing.assert_allclose(expected[0][[0, -1]], ends[[0, 3]], atol=1e-12)
    np.testing.assert_allclose(expected[1][[0, -1]], ends[[1, 4]], atol=1e-9)
    np.testing.assert_allclose(expected[2][[0, -1]], ends[[2, 5]], atol=1e-6)
    step = 1e-6
    above, below = quintic.basis(s[1:-1, 0] + step), quintic.basis(s[1:-1, 0] - step)
    np.testing.assert_allclose((above[0] - below[0]) / (2 * step), first[1:-1], atol=1e-6)
    np.testing.assert_allclose((above[1] - below[1]) / (2 * step), second[1:-1], atol=1e-5)


@pytest.mark.parametrize("robot", sorted(COMMANDS))
def test_points_keep_the_planned_motion_within_tolerance(robot) -> None:
    planner = Planner(PlannerConfig(robot=robot))
    state = GaitState.standing(planner.robot)
    plan = planner.plan(COMMANDS[robot], state)
    dense = planner.recheck.cycle(
        plan.command, state, plan.per, plan.yh, planner.config.recheck_rate
    )
    time, motion = dense.samples.time, (dense.joints, dense.rates, dense.accelerations)
    rows = quintic_points(time, *motion, TOLERANCE, 0.1)
    assert rows[0] == 0 and rows[-1] == len(time) - 1 and np.all(np.diff(rows) > 0)
    assert np.diff(time[rows]).max() <= 0.1 + 1e-9
    assert all(miss <= limit for miss, limit in zip(misses(time, *motion, rows), TOLERANCE))
    assert len(rows) < len(plan.motion.time) / 4  # measured: 80 of 4001 samples (401 at 100 Hz)
    # What the planner publishes: those samples of its own motion, over the plan's span.
    np.testing.assert_array_equal(plan.trajectory.time, time[rows])
    np.testing.assert_array_equal(
        plan.trajectory.q[:, planner.robot.joint_q_indices()], dense.joints[rows]
    )
    # Each tolerance binds on its own: a tighter one keeps more samples.
    for which in range(3):
        tighter = list(TOLERANCE)
        tighter[which] /= 10.0
        assert len(quintic_points(time, *motion, tuple(tighter), 0.1)) > len(rows), which


def test_a_quintic_motion_keeps_the_spacing_grid_and_a_bump_gets_points_of_its_own() -> None:
    time = np.linspace(0.0, 2.0, 2001)
    polynomial = np.polynomial.Polynomial([0.1, -0.3, 0.2, 0.05, -0.02, 0.004])
    motion = [
        np.column_stack([polynomial.deriv(order)(time) if order else polynomial(time)] * 2)
        for order in range(3)
    ]
    rows = quintic_points(time, *motion, TOLERANCE, 0.1)
    np.testing.assert_array_equal(
        rows, np.arange(0, 2001, 100)
    )  # a quintic is interpolated exactly
    # A narrow bump (20 ms wide) in one joint at t = 1.23 s: the extra points are all beside it.
    width, centre = 0.01, 1.23
    bump = [
        np.exp(-(((time - centre) / width) ** 2)),
        -2 * (time - centre) / width**2 * np.exp(-(((time - centre) / width) ** 2)),
        (4 * (time - centre) ** 2 / width**4 - 2 / width**2)
        * np.exp(-(((time - centre) / width) ** 2)),
    ]
    for order in range(3):
        motion[order][:, 1] += 1e-3 * bump[order]
    bumped = quintic_points(time, *motion, TOLERANCE, 0.1)
    extra = np.setdiff1d(bumped, rows)
    assert len(extra) > 3 and np.all(np.abs(time[extra] - centre) < 0.1)
    assert all(miss <= limit for miss, limit in zip(misses(time, *motion, bumped), TOLERANCE))


def test_an_uneven_last_step_is_kept_at_both_ends() -> None:
    time = np.append(np.arange(0.0, 0.3, 0.001), 0.2994)  # the cycle's end off the grid
    motion = [
        np.column_stack([np.sin(3 * time), np.cos(2 * time)]),
        np.column_stack([3 * np.cos(3 * time), -2 * np.sin(2 * time)]),
        np.column_stack([-9 * np.sin(3 * time), -4 * np.cos(2 * time)]),
    ]
    rows = quintic_points(time, *motion, TOLERANCE, 0.1)
    assert {len(time) - 2, len(time) - 1} <= set(rows.tolist())
    assert all(miss <= limit for miss, limit in zip(misses(time, *motion, rows), TOLERANCE))


def test_uniform_points_are_the_output_samples() -> None:
    planner = Planner(PlannerConfig(trajectory_points="uniform"))
    plan = planner.plan(COMMANDS["default"], GaitState.standing(planner.robot))
    for name in ("time", "q", "v", "a"):
        np.testing.assert_array_equal(getattr(plan.trajectory, name), getattr(plan.motion, name))
    with pytest.raises(ValueError, match="^trajectory_points: "):
        Planner(PlannerConfig(trajectory_points="every"))
    with pytest.raises(ValueError, match="^trajectory_tolerance: "):
        Planner(PlannerConfig(trajectory_tolerance=(1e-5, 0.0, 1.0)))


@pytest.mark.parametrize("robot", sorted(COMMANDS))
def test_the_plant_executes_the_points_as_it_executes_every_output_sample(robot) -> None:
    # The plant resamples a trajectory of fewer points than its plan at the plan's samples (for
    # the plan's feed-forward): executed, the two trajectories differ within the tolerance.
    executed = {}
    for points in ("uniform", "adaptive"):
        planner = Planner(PlannerConfig(robot=robot, trajectory_points=points))
        plan = planner.plan(COMMANDS[robot], GaitState.standing(planner.robot))
        start, trajectory = plan.motion.time[0], plan.trajectory
        joints_q, joints_v = planner.robot.joint_q_indices(), planner.robot.joint_v_indices()
        target = JointTrajectoryTarget(
            trajectory.time - start,
            tuple(planner.robot.joint_names),
            trajectory.q[:, joints_q],
            trajectory.v[:, joints_v],
            trajectory.a[:, joints_v],
        )
        schedule = PlanSchedule(
            plan.motion.time - start, plan.motion.q[:, :7], plan.samples.stance
        )
        config = PlantConfig(kp=default_gains(planner.robot)[0].tolist())
        execution = Execution.prepare(
            QueuedTrajectory(target, 0.0, None, 0.0),
            schedule,
            "",
            planner.robot,
            "plan",
            0.0,
            0.0,
            config,
            0.0,
        )
        assert (
            execution.note == "contact schedule and inverse-dynamics feed-forward of its gait_plan"
        )
        report = PlantSimulator(planner.robot, config).run(
            execution.target,
            execution.schedule,
            initial_q=plan.motion.q[0],
            initial_v=plan.motion.v[0],
        )
        assert not report.events_of("tip", "slip", "fall")
        executed[points] = report.q
    assert len(executed["uniform"]) == len(executed["adaptive"])
    assert (
        np.abs(executed["uniform"][:, 7:] - executed["adaptive"][:, 7:]).max() < 1e-4
    )  # measured: 3e-5 rad
