"""Tests for quad_gait_planner.gait.bezier: boundary conditions, derivatives, C2 joins, casadi
use, validation."""

import casadi as ca
import numpy as np
import pytest

from quad_gait_planner.gait.bezier import (
    BezierCurve,
    PiecewiseCurve,
    bernstein,
    bernstein_derivative,
    cubic,
    piecewise_quintic,
    quintic_control_points,
    quintic_eval,
    quintic_from_boundary,
)


def _random_boundary(rng: np.random.Generator, dim: int = 3) -> list[np.ndarray]:
    """Return x0, v0, a0, x1, v1, a1 as random vectors of size dim."""
    return [rng.normal(size=dim) for _ in range(6)]


def _central_difference(function, t: np.ndarray, step: float) -> np.ndarray:
    """Return (f(t + h) - f(t - h)) / 2h row-wise."""
    return (function(t + step) - function(t - step)) / (2.0 * step)


def test_bernstein_shape_partition_of_unity_and_ends() -> None:
    u = np.linspace(0.0, 1.0, 11)
    basis = bernstein(4, u)
    assert basis.shape == (11, 5)
    np.testing.assert_allclose(basis.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_array_equal(basis[0], [1, 0, 0, 0, 0])
    np.testing.assert_array_equal(basis[-1], [0, 0, 0, 0, 1])
    assert bernstein(4, 0.3).shape == (5,)


@pytest.mark.parametrize("order", [1, 2])
def test_bernstein_derivative_matches_finite_difference(order: int) -> None:
    u = np.linspace(0.1, 0.9, 9)
    step = 1e-5
    lower = bernstein_derivative(6, u - step, order - 1)
    upper = bernstein_derivative(6, u + step, order - 1)
    expected = (upper - lower) / (2.0 * step)
    actual = bernstein_derivative(6, u, order)
    np.testing.assert_allclose(actual, expected, rtol=1e-6, atol=1e-6 * np.max(np.abs(expected)))
    # The basis sums to 1 for every u, so each derivative of that sum is 0.
    np.testing.assert_allclose(actual.sum(axis=1), 0.0, atol=1e-12)


def test_bernstein_derivative_above_degree_is_zero() -> None:
    np.testing.assert_array_equal(bernstein_derivative(1, [0.2, 0.7], 2), np.zeros((2, 2)))


def test_quintic_from_boundary_meets_boundary_conditions() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        x0, v0, a0, x1, v1, a1 = _random_boundary(rng)
        duration = rng.uniform(0.2, 2.0)
        curve = quintic_from_boundary(x0, v0, a0, x1, v1, a1, duration)
        assert curve.degree == 5 and curve.dim == 3
        np.testing.assert_allclose(curve.position(0.0), x0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curve.velocity(0.0), v0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curve.acceleration(0.0), a0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curve.position(duration), x1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curve.velocity(duration), v1, rtol=0, atol=1e-12)
        np.testing.assert_allclose(curve.acceleration(duration), a1, rtol=0, atol=1e-12)


def test_quintic_scalars_are_dim_one() -> None:
    curve = quintic_from_boundary(0.0, 1.0, 0.0, 2.0, 0.0, -1.0, 1.5)
    assert curve.dim == 1
    assert curve.position(0.5).shape == (1,)
    assert curve.position([0.0, 0.5, 1.5]).shape == (3, 1)
    np.testing.assert_allclose(curve.position(1.5), [2.0], atol=1e-12)


@pytest.mark.parametrize("degree", [3, 5, 7])
def test_derivatives_match_central_differences(degree: int) -> None:
    rng = np.random.default_rng(degree)
    duration = 0.8
    curve = BezierCurve(rng.normal(size=(degree + 1, 3)), duration)
    t = rng.uniform(0.05, 0.95, size=25) * duration
    step = 1e-5 * duration
    # Central differences are O(h^2) accurate, plus round-off ~ eps * |f| / h ~ 1e-11: 1e-6
    # relative is ample.
    pairs = ((curve.velocity, curve.position), (curve.acceleration, curve.velocity))
    for derivative, antiderivative in pairs:
        expected = _central_difference(antiderivative, t, step)
        scale = max(1.0, np.max(np.abs(expected)))
        np.testing.assert_allclose(derivative(t), expected, rtol=0, atol=1e-6 * scale)


def test_vectorised_and_scalar_shapes() -> None:
    curve = cubic([0, 0], [1, 0], [1, 1], [2, 1], 2.0)
    t = np.linspace(0.0, 2.0, 7)
    assert curve.position(t).shape == (7, 2)
    assert curve.velocity(t).shape == (7, 2)
    assert curve.acceleration(1.0).shape == (2,)
    np.testing.assert_allclose(curve.position(t)[3], curve.position(t[3]), atol=0)


def test_cubic_end_points_and_end_velocities() -> None:
    rng = np.random.default_rng(3)
    p0, p1, p2, p3 = (rng.normal(size=3) for _ in range(4))
    duration = 0.6
    curve = cubic(p0, p1, p2, p3, duration)
    np.testing.assert_allclose(curve.position(0.0), p0, atol=1e-12)
    np.testing.assert_allclose(curve.position(duration), p3, atol=1e-12)
    # Paper eq. 13: c'(0) = 3 (P1 - P0) / D and c'(D) = 3 (P3 - P2) / D.
    np.testing.assert_allclose(curve.velocity(0.0), 3.0 * (p1 - p0) / duration, atol=1e-12)
    np.testing.assert_allclose(curve.velocity(duration), 3.0 * (p3 - p2) / duration, atol=1e-12)


def _random_piecewise(rng: np.random.Generator, dim: int | None):
    knot_count = 6
    times = 0.4 + np.cumsum(np.concatenate(([0.0], rng.uniform(0.1, 1.0, knot_count - 1))))
    shape = (knot_count,) if dim is None else (knot_count, dim)
    positions, velocities, accelerations = (rng.normal(size=shape) for _ in range(3))
    return times, positions, velocities, accelerations


@pytest.mark.parametrize("dim", [None, 1, 3])
def test_piecewise_quintic_is_c2_and_interpolates_knots(dim: int | None) -> None:
    rng = np.random.default_rng(11)
    times, positions, velocities, accelerations = _random_piecewise(rng, dim)
    curve = piecewise_quintic(times, positions, velocities, accelerations)
    assert len(curve.segments) == len(times) - 1
    np.testing.assert_allclose(curve.breakpoints, times, rtol=0, atol=1e-12)
    assert curve.duration == pytest.approx(times[-1] - times[0])
    for i in range(1, len(curve.segments)):
        left, right = curve.segments[i - 1], curve.segments[i]
        for name in ("position", "velocity", "acceleration"):
            left_limit = getattr(left, name)(left.duration)
            right_limit = getattr(right, name)(0.0)
            np.testing.assert_allclose(
                left_limit, right_limit, rtol=0, atol=1e-9, err_msg=f"{name} at knot {i}"
            )
    column = lambda values: values.reshape(len(times), -1)  # noqa: E731 - (k,) knots are dim 1
    np.testing.assert_allclose(curve.position(times), column(positions), rtol=0, atol=1e-9)
    np.testing.assert_allclose(curve.velocity(times), column(velocities), rtol=0, atol=1e-9)
    np.testing.assert_allclose(curve.acceleration(times), column(accelerations), rtol=0, atol=1e-9)


def test_piecewise_evaluation_near_knots_is_continuous() -> None:
    rng = np.random.default_rng(5)
    curve = piecewise_quintic(*_random_piecewise(rng, 2))
    # Jerk is free to jump at knots and reaches ~1e4 m/s^3 on short random segments, so step and
    # tolerance allow for |jerk| * eps ~ 1e-8 on top of round-off.
    eps = 1e-12
    for knot in curve.breakpoints[1:-1]:
        for evaluate in (curve.position, curve.velocity, curve.acceleration):
            np.testing.assert_allclose(
                evaluate(knot - eps), evaluate(knot + eps), rtol=0, atol=1e-6
            )


def test_segment_index_at_breakpoints() -> None:
    segment = cubic(0.0, 1.0, 2.0, 3.0, 1.0)
    curve = PiecewiseCurve([segment, segment, segment])
    np.testing.assert_array_equal(curve.breakpoints, [0.0, 1.0, 2.0, 3.0])
    assert curve.segment_index(0.0) == 0
    assert curve.segment_index(1.0) == 1  # a breakpoint belongs to the next segment ...
    assert curve.segment_index(3.0) == 2  # ... except at the end
    np.testing.assert_array_equal(
        curve.segment_index([0.5, 1.0, 1.5, 2.999, 3.0]), [0, 1, 1, 2, 2]
    )
    assert curve.position([0.0, 1.5, 3.0]).shape == (3, 1)


def test_piecewise_with_start_time() -> None:
    curve = PiecewiseCurve([cubic(0.0, 0.0, 1.0, 1.0, 2.0)], start_time=5.0)
    np.testing.assert_allclose(curve.position(7.0), [1.0])
    with pytest.raises(ValueError, match="t"):
        curve.position(1.0)


@pytest.mark.parametrize("symbol", [ca.SX, ca.MX])
def test_quintic_with_casadi_symbols_matches_numpy(symbol) -> None:
    dim = 3
    names = ("x0", "v0", "a0", "x1", "v1", "a1")
    symbols = [symbol.sym(name, dim) for name in names]
    duration = symbol.sym("duration")
    control_points = quintic_control_points(*symbols, duration)
    rng = np.random.default_rng(7)
    values = _random_boundary(rng, dim)
    duration_value = 0.9
    curve = quintic_from_boundary(*values, duration_value)
    for u in (0.0, 0.25, 0.6, 1.0):
        position, velocity, acceleration = quintic_eval(control_points, u, duration)
        function = ca.Function("quintic", [*symbols, duration], [position, velocity, acceleration])
        numeric = [np.asarray(out).ravel() for out in function(*values, duration_value)]
        t = u * duration_value
        np.testing.assert_allclose(numeric[0], curve.position(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(numeric[1], curve.velocity(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(numeric[2], curve.acceleration(t), rtol=0, atol=1e-12)


def test_quintic_eval_with_numpy_points_matches_curve() -> None:
    rng = np.random.default_rng(8)
    values = _random_boundary(rng)
    curve = quintic_from_boundary(*values, 1.3)
    position, velocity, acceleration = quintic_eval(list(curve.control_points), 0.4, 1.3)
    np.testing.assert_allclose(position, curve.position(0.4 * 1.3), atol=1e-12)
    np.testing.assert_allclose(velocity, curve.velocity(0.4 * 1.3), atol=1e-12)
    np.testing.assert_allclose(acceleration, curve.acceleration(0.4 * 1.3), atol=1e-12)


def test_quintic_eval_at_a_symbolic_u_matches_curve() -> None:
    """A casadi-symbolic u (the NLP's parameterised sample instants) gives the curve's values."""
    rng = np.random.default_rng(9)
    values = _random_boundary(rng)
    curve = quintic_from_boundary(*values, 1.3)
    u = ca.SX.sym("u")
    function = ca.Function("at_u", [u], list(quintic_eval(list(curve.control_points), u, 1.3)))
    for value in (0.0, 0.2, 0.55, 1.0):
        numeric = [np.asarray(out).ravel() for out in function(value)]
        t = value * 1.3
        np.testing.assert_allclose(numeric[0], curve.position(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(numeric[1], curve.velocity(t), rtol=0, atol=1e-12)
        np.testing.assert_allclose(numeric[2], curve.acceleration(t), rtol=0, atol=1e-12)


_GOOD = [np.zeros(2)] * 6


@pytest.mark.parametrize(
    ("build", "name"),
    [
        (lambda: BezierCurve(np.zeros((4, 2)), 0.0), "duration"),
        (lambda: BezierCurve(np.zeros((4, 2)), -1.0), "duration"),
        (lambda: BezierCurve(np.zeros((4, 2)), np.inf), "duration"),
        (lambda: BezierCurve(np.full((4, 2), np.nan), 1.0), "control_points"),
        (lambda: BezierCurve(np.zeros((0, 2)), 1.0), "control_points"),
        (lambda: BezierCurve(np.zeros((4, 2)), 1.0).position(1.5), "t"),
        (lambda: BezierCurve(np.zeros((4, 2)), 1.0).position(np.nan), "t"),
        (lambda: cubic([0, 0], [1, 0], [1, 1, 1], [2, 1], 1.0), "p2"),
        (lambda: quintic_from_boundary(*_GOOD[:5], np.zeros(3), 1.0), "a1"),
        (lambda: quintic_from_boundary(*_GOOD[:2], [np.nan, 0], *_GOOD[3:], 1.0), "a0"),
        (lambda: quintic_from_boundary(*_GOOD, 0.0), "duration"),
        (lambda: quintic_eval([0.0] * 5, 0.5, 1.0), "control_points"),
        (lambda: quintic_eval([0.0] * 6, 1.5, 1.0), "u"),
        (lambda: quintic_eval([0.0] * 6, 0.5, -1.0), "duration"),
        (lambda: bernstein(-1, 0.5), "n"),
        (lambda: bernstein(3, [0.2, -0.5]), "u"),
        (lambda: bernstein_derivative(3, 0.5, -1), "order"),
        (
            lambda: piecewise_quintic([0.0, 1.0, 1.0], np.zeros(3), np.zeros(3), np.zeros(3)),
            "times",
        ),
        (
            lambda: piecewise_quintic([0.0, 2.0, 1.0], np.zeros(3), np.zeros(3), np.zeros(3)),
            "times",
        ),
        (lambda: piecewise_quintic([0.0], np.zeros(1), np.zeros(1), np.zeros(1)), "times"),
        (
            lambda: piecewise_quintic([0.0, 1.0], np.zeros(3), np.zeros(2), np.zeros(2)),
            "positions",
        ),
        (
            lambda: piecewise_quintic(
                [0.0, 1.0], np.zeros((2, 3)), np.zeros((2, 2)), np.zeros((2, 3))
            ),
            "velocities",
        ),
        (
            lambda: piecewise_quintic([0.0, 1.0], np.zeros(2), np.zeros(2), [0.0, np.nan]),
            "accelerations",
        ),
        (lambda: PiecewiseCurve([]), "segments"),
        (
            lambda: PiecewiseCurve(
                [cubic(0, 0, 0, 0, 1.0), cubic([0, 0], [0, 0], [0, 0], [0, 0], 1.0)]
            ),
            "segments",
        ),
    ],
)
def test_bad_inputs_raise_value_error_naming_argument(build, name: str) -> None:
    with pytest.raises(ValueError, match=rf"\b{name}\b"):
        build()


def test_curves_are_immutable() -> None:
    curve = cubic(0.0, 1.0, 2.0, 3.0, 1.0)
    with pytest.raises(AttributeError):
        curve.duration = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        curve.control_points[0, 0] = 5.0
