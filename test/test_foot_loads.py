"""The foot-load derivation (``gait.foot_loads``) against a linear program over the contact
forces, at every re-check sample of the shipped robots' default plans; the planner's foot-load
and friction rows against what they claim.

The LP (HiGHS through CasADi, independent of the derivation): the stance feet's normal forces as
shares w of the vertical force, sum w = 1, sum w_i p_i = the ZMP (their centre of pressure),
maximise the smallest share t; one program per sample, all of a cycle's solved as one LP.  The
derivation says t* = min over the support polygon's edges of dist(ZMP, edge) / (n d_c(edge)).
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from planning_fixtures import planner_for, shipped_robot
from quad_gait_planner.gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from quad_gait_planner.gait.foot_loads import largest_min_share, required_distances
from quad_gait_planner.gait.motion import sampled_motion
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.model.kinematics import leg_geometries
from quad_gait_planner.model.robot_file import ROBOTS_DIR
from quad_gait_planner.model.robot_model import ROBOT_NAMES
from quad_gait_planner.planning.nlp import NlpOptions
from quad_gait_planner.planning.planner import RECHECK_TOLERANCE, Planner

pytestmark = pytest.mark.slow

PLANNED = ("go2", "a1", "anymal_c", "hyq", "solo12", "default")
"""Robots whose default plans are checked (their models are compiled for test_robot_walks too);
the others are checked along a cycle of their default command at per 0.5 (250 Hz), evaluated by
pinocchio without a compiled model."""
LP_TOLERANCE = 1e-8


def lp_min_shares(feet: list, zmp: np.ndarray) -> np.ndarray:
    """Per sample k (stance feet ``feet[k]``, n x 2; ZMP zmp[k]) the LP's largest smallest share:
    max t_k s.t. sum w = 1, sum w_i p_i = z_k, w_i >= t_k, w >= 0.  The samples' programs are
    independent, so one LP maximising sum t_k solves them all at once (HiGHS)."""
    rows, cols, values, low, high = [], [], [], [], []
    column, row = 0, 0
    for points, z in zip(feet, zmp):
        n, t = len(points), column + len(points)
        for i in range(n):
            rows += [row, row + 1, row + 2, row + 3 + i, row + 3 + i]
            cols += [column + i] * 4 + [t]
            values += [1.0, points[i][0], points[i][1], 1.0, -1.0]
        low += [1.0, z[0], z[1]] + [0.0] * n
        high += [1.0, z[0], z[1]] + [np.inf] * n
        column, row = t + 1, row + 3 + n
    a = ca.DM.triplet(rows, cols, ca.DM(values), row, column)
    is_t = np.zeros(column, dtype=bool)
    starts = np.cumsum([0] + [len(points) + 1 for points in feet])
    is_t[starts[1:] - 1] = True
    options = {
        "highs": {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
        "error_on_fail": True,
    }
    solver = ca.conic(
        "loads", "highs", {"a": a.sparsity(), "h": ca.Sparsity(column, column)}, options
    )
    solution = solver(
        g=np.where(is_t, -1.0, 0.0),
        a=a,
        lba=low,
        uba=high,
        lbx=np.where(is_t, -1.0, 0.0),
        ubx=np.full(column, np.inf),
    )
    return np.array(solution["x"]).ravel()[is_t]


def lp_min_share(feet_xy: np.ndarray, zmp: np.ndarray) -> float:
    return float(lp_min_shares([feet_xy], np.asarray(zmp)[None])[0])


def _check_against_lp(feet: np.ndarray, stance: np.ndarray, zmp: np.ndarray, shares) -> float:
    on_ground = [feet[k][stance[k]][:, :2] for k in range(len(zmp))]
    return float(np.max(np.abs(lp_min_shares(on_ground, zmp) - np.asarray(shares))))


@pytest.mark.parametrize("name", PLANNED)
def test_the_load_share_is_the_lp_optimum_at_every_recheck_sample(name: str) -> None:
    planner = planner_for(name)
    robot = planner.robot
    command = StepCommand(*robot.default_command)
    plan = planner.plan(command, GaitState.standing(robot))
    assert plan.success, plan.reason
    dense = planner.recheck.cycle(
        command, plan.start_state, plan.per, plan.yh, planner.config.recheck_rate
    )
    samples = dense.samples
    assert len(samples.time) > 3000  # every 1 ms of a cycle of 3.3 s or more
    worst = _check_against_lp(samples.foot_position, samples.stance, dense.zmp, dense.load_share)
    assert worst < LP_TOLERANCE, worst
    assert plan.min_load_share == pytest.approx(dense.load_share.min(), abs=1e-12)
    # The share is a real quantity: positive, and far from the trivial 1 / n.
    assert 0.0 < plan.min_load_share < 0.2


@pytest.mark.parametrize("name", sorted(set(ROBOT_NAMES) - set(PLANNED)))
def test_the_load_share_is_the_lp_optimum_along_a_cycle(name: str) -> None:
    robot = shipped_robot(name)
    standing = GaitState.standing(robot)
    yh = 0.2 * np.ptp(standing.feet[:, 1])
    sampled = sample_cycle(
        cycle_segments(StepCommand(*robot.default_command), standing, "B", 0.5, yh), 0.0, 250.0
    )
    motion = sampled_motion(robot, leg_geometries(robot), sampled)
    zmp = zmp_trajectory(robot, motion.q, motion.v, motion.a)
    shares = [
        largest_min_share(sampled.foot_position[k][sampled.stance[k]][:, :2], zmp[k])
        for k in range(len(zmp))
    ]
    assert _check_against_lp(sampled.foot_position, sampled.stance, zmp, shares) < LP_TOLERANCE


def test_shares_of_simple_polygons() -> None:
    triangle = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    # Three feet: the barycentric coordinates, the smallest of them.
    assert largest_min_share(triangle, np.array([0.2, 0.3])) == pytest.approx(0.2)
    assert largest_min_share(triangle, triangle.mean(axis=0)) == pytest.approx(1 / 3)
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert largest_min_share(square, np.array([0.5, 0.5])) == pytest.approx(0.25)
    assert largest_min_share(square, np.array([0.1, 0.5])) == pytest.approx(0.1 / 2)
    assert largest_min_share(square, np.array([-0.1, 0.5])) < 0.0  # outside: no distribution
    _, _, required = required_distances(square, 0.1)
    np.testing.assert_allclose(required, 4 * 0.1 * 0.5)


def without_load_rows(robot: str = "default") -> Planner:
    """The robot's planner with min_foot_load 0 (its robot file's replaced)."""
    base = planner_for(robot)
    options = replace(base.config.nlp, min_foot_load=0.0)
    return Planner(replace(base.config, nlp=options), robot=base.robot)


@pytest.fixture(scope="module")
def loaded_planner():
    """The default robot planned with every stance foot carrying at least 8 % (without load rows
    its default plan's lightest foot can carry 5.2 %)."""
    base = planner_for("default")
    options = replace(base.config.nlp, min_foot_load=0.08)
    return Planner(replace(base.config, nlp=options), robot=base.robot)


def test_a_minimum_foot_load_binds_and_holds_at_every_recheck_sample(loaded_planner) -> None:
    robot = loaded_planner.robot
    command = StepCommand(*robot.default_command)
    free = without_load_rows().plan(command, GaitState.standing(robot))
    plan = loaded_planner.plan(command, GaitState.standing(robot))
    assert plan.success, plan.reason
    # The re-check accepts the ZMP RECHECK_TOLERANCE short of the shrunk polygon: for the
    # default robot's support polygons (n d_c >= 0.35 m) a share at most 3e-4 short.
    short = RECHECK_TOLERANCE / 0.35
    assert free.min_load_share < 0.08 <= plan.min_load_share + short
    assert plan.per != pytest.approx(free.per, abs=1e-3)  # the gait changed to meet it
    assert plan.recheck_margin >= loaded_planner.config.nlp.zmp_margin - 1e-4
    dense = loaded_planner.recheck.cycle(
        command, plan.start_state, plan.per, plan.yh, loaded_planner.config.recheck_rate
    )
    samples = dense.samples
    lp = lp_min_shares(
        [samples.foot_position[k][samples.stance[k]][:, :2] for k in range(len(dense.zmp))],
        dense.zmp,
    )
    assert lp.min() >= 0.08 - short


@pytest.mark.parametrize("name", ["default", "go2"])
def test_a_robot_files_min_foot_load_is_its_planners_unless_one_is_given(name) -> None:
    """The robot file's share is the planner's when NlpOptions leaves it None; its default plan
    then carries it, and an explicit 0 gives the plan without load rows, which does not."""
    text = (ROBOTS_DIR / f"{name}.yaml").read_text()
    share = float(re.search(r"^min_foot_load: (\S+)$", text, re.MULTILINE).group(1))
    planner = planner_for(name)
    assert NlpOptions().min_foot_load is None
    assert planner.config.nlp.min_foot_load == planner.recheck.min_foot_load == share > 0.0
    free = without_load_rows(name)
    assert free.config.nlp.min_foot_load == free.recheck.min_foot_load == 0.0
    robot = planner.robot
    command = StepCommand(*robot.default_command)
    plan = planner.plan(command, GaitState.standing(robot))
    unloaded = free.plan(command, GaitState.standing(robot))
    assert plan.success and unloaded.success, (plan.reason, unloaded.reason)
    short = RECHECK_TOLERANCE / 0.2  # n d_c >= 0.2 m for both robots' support polygons
    assert unloaded.min_load_share < share <= plan.min_load_share + short


def test_a_loaded_command_at_its_largest_feasible_speed_is_planned() -> None:
    """Go2's arc (10 % on every stance foot) at 95 % of the speed its refusal names: the load
    rows, held at the ZMP's slots, fall short between them by less than the exchange tolerance,
    and the plan is accepted (it was refused '0.0000 m short'), its loads within the re-check's
    tolerance."""
    planner = planner_for("go2")
    state = GaitState.standing(planner.robot)
    command = StepCommand(0.075, 0.04, 0.0375, turn=math.pi / 20)
    refused = planner.plan(command, state)
    assert not refused.success and refused.max_feasible_speed < command.speed
    slower = replace(command, speed=0.95 * refused.max_feasible_speed, travel=None)
    plan = planner.plan(slower, state)
    assert plan.success, plan.reason
    assert plan.min_load_share >= planner.config.nlp.min_foot_load - RECHECK_TOLERANCE / 0.2


def test_a_robot_file_without_min_foot_load_plans_without_load_rows() -> None:
    assert "min_foot_load" not in (ROBOTS_DIR / "solo12.yaml").read_text()
    assert planner_for("solo12").config.nlp.min_foot_load == 0.0


def test_an_unreachable_load_is_refused_naming_the_family_time_step_and_phase() -> None:
    base = planner_for("default")
    options = replace(base.config.nlp, min_foot_load=0.15)
    planner = Planner(replace(base.config, nlp=options), robot=base.robot)
    robot = planner.robot
    plan = planner.plan(StepCommand(*robot.default_command), GaitState.standing(robot))
    assert not plan.success
    assert plan.reason.startswith("infeasible: foot_load: the ZMP is "), plan.reason
    assert "carries 15.0% of the weight at t = " in plan.reason
    assert "(step " in plan.reason and "phase " in plan.reason


def test_the_friction_rows_are_pinocchios_contact_force() -> None:
    """The friction family's quantity, the ground's force in weights, against pinocchio's
    centroidal momentum rate plus the weight, at every re-check sample of a plan."""
    planner = planner_for("solo12")
    robot = planner.robot
    command = StepCommand(*robot.default_command)
    plan = planner.plan(command, GaitState.standing(robot))
    dense = planner.recheck.cycle(command, plan.start_state, plan.per, plan.yh, 1000.0)
    motion = dense.motion(robot)
    data = robot.model.createData()
    weight = robot.total_mass * 9.81
    expected = []
    for q, v, a in zip(motion.q, motion.v, motion.a):
        pin.computeCentroidalMomentumTimeVariation(robot.model, data, q, v, a)
        expected.append((data.dhg.linear - robot.model.gravity.linear * robot.total_mass) / weight)
    np.testing.assert_allclose(dense.quantities["friction"], expected, rtol=0, atol=1e-9)
    ratio = np.hypot(*np.array(expected)[:, :2].T) / np.array(expected)[:, 2]
    assert 0.05 < ratio.max() <= NlpOptions().mu_plan  # a real sideways force, within mu_plan
