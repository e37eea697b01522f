"""Planner.plan end to end: validation, solve, the 1 kHz re-check (redone here independently
with pinocchio), chained cycles, Solo-12, infeasible commands with the largest feasible speed,
bad commands rejected before any solve, configuration errors, and the three sequences.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from planning_fixtures import (
    COMMANDS,
    DEFAULT_COMMAND,
    INFEASIBLE_COMMAND,
    chained_plans,
    planner_for,
    reference_plan,
    standing,
    support_margins,
)
from quad_gait_planner.gait.crawl import (
    SEQUENCES,
    SampledCycle,
    StepCommand,
    cycle_segments,
    end_state,
    sample_cycle,
)
from quad_gait_planner.gait.motion import sampled_motion
from quad_gait_planner.planning.plan_io import walk_to_dict
from quad_gait_planner.planning.command_checks import CommandError
from quad_gait_planner.planning.nlp import NlpOptions
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.gait.support_polygon import SupportPolygon
from quad_gait_planner.gait.zmp import zmp_trajectory

TOL = 1e-9


def _margin() -> float:
    return planner_for("default").config.nlp.zmp_margin


@pytest.fixture(scope="module")
def plan():
    plan = reference_plan("default")
    assert plan.success, plan.reason
    return plan


@pytest.fixture(scope="module")
def pinocchio_recheck(plan):
    """The plan's cycle at 1 kHz, redone without the planner's compiled model: gait samples ->
    whole_body_motion (pinocchio IK rates) -> zmp_trajectory -> SupportPolygon.signed_distance."""
    planner = planner_for("default")
    state = standing("default")
    sampled = sample_cycle(
        cycle_segments(DEFAULT_COMMAND, state, "B", plan.per, plan.yh), state.time, 1000.0
    )
    motion = sampled_motion(planner.robot, planner.geometries, sampled)
    zmp = zmp_trajectory(planner.robot, motion.q, motion.v, motion.a)
    return sampled, motion, zmp, support_margins(sampled, zmp)


# --- the default command -------------------------------------------------------------------------
def test_default_command_solves(plan) -> None:
    options = planner_for("default").config.nlp
    assert plan.reason == "ok" and plan.solver_status == "Solve_Succeeded"
    assert options.per_bounds[0] <= plan.per <= options.per_bounds[1]
    assert 0.1 <= plan.per <= 0.9 and plan.yh >= 0.0
    assert plan.step_duration == pytest.approx(DEFAULT_COMMAND.step_duration)
    assert plan.min_margin >= options.zmp_margin
    assert plan.recheck_margin >= options.zmp_margin - 1e-4
    assert plan.iterations > 0 and plan.solve_time > 0.0
    assert plan.max_feasible_speed is None


def test_recheck_at_1khz_agrees_with_pinocchio(plan, pinocchio_recheck) -> None:
    sampled, _, zmp, margins = pinocchio_recheck
    assert len(sampled.time) == 4001
    assert margins.min() >= _margin() - 1e-4
    assert abs(margins.min() - plan.recheck_margin) <= 1e-6
    # The planner's own dense evaluation, sample by sample.
    samples, _, dense_zmp, dense_margin = planner_for("default").evaluate(
        DEFAULT_COMMAND, standing("default"), plan.per, plan.yh, 1000.0
    )
    np.testing.assert_allclose(samples.time, sampled.time, atol=1e-12)
    np.testing.assert_allclose(dense_zmp, zmp, rtol=0, atol=TOL)
    np.testing.assert_allclose(dense_margin, margins, rtol=0, atol=TOL)
    assert abs(dense_margin.min() - plan.recheck_margin) <= 1e-6
    # The 1 kHz check finds nothing the 100 Hz NLP samples missed by more than 0.1 mm.
    assert plan.min_margin - margins.min() <= 1e-4


def test_plan_output_is_the_dense_motion_at_the_output_rate(plan, pinocchio_recheck) -> None:
    sampled, motion, zmp, margins = pinocchio_recheck
    step = int(round(1000.0 / planner_for("default").config.output_rate))
    keep = np.arange(0, len(sampled.time), step)
    assert len(plan.samples.time) == len(keep) == 401
    np.testing.assert_allclose(plan.samples.time, sampled.time[keep], atol=1e-12)
    np.testing.assert_allclose(plan.samples.foot_position, sampled.foot_position[keep], atol=TOL)
    for field in ("q", "v", "a"):
        reference = getattr(motion, field)[keep]
        np.testing.assert_allclose(
            getattr(plan.motion, field),
            reference,
            rtol=0,
            atol=TOL * max(1.0, np.abs(reference).max()),
            err_msg=field,
        )
    np.testing.assert_allclose(plan.zmp, zmp[keep], atol=TOL)
    np.testing.assert_allclose(plan.margin, margins[keep], atol=TOL)
    expected_end = end_state(DEFAULT_COMMAND, standing("default"), "B", plan.per, plan.yh)
    np.testing.assert_allclose(plan.end_state.body_position, expected_end.body_position, atol=TOL)
    np.testing.assert_allclose(plan.end_state.feet, expected_end.feet, atol=TOL)
    assert plan.start_state is standing("default")


def test_warm_start_gives_the_same_plan_in_fewer_iterations(plan) -> None:
    warm = planner_for("default").plan(DEFAULT_COMMAND, standing("default"), plan.warm_start)
    assert warm.success
    assert warm.per == pytest.approx(plan.per, abs=1e-6)
    assert warm.yh == pytest.approx(plan.yh, abs=1e-6)
    assert warm.recheck_margin == pytest.approx(plan.recheck_margin, abs=1e-6)
    assert warm.iterations < plan.iterations


# --- chained cycles ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ("default", "solo12"))
def test_chained_cycles_are_continuous(name) -> None:
    plans = chained_plans(name, 3)
    assert len(plans) == 3 and all(p.success for p in plans), [p.reason for p in plans]
    command = COMMANDS[name]
    for k, (before, after) in enumerate(zip(plans[:-1], plans[1:])):
        assert after.start_state is before.end_state
        assert after.start_state.time == pytest.approx(4 * command.step_duration * (k + 1))
        # The last output sample of cycle k (its end) is the first of cycle k + 1: C2 key points
        # and the same joint motion.
        a, b = before.samples, after.samples
        assert a.time[-1] == pytest.approx(b.time[0], abs=1e-12)
        for field in (
            "body_position",
            "body_velocity",
            "body_acceleration",
            "foot_position",
            "foot_velocity",
            "foot_acceleration",
        ):
            np.testing.assert_allclose(
                getattr(a, field)[-1], getattr(b, field)[0], atol=TOL, err_msg=field
            )
        for field in ("q", "v", "a"):
            left, right = getattr(before.motion, field)[-1], getattr(after.motion, field)[0]
            np.testing.assert_allclose(
                left, right, atol=TOL * max(1.0, np.abs(left).max()), err_msg=field
            )
        np.testing.assert_allclose(
            after.samples.body_position[-1, 0] - before.samples.body_position[-1, 0],
            command.length,
            atol=TOL,
        )
        # Warm-started from the previous cycle: fewer iterations than the cold first cycle.
        assert after.iterations < plans[0].iterations


def test_solo12_plans_with_its_urdf_joint_names() -> None:
    plan = reference_plan("solo12")
    assert plan.success, plan.reason
    planner = planner_for("solo12")
    assert plan.min_margin >= planner.config.nlp.zmp_margin
    assert plan.recheck_margin >= planner.config.nlp.zmp_margin - 1e-4
    model = planner.robot.model
    urdf_names = [model.names[j] for leg in planner.robot.leg_joint_ids for j in leg]
    assert urdf_names[:3] == ["FL_HAA", "FL_HFE", "FL_KFE"]
    document = walk_to_dict([plan], planner.robot)
    assert document["joint_names"] == urdf_names
    assert document["robot"] == planner.robot.name
    assert np.array(document["cycles"][0]["samples"]["joint_positions"]).shape == (
        len(plan.samples.time),
        12,
    )


# --- an infeasible command -----------------------------------------------------------------------
REASON = re.compile(
    r"zmp: the ZMP is (?P<amount>\d+\.\d+) m short of the (?P<margin>\d+\.\d+) m margin "
    r"at t = (?P<time>\d+\.\d+) s \(step (?P<step>\d), phase (?P<phase>\d)"
)
ANY_REASON = re.compile(
    r"infeasible: (?P<family>\w+): .+ at t = \d+\.\d+ s \(step \d, phase \d.*; "
    r"(the largest feasible speed at this length and height is \d+\.\d+ m/s|no speed down)"
)


@pytest.fixture(scope="module")
def infeasible():
    return planner_for("default").plan(INFEASIBLE_COMMAND, standing("default"))


def test_infeasible_command_names_zmp_time_step_phase_and_amount(infeasible) -> None:
    assert not infeasible.success
    assert infeasible.reason.startswith("infeasible")
    match = REASON.search(infeasible.reason)
    assert match, infeasible.reason
    assert float(match["amount"]) > 0.0
    assert float(match["margin"]) == pytest.approx(_margin())
    step, phase, t = int(match["step"]), int(match["phase"]), float(match["time"])
    assert 1 <= step <= 4 and 1 <= phase <= 3
    # The time lies in the named step and phase of the returned (infeasible) parameters.
    segment = cycle_segments(
        INFEASIBLE_COMMAND, standing("default"), "B", infeasible.per, infeasible.yh
    )[3 * (step - 1) + phase - 1]
    assert (
        float(segment.start) - 1e-3 <= t <= float(segment.start) + float(segment.duration) + 1e-3
    )
    assert (
        infeasible.samples is None and infeasible.motion is None and infeasible.end_state is None
    )
    assert infeasible.iterations > 0


def test_a_solve_stopped_far_off_is_not_the_reason(monkeypatch) -> None:
    # A solve that ends at its iteration limit far from any sensible point (as a warm start can
    # make it, NaN rows and all): the reason is still the binding constraint, the ZMP margin.
    planner = Planner(PlannerConfig(nlp=replace(NlpOptions(), zmp_margin=0.06)))
    nlp = planner.nlp(1.0)
    solve, calls = nlp.solve, []

    def stopped_far_off(*args, **kwargs):
        result = solve(*args, **kwargs)
        calls.append(kwargs.get("initial_guess") is not None)
        if len(calls) > 1:
            return result
        constraints = {name: rows.copy() for name, rows in result.constraints.items()}
        constraints["friction"][3] = -51.9  # a row the diverged point leaves far outside the cone
        return replace(
            result,
            success=False,
            status="Maximum_Iterations_Exceeded",
            **{"constraints": constraints},
        )

    monkeypatch.setattr(nlp, "solve", stopped_far_off)
    plan = planner.plan(StepCommand(0.2, 0.05, 0.05), standing("default"))
    assert not plan.success and REASON.search(plan.reason), plan.reason
    assert "friction" not in plan.reason and calls[-1], calls  # solved again from the search's


def test_max_feasible_speed_is_the_boundary(infeasible) -> None:
    speed = infeasible.max_feasible_speed
    assert isinstance(speed, float) and 0.0 < speed < INFEASIBLE_COMMAND.speed
    assert f"{speed:.4f} m/s" in infeasible.reason
    planner, state = planner_for("default"), standing("default")
    length, height = INFEASIBLE_COMMAND.length, INFEASIBLE_COMMAND.height
    slower = planner.plan(StepCommand(length, height, 0.95 * speed), state)
    assert slower.success, slower.reason
    faster = planner.plan(StepCommand(length, height, 1.3 * speed), state)
    assert not faster.success and re.match(r"infeasible: (zmp|foot_load): ", faster.reason)
    assert faster.max_feasible_speed == pytest.approx(speed, rel=0.05)


def test_a_zmp_peak_the_re_check_finds_without_a_re_solve_is_named_with_its_shortfall() -> None:
    """At 10 Hz the NLP's ZMP samples miss the cycle's lowest margin by more than the re-check's
    1e-4 m: with the margin required just below the sampled optimum and no re-solve allowed, the
    plan fails at the 1 kHz re-check, naming the ZMP, its shortfall there and when."""
    robot = planner_for("default").robot
    sparse = replace(planner_for("default").config.nlp, sample_rate=10.0, min_foot_load=0.0)
    first = Planner(PlannerConfig(nlp=sparse, max_retries=0), robot=robot).plan(
        DEFAULT_COMMAND, standing("default")
    )
    assert first.success, first.reason
    required = first.min_margin - 1e-5
    assert first.recheck_margin < required - 2e-4  # the case exists
    planner = Planner(
        PlannerConfig(nlp=replace(sparse, zmp_margin=required), max_retries=0), robot=robot
    )
    plan = planner.plan(DEFAULT_COMMAND, standing("default"))
    assert not plan.success
    match = re.fullmatch(
        r"infeasible at the 1000 Hz re-check after 0 re-solves: zmp: the ZMP is (\d+\.\d+) m "
        r"short of the (\d+\.\d+) m margin at t = (\d+\.\d+) s",
        plan.reason,
    )
    assert match, plan.reason
    # The required margin does not move the plan-mode optimum: the shortfall is the first plan's.
    assert float(match[1]) == pytest.approx(required - first.recheck_margin, abs=1e-4)
    assert float(match[2]) == pytest.approx(required, abs=1e-3)
    assert 0.0 <= float(match[3]) <= 4 * DEFAULT_COMMAND.step_duration


# --- bad commands --------------------------------------------------------------------------------
BAD_COMMANDS = [
    # (command, field, text that states the limit)
    (StepCommand(math.nan, 0.05, 0.05), "length", "finite"),
    (StepCommand(0.2, math.inf, 0.05), "height", "finite"),
    (StepCommand(0.2, 0.05, -math.inf), "speed", "finite"),
    (StepCommand(-1.0, 0.05, 0.05), "length", "positive"),
    (StepCommand(0.2, -1.0, 0.05), "height", "positive"),
    (StepCommand(0.2, 0.05, 0.0), "speed", "positive"),
    (StepCommand(0.0, 0.05, 0.05), "length", "positive"),
    (StepCommand(1e6, 0.05, 0.05), "length", "largest stride is {max_length}"),
    (StepCommand(0.3, 0.05, 0.05), "length", "largest stride is {max_length}"),
    (StepCommand(0.2, 0.7, 0.05), "height", "largest swing height is"),
    (StepCommand(0.2, 1e6, 0.05), "height", "largest swing height is"),
    (StepCommand(0.2, 0.05, 1.0), "speed", "0.0050-0.2000 m/s"),  # T = 0.05 s: too short
    (StepCommand(0.2, 0.05, 1e-4), "speed", "0.0050-0.2000 m/s"),  # T = 500 s: too long
    (StepCommand(0.2, 0.05, 1e300), "speed", "0.0050-0.2000 m/s"),
    (StepCommand("0.2", 0.05, 0.05), "length", "must be a number, got str"),
    (StepCommand(0.2, True, 0.05), "height", "must be a number, got bool"),
    (StepCommand(0.2, 0.05, None), "speed", "must be a number, got NoneType"),
]


@pytest.mark.parametrize(
    "command, field, limit",
    BAD_COMMANDS,
    ids=[f"{f}-{c.length}-{c.height}-{c.speed}" for c, f, _ in BAD_COMMANDS],
)
def test_bad_commands_are_rejected_before_any_solve(command, field, limit, monkeypatch) -> None:
    planner = planner_for("default")

    def no_solve(*args, **kwargs):
        raise AssertionError("a bad command reached the NLP")

    monkeypatch.setattr(planner, "nlp", no_solve)
    plan = planner.plan(command, standing("default"))
    assert not plan.success
    assert plan.reason.startswith(f"{field}:"), plan.reason
    assert (
        limit.format(max_length=f"{planner.command_checks.max_length:.3f}") in plan.reason
    ), plan.reason
    assert plan.solve_time == 0.0 and plan.iterations == 0
    assert plan.samples is None and plan.end_state is None and plan.max_feasible_speed is None


def test_length_and_height_limits_in_the_reasons_are_tight() -> None:
    """The limits quoted are the validation's own boundaries (reach only: see the report on
    heights between the body and that limit)."""
    planner, state = planner_for("default"), standing("default")
    reason = planner.plan(StepCommand(0.2, 0.7, 0.05), state).reason
    height = float(re.search(r"largest swing height is (\d+\.\d+) m", reason)[1])
    planner.command_checks.validate(StepCommand(0.2, height - 0.002, 0.05), state)
    with pytest.raises(CommandError, match="height"):
        planner.command_checks.validate(StepCommand(0.2, height + 0.002, 0.05), state)
    reason = planner.plan(StepCommand(0.3, 0.05, 0.05), state).reason
    length = float(re.search(r"largest stride is (\d+\.\d+) m", reason)[1])
    assert length == pytest.approx(planner.command_checks.max_length, abs=5e-4)
    planner.command_checks.validate(StepCommand(length - 0.002, 0.01, 0.05), state)
    with pytest.raises(CommandError, match="length"):
        planner.command_checks.validate(StepCommand(length + 0.002, 0.01, 0.05), state)


def test_planner_keeps_working_after_bad_commands(plan) -> None:
    planner = planner_for("default")
    for command, _, _ in BAD_COMMANDS:
        assert not planner.plan(command, standing("default")).success
    again = planner.plan(DEFAULT_COMMAND, standing("default"))
    assert again.success
    assert again.per == pytest.approx(plan.per, abs=1e-9) and again.yh == pytest.approx(
        plan.yh, abs=1e-9
    )


# --- configuration -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes, field",
    [
        ({"sequence": "D"}, "sequence"),
        ({"sequence": "b"}, "sequence"),
        ({"recheck_rate": 1050.0}, "recheck_rate"),
        ({"recheck_rate": 50.0}, "recheck_rate"),
        ({"recheck_rate": 0.0}, "recheck_rate"),
        ({"output_rate": -100.0}, "output_rate"),
        ({"output_rate": 0.0}, "output_rate"),
        ({"recheck_rate": float("nan")}, "recheck_rate"),
        ({"min_step_duration": 20.0}, "min_step_duration"),
        ({"nlp": replace(NlpOptions(), min_foot_load=0.3)}, "min_foot_load"),
        ({"nlp": replace(NlpOptions(), min_foot_load=-0.01)}, "min_foot_load"),
        ({"nlp": replace(NlpOptions(), min_foot_load=float("nan"))}, "min_foot_load"),
    ],
)
def test_planner_config_validation(changes, field) -> None:
    with pytest.raises(ValueError, match=field):
        Planner(PlannerConfig(**changes), robot=planner_for("default").robot)


# --- the three sequences -------------------------------------------------------------------------
def _smallest_triangle(feet_samples) -> float:
    """Smallest support-triangle area [m^2] over the samples with a leg in the air."""
    areas = [
        SupportPolygon.from_points(feet[stance][:, :2]).area
        for feet, stance in zip(feet_samples.foot_position, feet_samples.stance)
        if stance.sum() == 3
    ]
    return float(min(areas))


def _shifts(sampled) -> int:
    """Steps whose phase 1 moves the body sideways."""
    count = 0
    for step in range(4):
        y = sampled.body_position[(sampled.step == step) & (sampled.phase == 1), 1]
        count += np.ptp(y) > 1e-6
    return count


@pytest.fixture(scope="module")
def sequence_plans():
    return {sequence: reference_plan("default", sequence) for sequence in sorted(SEQUENCES)}


def test_sequence_comparison(sequence_plans, capsys) -> None:
    state = standing("default")
    table = {}
    for sequence, plan in sequence_plans.items():
        if plan.success:
            sampled = plan.samples
            assert plan.min_margin >= _margin() and plan.recheck_margin >= _margin() - 1e-4
        else:
            # Infeasible is an answer too, if it says why and how fast would work.
            assert ANY_REASON.match(plan.reason), plan.reason
            assert (
                plan.max_feasible_speed is None or plan.max_feasible_speed < DEFAULT_COMMAND.speed
            )
            sampled = sample_cycle(
                cycle_segments(DEFAULT_COMMAND, state, sequence, plan.per, plan.yh), 0.0, 100.0
            )
        travel = float(np.abs(np.diff(sampled.body_position[:, 1])).sum())
        table[sequence] = dict(
            success=plan.success,
            per=plan.per,
            yh=plan.yh,
            margin=plan.min_margin,
            area=_smallest_triangle(sampled),
            travel=travel,
            shifts=_shifts(sampled),
            max_speed=plan.max_feasible_speed,
        )
    with capsys.disabled():
        print("\nsequence comparison, default robot, command", DEFAULT_COMMAND)
        for sequence, row in table.items():
            print(
                f"  {sequence}: success={row['success']} per={row['per']:.3f} "
                f"yh={row['yh'] * 1000:.1f} mm "
                f"margin={row['margin'] * 1000:.1f} mm smallest triangle={row['area']:.4f} m^2 "
                f"lateral travel={row['travel'] * 1000:.0f} mm shifts={row['shifts']} "
                f"max feasible speed={row['max_speed']}"
            )
    # What must hold whatever the solver picks: every sequence lifts one leg at a time, so the
    # smallest triangle is at most half the standing rectangle; A alternates sides each step.
    rectangle = SupportPolygon.from_points(state.feet[:, :2]).area
    for row in table.values():
        assert 0.0 < row["area"] <= rectangle / 2 + 1e-12
    assert table["A"]["shifts"] == 4 and table["B"]["shifts"] == 2 and table["C"]["shifts"] == 3
    assert table["A"]["shifts"] >= table["B"]["shifts"]
    # B keeps the legs of one side together: no triangle smaller than half the rectangle.
    assert table["B"]["area"] == pytest.approx(rectangle / 2, rel=1e-9)
    assert table["B"]["success"], "the paper's sequence must plan at the default command"
    for other in ("A", "C"):
        if table[other]["success"]:
            # With comparable offsets, more shifts mean more sideways travel.
            assert table["B"]["travel"] < table[other]["travel"]


# --- a command repeated from where its own cycle ended ------------------------------------------
def _assert_same_plan(moved, planned) -> None:
    """Every field of two plans equal: numbers within TOL, arrays elementwise."""
    for name in (
        "success",
        "reason",
        "sequence",
        "command",
        "step_duration",
        "max_feasible_speed",
    ):
        assert getattr(moved, name) == getattr(planned, name), name
    for name in ("per", "yh", "min_margin", "recheck_margin"):
        assert getattr(moved, name) == pytest.approx(getattr(planned, name), abs=TOL), name
    for name in SampledCycle.__dataclass_fields__:
        np.testing.assert_allclose(
            getattr(moved.samples, name), getattr(planned.samples, name), rtol=0, atol=TOL
        )
    for name in ("time", "q", "v", "a"):
        np.testing.assert_allclose(
            getattr(moved.motion, name), getattr(planned.motion, name), rtol=0, atol=TOL
        )
    np.testing.assert_allclose(moved.zmp, planned.zmp, rtol=0, atol=TOL)
    np.testing.assert_allclose(moved.margin, planned.margin, rtol=0, atol=TOL)
    for name in ("body_position", "body_velocity", "body_acceleration", "feet", "time"):
        np.testing.assert_allclose(
            getattr(moved.end_state, name), getattr(planned.end_state, name), rtol=0, atol=TOL
        )


@pytest.mark.parametrize("robot", ("default", "solo12"))
def test_a_repeated_command_from_where_its_cycle_ended_is_the_previous_plan_moved_on(
    robot,
) -> None:
    """Given the previous plan, the third cycle of a walk is that plan moved on by a stride, and
    it equals the third cycle planned (solved and re-checked at 1 kHz) from scratch."""
    planner, command = planner_for(robot), COMMANDS[robot]
    _, second = chained_plans(robot, cycles=2)
    moved = planner.plan(command, second.end_state, second.warm_start, previous=second)
    planned = planner.plan(command, second.end_state, second.warm_start)
    assert moved.solve_time == 0.0 and planned.solve_time > 0.0
    _assert_same_plan(moved, planned)
    assert moved.start_state is second.end_state


def test_a_previous_plan_of_another_problem_is_not_moved_on() -> None:
    """Another command, or the same one from a state that is not the previous start moved on,
    is planned (solved and re-checked) as without the previous plan."""
    planner, command = planner_for("default"), DEFAULT_COMMAND
    _, second = chained_plans("default", cycles=2)
    other = StepCommand(command.length, command.height * 0.9, command.speed)
    pushed = replace(
        second.end_state, body_velocity=second.end_state.body_velocity + [0.01, 0.0, 0.0]
    )
    for next_command, state in ((other, second.end_state), (command, pushed)):
        with_previous = planner.plan(next_command, state, second.warm_start, previous=second)
        assert with_previous.solve_time > 0.0
        _assert_same_plan(with_previous, planner.plan(next_command, state, second.warm_start))
