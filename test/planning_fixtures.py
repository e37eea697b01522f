"""Shared, cached planners and plans for the planning-layer tests.

pytest loads only ``conftest.py`` by itself, so the test modules import these helpers and wrap
them in module-scoped fixtures.  The caches below live as long as the test session (this module
is imported once), so every test module shares one Planner per (robot, sequence) and one plan
per (robot, command): the first Planner of a robot compiles C code (cached on disk afterwards)
and the first plan of a step-duration class builds its NLP (~3 s), so they must not be rebuilt
per test.  Everything returned here is shared: tests must treat it as read-only.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pinocchio as pin

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.planner import GaitPlan, Planner, PlannerConfig
from quad_gait_planner.gait.support_polygon import SupportPolygon

DEFAULT_COMMAND = StepCommand(0.2, 0.05, 0.05)
"""The default robot's reference command: length [m], height [m], speed [m/s] (T = 1 s)."""

SOLO12_COMMAND = StepCommand(0.12, 0.04, 0.03)
"""A feasible command for Solo-12 (T = 1 s)."""

COMMANDS = {"default": DEFAULT_COMMAND, "solo12": SOLO12_COMMAND}

INFEASIBLE_COMMAND = StepCommand(0.2, 0.05, 0.2)
"""Too fast for the default robot at the default margin (T = 0.25 s)."""


@lru_cache(maxsize=None)
def shipped_robot(name: str):
    """A shipped robot's model, loaded once per test session (a URDF robot's load reads its
    meshes through example-robot-data: 1-4 s)."""
    return load_robot(name)


@lru_cache(maxsize=None)
def planner_for(robot: str = "default", sequence: str = "B") -> Planner:
    """The shared Planner of a robot and sequence (the robot model is shared across sequences)."""
    if sequence == "B":
        return Planner(PlannerConfig(robot=robot), robot=shipped_robot(robot))
    return Planner(PlannerConfig(robot=robot, sequence=sequence), robot=planner_for(robot).robot)


@lru_cache(maxsize=None)
def standing(robot: str = "default") -> GaitState:
    return GaitState.standing(planner_for(robot).robot)


@lru_cache(maxsize=None)
def reference_plan(robot: str = "default", sequence: str = "B") -> GaitPlan:
    """One cycle from standing at the robot's reference command, without a warm start."""
    return planner_for(robot, sequence).plan(COMMANDS[robot], standing(robot))


@lru_cache(maxsize=None)
def chained_plans(robot: str = "default", cycles: int = 3) -> tuple[GaitPlan, ...]:
    """``cycles`` consecutive cycles of the reference command, each warm-started from the last."""
    planner, state, warm, plans = planner_for(robot), standing(robot), None, []
    for _ in range(cycles):
        plan = planner.plan(COMMANDS[robot], state, warm)
        plans.append(plan)
        if not plan.success:
            break
        state, warm = plan.end_state, plan.warm_start
    return tuple(plans)


def support_margins(samples, zmp: np.ndarray) -> np.ndarray:
    """Signed distance [m] of each ZMP sample to the support polygon of that sample's stance
    feet (independent of the planner: one SupportPolygon per sample)."""
    return np.array(
        [
            SupportPolygon.from_points(
                samples.foot_position[k][samples.stance[k]][:, :2]
            ).signed_distance(zmp[k])
            for k in range(len(zmp))
        ]
    )


def knee_heights(robot, q: np.ndarray) -> np.ndarray:
    """World z [m] of every knee joint (the kfe joint's placement) at configuration q (nq)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    return np.array([data.oMi[ids[2]].translation[2] for ids in robot.leg_joint_ids])
