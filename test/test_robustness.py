"""Robustness trials: the perturbed plant model, the push and its window, and one trial's outcome.

The gait here is the default robot's planned cycle evaluated at its known solution (per, yh) by
``Planner.evaluate`` (no NLP solve, so the test stays fast): the trials only need a consistent
plan with its samples, motion, ZMP and margins.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.planner import GaitPlan, Planner, PlannerConfig
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.evaluation.robustness import (
    ROOT_JOINT,
    ModelError,
    ModelErrorBounds,
    PreparedPlan,
    Scenario,
    critical_push,
    critical_sample,
    perturbed_model,
    run_trial,
)

COMMAND = StepCommand(0.2, 0.05, 0.05)
PER, YH = 0.583, 0.1123  # the planner's solution for COMMAND without load rows (sequence B)


@pytest.fixture(scope="module")
def cycle(default_robot) -> GaitPlan:
    planner = Planner(PlannerConfig(robot="default"), robot=default_robot)
    state = GaitState.standing(default_robot)
    samples, motion, zmp, margin = planner.evaluate(COMMAND, state, PER, YH, 100.0)
    return GaitPlan(
        command=COMMAND,
        success=True,
        reason="ok",
        sequence="B",
        per=PER,
        yh=YH,
        samples=samples,
        motion=motion,
        zmp=zmp,
        margin=margin,
        start_state=state,
    )


@pytest.fixture(scope="module")
def prepared(default_robot, cycle) -> PreparedPlan:
    return PreparedPlan.of(default_robot, cycle)


def _masses(model: pin.Model) -> np.ndarray:
    return np.array([inertia.mass for inertia in model.inertias])


def test_perturbed_model_has_the_requested_masses_and_com_and_the_nominal_is_untouched(
    robots,
) -> None:
    nominal = robots.model
    masses, body_lever = _masses(nominal), nominal.inertias[ROOT_JOINT].lever.copy()
    body_rotational = nominal.inertias[ROOT_JOINT].inertia.copy()
    scales = tuple(np.linspace(0.9, 1.1, 12))
    error = ModelError(1.2, scales, (0.02, -0.01, 0.0))
    model = perturbed_model(robots, error)

    assert model.inertias[ROOT_JOINT].mass == pytest.approx(1.2 * masses[ROOT_JOINT], rel=1e-12)
    np.testing.assert_allclose(
        model.inertias[ROOT_JOINT].lever, body_lever + [0.02, -0.01, 0.0], atol=1e-15
    )
    np.testing.assert_allclose(
        model.inertias[ROOT_JOINT].inertia, 1.2 * body_rotational, rtol=1e-12
    )
    joints = [joint for leg in robots.leg_joint_ids for joint in leg]
    np.testing.assert_allclose(
        _masses(model)[joints], masses[joints] * np.array(scales), rtol=1e-12
    )
    # The nominal model is unchanged and the kinematics are the same.
    np.testing.assert_array_equal(_masses(nominal), masses)
    np.testing.assert_array_equal(nominal.inertias[ROOT_JOINT].lever, body_lever)
    for joint in range(1, nominal.njoints):
        assert model.jointPlacements[joint].isApprox(nominal.jointPlacements[joint], 0.0)


def test_drawn_model_errors_stay_within_bounds_and_are_seeded() -> None:
    bounds = ModelErrorBounds()
    errors = Scenario((0.0,), model_count=50, seed=3).model_errors()
    assert [e.describe() for e in errors] == [
        e.describe() for e in Scenario((0.0,), 50, 3).model_errors()
    ]
    body = np.array([e.body_mass_scale for e in errors])
    links = np.array([e.link_mass_scales for e in errors])
    offsets = np.array([e.body_com_offset for e in errors])
    assert np.all(np.abs(body - 1.0) <= bounds.body_mass) and np.ptp(body) > bounds.body_mass
    assert np.all(np.abs(links - 1.0) <= bounds.link_mass) and np.ptp(links) > bounds.link_mass
    assert np.all(np.linalg.norm(offsets, axis=1) <= bounds.body_com_offset + 1e-15)
    assert np.max(np.linalg.norm(offsets, axis=1)) > 0.5 * bounds.body_com_offset


def test_plant_rejects_a_model_of_another_structure(default_robot, solo12_robot) -> None:
    with pytest.raises(ValueError, match=r"^plant_model: "):
        PlantSimulator(default_robot, plant_model=solo12_robot.model)


def _run(robot, prepared, **options):
    force = options.pop("force", None)
    return PlantSimulator(robot, **options).run(
        prepared.target,
        prepared.schedule,
        prepared.initial_q,
        prepared.initial_v,
        base_force=force,
    )


def test_zero_error_and_zero_push_reproduce_the_nominal_run(default_robot, prepared) -> None:
    nominal = _run(default_robot, prepared)
    zero = _run(
        default_robot,
        prepared,
        plant_model=perturbed_model(default_robot, ModelError()),
        force=critical_push(prepared.plan, 0.0).force_at,
    )
    np.testing.assert_array_equal(zero.q, nominal.q)
    np.testing.assert_array_equal(zero.contact_force, nominal.contact_force)
    assert zero.events == nominal.events
    trial = run_trial(default_robot, prepared, ModelError(), critical_push(prepared.plan, 0.0))
    assert trial.success and trial.tips == trial.slips == trial.falls == 0, trial
    assert trial.walked == pytest.approx(COMMAND.length, rel=0.05)


def _lateral_momentum(robot, q: np.ndarray, v: np.ndarray) -> float:
    data = robot.model.createData()
    pin.centerOfMass(robot.model, data, q, v)
    return robot.total_mass * float(data.vcom[0][1])


def test_push_acts_only_inside_its_window_with_its_impulse(default_robot, prepared) -> None:
    push = critical_push(prepared.plan, impulse=1.0, duration=0.1)
    assert push.impulse == pytest.approx(1.0)
    assert push.force_at(push.start - 1e-9).tolist() == [0.0, 0.0, 0.0]
    assert push.force_at(push.start + push.duration).tolist() == [0.0, 0.0, 0.0]
    assert np.linalg.norm(push.force_at(push.start + 0.05)) == pytest.approx(10.0)
    # Centred on the smallest planned margin, lateral, toward the nearest support edge.
    k = critical_sample(prepared.plan)
    assert push.start + 0.5 * push.duration == pytest.approx(prepared.plan.samples.time[k])
    assert push.force[0] == push.force[2] == 0.0 and push.force[1] != 0.0

    nominal = _run(default_robot, prepared)
    pushed = _run(default_robot, prepared, force=push.force_at)
    # report.time[k] ends step k; a step is pushed when its middle is inside the window.
    before = pushed.time <= push.start + 1e-9
    np.testing.assert_array_equal(pushed.q[before], nominal.q[before])
    assert not np.array_equal(pushed.v[~before][0], nominal.v[~before][0])
    # Over the window the robot's lateral momentum changes by the push's impulse plus the
    # ground's lateral impulse (no impact in this window, whose impulse the forces would miss:
    # phase 1, four feet down, and a push too small to lift a foot).
    first = int(np.flatnonzero(before)[-1])  # the state at the window's start
    last = first + int(round(push.duration / 0.001))  # ... and at its end
    window = (push.start, push.start + push.duration + 1e-9)
    assert not [
        e
        for e in pushed.events
        if e.kind in ("touchdown", "liftoff") and window[0] < e.time <= window[1]
    ]
    # Compared with the unpushed run, so that the integrator's own O(dt) momentum drift cancels.
    change, ground = [], []
    for report in (pushed, nominal):
        change.append(
            _lateral_momentum(default_robot, report.q[last], report.v[last])
            - _lateral_momentum(default_robot, report.q[first], report.v[first])
        )
        ground.append(0.001 * report.contact_force[first + 1 : last + 1, :, 1].sum())
    assert change[0] - change[1] == pytest.approx(
        push.force[1] * push.duration + ground[0] - ground[1], abs=0.02 * push.impulse
    )


def test_large_push_is_a_tip_or_fall(default_robot, prepared) -> None:
    trial = run_trial(
        default_robot,
        prepared,
        None,
        critical_push(prepared.plan, impulse=1.0 * default_robot.total_mass),
    )
    assert not trial.success and trial.tips + trial.falls > 0, trial


@pytest.mark.slow
def test_trials_in_mujoco_walk_nominal_and_model_error_and_tip_under_a_large_push(
    default_robot, prepared
) -> None:
    """The same trials in the second plant: the nominal cycle and a drawn model error walk
    cleanly, a push of 1 m/s tips or fells it; a trial names its engine's outcome alone."""
    nominal = run_trial(default_robot, prepared, physics="mujoco")
    assert nominal.success and nominal.walked == pytest.approx(COMMAND.length, rel=0.1), nominal
    error = Scenario((0.0,), model_count=1, seed=0).model_errors()[0]
    assert run_trial(default_robot, prepared, error, physics="mujoco").success
    pushed = run_trial(
        default_robot,
        prepared,
        None,
        critical_push(prepared.plan, impulse=1.0 * default_robot.total_mass),
        physics="mujoco",
    )
    assert not pushed.success and pushed.tips + pushed.falls > 0, pushed
    with pytest.raises(ValueError, match="^physics: expected one of pinocchio, mujoco"):
        run_trial(default_robot, prepared, physics="bullet")


def test_the_targets_bench_prints_a_row_per_plant_and_friction(tmp_path) -> None:
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "bench" / "bench_robustness_targets.py"
    figure = tmp_path / "targets.png"
    completed = subprocess.run(
        [sys.executable, str(script), "--robot", "solo12", "--physics", "pinocchio"]
        + ["--mu", "0.8", "0.5", "--models", "1", "--out", str(figure)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert completed.returncode == 0, completed.stderr[-2000:]
    rows = [line for line in completed.stdout.splitlines() if line.startswith("| solo12 |")]
    assert [row.split("|")[2:4] for row in rows] == [
        [" pinocchio ", " 0.8 "],
        [" pinocchio ", " 0.5 "],
    ]
    # Solo-12's typical command stands the bench's pushes (3 runs a friction): no fall, no tip.
    assert all(row.split("|")[5:7] == [" 1.00 ", " 1.00 "] for row in rows), rows
    assert figure.stat().st_size > 0
