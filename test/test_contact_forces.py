"""A plan's contact forces and joint torques (``planning.contact_forces``) against pinocchio: the
forces carry the motion's contact wrench (centroidal momentum rate plus gravity, moment about the
origin) to 1e-9, load every stance foot with at least its share, keep every foot within mu_plan,
and the torques are inverse dynamics minus the feet's J^T f."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest

from planning_fixtures import planner_for
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.contact_forces import LOAD_FLOOR, planned_contacts
from quad_gait_planner.planning.planner import Planner
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.contact_schedule import ContactSchedule
from quad_gait_planner.sim.events import EventKind
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget

pytestmark = pytest.mark.slow

ROBOTS = ("default", "solo12", "a1")  # point feet, point feet, 2 cm spheres


@pytest.fixture(scope="module", params=ROBOTS)
def planned(request):
    planner = planner_for(request.param)
    robot = planner.robot
    plan = planner.plan(StepCommand(*robot.default_command), GaitState.standing(robot))
    assert plan.success, plan.reason
    return planner, plan, planned_contacts(robot, plan, planner.config.nlp.min_foot_load)


def test_the_forces_carry_the_motions_contact_wrench(planned) -> None:
    planner, plan, contacts = planned
    robot, motion = planner.robot, plan.motion
    model, data = robot.model, robot.model.createData()
    gravity = model.gravity.linear
    worst_force = worst_moment = 0.0
    for k, (q, v, a) in enumerate(zip(motion.q, motion.v, motion.a)):
        pin.computeCentroidalMomentumTimeVariation(model, data, q, v, a)
        com = data.com[0]
        force = data.dhg.linear - robot.total_mass * gravity
        # The contact wrench's moment about the COM is the angular momentum's rate there.
        moment = data.dhg.angular
        pin.framesForwardKinematics(model, data, q)
        feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
        forces = contacts.forces[k]
        worst_force = max(worst_force, np.abs(forces.sum(axis=0) - force).max())
        carried = np.cross(feet - com, forces).sum(axis=0)
        worst_moment = max(worst_moment, np.abs(carried - moment).max())
        assert not np.any(forces[~plan.samples.stance[k]])  # swing feet carry nothing
    weight = robot.total_mass * 9.81
    assert worst_force < 1e-9 * weight and worst_moment < 1e-9 * weight


def test_every_stance_foot_is_loaded_and_within_friction(planned) -> None:
    planner, plan, contacts = planned
    stance = plan.samples.stance
    normal = contacts.forces[:, :, 2]
    total = normal.sum(axis=1)
    share = np.where(stance, normal, np.inf).min(axis=1) / total
    floor = max(planner.config.nlp.min_foot_load, LOAD_FLOOR)
    # At least the floor where the ZMP allows it (the plan's min_load_share), else the most.
    assert np.all(share >= np.minimum(floor, plan.min_load_share) - 1e-9)
    tangential = np.hypot(contacts.forces[:, :, 0], contacts.forces[:, :, 1])
    ratio = np.where(stance, tangential / np.where(stance, normal, 1.0), 0.0)
    # Each foot at most the total ratio (<= mu_plan), plus what the yaw moment's forces add.
    assert ratio.max() <= planner.config.nlp.mu_plan
    assert ratio.max() > 0.05  # a real sideways force


def test_the_torques_are_inverse_dynamics_minus_the_feet_jacobians(planned) -> None:
    planner, plan, _ = planned
    robot = planner.robot
    contacts = planned_contacts(robot, plan, planner.config.nlp.min_foot_load, points=True)
    model, data = robot.model, robot.model.createData()
    motion = plan.trajectory
    assert len(contacts.torques) == len(motion.q) == len(plan.trajectory_stance)
    worst = 0.0
    for q, v, a, forces, torques in zip(
        motion.q, motion.v, motion.a, contacts.forces, contacts.torques
    ):
        expected = pin.rnea(model, data, q, v, a).copy()
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        for frame, force in zip(robot.foot_frame_ids, forces):
            jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
            expected -= jacobian.T @ force
        # The base rows vanish: the contact forces carry the whole motion.
        assert np.abs(expected[:6]).max() < 1e-8 * robot.total_mass * 9.81
        worst = max(worst, np.abs(expected[6:] - torques).max())
    assert worst < 1e-9


def test_a_uniform_trajectorys_efforts_walk_the_plant() -> None:
    """With uniform points the trajectory carries the planned torques as efforts (the planner
    node's joint_trajectory): the plant, feeding them forward, walks the cycle cleanly."""
    base = planner_for("default")
    planner = Planner(replace(base.config, trajectory_points="uniform"), robot=base.robot)
    robot = planner.robot
    plan = planner.plan(StepCommand(*robot.default_command), GaitState.standing(robot))
    torques = planned_contacts(robot, plan, points=True).torques
    motion, iq, iv = plan.trajectory, robot.joint_q_indices(), robot.joint_v_indices()
    target = JointTrajectoryTarget(
        motion.time, robot.joint_names, motion.q[:, iq], motion.v[:, iv], motion.a[:, iv], torques
    )
    report = PlantSimulator(robot, PlantConfig()).run(
        target, ContactSchedule.from_samples(plan.samples), motion.q[0], motion.v[0]
    )
    problems = [e for e in report.events if e.kind in (EventKind.TIP, EventKind.SLIP)]
    assert report.status == "ok" and not problems, problems
    assert report.q[-1, 0] - motion.q[0, 0] == pytest.approx(robot.default_command[0], rel=0.01)
