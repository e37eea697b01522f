"""Bezier curves for smooth gait trajectories.

A degree-n Bezier curve with control points P_0..P_n is

    c(u) = sum_i P_i B_i^n(u),    B_i^n(u) = C(n, i) u^i (1 - u)^(n - i),    u in [0, 1].

Curves here are timed: u = t / duration with t in [0, duration] [s], so every
derivative with respect to t carries a factor 1 / duration per order.

Control points carry the frame and unit of the quantity they describe; for foot
and body trajectories that is the world frame (REP 103: x forward, y left,
z up) in [m], so velocities come out in [m/s] and accelerations in [m/s^2].

Two kinds of curve are built: the cubic of the paper, c(u) = sum_i P_i B_i^3(u),
and a quintic fixed by position, velocity and acceleration at both ends, so
that segments chained knot to knot form a C2 trajectory.

``quintic_control_points`` and ``quintic_eval`` use only +, -, * and / on the
points, so they also accept casadi SX/MX symbols for use in an NLP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Relative slack on time and parameter ranges, so that round-off (e.g. in
# summed segment durations) does not reject a query at an end point. Values
# inside the slack are clipped onto the range.
_RANGE_SLACK = 1e-9


def _finite_array(value: ArrayLike, name: str) -> FloatArray:
    """Return ``value`` as a float array; raise ValueError naming ``name`` if not numeric or not
    finite."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be numeric: {error}") from error
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite values")
    return array


def _positive_duration(duration: Any, name: str = "duration") -> float:
    """Return ``duration`` [s] as a float, checked to be finite and > 0."""
    try:
        value = float(duration)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be a real number [s]: {error}") from error
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be finite and > 0 [s], got {duration!r}")
    return value


def _check_nonnegative_int(value: Any, name: str) -> int:
    """Return ``value`` as an int, checked to be a non-negative integer (bools rejected)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} must be a non-negative integer, got {value!r}")
    return int(value)


def _clipped_range(values: ArrayLike, low: float, high: float, name: str) -> FloatArray:
    """Return ``values`` (0-d or 1-d) clipped to [low, high]; raise if outside by more than the
    slack."""
    array = _finite_array(values, name)
    if array.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-d array, got shape {array.shape}")
    slack = _RANGE_SLACK * max(1.0, abs(low), abs(high))
    if np.any(array < low - slack) or np.any(array > high + slack):
        raise ValueError(f"{name} must lie in [{low}, {high}]")
    return np.clip(array, low, high)


def _same_shape_vectors(values: dict[str, ArrayLike]) -> list[FloatArray]:
    """Return the values as 1-d float arrays (scalars become dim 1), checked to share one shape."""
    arrays = []
    for name, value in values.items():
        array = np.atleast_1d(_finite_array(value, name))
        if array.ndim != 1:
            raise ValueError(f"{name} must be a scalar or a 1-d vector, got shape {array.shape}")
        arrays.append(array)
    first_name = next(iter(values))
    for name, array in zip(values, arrays):
        if array.shape != arrays[0].shape:
            raise ValueError(
                f"{name} has shape {array.shape} but {first_name} has shape {arrays[0].shape}; "
                "they must match"
            )
    return arrays


def bernstein(n: int, u: ArrayLike) -> FloatArray:
    """Evaluate the degree-n Bernstein basis B_0^n..B_n^n at parameters u.

    Args:
        n: Degree, >= 0.
        u: Curve parameter(s) in [0, 1] (dimensionless), a scalar or a 1-d array.

    Returns:
        Shape (len(u), n + 1) for 1-d u, shape (n + 1,) for scalar u.
    """
    n = _check_nonnegative_int(n, "n")
    u_array = _clipped_range(u, 0.0, 1.0, "u")[..., None]
    i = np.arange(n + 1)
    binomials = np.array([math.comb(n, k) for k in range(n + 1)], dtype=float)
    # numpy defines 0.0**0 == 1, which gives the right basis values at u = 0 and u = 1.
    return binomials * u_array**i * (1.0 - u_array) ** (n - i)


def bernstein_derivative(n: int, u: ArrayLike, order: int = 1) -> FloatArray:
    """Evaluate the ``order``-th derivative d^k/du^k of the degree-n Bernstein basis at u.

    Uses the closed form d^k c/du^k = n!/(n-k)! sum_i (Delta^k P)_i B_i^{n-k}(u),
    where Delta is the forward difference of control points (Delta P)_i = P_{i+1} - P_i.
    Applying it to the identity instead of to points gives the weights: column j of
    the result multiplies P_j. Derivatives of order > n are zero.

    Args:
        n: Degree, >= 0.
        u: Curve parameter(s) in [0, 1], a scalar or a 1-d array.
        order: Derivative order k >= 0 (0 returns the basis itself).

    Returns:
        Weights per control point: shape (len(u), n + 1), or (n + 1,) for scalar u.
    """
    n = _check_nonnegative_int(n, "n")
    order = _check_nonnegative_int(order, "order")
    if order > n:
        u_array = _clipped_range(u, 0.0, 1.0, "u")
        return np.zeros(u_array.shape + (n + 1,))
    reduced = bernstein(n - order, u)
    differences = np.diff(np.eye(n + 1), n=order, axis=0)
    return math.perm(n, order) * (reduced @ differences)


def quintic_control_points(
    x0: Any, v0: Any, a0: Any, x1: Any, v1: Any, a1: Any, duration: Any
) -> list[Any]:
    """Return the 6 control points of the quintic with the given boundary state.

    From c'(0) = 5 (P1 - P0) / D and c''(0) = 20 (P2 - 2 P1 + P0) / D^2 (and the
    mirror image at u = 1), with D = duration:
    P0 = x0, P1 = x0 + v0 D/5, P2 = x0 + 2 v0 D/5 + a0 D^2/20,
    P3 = x1 - 2 v1 D/5 + a1 D^2/20, P4 = x1 - v1 D/5, P5 = x1.

    Only +, -, * and / are applied, so numpy arrays, floats and casadi SX/MX
    symbols all work (plain Python lists do not). No validation is done here;
    ``quintic_from_boundary`` is the checked numeric entry point.

    Args:
        x0, x1: Position at t = 0 and t = duration [m].
        v0, v1: Velocity at t = 0 and t = duration [m/s].
        a0, a1: Acceleration at t = 0 and t = duration [m/s^2].
        duration: Segment duration D [s], > 0.

    Returns:
        [P0, P1, P2, P3, P4, P5], each of the type and shape of the inputs [m].
    """
    d = duration
    return [
        x0,
        x0 + v0 * d / 5,
        x0 + 2 * v0 * d / 5 + a0 * d * d / 20,
        x1 - 2 * v1 * d / 5 + a1 * d * d / 20,
        x1 - v1 * d / 5,
        x1,
    ]


def _weighted_sum(weights: FloatArray, points: Sequence[Any]) -> Any:
    """Return sum_i weights[i] * points[i] using only * and + (casadi-safe)."""
    # Python floats, not numpy scalars: numpy scalars would try to turn a casadi symbol
    # into an array.
    total = float(weights[0]) * points[0]
    for weight, point in zip(weights[1:], points[1:]):
        total = total + float(weight) * point
    return total


def _symbolic_weights(n: int, u: Any, order: int) -> list[Any]:
    """``bernstein_derivative(n, u, order)`` for one casadi-symbolic u: a weight expression per
    control point."""
    m = n - order
    basis = [math.comb(m, i) * u**i * (1 - u) ** (m - i) for i in range(m + 1)]
    differences = np.diff(np.eye(n + 1), n=order, axis=0)
    return [math.perm(n, order) * _symbolic_sum(differences[:, j], basis) for j in range(n + 1)]


def _symbolic_sum(weights: Sequence[Any], points: Sequence[Any]) -> Any:
    """sum_i weights[i] * points[i] for symbolic weights (zero numeric weights skipped)."""
    terms = [
        (float(w) if isinstance(w, (float, np.floating)) else w) * point
        for w, point in zip(weights, points)
        if not (isinstance(w, (float, np.floating)) and w == 0.0)
    ]
    total = terms[0] if terms else 0.0
    for term in terms[1:]:
        total = total + term
    return total


def quintic_eval(control_points: Sequence[Any], u: float, duration: Any) -> tuple[Any, Any, Any]:
    """Evaluate a quintic Bezier segment and its time derivatives at one parameter u.

    The Bernstein weights at a numeric u are plain floats, and they are combined
    with the control points by * and + only, so the control points (and the
    duration) may be casadi SX/MX symbols.

    Args:
        control_points: Sequence of 6 points [m] (arrays, floats or casadi expressions).
        u: Curve parameter in [0, 1] (u = t / duration), numeric or a casadi symbol.
        duration: Segment duration [s], > 0 (may be symbolic).

    Returns:
        (position [m], velocity [m/s], acceleration [m/s^2]) at t = u * duration.
    """
    if len(control_points) != 6:
        raise ValueError(
            f"control_points must hold 6 points for a quintic, got {len(control_points)}"
        )
    if isinstance(duration, (int, float, np.number)):
        _positive_duration(duration)
    if type(u).__module__.startswith("casadi"):
        # A symbolic u (the NLP's parameterised sample instants): symbolic weights.
        weights = [_symbolic_weights(5, u, order) for order in range(3)]
        combine = _symbolic_sum
    else:
        try:
            u_value = float(u)
        except (TypeError, ValueError, RuntimeError) as error:
            raise ValueError(f"u must be a numeric scalar in [0, 1]: {error}") from error
        weights = [bernstein_derivative(5, u_value, order) for order in range(3)]
        combine = _weighted_sum
    position = combine(weights[0], control_points)
    velocity = combine(weights[1], control_points) / duration
    acceleration = combine(weights[2], control_points) / (duration * duration)
    return position, velocity, acceleration


@dataclass(frozen=True, eq=False)
class BezierCurve:
    """A timed Bezier curve c(t / duration) of degree n in ``dim`` dimensions.

    eq=False because the generated field-wise __eq__/__hash__ do not work on numpy arrays.

    Attributes:
        control_points: Shape (n + 1, dim) [m] (a 1-d array is taken as dim 1); stored read-only.
        duration: Time to traverse the curve [s], > 0; the parameter is u = t / duration.
    """

    control_points: FloatArray
    duration: float

    def __post_init__(self) -> None:
        points = np.array(_finite_array(self.control_points, "control_points"))
        if points.ndim == 1:
            points = points[:, None]
        if points.ndim != 2 or points.shape[0] < 1 or points.shape[1] < 1:
            raise ValueError(
                f"control_points must have shape (n + 1, dim) with n + 1 >= 1, got {points.shape}"
            )
        points.flags.writeable = False
        object.__setattr__(self, "control_points", points)
        object.__setattr__(self, "duration", _positive_duration(self.duration))

    @property
    def degree(self) -> int:
        """Polynomial degree n (number of control points minus one)."""
        return self.control_points.shape[0] - 1

    @property
    def dim(self) -> int:
        """Number of spatial dimensions of a point."""
        return self.control_points.shape[1]

    def position(self, t: ArrayLike) -> FloatArray:
        """Return c(t) [m]: shape (len(t), dim) for 1-d t in [0, duration] [s], shape (dim,) for
        scalar t."""
        return self.derivative(t, 0)

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Return dc/dt [m/s] at t [s]; shapes as in ``position``."""
        return self.derivative(t, 1)

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """Return d^2c/dt^2 [m/s^2] at t [s]; shapes as in ``position``."""
        return self.derivative(t, 2)

    def derivative(self, t: ArrayLike, order: int) -> FloatArray:
        """Return d^k c/dt^k [m/s^k] at t [s] for k = ``order`` >= 0; shapes as in ``position``."""
        times = _clipped_range(t, 0.0, self.duration, "t")
        weights = bernstein_derivative(self.degree, times / self.duration, order)
        return (weights @ self.control_points) / self.duration**order


def cubic(
    p0: ArrayLike, p1: ArrayLike, p2: ArrayLike, p3: ArrayLike, duration: float
) -> BezierCurve:
    """Return the cubic c(u) = sum_i P_i B_i^3(u) of the paper, traversed in ``duration`` [s].

    Its end velocities are 3 (P1 - P0) / D and 3 (P3 - P2) / D (paper eq. 13).

    Args:
        p0, p1, p2, p3: Control points [m], vectors of one shape (scalars are dim 1).
        duration: Traversal time D [s], > 0.
    """
    points = _same_shape_vectors({"p0": p0, "p1": p1, "p2": p2, "p3": p3})
    return BezierCurve(np.stack(points), duration)


def quintic_from_boundary(
    x0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    x1: ArrayLike,
    v1: ArrayLike,
    a1: ArrayLike,
    duration: float,
) -> BezierCurve:
    """Return the quintic whose position, velocity and acceleration at t = 0 and t = duration
    are given.

    Args:
        x0, x1: Positions at the start and end [m].
        v0, v1: Velocities at the start and end [m/s].
        a0, a1: Accelerations at the start and end [m/s^2].
        duration: Traversal time [s], > 0.

    All six are vectors of one shape; scalars are treated as dim 1.
    """
    duration = _positive_duration(duration)
    boundary = _same_shape_vectors({"x0": x0, "v0": v0, "a0": a0, "x1": x1, "v1": v1, "a1": a1})
    return BezierCurve(np.stack(quintic_control_points(*boundary, duration)), duration)


@dataclass(frozen=True, eq=False)
class PiecewiseCurve:
    """Bezier segments played one after another, starting at ``start_time``.

    A time exactly at an inner breakpoint belongs to the later segment; the final
    end time belongs to the last segment.

    Attributes:
        segments: Non-empty sequence of BezierCurve of one dim (stored as a tuple).
        start_time: Time at which the first segment starts [s]; 0 by default.
    """

    segments: tuple[BezierCurve, ...]
    start_time: float = 0.0

    def __post_init__(self) -> None:
        segments = tuple(self.segments)
        if not segments:
            raise ValueError("segments must hold at least one BezierCurve")
        if not all(isinstance(segment, BezierCurve) for segment in segments):
            raise ValueError("segments must all be BezierCurve instances")
        if len({segment.dim for segment in segments}) != 1:
            raise ValueError("segments must all have the same dim")
        start_time = float(_finite_array(self.start_time, "start_time"))
        object.__setattr__(self, "segments", segments)
        object.__setattr__(self, "start_time", start_time)

    @property
    def breakpoints(self) -> FloatArray:
        """Segment boundary times [s], shape (len(segments) + 1,): start_time, then cumulative
        end times."""
        durations = [segment.duration for segment in self.segments]
        return self.start_time + np.concatenate(([0.0], np.cumsum(durations)))

    @property
    def duration(self) -> float:
        """Total duration of all segments [s]."""
        return float(sum(segment.duration for segment in self.segments))

    @property
    def dim(self) -> int:
        """Number of spatial dimensions of a point."""
        return self.segments[0].dim

    def segment_index(self, t: ArrayLike) -> int | NDArray[np.intp]:
        """Return the index of the segment that plays at time t [s] (an int for scalar t)."""
        breakpoints = self.breakpoints
        times = _clipped_range(t, breakpoints[0], breakpoints[-1], "t")
        return self._segment_index(times, breakpoints)

    def _segment_index(self, times: FloatArray, breakpoints: FloatArray) -> Any:
        # side="right" puts a time equal to a breakpoint into the later segment; the clip keeps the
        # end time in the last segment.
        index = np.searchsorted(breakpoints, times, side="right") - 1
        index = np.clip(index, 0, len(self.segments) - 1)
        return int(index) if index.ndim == 0 else index

    def position(self, t: ArrayLike) -> FloatArray:
        """Return the position [m]: shape (len(t), dim) for 1-d t [s], shape (dim,) for
        scalar t."""
        return self.derivative(t, 0)

    def velocity(self, t: ArrayLike) -> FloatArray:
        """Return the velocity [m/s] at t [s]; shapes as in ``position``."""
        return self.derivative(t, 1)

    def acceleration(self, t: ArrayLike) -> FloatArray:
        """Return the acceleration [m/s^2] at t [s]; shapes as in ``position``."""
        return self.derivative(t, 2)

    def derivative(self, t: ArrayLike, order: int) -> FloatArray:
        """Return the ``order``-th time derivative [m/s^k] at t [s]; shapes as in ``position``."""
        breakpoints = self.breakpoints
        times = _clipped_range(t, breakpoints[0], breakpoints[-1], "t")
        is_scalar = times.ndim == 0
        times = np.atleast_1d(times)
        index = np.atleast_1d(self._segment_index(times, breakpoints))
        result = np.empty((times.size, self.dim))
        for i, segment in enumerate(self.segments):
            mask = index == i
            if np.any(mask):
                # Clip because t - breakpoint can overshoot the segment duration by round-off.
                local = np.clip(times[mask] - breakpoints[i], 0.0, segment.duration)
                result[mask] = segment.derivative(local, order)
        return result[0] if is_scalar else result


def piecewise_quintic(
    times: ArrayLike,
    positions: ArrayLike,
    velocities: ArrayLike,
    accelerations: ArrayLike,
) -> PiecewiseCurve:
    """Return quintic segments through consecutive knots; the result is C2 at every knot by
    construction.

    Args:
        times: Knot times [s], shape (k,), k >= 2, strictly increasing. The curve starts at
            times[0].
        positions: Knot positions [m], shape (k, dim) or (k,) (dim 1).
        velocities: Knot velocities [m/s], same shape as positions.
        accelerations: Knot accelerations [m/s^2], same shape as positions.
    """
    knot_times = _finite_array(times, "times")
    if knot_times.ndim != 1 or knot_times.size < 2:
        raise ValueError(f"times must have shape (k,) with k >= 2, got {knot_times.shape}")
    if np.any(np.diff(knot_times) <= 0.0):
        raise ValueError("times must be strictly increasing")
    knots = []
    k = knot_times.size
    named = (
        ("positions", positions),
        ("velocities", velocities),
        ("accelerations", accelerations),
    )
    for name, values in named:
        array = _finite_array(values, name)
        if array.ndim == 1:
            array = array[:, None]
        if array.ndim != 2 or array.shape[0] != k:
            raise ValueError(
                f"{name} must have shape ({k}, dim) or ({k},), got {np.shape(values)}"
            )
        if knots and array.shape != knots[0].shape:
            raise ValueError(
                f"{name} has shape {np.shape(values)} but positions has shape "
                f"{np.shape(positions)}"
            )
        knots.append(array)
    x, v, a = knots
    durations = np.diff(knot_times)
    segments = tuple(
        quintic_from_boundary(x[i], v[i], a[i], x[i + 1], v[i + 1], a[i + 1], durations[i])
        for i in range(k - 1)
    )
    return PiecewiseCurve(segments, start_time=float(knot_times[0]))
