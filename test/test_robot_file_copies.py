"""A robot is one file: copies of the shipped robot files, edited, loaded by path and planned.

Each test copies config/robots/<name>.yaml to a temporary folder, edits the text (a new name and
one physical change), plans the robot's reference command with
``Planner(PlannerConfig(robot=str(path)))`` and checks that the edit reached the plan.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from planning_fixtures import DEFAULT_COMMAND, SOLO12_COMMAND, reference_plan
from quad_gait_planner.evaluation.robot_walks import walk
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.robot_file import ROBOTS_DIR
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.planner import Planner, PlannerConfig


def _edited_copy(name: str, folder: Path, new_name: str, *replacements: tuple[str, str]) -> Path:
    """config/robots/<name>.yaml copied to folder/<new_name>.yaml, renamed and edited."""
    path = folder / f"{new_name}.yaml"
    shutil.copyfile(ROBOTS_DIR / f"{name}.yaml", path)
    text = path.read_text()
    for old, new in ((f"name: {name}\n", f"name: {new_name}\n"), *replacements):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path.write_text(text)
    return path


def test_default_copy_with_narrower_hips(tmp_path: Path) -> None:
    # Hip abduction limited to +-0.4 rad instead of +-0.6: the reference plan swings it past 0.4.
    original = reference_plan("default")
    haa = slice(7, 19, 3)
    assert np.abs(original.motion.q[:, haa]).max() > 0.42
    path = _edited_copy(
        "default",
        tmp_path,
        "narrow_hips",
        ("[-0.6, -1.7, -2.8]", "[-0.4, -1.7, -2.8]"),
        ("[0.6, 1.7, -0.05]", "[0.4, 1.7, -0.05]"),
        ("[-0.6, -1.7, 0.05]", "[-0.4, -1.7, 0.05]"),
        ("[0.6, 1.7, 2.8]", "[0.4, 1.7, 2.8]"),
    )
    planner = Planner(PlannerConfig(robot=str(path)))
    robot = planner.robot
    assert robot.name == "narrow_hips"
    np.testing.assert_array_equal(robot.upper_limit[::3], np.full(4, 0.4))
    np.testing.assert_array_equal(robot.lower_limit[::3], np.full(4, -0.4))
    plan = planner.plan(DEFAULT_COMMAND, GaitState.standing(robot))
    assert plan.success, plan.reason
    assert np.abs(plan.motion.q[:, haa]).max() <= 0.4 + 1e-6
    assert plan.per != pytest.approx(original.per, abs=1e-6)


def test_solo12_copy_with_a_crouched_standing_pose(tmp_path: Path) -> None:
    # The standing pose from explicit joint angles instead of the SRDF's: knees bent further
    # (hfe 0.9, kfe 1.8 rad instead of 0.8, 1.6), so the base stands lower.
    original = reference_plan("solo12")
    crouched = (
        "joints: {lf: [0.1, 0.9, -1.8], rf: [-0.1, 0.9, -1.8], lh: [0.1, -0.9, 1.8], "
        "rh: [-0.1, -0.9, 1.8]}"
    )
    path = _edited_copy("solo12", tmp_path, "solo12_crouched", ("reference: standing", crouched))
    planner = Planner(PlannerConfig(robot=str(path)))
    robot = planner.robot
    assert robot.name == "solo12_crouched"
    np.testing.assert_array_equal(
        robot.q_standing[7:], [0.1, 0.9, -1.8, -0.1, 0.9, -1.8, 0.1, -0.9, 1.8, -0.1, -0.9, 1.8]
    )
    standing_height = original.motion.q[0, 2]
    assert robot.q_standing[2] < standing_height - 0.02  # lower by about 24 mm
    plan = planner.plan(SOLO12_COMMAND, GaitState.standing(robot))
    assert plan.success, plan.reason
    # The plan walks at the new standing height (the crawl keeps the base height).
    np.testing.assert_allclose(plan.motion.q[:, 2], robot.q_standing[2], atol=1e-9)
    assert plan.per != pytest.approx(original.per, abs=1e-6)


def test_a_new_robot_made_as_the_readme_says_plans_and_walks(tmp_path: Path) -> None:
    """README "Add a robot": solo12.yaml copied, renamed, pointed at another URDF (A1's), its
    legs left to the loader, the URDF's own limits kept, its foot radius and a default command
    set; it plans and walks 3 cycles in the plant with no tip, slip or fall."""
    text = (ROBOTS_DIR / "solo12.yaml").read_text()
    kept = []
    for line in text.splitlines():
        if line.startswith(("lower_limit:", "upper_limit:", "effort_limit:", "velocity_limit:")):
            continue  # 5. only what the URDF lacks: A1's URDF has real limits
        if line.startswith(("legs:", "  lf:", "  rf:", "  lh:", "  rh:")):
            continue  # 3. the loader finds A1's FL/FR/RL/RR joints and feet by their names
        kept.append(line)
    text = "\n".join(kept) + "\n"
    for old, new in (
        ("name: solo12\n", "name: my_a1\n"),
        ("example_robot_data: solo12", "example_robot_data: a1"),
        ("foot_radius: 0.0\n", "foot_radius: 0.02\n"),
        (
            "command: {length: 0.1, height: 0.03, speed: 0.03}",
            "command: {length: 0.14, " "height: 0.03, speed: 0.035}",
        ),
    ):
        assert text.count(old) == 1, old
        text = text.replace(old, new)
    path = tmp_path / "my_a1.yaml"
    path.write_text(text)
    planner = Planner(PlannerConfig(robot=str(path)))
    robot = planner.robot
    assert robot.name == "my_a1" and robot.joint_names[:3] == (
        "FL_hip_joint",
        "FL_thigh_joint",
        "FL_calf_joint",
    )
    shipped = load_robot("a1")
    np.testing.assert_array_equal(robot.upper_limit, shipped.upper_limit)
    np.testing.assert_allclose(robot.q_standing, shipped.q_standing, atol=1e-12)
    result = walk(planner, StepCommand(*robot.default_command), cycles=3)
    assert not result.refused, result.plans[-1].reason
    assert (result.tips, result.slips, result.falls, result.status) == (0, 0, 0, "ok")
    assert abs(result.distance_error) <= 0.1
