"""Every shipped robot: its symbolic ZMP is pinocchio's along a cycle of its default command, and
go2, a1, anymal_c, hyq, solo12 and the paper's robot plan that command and walk 3 cycles in the
plant with no tip, slip or fall, the distance within 10 % of the plan.

The walking robots compile their models to C (~20 s each, cached on disk by content); the ZMP
check of the others evaluates the CasADi function uncompiled.
"""

from __future__ import annotations

import numpy as np
import pytest

from planning_fixtures import planner_for, shipped_robot
from quad_gait_planner.evaluation.robot_walks import walk
from quad_gait_planner.gait.crawl import GaitState, StepCommand, cycle_segments, sample_cycle
from quad_gait_planner.gait.motion import sampled_motion
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.model.kinematics import leg_geometries
from quad_gait_planner.model.robot_model import ROBOT_NAMES
from quad_gait_planner.planning.symbolic_model import zmp_function

pytestmark = pytest.mark.slow

WALKERS = ("go2", "a1", "anymal_c", "hyq", "solo12", "default")
TOL = 1e-9  # [m]
DISTANCE_TOLERANCE = 0.10


@pytest.mark.parametrize("name", ROBOT_NAMES)
def test_symbolic_zmp_is_pinocchios_along_a_cycle(name: str) -> None:
    """A cycle of the default command at per 0.5 and a sway of 40 % of the half foot width,
    sampled at 200 Hz: it starts in the standing pose, and the ZMP of its whole-body motion is
    the same, symbolic and pinocchio's."""
    robot = shipped_robot(name)
    geometries = leg_geometries(robot)
    standing = GaitState.standing(robot)
    half_width = 0.5 * np.ptp(standing.feet[:, 1])
    segments = cycle_segments(
        StepCommand(*robot.default_command), standing, "B", 0.5, 0.4 * half_width
    )
    sampled = sample_cycle(segments, 0.0, 200.0)
    motion = sampled_motion(robot, geometries, sampled)
    # The cycle starts where the robot stands: the foot frames on the ground at foot_radius (a
    # spherical foot's centre), the same joint angles.
    np.testing.assert_allclose(standing.feet[:, 2], robot.foot_radius, rtol=0, atol=0)
    np.testing.assert_allclose(motion.q[0], robot.q_standing, rtol=0, atol=1e-9)
    numeric = zmp_trajectory(robot, motion.q, motion.v, motion.a)
    symbolic = np.array(
        zmp_function(robot).map(len(motion.time))(motion.q.T, motion.v.T, motion.a.T)
    ).T
    np.testing.assert_allclose(symbolic, numeric, rtol=0, atol=TOL)
    # Not a trivial motion: the ZMP leaves the body's ground projection by centimetres.
    assert np.abs(numeric - sampled.body_position[:, :2]).max() > 0.01


@pytest.mark.parametrize("name", WALKERS)
def test_the_default_command_plans_and_walks_three_cycles(name: str) -> None:
    planner = planner_for(name)
    command = StepCommand(*planner.robot.default_command)
    result = walk(planner, command, cycles=3)
    assert not result.refused, result.plans[-1].reason
    margin = planner.config.nlp.zmp_margin
    assert all(plan.recheck_margin >= margin - 1e-4 for plan in result.plans)
    # What the planner certified is the exact ZMP of what it sends.
    plan = result.plans[0]
    exact = zmp_trajectory(planner.robot, plan.motion.q, plan.motion.v, plan.motion.a)
    np.testing.assert_allclose(plan.zmp, exact, rtol=0, atol=TOL)
    assert (result.tips, result.slips, result.falls, result.status) == (0, 0, 0, "ok")
    assert result.planned == pytest.approx(3 * command.length)
    assert abs(result.distance_error) <= DISTANCE_TOLERANCE, (result.walked, result.planned)
