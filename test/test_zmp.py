"""The Zero Moment Point (paper section 4-1): two exact methods, the cart-table approximation,
hand-checked cases and the batch interface.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.gait.motion import whole_body_motion
from quad_gait_planner.gait.zmp import (
    link_momentum_rates,
    zmp_cart_table,
    zmp_centroidal,
    zmp_from_momentum_rates,
    zmp_link_sum,
    zmp_trajectory,
)

EXACT = (zmp_centroidal, zmp_link_sum)


def _com(robot, q):
    return pin.centerOfMass(robot.model, robot.model.createData(), q).copy()


@pytest.fixture(scope="module")
def motion(robots, geometries_of, key_points):
    """A whole-body motion of 1 s at 200 Hz: body sway plus a swinging front-left foot."""
    points = key_points(robots, np.linspace(0.0, 1.0, 201))
    return whole_body_motion(robots, geometries_of(robots), *points.arguments())


def test_exact_methods_agree_on_random_states(robots, random_q) -> None:
    rng = np.random.default_rng(11)
    nv = robots.model.nv
    for _ in range(40):
        q, v, a = random_q(robots, rng), rng.normal(size=nv), rng.normal(size=nv)
        centroidal, link_sum = zmp_centroidal(robots, q, v, a), zmp_link_sum(robots, q, v, a)
        np.testing.assert_allclose(centroidal, link_sum, atol=1e-9, rtol=0)
        # The two also agree on c and dP; the ZMP itself moves away from the COM here.
        com, linear_rate, _ = link_momentum_rates(robots, q, v, a)
        np.testing.assert_allclose(com, _com(robots, q), atol=1e-12)
        assert np.linalg.norm(centroidal - com[:2]) > 1e-4


def test_exact_methods_agree_along_a_motion(robots, motion) -> None:
    centroidal = zmp_trajectory(robots, motion.q, motion.v, motion.a, "centroidal")
    link_sum = zmp_trajectory(robots, motion.q, motion.v, motion.a, "link_sum")
    np.testing.assert_allclose(centroidal, link_sum, atol=1e-9, rtol=0)
    # The motion is dynamic: the ZMP leaves the COM's ground projection by millimetres at least.
    coms = np.array([_com(robots, q)[:2] for q in motion.q])
    assert np.abs(centroidal - coms).max() > 1e-3


def test_static_robot_zmp_is_com_projection(robots, random_q) -> None:
    rng = np.random.default_rng(12)
    zero = np.zeros(robots.model.nv)
    for q in [robots.q_standing] + [random_q(robots, rng) for _ in range(10)]:
        com = _com(robots, q)
        for method in EXACT + (zmp_cart_table,):
            np.testing.assert_allclose(method(robots, q, zero, zero), com[:2], atol=1e-12, rtol=0)


def test_pure_translation_matches_cart_table(robots, random_q) -> None:
    """Base accelerating (a_x, a_y) with nothing rotating and the legs fixed to it.

    Every link then has the same acceleration a, so dP = M a and dH_O = sum p_i x m_i a = M c x a,
    and with a_z = 0 the exact ZMP is c_xy - c_z a_xy / g: the cart-table value.
    """
    rng = np.random.default_rng(13)
    nv = robots.model.nv
    for _ in range(10):
        q = random_q(robots, rng)
        q[3:7] = [0.0, 0.0, 0.0, 1.0]  # level base: the base-frame acceleration is the world one
        acceleration = np.array([rng.uniform(-3, 3), rng.uniform(-3, 3), 0.0])
        a = np.zeros(nv)
        a[:3] = acceleration
        com = _com(robots, q)
        expected = com[:2] - com[2] * acceleration[:2] / 9.81
        for method in EXACT + (zmp_cart_table,):
            np.testing.assert_allclose(
                method(robots, q, np.zeros(nv), a), expected, atol=1e-9, rtol=0
            )
        # The momentum rates themselves, by hand.
        _, linear_rate, angular_rate = link_momentum_rates(robots, q, np.zeros(nv), a)
        mass = robots.total_mass
        np.testing.assert_allclose(linear_rate, mass * acceleration, atol=1e-12)
        np.testing.assert_allclose(angular_rate, mass * np.cross(com, acceleration), atol=1e-12)


def test_cart_table_differs_for_a_swinging_leg(robots) -> None:
    """Front-left hip swinging (hfe at 3 rad/s, accelerating at 30 rad/s^2), body at rest."""
    q = robots.q_standing.copy()
    v, a = np.zeros(robots.model.nv), np.zeros(robots.model.nv)
    hfe = robots.leg_v_indices(0)[1]
    v[hfe], a[hfe] = 3.0, 30.0
    exact = zmp_centroidal(robots, q, v, a)
    np.testing.assert_allclose(zmp_link_sum(robots, q, v, a), exact, atol=1e-9)
    assert np.linalg.norm(zmp_cart_table(robots, q, v, a) - exact) > 1e-4


def test_trajectory_shape_and_per_sample(robots, motion) -> None:
    functions = {
        "centroidal": zmp_centroidal,
        "link_sum": zmp_link_sum,
        "cart_table": zmp_cart_table,
    }
    q_all, v_all, a_all = motion.q[::4], motion.v[::4], motion.a[::4]
    for method, function in functions.items():
        for ground in (0.0, 0.05):
            batch = zmp_trajectory(robots, q_all, v_all, a_all, method, ground)
            assert batch.shape == (len(q_all), 2)
            single = np.array(
                [function(robots, q, v, a, ground) for q, v, a in zip(q_all, v_all, a_all)]
            )
            np.testing.assert_array_equal(batch, single)
    # The default method is the centroidal one; a single sample (1-d arrays) gives shape (1, 2).
    np.testing.assert_array_equal(
        zmp_trajectory(robots, motion.q, motion.v, motion.a),
        zmp_trajectory(robots, motion.q, motion.v, motion.a, "centroidal"),
    )
    one = zmp_trajectory(robots, motion.q[5], motion.v[5], motion.a[5])
    assert one.shape == (1, 2)


def test_trajectory_bad_arguments(default_robot) -> None:
    robot = default_robot
    q = np.tile(robot.q_standing, (3, 1))
    v = np.zeros((3, robot.model.nv))
    with pytest.raises(ValueError, match=r"^method: .*'zmp_exact'"):
        zmp_trajectory(robot, q, v, v, "zmp_exact")
    with pytest.raises(ValueError, match=r"^q, v, a: expected N x 19, N x 18, N x 18"):
        zmp_trajectory(robot, q[:, :18], v, v)
    with pytest.raises(ValueError, match=r"^q, v, a: expected"):
        zmp_trajectory(robot, q, v, v[:, :17])
    with pytest.raises(ValueError, match=r"^q, v, a: sample counts differ \(3, 2, 3\)"):
        zmp_trajectory(robot, q, v[:2], v)


def test_momentum_formula_by_hand() -> None:
    """M = 10 kg, c = (0.1, 0.2, 0.5) m, dP = (1, 2, 3) N, dH = (0.3, -0.4, 0) N m, g = 9.81.

    Moment balance about the ground point p = (x, y, z_g) with F = dP + M g e_z:
    x = (M g c_x - dH_y + z_g dP_x) / (M g + dP_z) = (9.81 + 0.4 + z_g) / 101.1,
    y = (M g c_y + dH_x + z_g dP_y) / (M g + dP_z) = (19.62 + 0.3 + 2 z_g) / 101.1.
    """
    args = (10.0, np.array([0.1, 0.2, 0.5]), np.array([1.0, 2.0, 3.0]), np.array([0.3, -0.4, 0.0]))
    np.testing.assert_allclose(
        zmp_from_momentum_rates(*args, 0.0, 9.81), [10.21 / 101.1, 19.92 / 101.1], atol=1e-15
    )
    np.testing.assert_allclose(
        zmp_from_momentum_rates(*args, 0.1, 9.81), [10.31 / 101.1, 20.12 / 101.1], atol=1e-15
    )
    # The moment of the ground reaction about that point has no horizontal component.
    mass, com, linear_rate, angular_rate = args
    for ground in (0.0, 0.1):
        point = np.append(zmp_from_momentum_rates(*args, ground, 9.81), ground)
        force = linear_rate + mass * 9.81 * np.array([0.0, 0.0, 1.0])
        contact_moment_origin = angular_rate - np.cross(com, mass * np.array([0.0, 0.0, -9.81]))
        moment = contact_moment_origin - np.cross(point, force)
        np.testing.assert_allclose(moment[:2], 0.0, atol=1e-14)


def test_ground_height_shift(robots, motion) -> None:
    """Raising the ground by h moves the exact ZMP by h dP_xy / (M g + dP_z), the cart-table by
    h c''_xy / g."""
    height = 0.1
    mass = robots.total_mass
    data = robots.model.createData()
    for q, v, a in zip(motion.q[::20], motion.v[::20], motion.a[::20]):
        pin.centerOfMass(robots.model, data, q, v, a)
        com_acceleration = data.acom[0].copy()
        linear_rate = mass * com_acceleration
        exact_shift = height * linear_rate[:2] / (mass * 9.81 + linear_rate[2])
        for method in EXACT:
            shift = method(robots, q, v, a, height) - method(robots, q, v, a)
            np.testing.assert_allclose(shift, exact_shift, atol=1e-12)
        cart_shift = zmp_cart_table(robots, q, v, a, height) - zmp_cart_table(robots, q, v, a)
        np.testing.assert_allclose(cart_shift, height * com_acceleration[:2] / 9.81, atol=1e-12)
