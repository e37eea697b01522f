"""Equation of motion D q'' + C q' + g = tau (paper eq. 5-9) at random states of both robots.

q is drawn by pinocchio.randomConfiguration (base position in [-1, 1] m, random orientation,
joints within limits), v and a from a normal distribution.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.model.dynamics import (
    coriolis_matrix,
    gravity_vector,
    inverse_dynamics,
    mass_matrix,
    mass_matrix_from_jacobians,
)

SAMPLES = 8


@pytest.fixture(scope="module")
def states(robots, random_q):
    rng = np.random.default_rng(sum(robots.name.encode()))  # fixed per robot
    nv = robots.model.nv
    return [
        (random_q(robots, rng), rng.normal(size=nv), rng.normal(size=nv)) for _ in range(SAMPLES)
    ]


def test_equation_of_motion_equals_rnea(robots, states) -> None:
    for q, v, a in states:
        tau = inverse_dynamics(robots, q, v, a)
        lagrange = (
            mass_matrix(robots, q) @ a
            + coriolis_matrix(robots, q, v) @ v
            + gravity_vector(robots, q)
        )
        np.testing.assert_allclose(lagrange, tau, atol=1e-9 * max(1.0, np.abs(tau).max()), rtol=0)


def test_gravity_is_rnea_at_rest(robots, states) -> None:
    zero = np.zeros(robots.model.nv)
    for q, _, _ in states:
        g = gravity_vector(robots, q)
        np.testing.assert_allclose(g, inverse_dynamics(robots, q, zero, zero), atol=1e-12, rtol=0)
        # The base's vertical force balances the weight: the base force is in base axes, so
        # rotate it back to the world: R f = M g e_z.
        rotation = pin.Quaternion(q[3:7]).toRotationMatrix()
        weight = robots.total_mass * 9.81
        np.testing.assert_allclose(rotation @ g[:3], [0.0, 0.0, weight], atol=1e-9 * weight)


def test_mass_matrix_symmetric_positive_definite(robots, states) -> None:
    for q, _, _ in states:
        inertia = mass_matrix(robots, q)
        assert inertia.shape == (robots.model.nv, robots.model.nv)
        np.testing.assert_array_equal(inertia, inertia.T)
        assert np.linalg.eigvalsh(inertia).min() > 0.0
        # The base's translational block is the total mass times the identity.
        np.testing.assert_allclose(inertia[:3, :3], robots.total_mass * np.eye(3), atol=1e-12)


def test_mass_matrix_equals_jacobian_form(robots, states) -> None:
    """Paper eq. 5: D = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i."""
    for q, _, _ in states:
        inertia = mass_matrix(robots, q)
        np.testing.assert_allclose(
            mass_matrix_from_jacobians(robots, q),
            inertia,
            atol=1e-10 * max(1.0, np.abs(inertia).max()),
            rtol=0,
        )


def test_mass_matrix_derivative_minus_twice_coriolis_is_skew(robots, states) -> None:
    """D' - 2C is skew-symmetric, D' by central differences along q(t) = integrate(q, v t)."""
    model = robots.model
    dt = 1e-5
    for q, v, _ in states:
        forward = mass_matrix(robots, pin.integrate(model, q, v * dt))
        backward = mass_matrix(robots, pin.integrate(model, q, -v * dt))
        derivative = (forward - backward) / (2.0 * dt)
        coriolis = coriolis_matrix(robots, q, v)
        skew = derivative - 2.0 * coriolis
        scale = max(np.abs(derivative).max(), np.abs(coriolis).max())
        assert scale > 1e-3  # the check is not vacuous
        np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-8 * scale, rtol=0)
        # The same derivative also satisfies D' = C + C^T (the property's usual form).
        np.testing.assert_allclose(derivative, coriolis + coriolis.T, atol=1e-8 * scale, rtol=0)


def test_coriolis_vanishes_at_rest(robots, states) -> None:
    for q, _, _ in states:
        np.testing.assert_array_equal(coriolis_matrix(robots, q, np.zeros(robots.model.nv)), 0.0)
