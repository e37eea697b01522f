"""A GaitPlan as JSON (the schema in the README) and as a plot of its ZMP route."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..gait.crawl import gait_parameters
from .contact_forces import planned_contacts
from .planner import GaitPlan
from ..model.robot_model import RobotModel
from ..model.robot_file import LEG_NAMES


def _polygon_at(plan: GaitPlan, k: int) -> list[list[float]]:
    """Vertices (counter-clockwise, x y [m]) of the support polygon at sample k."""
    return plan.samples.support_polygon(k).vertices.tolist()


def _polygons(plan: GaitPlan) -> list[list[list[float]]]:
    return [_polygon_at(plan, k) for k in range(len(plan.samples.time))]


def cycle_to_dict(plan: GaitPlan, robot: RobotModel, min_foot_load: float = 0.0) -> dict[str, Any]:
    """One cycle's plan as plain JSON types (SI units, world frame, quaternion x y z w; times
    from the start of the first cycle of the chain); its contact forces and joint torques by
    ``contact_forces.planned_contacts`` with ``min_foot_load``."""
    result: dict[str, Any] = {
        "success": plan.success,
        "reason": plan.reason,
        "solver": {
            "status": plan.solver_status,
            "iterations": plan.iterations,
            "solve_time": plan.solve_time,
        },
        "max_feasible_speed": plan.max_feasible_speed,
    }
    if not plan.success:
        return result
    previous_yh = abs(
        float(plan.start_state.body_position[1] - np.mean(plan.start_state.feet[:, 1]))
    )
    table = gait_parameters(plan.command, plan.per, plan.yh, previous_yh)
    motion, samples = plan.motion, plan.samples
    joints_q, joints_v = robot.joint_q_indices(), robot.joint_v_indices()
    contacts = planned_contacts(robot, plan, min_foot_load)
    result.update(
        {
            "start_time": float(motion.time[0]),
            "parameters": {
                "per": plan.per,
                "yh": plan.yh,
                "step_duration": plan.step_duration,
                "table2_first_step": table.__dict__,
            },
            "min_margin": plan.min_margin,
            "recheck_margin": plan.recheck_margin,
            "min_load_share": plan.min_load_share,
            "samples": {
                "time": motion.time.tolist(),
                "base_position": motion.q[:, :3].tolist(),
                "base_quaternion": motion.q[:, 3:7].tolist(),
                "joint_positions": motion.q[:, joints_q].tolist(),
                "joint_velocities": motion.v[:, joints_v].tolist(),
                "joint_accelerations": motion.a[:, joints_v].tolist(),
                "stance": samples.stance.tolist(),
                "foot_positions": samples.foot_position.tolist(),
                "contact_forces": contacts.forces.tolist(),
                "joint_torques": contacts.torques.tolist(),
                "zmp": plan.zmp.tolist(),
                "support_polygon": _polygons(plan),
                "margin": plan.margin.tolist(),
            },
        }
    )
    return result


def walk_to_dict(
    plans: list[GaitPlan], robot: RobotModel, min_foot_load: float = 0.0
) -> dict[str, Any]:
    """Consecutive cycles of one command as one document: what was planned, the outcome (the
    last cycle's reason), and ``cycles`` in order, each starting where the one before ended (its
    first sample repeats the previous cycle's last, at the same time)."""
    command = plans[0].command
    return {
        "robot": robot.name,
        "sequence": plans[0].sequence,
        "command": {
            "length": command.length,
            "height": command.height,
            "speed": command.speed,
            "lateral": command.lateral,
            "turn": command.turn,
        },
        "success": all(plan.success for plan in plans),
        "reason": plans[-1].reason,
        "joint_names": list(robot.joint_names),
        "leg_names": list(LEG_NAMES),
        "cycles": [cycle_to_dict(plan, robot, min_foot_load) for plan in plans],
    }


def write_json(
    plans: list[GaitPlan], robot: RobotModel, path: Path, min_foot_load: float = 0.0
) -> None:
    """Write the cycles' JSON document to ``path`` (its folder made as needed)."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(walk_to_dict(plans, robot, min_foot_load), indent=1))


def draw_route(axes, plans: list[GaitPlan]) -> None:
    """Top view on matplotlib ``axes``: each phase's support polygon, the planned ZMP and the
    body's path of every successful plan, labelled, in metres, equal aspect."""
    for plan in plans:
        if not plan.success:
            continue
        samples = plan.samples
        seen = set()
        for k in range(len(samples.time)):
            key = (samples.step[k], samples.phase[k])
            if key in seen:
                continue
            seen.add(key)
            vertices = np.array(_polygon_at(plan, k))
            closed = np.vstack([vertices, vertices[:1]])
            axes.plot(closed[:, 0], closed[:, 1], color="tab:blue", alpha=0.35, lw=1)
        axes.plot(plan.zmp[:, 0], plan.zmp[:, 1], color="tab:red", lw=1.5)
        axes.plot(
            samples.body_position[:, 0], samples.body_position[:, 1], color="k", lw=1, ls="--"
        )
        if samples.body_yaw is not None and np.any(samples.body_yaw[:, 0] != 0.0):
            every = slice(None, None, max(1, len(samples.time) // 8))
            yaw = samples.body_yaw[every, 0]
            axes.quiver(
                samples.body_position[every, 0],
                samples.body_position[every, 1],
                np.cos(yaw),
                np.sin(yaw),
                color="k",
                width=0.003,
            )
    axes.plot([], [], color="tab:blue", label="support polygons")
    axes.plot([], [], color="tab:red", label="planned ZMP (exact multibody)")
    axes.plot([], [], color="k", ls="--", label="body COM path")
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_aspect("equal")


def plot_plan(plans: list[GaitPlan], path: Path, title: str = "") -> None:
    """ZMP route over the support polygons (top view) and the margin over time, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (top, bottom) = plt.subplots(
        2, 1, figsize=(9, 9), gridspec_kw={"height_ratios": [2, 1]}
    )
    draw_route(top, plans)
    for plan in plans:
        if plan.success:
            bottom.plot(plan.samples.time, plan.margin * 1000.0, color="tab:red")
    top.legend(loc="upper left", fontsize=8)
    top.set_title(title)
    bottom.axhline(0.0, color="k", lw=0.8)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("ZMP margin [mm]")
    figure.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)
