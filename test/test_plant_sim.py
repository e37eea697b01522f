"""The plant simulator: standing, the contact forces' sign and frame against the equation of
motion, release and touchdown, a fall, a planned gait cycle, and input validation.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.kinematics import solve_leg_ik
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.contact_schedule import ContactSchedule
from quad_gait_planner.sim.feedforward import motion_feedforward
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget
from quad_gait_planner.sim.wrench_distribution import distribute_wrench, support_weights
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.gait.support_polygon import SupportPolygon

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
GRAVITY = 9.81


# --- helpers -------------------------------------------------------------------------------


def _standing_feet(robot) -> np.ndarray:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.q_standing)
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    feet[:, 2] = 0.0
    return feet


def _pose(
    robot, geometries, base: np.ndarray, rotation: np.ndarray, feet: np.ndarray
) -> np.ndarray:
    """The configuration with the base at (base, rotation) and the feet at ``feet`` (world)."""
    q = pin.neutral(robot.model)
    q[:3] = base
    q[3:7] = pin.Quaternion(rotation).coeffs()
    for leg, geometry in enumerate(geometries):
        q[robot.leg_q_indices(leg)] = solve_leg_ik(geometry, rotation.T @ (feet[leg] - base))
    return q


def _constant_target(robot, q: np.ndarray, duration: float) -> JointTrajectoryTarget:
    time = np.linspace(0.0, duration, 11)
    joints = np.tile(q[robot.joint_q_indices()], (len(time), 1))
    return JointTrajectoryTarget(
        time, robot.joint_names, joints, np.zeros_like(joints), np.zeros_like(joints)
    )


def _smoothstep(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def _leg_motion(
    robot, geometries, base, feet_path: np.ndarray, time: np.ndarray
) -> JointTrajectoryTarget:
    """Joint targets putting the feet on ``feet_path`` (N x 4 x 3, world) under a fixed level
    base."""
    positions = np.empty((len(time), 12))
    for k in range(len(time)):
        for leg, geometry in enumerate(geometries):
            positions[k, 3 * leg : 3 * leg + 3] = solve_leg_ik(geometry, feet_path[k, leg] - base)
    velocities = np.gradient(positions, time, axis=0)
    accelerations = np.gradient(velocities, time, axis=0)
    return JointTrajectoryTarget(time, robot.joint_names, positions, velocities, accelerations)


def _kinds(report) -> list[str]:
    return [event.kind.value for event in report.events]


# --- (a) standing --------------------------------------------------------------------------


def test_spherical_feet_stand_with_their_frames_a_radius_above_the_ground() -> None:
    """A1's feet are 2 cm spheres: standing, each foot frame is a contact anchored at z = 0.02
    m, and holding the standing pose for 1 s neither lands nor lifts a foot nor moves the base."""
    robot = load_robot("a1")
    assert robot.foot_radius == 0.02
    simulator = PlantSimulator(robot, PlantConfig())
    state = simulator.state
    assert state.contact.all()
    np.testing.assert_allclose(state.anchor[:, 2], robot.foot_radius, rtol=0, atol=1e-12)
    report = simulator.run(_constant_target(robot, robot.q_standing, 1.0))
    assert _kinds(report) == [] and report.status == "ok"
    assert report.contact.all()
    np.testing.assert_allclose(report.q[-1, :3], robot.q_standing[:3], atol=1e-4)


def test_standing_still_for_one_second(robots) -> None:
    sim = PlantSimulator(robots)
    report = sim.run(_constant_target(robots, robots.q_standing, 1.0))
    assert report.status == "ok" and report.events == ()
    assert report.time[-1] == pytest.approx(1.0)
    assert np.all(report.contact)
    assert np.max(np.abs(report.q[:, 2] - robots.q_standing[2])) < 1e-3
    weight = robots.total_mass * GRAVITY
    np.testing.assert_allclose(report.contact_force[:, :, 2].sum(axis=1), weight, rtol=5e-3)
    data = robots.model.createData()
    com = np.array([pin.centerOfMass(robots.model, data, q)[:2].copy() for q in report.q[::100]])
    assert np.max(np.linalg.norm(report.cop[::100] - com, axis=1)) < 1e-3


def test_step_interface_and_state(default_robot) -> None:
    robot = default_robot
    sim = PlantSimulator(robot)
    state = sim.reset()
    assert state.time == 0.0 and np.all(state.contact) and not state.fallen
    joints = robot.q_standing[robot.joint_q_indices()]
    step = sim.step(joints, np.zeros(12), np.zeros(12))
    assert step.time == pytest.approx(sim.config.time_step)
    assert step.q.shape == (19,) and step.v.shape == (18,) and step.torque.shape == (12,)
    assert step.contact_force.shape == (4, 3) and step.foot_position.shape == (4, 3)
    assert step.status == "ok" and step.events == ()
    assert sim.state.time == step.time
    np.testing.assert_allclose(sim.state.anchor[:, 2], 0.0)


# --- (b) contact forces against the equation of motion -------------------------------------


@pytest.fixture(scope="module")
def leaning_pose(geometries_of):
    """A static pose per robot: base shifted and turned (yaw, roll, pitch), feet on the ground."""

    def make(robot):
        feet = _standing_feet(robot)
        height = robot.q_standing[2]
        base = robot.q_standing[:3] + np.array([0.06, -0.04, -0.05]) * height
        rotation = pin.rpy.rpyToMatrix(0.05, -0.04, 0.3)
        return _pose(robot, geometries_of(robot), base, rotation, feet)

    return make


def _reference_terms(robot, q: np.ndarray):
    """D(q), g(q), the feet's Jacobians (LOCAL_WORLD_ALIGNED, 3 x nv each) and positions."""
    model, data = robot.model, robot.model.createData()
    mass_matrix = pin.crba(model, data, q)
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
    gravity = pin.computeGeneralizedGravity(model, data, q).copy()
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    jacobians = [
        pin.getFrameJacobian(model, data, f, LWA)[:3].copy() for f in robot.foot_frame_ids
    ]
    feet = np.array([data.oMf[f].translation for f in robot.foot_frame_ids])
    com = pin.centerOfMass(model, data, q).copy()
    return mass_matrix, gravity, jacobians, feet, com


def test_static_contact_forces_balance_gravity_row_by_row(robots, leaning_pose) -> None:
    q = leaning_pose(robots)
    sim = PlantSimulator(robots)
    assert np.all(sim.reset(q).contact)
    step = sim.step(q[robots.joint_q_indices()], np.zeros(12), np.zeros(12))
    _, gravity, jacobians, feet, com = _reference_terms(robots, q)
    forces = step.contact_force
    weight = robots.total_mass * GRAVITY
    # Static: the feed-forward holds the pose, so the step barely moves it ...
    assert np.max(np.abs(step.v)) < 1e-6
    # ... and g(q) - S^T tau = J_c^T lambda, every row (base rows and joint rows).
    generalized = sum(j.T @ f for j, f in zip(jacobians, forces))
    applied = np.concatenate([np.zeros(6), step.torque])
    np.testing.assert_allclose(gravity - applied, generalized, atol=1e-6 * weight)
    # Base rows in world terms: the forces push up and carry the weight, with no net moment
    # about the centre of mass.
    assert np.all(forces[:, 2] > 0.0)
    np.testing.assert_allclose(forces.sum(axis=0), [0.0, 0.0, weight], atol=1e-6 * weight)
    moment = np.cross(feet - com, forces).sum(axis=0)
    np.testing.assert_allclose(moment, 0.0, atol=1e-6 * weight)


def test_contact_forces_satisfy_the_equation_of_motion_when_moving(robots, leaning_pose) -> None:
    """A torque that does not hold the pose: D a + g - S^T tau = J_c^T lambda still holds."""
    q = leaning_pose(robots)
    sim = PlantSimulator(robots)
    sim.reset(q)
    offsets = np.tile([0.05, -0.08, 0.1], 4)
    step = sim.step(q[robots.joint_q_indices()] + offsets, np.zeros(12), np.zeros(12))
    mass_matrix, gravity, jacobians, _, _ = _reference_terms(robots, q)
    acceleration = step.v / sim.config.time_step  # from rest, semi-implicit Euler
    assert np.max(np.abs(acceleration)) > 1.0
    generalized = sum(j.T @ f for j, f in zip(jacobians, step.contact_force))
    applied = np.concatenate([np.zeros(6), step.torque])
    residual = mass_matrix @ acceleration + gravity - applied - generalized
    np.testing.assert_allclose(residual, 0.0, atol=1e-6 * robots.total_mass * GRAVITY)


def test_force_distribution_reproduces_the_wrench() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        n = int(rng.integers(2, 5))
        points = np.column_stack([rng.uniform(-0.3, 0.3, (n, 2)), np.zeros(n)])
        weights = rng.dirichlet(np.ones(n))
        centre = weights @ points[:, :2]
        origin = np.array([*rng.uniform(-0.1, 0.1, 2), 0.3])
        force = np.array([*rng.uniform(-30, 30, 2), rng.uniform(100, 400)])
        # The moment of ``force`` acting at the ground point ``centre`` plus a yaw moment.
        lever = np.array([centre[0], centre[1], 0.0]) - origin
        moment = np.cross(lever, force) + np.array([0.0, 0.0, rng.uniform(-5, 5)])
        forces = np.array(distribute_wrench(force, moment, origin, points.tolist()))
        np.testing.assert_allclose(forces.sum(axis=0), force, atol=1e-9)
        np.testing.assert_allclose(
            np.cross(points - origin, forces).sum(axis=0), moment, atol=1e-9
        )
        if n >= 3:
            share = support_weights(points[:, :2].tolist(), centre)
            assert min(share) >= -1e-12
            np.testing.assert_allclose(np.array(share) @ points[:, :2], centre, atol=1e-12)


def test_the_moment_about_the_vertical_goes_to_the_feet_by_their_loads() -> None:
    # Reference: the tangential forces dF of least sum |dF_i|^2 / w_i that add no force and make
    # the yaw moment left after the loads' shares of the force, from the KKT system (numpy).
    rng = np.random.default_rng(5)
    points = np.array(
        [[0.25, 0.25, 0.0], [0.25, -0.25, 0.0], [-0.25, 0.25, 0.0], [-0.25, -0.25, 0]]
    )
    origin = np.array([0.0, 0.0, 0.3])
    for _ in range(50):
        centre = np.array([rng.uniform(-0.2, 0.2), rng.uniform(0.1, 0.22)])  # the right feet light
        force = np.array([*rng.uniform(-30, 30, 2), rng.uniform(100, 400)])
        yaw = rng.uniform(-10, 10)
        lever = np.array([centre[0], centre[1], 0.0]) - origin
        moment = np.cross(lever, force) + np.array([0.0, 0.0, yaw])
        forces = np.array(distribute_wrench(force, moment, origin, points.tolist(), 0.0, 0.1))
        weights = forces[:, 2] / force[2]
        added = forces[:, :2] - weights[:, None] * force[:2]
        rows = np.zeros((3, 8))
        rows[0, 0::2] = rows[1, 1::2] = 1.0
        rows[2, 0::2], rows[2, 1::2] = -(points[:, 1] - origin[1]), points[:, 0] - origin[0]
        residual = moment[2] - np.cross(weights @ points - origin, force)[2]
        scale = np.diag(np.repeat(weights, 2))
        reference = scale @ rows.T @ np.linalg.solve(rows @ scale @ rows.T, [0.0, 0.0, residual])
        np.testing.assert_allclose(added.ravel(), reference, atol=1e-9)


def test_motion_feedforward_holds_a_static_pose(robots, leaning_pose) -> None:
    q = leaning_pose(robots)
    torque = motion_feedforward(
        robots, q[None], np.zeros((1, 18)), np.zeros((1, 18)), np.ones((1, 4), dtype=bool)
    )[0]
    sim = PlantSimulator(robots)
    sim.reset(q)
    step = sim.step(q[robots.joint_q_indices()], np.zeros(12), np.zeros(12), effort=torque)
    assert np.max(np.abs(step.v)) < 1e-6
    np.testing.assert_allclose(step.torque, torque, atol=1e-6 * np.abs(torque).max())


# --- (c) release and (d) touchdown ---------------------------------------------------------

LIFT = 0.15  # [-] of the standing height


def _shifted_base(robot, feet: np.ndarray) -> np.ndarray:
    """The base moved towards the hind-right foot: the COM inside the triangle rf, lh, rh."""
    return robot.q_standing[:3] + np.array([-0.2 * feet[0, 0], -0.2 * feet[0, 1], 0.0])


def _lift_front_left(robot, geometries):
    """The body shifts over the other three feet (0-0.3 s), then the lf foot's target rises
    sharply, by 0.15 h within 0.1 s from t = 0.35 s; 0.6 s in all, targets at 1 kHz."""
    feet = _standing_feet(robot)
    time = np.arange(0.0, 0.6 + 1e-9, 0.001)
    shift = _smoothstep(time / 0.3)[:, None] * (_shifted_base(robot, feet) - robot.q_standing[:3])
    path = np.tile(feet, (len(time), 1, 1)) - shift[:, None, :]  # feet relative to a fixed base
    path[:, 0, 2] += LIFT * robot.q_standing[2] * _smoothstep((time - 0.35) / 0.1)
    return _leg_motion(robot, geometries, robot.q_standing[:3], path, time)


def test_lifted_foot_is_released_and_is_a_tip_in_stance(robots, geometries_of) -> None:
    target = _lift_front_left(robots, geometries_of(robots))
    schedule = ContactSchedule(target.time, np.ones((len(target.time), 4), dtype=bool))
    report = PlantSimulator(robots).run(target, schedule)
    assert report.status == "ok"
    liftoffs, tips = report.events_of("liftoff"), report.events_of("tip")
    assert [e.leg_name for e in liftoffs] == ["lf"] and [e.leg_name for e in tips] == ["lf"]
    assert tips[0].time == liftoffs[0].time > 0.35 and liftoffs[0].value < 0.0
    k = int(np.searchsorted(report.time, liftoffs[0].time))
    # Its normal force fell from its standing share before the release (the feed-forward keeps
    # LOAD_FLOOR of the weight on a planned stance foot, the joint PD lifts it) ...
    loaded = report.contact_force[int(np.searchsorted(report.time, 0.35)), 0, 2]
    assert loaded > 0.05 * robots.total_mass * GRAVITY
    assert 0.0 <= report.contact_force[k - 1, 0, 2] < 0.7 * loaded
    # ... it carries none once released, and the foot leaves the ground.
    assert not report.contact[k, 0] and np.all(report.contact_force[k:, 0] == 0.0)
    assert report.foot_position[-1, 0, 2] > 0.5 * LIFT * robots.q_standing[2]
    assert np.all(report.contact[:, 1:])


def test_lifted_foot_without_a_schedule_is_no_tip(robots, geometries_of) -> None:
    report = PlantSimulator(robots).run(_lift_front_left(robots, geometries_of(robots)))
    assert any(e.leg == 0 for e in report.events_of("liftoff"))
    assert report.events_of("tip") == ()


def test_lowered_foot_touches_down_and_becomes_a_contact(robots, geometries_of) -> None:
    geometries = geometries_of(robots)
    feet = _standing_feet(robots)
    height = robots.q_standing[2]
    base = _shifted_base(robots, feet)
    time = np.arange(0.0, 0.6 + 1e-9, 0.001)
    path = np.tile(feet, (len(time), 1, 1))
    lift, below = 0.15 * height, 0.003 * height
    path[:, 0, 2] = lift - (lift + below) * _smoothstep((time - 0.05) / 0.3)
    target = _leg_motion(robots, geometries, base, path, time)
    initial = _pose(robots, geometries, base, np.eye(3), path[0])
    sim = PlantSimulator(robots)
    assert sim.reset(initial).contact.tolist() == [False, True, True, True]
    report = sim.run(target, initial_q=initial)
    touchdowns = report.events_of("touchdown")
    assert [e.leg for e in touchdowns] == [0] and touchdowns[0].value < 0.0
    assert report.status == "ok" and report.events_of("tip", "slip", "fall", "liftoff") == ()
    k = int(np.searchsorted(report.time, touchdowns[0].time))
    assert not report.contact[k - 1, 0] and np.all(report.contact[k:, 0])
    assert report.contact_force[-1, 0, 2] > 0.05 * robots.total_mass * GRAVITY
    # The impact stopped the foot: it stays where it landed.
    drift = np.linalg.norm(report.foot_position[k:, 0] - report.foot_position[k, 0], axis=1)
    assert np.max(drift) < 5e-4
    assert abs(report.foot_position[k, 0, 2]) < 1e-3


# --- (e) a fall ----------------------------------------------------------------------------


def test_limp_robot_falls(default_robot) -> None:
    config = PlantConfig(kp=0.0, kd=0.0, feedforward=False)
    report = PlantSimulator(default_robot, config).run(
        _constant_target(default_robot, default_robot.q_standing, 2.0)
    )
    assert report.status == "fell" and "fell" in report.reason
    falls = report.events_of("fall")
    assert len(falls) == 1 and report.events[-1] == falls[0]
    assert falls[0].time == report.time[-1] < 2.0
    assert np.all(report.torque == 0.0)


# --- (f) a planned gait cycle --------------------------------------------------------------

STRIDE = 0.2


@pytest.fixture(scope="module")
def planned_cycle(default_robot):
    planner = Planner(PlannerConfig(robot="default"), robot=default_robot)
    plan = planner.plan(StepCommand(STRIDE, 0.05, 0.05), GaitState.standing(default_robot))
    assert plan.success, plan.reason
    return plan


def _check_walk(report, robot) -> None:
    assert report.status == "ok", report.reason
    bad = report.events_of("tip", "slip", "fall")
    assert bad == (), [(e.kind.value, e.time, e.leg_name, e.detail) for e in bad]
    walked = report.q[-1, 0] - report.initial_q[0]
    assert abs(walked - STRIDE) < 0.1 * STRIDE
    margins = []
    for k in np.flatnonzero(report.contact.sum(axis=1) >= 3):
        feet = report.foot_position[k][report.contact[k]][:, :2]
        margins.append(SupportPolygon.from_points(feet).signed_distance(report.cop[k]))
    assert len(margins) == len(report.time)  # the crawl always has three feet down
    assert min(margins) >= 0.0
    # Baumgarte stabilisation keeps every contact foot where it landed.
    for leg in range(4):
        in_contact = report.contact[:, leg]
        starts = np.flatnonzero(in_contact & ~np.concatenate([[False], in_contact[:-1]]))
        for start in starts:
            end = start + int(np.argmin(np.concatenate([in_contact[start:], [False]])))
            drift = np.abs(report.foot_position[start:end, leg] - report.foot_position[start, leg])
            assert drift.max() < 5e-4


def test_planned_cycle_with_planned_feedforward(planned_cycle, default_robot) -> None:
    plan = planned_cycle
    target = JointTrajectoryTarget.from_motion(default_robot, plan.motion, plan.samples.stance)
    schedule = ContactSchedule.from_samples(plan.samples)
    report = PlantSimulator(default_robot).run(
        target, schedule, initial_q=plan.motion.q[0], initial_v=plan.motion.v[0]
    )
    _check_walk(report, default_robot)
    assert report.time[-1] == pytest.approx(plan.motion.time[-1])


def test_planned_cycle_with_online_feedforward(planned_cycle, default_robot) -> None:
    plan = planned_cycle
    target = JointTrajectoryTarget.from_motion(default_robot, plan.motion)
    report = PlantSimulator(default_robot).run(
        target,
        ContactSchedule.from_samples(plan.samples),
        initial_q=plan.motion.q[0],
        initial_v=plan.motion.v[0],
    )
    _check_walk(report, default_robot)
    joint_error = report.q[:, 7:] - target.sample(report.time)[0]
    assert np.max(np.abs(joint_error)) < 0.01


# --- interpolation between trajectory samples ----------------------------------------------


def _polynomial_target(degree: int, times: np.ndarray):
    """A target whose 12 joints follow random polynomials of ``degree`` exactly at ``times``,
    and the polynomials (for values between the samples)."""
    rng = np.random.default_rng(degree)
    polynomials = [np.polynomial.Polynomial(rng.normal(size=degree + 1)) for _ in range(12)]

    def at(t, order=0):
        return np.column_stack(
            [poly.deriv(order)(t) if order else poly(t) for poly in polynomials]
        )

    target = JointTrajectoryTarget(
        times, tuple(f"j{k}" for k in range(12)), at(times), at(times, 1), at(times, 2)
    )
    return target, at


@pytest.mark.parametrize("method, degree", [("quintic", 5), ("hermite", 3), ("linear", 1)])
def test_interpolation_reproduces_polynomials_of_its_degree(method, degree) -> None:
    times = np.array([0.0, 0.07, 0.1, 0.25, 0.3])  # uneven intervals
    target, at = _polynomial_target(degree, times)
    between = np.linspace(0.0, 0.3, 61)
    q, v, a, efforts = target.sample(between, method)
    np.testing.assert_allclose(q, at(between), atol=1e-10)
    if method != "linear":  # velocities are the interpolant's derivative
        np.testing.assert_allclose(v, at(between, 1), atol=1e-9)
    if method == "quintic":  # and so are its accelerations
        np.testing.assert_allclose(a, at(between, 2), atol=1e-7)
    assert efforts is None


def test_quintic_velocity_and_acceleration_are_its_derivatives() -> None:
    # Through samples of a function no quintic reproduces, checked by central differences.
    times = np.linspace(0.0, 0.4, 9)
    rates = np.tile(3.0 * np.cos(3.0 * times)[:, None], (1, 12))
    curvature = np.tile(-9.0 * np.sin(3.0 * times)[:, None], (1, 12))
    target = JointTrajectoryTarget(
        times,
        tuple(f"j{k}" for k in range(12)),
        np.tile(np.sin(3.0 * times)[:, None], (1, 12)),
        rates,
        curvature,
    )
    t, h = np.linspace(0.013, 0.387, 40), 1e-5
    q_plus, v_plus, _, _ = target.sample(t + h, "quintic")
    q_minus, v_minus, _, _ = target.sample(t - h, "quintic")
    _, v, a, _ = target.sample(t, "quintic")
    np.testing.assert_allclose(v, (q_plus - q_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * h), atol=1e-4)


def test_quintic_follows_a_planned_motion_closer_than_cubic(default_robot, planned_cycle) -> None:
    # The 100 Hz trajectory against the planner's own motion at 1 kHz: the quintic uses the
    # accelerations the trajectory carries (measured: 5.0e-5 against 3.7e-4 rad).
    planner = Planner(PlannerConfig(robot="default", output_rate=1000.0), robot=default_robot)
    plan = planner.plan(planned_cycle.command, planned_cycle.start_state)
    exact = JointTrajectoryTarget.from_motion(default_robot, plan.motion)
    target = JointTrajectoryTarget.from_motion(default_robot, planned_cycle.motion)
    error = {
        method: np.abs(target.sample(exact.time, method)[0] - exact.positions).max()
        for method in ("quintic", "hermite")
    }
    assert error["quintic"] < 1e-4 < error["hermite"]
    assert error["quintic"] < error["hermite"] / 4


# --- (g) input validation ------------------------------------------------------------------


def _good_arrays(count: int = 5):
    time = np.linspace(0.0, 0.1, count)
    zeros = np.zeros((count, 12))
    return time, zeros


def test_trajectory_with_wrong_joint_names_is_rejected(default_robot) -> None:
    time, zeros = _good_arrays()
    names = list(default_robot.joint_names)
    names[3] = "no_such_joint"
    target = JointTrajectoryTarget(time, names, zeros, zeros, zeros)
    with pytest.raises(ValueError, match=r"^joint_names: .*no_such_joint"):
        PlantSimulator(default_robot).run(target)
    with pytest.raises(ValueError, match=r"^joint_names: repeated"):
        JointTrajectoryTarget(time, names[:11] + names[:1], zeros, zeros, zeros)


def test_trajectory_columns_are_reordered_by_name(default_robot) -> None:
    time = np.linspace(0.0, 0.2, 5)
    joints = np.tile(default_robot.q_standing[default_robot.joint_q_indices()], (5, 1))
    order = np.random.default_rng(0).permutation(12)
    shuffled = JointTrajectoryTarget(
        time,
        [default_robot.joint_names[i] for i in order],
        joints[:, order],
        np.zeros((5, 12)),
        np.zeros((5, 12)),
    )
    np.testing.assert_array_equal(shuffled.for_robot(default_robot).positions, joints)
    assert PlantSimulator(default_robot).run(shuffled).events == ()


@pytest.mark.parametrize(
    "field, change",
    [
        ("time", lambda a: {**a, "time": np.array([0.0, 0.1, 0.1, 0.2, 0.3])}),
        ("time", lambda a: {**a, "time": np.array([0.0, 0.2, 0.1, 0.3, 0.4])}),
        ("time", lambda a: {**a, "time": np.array([0.0, np.nan, 0.2, 0.3, 0.4])}),
        ("positions", lambda a: {**a, "positions": np.where(np.eye(5, 12) > 0, np.nan, 0.0)}),
        ("positions", lambda a: {**a, "positions": np.zeros((5, 11))}),
        ("velocities", lambda a: {**a, "velocities": np.zeros((4, 12))}),
        ("accelerations", lambda a: {**a, "accelerations": np.full((5, 12), np.inf)}),
        ("efforts", lambda a: {**a, "efforts": np.zeros((5, 3))}),
    ],
)
def test_bad_trajectory_is_rejected_naming_the_field(default_robot, field, change) -> None:
    time, zeros = _good_arrays()
    arguments = {
        "time": time,
        "joint_names": default_robot.joint_names,
        "positions": zeros,
        "velocities": zeros,
        "accelerations": zeros,
    }
    with pytest.raises(ValueError, match=rf"^{field}: "):
        JointTrajectoryTarget(**change(arguments))


def test_bad_schedule_config_and_state_are_rejected(default_robot) -> None:
    with pytest.raises(ValueError, match=r"^stance: "):
        ContactSchedule(np.array([0.0, 1.0]), np.ones((2, 3), dtype=bool))
    with pytest.raises(ValueError, match=r"^time: "):
        ContactSchedule(np.array([1.0, 0.0]), np.ones((2, 4), dtype=bool))
    with pytest.raises(ValueError, match=r"^time_step: "):
        PlantConfig(time_step=0.0)
    with pytest.raises(ValueError, match=r"^kp: "):
        PlantConfig(kp=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"^interpolation: expected one of \('quintic'"):
        PlantConfig(interpolation="cubic")
    sim = PlantSimulator(default_robot)
    with pytest.raises(ValueError, match=r"^q: "):
        sim.reset(np.zeros(19))
    with pytest.raises(ValueError, match=r"^target_joint_q: "):
        sim.step(np.zeros(11), np.zeros(12), np.zeros(12))


def test_schedule_counts_a_transition_interval_as_swing() -> None:
    stance = np.ones((3, 4), dtype=bool)
    stance[2:, 0] = False  # lf lifts somewhere between 0.01 and 0.02 s
    schedule = ContactSchedule(np.array([0.0, 0.01, 0.02]), stance)
    planned = schedule.stance_at(np.array([0.005, 0.01, 0.015, 0.025]))
    assert planned[:, 0].tolist() == [True, True, False, False]
    assert np.all(planned[:, 1:])
