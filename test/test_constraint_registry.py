"""The constraint registry (``constraints``): a family added as one record, without touching the
NLP or the planner, is built into the symbolic model, the NLP, the 1 kHz re-check and the failure
reasons.

Two toy families: a knee-flexion limit (|knee angle| <= limit [rad], a ``SoftMinimum`` family in
the NLP), which the lateral sway moves, and a minimum base height (``RecheckOnly``: the body stays
at the start state's height whatever the gait, so no solve could raise it).  Both are registered
in every planner here, so the changed model compiles once; only their bounds, which live in
their rows, differ.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planning_fixtures import DEFAULT_COMMAND, planner_for, reference_plan, standing
from quad_gait_planner.planning.constraints import (
    FAMILIES,
    REGISTRY,
    ConstraintFamily,
    RecheckOnly,
    SoftMinimum,
    check_families,
    families_named,
    stack_rows,
)
from quad_gait_planner.planning.nlp import GaitNlp, NlpOptions
from quad_gait_planner.planning.planner import Planner, PlannerConfig


def _knee_angles(s):
    return s.joints[2::3]


def _base_height(s):
    return s.body_p[2:3]


def knee_flexion(limit: float) -> ConstraintFamily:
    """|knee angle| <= limit [rad] on every leg: 8 rows (limit - q, q + limit)."""
    return ConstraintFamily(
        "knee_flexion",
        8,
        "rad",
        0.05,
        SoftMinimum(300.0),
        _knee_angles,
        lambda knees, context: stack_rows(limit - knees, knees + limit),
        "the knee of leg {row} bends {amount:.4f} {unit} past its flexion limit",
        lambda robot: list(robot.leg_names) * 2,
    )


def base_height(minimum: float) -> ConstraintFamily:
    """The body's height above the ground >= minimum [m]."""
    return ConstraintFamily(
        "base_height",
        1,
        "m",
        0.01,
        RecheckOnly(),
        _base_height,
        lambda height, context: height - minimum,
        "the body is {amount:.4f} {unit} below its minimum height",
    )


def planner_with(
    knee_limit: float, minimum_height: float, min_foot_load: float | None = None
) -> Planner:
    """A planner of the default robot with both toy families added to the shipped ones."""
    families = FAMILIES + (knee_flexion(knee_limit), base_height(minimum_height))
    return Planner(
        PlannerConfig(nlp=replace(NlpOptions(), families=families, min_foot_load=min_foot_load)),
        robot=planner_for("default").robot,
    )


def _largest_knee_angle(planner: Planner, plan) -> float:
    """max |knee angle| [rad] of a plan over its cycle at 1 kHz."""
    _, motion, _, _ = planner.evaluate(
        plan.command, standing("default"), plan.per, plan.yh, 1000.0
    )
    return float(np.abs(motion.q[:, planner.robot.joint_q_indices()[2::3]]).max())


@pytest.fixture(scope="module")
def reference():
    plan = reference_plan("default")
    assert plan.success, plan.reason
    return plan


def test_loose_bounds_leave_the_answer_unchanged(reference) -> None:
    planner = planner_with(knee_limit=np.pi, minimum_height=0.0)
    plan = planner.plan(DEFAULT_COMMAND, standing("default"))
    assert plan.success, plan.reason
    assert plan.per == pytest.approx(reference.per, abs=1e-7)
    assert plan.yh == pytest.approx(reference.yh, abs=1e-7)
    assert plan.recheck_margin == pytest.approx(reference.recheck_margin, abs=1e-7)
    # The toy families are in the NLP (the knee) and in the re-check (both), with their slack.
    nlp = planner.nlp(DEFAULT_COMMAND.step_duration)
    result = nlp.solve(
        DEFAULT_COMMAND, standing("default"), planner.config.nlp.zmp_margin, plan.warm_start
    )
    assert (
        result.constraints["knee_flexion"].min() > 0.0 and "base_height" not in result.constraints
    )
    dense = planner.recheck.cycle(DEFAULT_COMMAND, standing("default"), plan.per, plan.yh, 1000.0)
    np.testing.assert_array_equal(
        dense.quantities["base_height"][:, 0], dense.samples.body_position[:, 2]
    )


def test_a_binding_knee_limit_moves_the_gait_and_holds_at_every_dense_sample() -> None:
    """Just below the reference plan's largest knee angle, the limit binds: the gait changes (and
    loses margin, since the reference maximised it without the limit), and the knees stay within
    the limit at every 1 kHz sample, not only at the NLP's 50 Hz samples.  Without foot-load
    rows: at the default robot's 7 % its knees have no room left."""
    free = planner_with(knee_limit=10.0, minimum_height=0.0, min_foot_load=0.0)
    reference = free.plan(DEFAULT_COMMAND, standing("default"))
    largest = _largest_knee_angle(free, reference)
    limit = largest - 0.002
    planner = planner_with(knee_limit=limit, minimum_height=0.0, min_foot_load=0.0)
    plan = planner.plan(DEFAULT_COMMAND, standing("default"))
    assert plan.success, plan.reason
    assert _largest_knee_angle(planner, plan) <= limit + 1e-6
    assert abs(plan.yh - reference.yh) > 1e-4 or abs(plan.per - reference.per) > 1e-4
    assert plan.min_margin < reference.min_margin - 1e-4
    assert plan.recheck_margin >= planner.config.nlp.zmp_margin - 1e-4


def test_a_height_no_gait_reaches_fails_with_a_reason_naming_the_family() -> None:
    """A minimum base height above the start state's: every gait keeps the body at that height,
    so the plan fails at the re-check, and the reason names the toy family and the shortfall."""
    state = standing("default")
    shortfall = 0.01
    planner = planner_with(
        knee_limit=np.pi, minimum_height=float(state.body_position[2]) + shortfall
    )
    plan = planner.plan(DEFAULT_COMMAND, state)
    assert not plan.success
    assert plan.reason.startswith(
        "infeasible at the 1000 Hz re-check: base_height: the body is "
        f"{shortfall:.4f} m below its minimum height at t = "
    ), plan.reason
    assert plan.motion is None and plan.end_state is None


def test_families_are_switched_by_name_and_checked() -> None:
    assert families_named(*REGISTRY) == FAMILIES
    without_knees = families_named("zmp", "joint_limits", "reach", "swing_clearance")
    assert [family.name for family in without_knees] == [
        "zmp",
        "joint_limits",
        "reach",
        "swing_clearance",
    ]
    with pytest.raises(ValueError, match="unknown constraint families"):
        families_named("zmp", "knee")
    with pytest.raises(ValueError, match="first family must be the ZMP"):
        check_families(FAMILIES[1:])
    with pytest.raises(ValueError, match="distinct"):
        check_families(FAMILIES + (FAMILIES[1],))
    with pytest.raises(ValueError, match="SoftMinimum"):
        check_families(families_named("zmp", "swing_clearance"))
    with pytest.raises(ValueError, match="rows_per_sample"):
        check_families(FAMILIES + (replace(knee_flexion(1.0), rows_per_sample=0),))


def test_a_family_left_out_is_neither_in_the_nlp_nor_in_the_recheck() -> None:
    """Without the knee clearance the NLP has no such rows, and the answer still meets the rest."""
    robot = planner_for("default").robot
    options = replace(
        NlpOptions(), families=families_named("zmp", "joint_limits", "reach", "swing_clearance")
    )
    planner = Planner(PlannerConfig(nlp=options), robot=robot)
    plan = planner.plan(DEFAULT_COMMAND, standing("default"))
    assert plan.success, plan.reason
    nlp = planner.nlp(DEFAULT_COMMAND.step_duration)
    loads = ["foot_load"] if planner.config.nlp.min_foot_load > 0.0 else []
    assert list(nlp.families) == ["zmp", "joint_limits", "reach", "swing_clearance"] + loads
    result = nlp.solve(DEFAULT_COMMAND, standing("default"), options.zmp_margin, plan.warm_start)
    assert set(result.constraints) == {"zmp", "joint_limits", "reach"} | set(loads)
    dense = planner.recheck.cycle(DEFAULT_COMMAND, standing("default"), plan.per, plan.yh, 1000.0)
    assert "knee_clearance" not in dense.quantities


def test_a_rows_function_of_the_wrong_size_is_refused() -> None:
    """rows_per_sample is checked against what the family's rows give when the NLP is built."""
    planner = planner_for("default")
    wrong = replace(knee_flexion(1.0), rows_per_sample=4)
    with pytest.raises(ValueError, match="knee_flexion.*rows per sample"):
        GaitNlp(
            planner.robot,
            planner.geometries,
            "B",
            1.0,
            replace(NlpOptions(), families=FAMILIES + (wrong, base_height(0.0))),
        )
