"""MuJoCo as a second plant (quad_gait_planner/sim/mujoco_plant.py): the model and state
conversions against pinocchio, standing still, three planned cycles walked per robot, ``steps``
in runs against ``run``, the ``cancel`` hook, the initial state, feed-forward and model error.

Run with -s to see the measured slides, unloaded times and costs.
"""

from __future__ import annotations

import types

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.evaluation.robot_walks import plan_cycles
from quad_gait_planner.evaluation.robustness import ModelError, PreparedPlan, perturbed_model
from quad_gait_planner.gait.crawl import StepCommand
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.sim import mujoco_plant
from quad_gait_planner.sim.events import EventKind
from quad_gait_planner.sim.mujoco_plant import MujocoPlant
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget

pytestmark = pytest.mark.slow

ROBOTS = ("default", "solo12", "a1")
SLIDE_TARGET = 0.005  # [m] the largest stance-foot slide
UNLOADED_TARGET = 0.020  # [s] the longest planned-stance time without contact force


@pytest.mark.parametrize("name", ROBOTS)
def test_conversions_match_pinocchio(name):
    robot = load_robot(name)
    plant = MujocoPlant(robot)
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(1)
    assert float(np.sum(plant.model.body_mass)) == pytest.approx(robot.total_mass, abs=1e-9)
    for _ in range(5):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v = rng.normal(size=model.nv)
        plant.set_state(q, v)
        back_q, back_v = plant.get_state()
        np.testing.assert_allclose(back_q, q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(back_v, v, rtol=0, atol=1e-12)
        pin.framesForwardKinematics(model, data, q)
        feet = np.array([data.oMf[frame].translation for frame in robot.foot_frame_ids])
        np.testing.assert_allclose(plant.foot_positions(), feet, rtol=0, atol=1e-9)


def standing_target(robot, duration=1.0):
    """Hold q_standing with the four-foot inverse-dynamics feed-forward."""
    time = np.linspace(0.0, duration, 11)
    count = len(time)
    motion = types.SimpleNamespace(
        time=time,
        q=np.tile(robot.q_standing, (count, 1)),
        v=np.zeros((count, robot.model.nv)),
        a=np.zeros((count, robot.model.nv)),
    )
    return JointTrajectoryTarget.from_motion(robot, motion, np.ones((count, 4), dtype=bool))


@pytest.mark.parametrize("name", ROBOTS)
def test_standing_still(name):
    robot = load_robot(name)
    plant = MujocoPlant(robot)
    report = plant.run(standing_target(robot))
    assert report.status == "ok"
    assert report.events == ()
    drift = np.linalg.norm(report.q[:, :3] - report.initial_q[:3], axis=1).max()
    assert drift < 1e-3
    # The first step starts with zero penetration (no force yet): judge from 0.1 s on.
    normal = report.contact_force[:, :, 2].sum(axis=1)
    error = np.abs(normal[report.time >= 0.1] / plant.weight - 1.0).max()
    print(f"\n{name}: standing drift {drift * 1e3:.3f} mm, normal force error {error:.2e}")
    assert error < 0.01
    assert report.contact.all()


_PLANS = {}


def planned_cycles(name):
    if name not in _PLANS:
        robot = load_robot(name)
        planner = Planner(PlannerConfig(robot=name))
        _PLANS[name] = (robot, plan_cycles(planner, StepCommand(*robot.default_command), 3))
    return _PLANS[name]


@pytest.mark.parametrize("name", ("solo12", "default", "a1"))
def test_walks_three_planned_cycles(name):
    robot, plans = planned_cycles(name)
    assert len(plans) == 3 and all(plan.success for plan in plans)
    plant = MujocoPlant(robot)
    dt = plant.config.time_step
    state, start_x, slide, unloaded, wall, simulated = None, None, 0.0, 0.0, 0.0, 0.0
    events = []
    for plan in plans:
        prepared = PreparedPlan.of(robot, plan)
        initial = (prepared.initial_q, prepared.initial_v) if state is None else state
        report = plant.run(prepared.target, prepared.schedule, *initial)
        assert report.status == "ok", report.reason
        if start_x is None:
            start_x = float(report.initial_q[0])
        state = (report.q[-1].copy(), report.v[-1].copy())
        events += report.events
        slide = max(slide, float(plant.max_slide.max()))
        planned = prepared.schedule.stance_at(report.time - 0.5 * dt)
        loaded = report.contact_force[:, :, 2] > mujoco_plant.CONTACT_FORCE * plant.weight
        for leg in range(4):
            run = 0
            for unloaded_in_stance in (planned[:, leg] & ~loaded[:, leg]).tolist():
                run = run + 1 if unloaded_in_stance else 0
                unloaded = max(unloaded, run * dt)
        wall += report.wall_time
        simulated += float(report.time[-1] - report.initial_time)
    walked = float(state[0][0]) - start_x
    planned_distance = sum(plan.command.length for plan in plans)
    kinds = [event.kind for event in events]
    print(
        f"\n{name}: walked {walked:.4f} m of {planned_distance:.4f} m, largest stance slide "
        f"{slide * 1e3:.3f} mm, longest planned-stance unloaded {unloaded * 1e3:.0f} ms, "
        f"tips {kinds.count(EventKind.TIP)}, slips {kinds.count(EventKind.SLIP)}, "
        f"touchdowns {kinds.count(EventKind.TOUCHDOWN)}, "
        f"liftoffs {kinds.count(EventKind.LIFTOFF)}, "
        f"wall {wall / simulated:.3f} s per simulated s"
    )
    assert EventKind.FALL not in kinds and EventKind.TIP not in kinds
    assert abs(walked - planned_distance) <= 0.1 * planned_distance
    assert slide <= SLIDE_TARGET and EventKind.SLIP not in kinds
    assert unloaded <= UNLOADED_TARGET


def _step_targets(plant, prepared, report):
    """run's per-step targets (end of each step) and tip stance, for ``steps``."""
    dt = plant.config.time_step
    ends = report.initial_time + dt * np.arange(1, len(report.time) + 1)
    target = prepared.target.for_robot(plant.robot)
    q, v, a, efforts = target.sample(ends, plant.config.interpolation)
    middle = ends - 0.5 * dt
    tip = prepared.schedule.stance_at(middle) & prepared.schedule.stance_at(
        middle + plant.config.tip_grace
    )
    return q, v, a, efforts, tip


def test_steps_in_runs_give_what_run_gives():
    robot, plans = planned_cycles("default")
    plant = MujocoPlant(robot)
    prepared = PreparedPlan.of(robot, plans[0])
    whole = plant.run(prepared.target, prepared.schedule, prepared.initial_q, prepared.initial_v)
    assert whole.status == "ok", whole.reason
    q, v, a, efforts, tip = _step_targets(plant, prepared, whole)
    plant.reset(whole.initial_q, whole.initial_v, whole.initial_time)
    parts = []
    for first in range(0, len(q), 37):  # as the node's real-time loop: runs of a few steps
        chosen = slice(first, first + 37)
        parts.append(plant.steps(q[chosen], v[chosen], a[chosen], tip[chosen], efforts[chosen]))
        assert parts[-1].status == "ok"
    np.testing.assert_allclose(parts[-1].q[-1], whole.q[-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(parts[-1].v[-1], whole.v[-1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(plant.state.q, whole.q[-1], rtol=0, atol=1e-9)
    stepped = np.concatenate([part.time for part in parts])
    np.testing.assert_allclose(stepped, whole.time, rtol=0, atol=1e-9)
    np.testing.assert_allclose(
        np.concatenate([part.contact_force for part in parts]), whole.contact_force, atol=1e-6
    )
    events = [(e.kind, e.leg, round(e.time, 9)) for part in parts for e in part.events]
    assert events == [(e.kind, e.leg, round(e.time, 9)) for e in whole.events]
    # The touchdowns and liftoffs of a walk, none of them a problem.
    assert {EventKind.TOUCHDOWN, EventKind.LIFTOFF} <= {kind for kind, _, _ in events}
    assert not {EventKind.TIP, EventKind.SLIP, EventKind.FALL} & {kind for kind, _, _ in events}


def test_cancel_stops_run_and_steps_as_plant_simulator():
    robot = load_robot("default")
    plant = MujocoPlant(robot)
    calls = []
    plant.cancel = lambda: calls.append(len(calls)) or len(calls) >= 3
    report = plant.run(standing_target(robot))
    every = mujoco_plant.CANCEL_EVERY
    assert report.status == "stopped" and len(report.time) == 3 * every, report.reason
    assert report.reason.startswith("stopped at t = ")
    assert plant.state.time == pytest.approx(report.time[-1])
    calls.clear()
    target = np.tile(robot.q_standing[robot.joint_q_indices()], (5 * every, 1))
    zeros = np.zeros_like(target)
    stepped = plant.steps(target, zeros, zeros)
    assert stepped.status == "stopped" and len(stepped.time) == 3 * every
    plant.cancel = lambda: False
    assert plant.steps(target, zeros, zeros).status == "ok"


def test_constructor_state_feedforward_and_model_error():
    robot = load_robot("default")
    q = robot.q_standing.copy()
    q[0] = 0.3
    plant = MujocoPlant(robot, q=q, time=2.0)
    assert plant.state.time == 2.0 and plant.state.q[0] == 0.3 and plant.state.contact.all()
    reference = PlantSimulator(robot)
    zero = np.zeros(robot.model.nv)
    np.testing.assert_allclose(
        plant.feedforward_torque(q, zero, np.zeros(12), [True] * 4),
        reference.feedforward_torque(q, zero, np.zeros(12), [True] * 4),
        atol=1e-12,
    )
    heavy = perturbed_model(robot, ModelError(body_mass_scale=1.5))
    plant = MujocoPlant(robot, plant_model=heavy)
    extra = 0.5 * robot.model.inertias[1].mass
    assert float(np.sum(plant.model.body_mass)) == pytest.approx(robot.total_mass + extra)
    report = plant.run(standing_target(robot, 0.5))  # the nominal feed-forward: it sags, stands
    assert report.status == "ok" and report.events == ()
    # The heavier body settles (sags and rebounds) before its feet carry its weight.
    normal = report.contact_force[report.time >= 0.4, :, 2].sum(axis=1)
    weight = (robot.total_mass + extra) * float(np.linalg.norm(robot.model.gravity.linear))
    assert np.abs(normal / weight - 1.0).max() < 0.01
