"""A plan's contact forces and joint torques: the ground forces that carry its whole-body motion,
spread over the stance feet, and the torques that go with them (inverse dynamics minus the feet's
J^T f), what a torque-controlled robot would feed forward.

The forces are ``sim.feedforward.motion_contact_wrenches``': the motion's contact wrench (the
base rows of its inverse dynamics) put through its centre of pressure (the ZMP) with load shares
of at least ``max(min_foot_load, LOAD_FLOOR)`` where the ZMP allows it (the plan's
``min_foot_load`` rows make it allow at least that), every foot with the same friction ratio
(the total one, which the plan's ``friction`` rows bound by mu_plan), the moment about the
vertical by tangential forces in proportion to each foot's load; they reproduce the wrench to
rounding.  About 0.1 ms per sample (pinocchio's RNEA and Jacobians), so computed for the samples
asked for only.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..model.robot_model import RobotModel
from ..sim.feedforward import motion_contact_wrenches
from ..sim.wrench_distribution import LOAD_FLOOR
from .planner import GaitPlan


class PlannedContacts(NamedTuple):
    """forces [N] (N x 4 x 3, world axes, ground on robot; zero for swing feet) and torques
    [N m] (N x 12, joint order) at N samples."""

    forces: np.ndarray
    torques: np.ndarray


def planned_contacts(
    robot: RobotModel, plan: GaitPlan, min_foot_load: float = 0.0, points: bool = False
) -> PlannedContacts:
    """At the plan's output samples (``plan.motion``), or with points=True at its joint
    trajectory's points (``plan.trajectory``, whose torques are the trajectory's efforts, its
    forces the ones those efforts carry)."""
    if not plan.success:
        raise ValueError(f"plan: only a successful plan has contact forces ({plan.reason})")
    motion, stance = (
        (plan.trajectory, plan.trajectory_stance) if points else (plan.motion, plan.samples.stance)
    )
    loaded = np.asarray(stance, dtype=bool).copy()
    if points:
        # Interpolated linearly between points (the trajectory's efforts), a foot's load is shed
        # over the interval before its liftoff and taken up over the one after its touchdown:
        # only points where it and both neighbours are in stance load it (the trajectory has
        # points on both sides of every contact switch, so these intervals are short).
        loaded[1:] &= stance[:-1]
        loaded[:-1] &= stance[1:]
    torques, forces = motion_contact_wrenches(
        robot, motion.q, motion.v, motion.a, loaded, floor=max(min_foot_load, LOAD_FLOOR)
    )
    return PlannedContacts(forces, torques)
