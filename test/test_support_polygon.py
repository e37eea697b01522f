"""Tests for quad_gait_planner.gait.support_polygon with hand-computed cases."""

import math

import numpy as np
import pytest

from quad_gait_planner.gait.support_polygon import SupportPolygon

UNIT_SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
RIGHT_TRIANGLE = [(0.0, 0.0), (4.0, 0.0), (0.0, 3.0)]


@pytest.fixture
def square() -> SupportPolygon:
    return SupportPolygon.from_points(UNIT_SQUARE)


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((0.5, 0.5), 0.5),  # centre
        ((0.25, 0.5), 0.25),  # nearest edge x = 0
        ((2.0, 0.5), -1.0),  # outside, facing edge x = 1
        ((2.0, 2.0), -math.sqrt(2.0)),  # outside, vertex region of (1, 1)
        ((0.5, 0.0), 0.0),  # on an edge
        ((1.0, 1.0), 0.0),  # on a vertex
        ((-0.5, 0.5), -0.5),
    ],
)
def test_unit_square_signed_distance(square: SupportPolygon, point, expected: float) -> None:
    assert square.signed_distance(point) == pytest.approx(expected, abs=1e-12)


def test_unit_square_properties(square: SupportPolygon) -> None:
    np.testing.assert_array_equal(square.vertices, UNIT_SQUARE)
    assert square.area == pytest.approx(1.0)
    np.testing.assert_allclose(square.centroid, [0.5, 0.5])
    assert square.contains((0.5, 0.0))
    assert square.contains((0.3, 0.7))
    assert not square.contains((1.1, 0.5))
    np.testing.assert_array_equal(square.contains([(0.5, 0.5), (2.0, 2.0)]), [True, False])


def test_vectorised_signed_distance(square: SupportPolygon) -> None:
    distances = square.signed_distance([(0.5, 0.5), (2.0, 0.5), (2.0, 2.0)])
    assert distances.shape == (3,)
    np.testing.assert_allclose(distances, [0.5, -1.0, -math.sqrt(2.0)], atol=1e-12)


def test_right_triangle_incentre_area_centroid() -> None:
    triangle = SupportPolygon.from_points(RIGHT_TRIANGLE)
    # Inradius of a 3-4-5 right triangle: (3 + 4 - 5) / 2 = 1, incentre (1, 1).
    assert triangle.signed_distance((1.0, 1.0)) == pytest.approx(1.0, abs=1e-12)
    assert triangle.area == pytest.approx(6.0)
    np.testing.assert_allclose(triangle.centroid, [4.0 / 3.0, 1.0])
    # 1 m beyond the hypotenuse 3x + 4y = 12 along its normal (3, 4) / 5, from its point (2, 1.5).
    assert triangle.signed_distance((2.0 + 0.6, 1.5 + 0.8)) == pytest.approx(-1.0)


def test_clockwise_input_gives_counter_clockwise_hull() -> None:
    polygon = SupportPolygon.from_points(RIGHT_TRIANGLE[::-1])
    assert polygon.area == pytest.approx(6.0)  # positive area means counter-clockwise


def test_hull_ignores_order_duplicates_and_collinear_points() -> None:
    rng = np.random.default_rng(0)
    on_edges = [(0.5, 0.0), (1.0, 0.5), (0.5, 1.0), (0.0, 0.25)]
    interior = [(0.5, 0.5), (0.2, 0.9)]
    duplicates = [(1.0, 1.0), (0.0, 0.0)]
    extra = on_edges + interior + duplicates
    points = np.array(UNIT_SQUARE + extra)
    reference = SupportPolygon.from_points(UNIT_SQUARE)
    for _ in range(10):
        shuffled = points[rng.permutation(len(points))]
        hull = SupportPolygon.from_points(shuffled)
        np.testing.assert_array_equal(hull.vertices, reference.vertices)


def test_hull_of_random_points_is_their_convex_hull() -> None:
    """The hull skips the constructor's checks (it is convex by construction): the checks must
    still accept it, every point must lie in it and every vertex must be one of the points."""
    rng = np.random.default_rng(2)
    for _ in range(300):
        points = rng.uniform(-0.5, 0.5, size=(int(rng.integers(3, 7)), 2))
        hull = SupportPolygon.from_points(points)
        checked = SupportPolygon(np.array(hull.vertices))
        for built, reference in zip(hull.edge_halfplanes(), checked.edge_halfplanes()):
            np.testing.assert_array_equal(built, reference)
        assert np.all(hull.signed_distance(points) >= -1e-12)
        assert all(np.any(np.all(points == vertex, axis=1)) for vertex in hull.vertices)


def test_hulls_are_kept_by_value_not_by_array() -> None:
    """from_points keeps recent hulls: one built from an array edited in place afterwards must
    not be handed out for the array's new points, and an edited array must get its own hull."""
    points = np.array(UNIT_SQUARE, dtype=float)
    square = SupportPolygon.from_points(points)
    points[2] = (3.0, 3.0)  # the same array object, now other points
    stretched = SupportPolygon.from_points(points)
    assert square.area == pytest.approx(1.0)
    assert stretched.area == pytest.approx(
        SupportPolygon(np.array([(0.0, 0.0), (1.0, 0.0), (3.0, 3.0), (0.0, 1.0)])).area
    )
    np.testing.assert_array_equal(
        SupportPolygon.from_points(UNIT_SQUARE).vertices, square.vertices
    )
    with pytest.raises(ValueError):
        square.vertices[0, 0] = 5.0  # what is shared cannot be edited
    with pytest.raises(ValueError):
        square.edge_halfplanes()[0][0, 0] = 5.0


def test_halfplanes_are_unit_inward_and_match_inside_distance() -> None:
    rng = np.random.default_rng(1)
    stance_feet = [(0.3, -0.2), (0.35, 0.15), (-0.3, 0.2), (-0.25, -0.18)]
    for vertices in (UNIT_SQUARE, RIGHT_TRIANGLE, stance_feet):
        polygon = SupportPolygon.from_points(vertices)
        normals, offsets = polygon.edge_halfplanes()
        k = polygon.vertices.shape[0]
        assert normals.shape == (k, 2) and offsets.shape == (k,)
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0)
        # Inward: the centroid is on the positive side of every edge.
        assert np.all(normals @ polygon.centroid - offsets > 0.0)
        # Random inside points as convex combinations of the vertices.
        weights = rng.dirichlet(np.ones(k), size=200)
        inside = weights @ polygon.vertices
        halfplane_min = np.min(inside @ normals.T - offsets, axis=1)
        np.testing.assert_allclose(
            halfplane_min, polygon.signed_distance(inside), rtol=0, atol=1e-12
        )
        assert np.all(halfplane_min >= -1e-12)


def test_halfplane_min_bounds_distance_from_above_outside(square: SupportPolygon) -> None:
    normals, offsets = square.edge_halfplanes()
    rng = np.random.default_rng(2)
    points = rng.uniform(-3.0, 4.0, size=(500, 2))
    outside = points[~square.contains(points)]
    halfplane_min = np.min(outside @ normals.T - offsets, axis=1)
    distance = square.signed_distance(outside)
    assert np.all(halfplane_min < 0.0)
    assert np.all(halfplane_min >= distance - 1e-12)
    # Vertex region: the half-planes see -1, the true distance is -sqrt(2).
    assert np.min(np.array([2.0, 2.0]) @ normals.T - offsets) == pytest.approx(-1.0)


def test_segment_is_degenerate() -> None:
    # Two stance feet, e.g. a trot diagonal; extra collinear points collapse onto the end points.
    segment = SupportPolygon.from_points([(0.0, 0.0), (2.0, 0.0), (1.0, 0.0), (2.0, 0.0)])
    np.testing.assert_array_equal(segment.vertices, [(0.0, 0.0), (2.0, 0.0)])
    assert segment.area == 0.0
    np.testing.assert_allclose(segment.centroid, [1.0, 0.0])
    queries = [(1.0, 0.0), (1.0, 0.5), (3.0, 0.0), (3.0, 1.0)]
    expected = [0.0, -0.5, -1.0, -math.sqrt(2.0)]
    np.testing.assert_allclose(segment.signed_distance(queries), expected, atol=1e-12)
    assert segment.contains((0.5, 0.0)) and not segment.contains((0.5, 0.1))
    normals, offsets = segment.edge_halfplanes()
    points = np.random.default_rng(3).uniform(-2.0, 4.0, size=(200, 2))
    halfplane_min = np.min(points @ normals.T - offsets, axis=1)
    assert np.all(halfplane_min <= 1e-12)
    assert np.all(halfplane_min >= segment.signed_distance(points) - 1e-12)
    assert np.min(np.array([1.0, 0.0]) @ normals.T - offsets) == pytest.approx(0.0, abs=1e-12)


def test_single_point_is_degenerate() -> None:
    point = SupportPolygon.from_points([(1.0, 2.0), (1.0, 2.0)])
    assert point.vertices.shape == (1, 2)
    assert point.signed_distance((1.0, 2.0)) == 0.0
    assert point.signed_distance((4.0, 6.0)) == pytest.approx(-5.0)
    np.testing.assert_allclose(point.centroid, [1.0, 2.0])
    normals, offsets = point.edge_halfplanes()
    assert np.min(np.array([4.0, 6.0]) @ normals.T - offsets) == pytest.approx(
        -4.0
    )  # -max(|dx|, |dy|)


@pytest.mark.parametrize(
    ("points", "name"),
    [
        ([(0.0, 0.0), (np.nan, 1.0), (1.0, 1.0)], "points"),
        ([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0)], "points"),
        ([0.0, 1.0], "points"),
        (np.zeros((0, 2)), "points"),
        ([], "points"),
        ([("a", "b")], "points"),
    ],
)
def test_from_points_rejects_bad_input(points, name: str) -> None:
    with pytest.raises(ValueError, match=name):
        SupportPolygon.from_points(points)


def test_constructor_rejects_non_convex_or_clockwise_vertices() -> None:
    with pytest.raises(ValueError, match="vertices"):
        SupportPolygon(np.array(UNIT_SQUARE[::-1]))  # clockwise
    with pytest.raises(ValueError, match="vertices"):
        SupportPolygon(
            np.array([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (1.0, 1.0)])
        )  # collinear vertex
    with pytest.raises(ValueError, match="vertices"):
        SupportPolygon(np.array([(0.0, 0.0), (0.0, 0.0)]))


def test_query_rejects_bad_points(square: SupportPolygon) -> None:
    for bad in ([np.nan, 0.0], [1.0, 2.0, 3.0], np.zeros((3, 3))):
        with pytest.raises(ValueError, match="point_or_points"):
            square.signed_distance(bad)
    with pytest.raises(ValueError, match="tolerance"):
        square.contains((0.5, 0.5), tolerance=-1.0)
