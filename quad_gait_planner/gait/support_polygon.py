"""Support polygon of the stance feet.

The support polygon is the convex hull of the stance feet's ground projections
(x, y) [m] in the world frame (REP 103: x forward, y left, z up; projecting
drops z). With three or four stance feet it is a triangle or quadrilateral;
with two (e.g. a trot) it degenerates to a segment and with one to a point.
A degenerate polygon has no interior, so every point's signed distance is <= 0
(0 exactly on the segment or point).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

# Twice the area [m^2] of a triangle below which its three points count as
# collinear when building the hull; far below any foot spacing, but above the
# round-off that would otherwise leave sliver vertices on straight edges.
_COLLINEAR_TOLERANCE = 1e-12

# How far [m] a vertex may lie outside another edge's half-plane and still count
# as convex, so that round-off in user-given vertices is not rejected.
_CONVEXITY_TOLERANCE = 1e-12


def _finite_points(value: ArrayLike, name: str) -> FloatArray:
    """Return ``value`` as a finite float array of shape (n, 2), n >= 1; else raise ValueError
    naming it."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{name} must be numeric: {error}") from error
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got {array.shape}")
    if array.shape[0] < 1:
        raise ValueError(f"{name} must hold at least one point")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must contain only finite values")
    return array


def _cross(origin: tuple, a: tuple, b: tuple) -> float:
    """Return the z component of (a - origin) x (b - origin) [m^2]; > 0 for a left turn."""
    return (a[0] - origin[0]) * (b[1] - origin[1]) - (a[1] - origin[1]) * (b[0] - origin[0])


def _half_hull(points: list[tuple]) -> list[tuple]:
    """Return one monotone chain of the hull, keeping only strict left turns (collinear points
    dropped)."""
    chain: list[tuple] = []
    for point in points:
        while len(chain) >= 2 and _cross(chain[-2], chain[-1], point) <= _COLLINEAR_TOLERANCE:
            chain.pop()
        chain.append(point)
    return chain


def _distance_to_edges(points: FloatArray, starts: FloatArray, ends: FloatArray) -> FloatArray:
    """Return the Euclidean distance [m] from each of m points to the nearest of k segments,
    shape (m,)."""
    edges = ends - starts  # (k, 2)
    lengths_sq = np.sum(edges**2, axis=1)
    # A zero-length edge (single-vertex polygon) is a point: divide by 1 instead, which projects
    # onto its start.
    safe_lengths_sq = np.where(lengths_sq > 0.0, lengths_sq, 1.0)
    relative = points[:, None, :] - starts[None, :, :]  # (m, k, 2)
    along = np.clip(np.sum(relative * edges, axis=2) / safe_lengths_sq, 0.0, 1.0)
    closest = starts[None, :, :] + along[:, :, None] * edges[None, :, :]
    return np.min(np.linalg.norm(points[:, None, :] - closest, axis=2), axis=1)


@dataclass(frozen=True, eq=False)
class SupportPolygon:
    """Convex support polygon in the world x-y plane.

    eq=False because the generated field-wise __eq__/__hash__ do not work on numpy arrays.

    Attributes:
        vertices: Shape (k, 2) [m], k >= 1, in counter-clockwise convex-hull order
            without repeated or collinear vertices (k = 1 point, k = 2 segment);
            stored read-only. Build from arbitrary foot points with ``from_points``.
    """

    vertices: FloatArray

    def __post_init__(self) -> None:
        vertices = np.array(_finite_points(self.vertices, "vertices"))
        k = vertices.shape[0]
        if k == 2 and np.array_equal(vertices[0], vertices[1]):
            raise ValueError("vertices must be distinct")
        halfplanes = None
        if k >= 3:
            incoming = vertices - np.roll(vertices, 1, axis=0)
            outgoing = np.roll(vertices, -1, axis=0) - vertices
            turns = incoming[:, 0] * outgoing[:, 1] - incoming[:, 1] * outgoing[:, 0]
            # Strict left turns alone would admit a self-intersecting star; every vertex on the
            # inner side of every edge is what makes the polygon convex. Turns first: a repeated
            # vertex gives a zero turn and a zero-length edge that has no normal.
            convex = turns.min() > 0.0
            if convex:
                halfplanes = _edge_halfplanes(vertices)
                normals, offsets = halfplanes
                convex = bool(np.min(vertices @ normals.T - offsets) >= -_CONVEXITY_TOLERANCE)
            if not convex:
                raise ValueError(
                    "vertices must be a convex polygon in counter-clockwise order without "
                    "collinear vertices; use SupportPolygon.from_points for arbitrary points"
                )
        vertices.flags.writeable = False
        object.__setattr__(self, "vertices", vertices)
        # Kept: the planner asks a polygon for its half-planes at every solve.
        if halfplanes is None:
            halfplanes = _edge_halfplanes(vertices)
        for array in halfplanes:
            array.flags.writeable = False
        object.__setattr__(self, "_halfplanes", halfplanes)

    @classmethod
    def from_points(cls, points: ArrayLike) -> SupportPolygon:
        """Return the convex hull of ground points (x, y) [m], world frame, shape (n, 2), n >= 1.

        Uses Andrew's monotone chain. Duplicates and points on the hull's edges
        are dropped; the hull starts at the lowest-x (then lowest-y) point and
        runs counter-clockwise. All-collinear input gives a segment, a single
        distinct point gives a point.
        """
        array = _finite_points(points, "points")
        # A gait cycle's dozen polygons are asked for many times per plan (every solve, every
        # check), and building one costs ~0.2 ms of numpy calls: recent hulls are kept by their
        # points' bytes.  Sharing is safe, since a SupportPolygon is immutable.
        return _cached_hull(cls, array.shape[0], array.tobytes())

    @classmethod
    def _hull(cls, array: FloatArray) -> SupportPolygon:
        """Andrew's monotone chain on finite points (n, 2)."""
        # On Python floats: a support polygon has 3-4 points, where numpy's per-call cost is
        # most of the work.  Sorted lexicographically (x, then y), exact duplicates dropped.
        ordered = sorted(set(map(tuple, array.tolist())))
        if len(ordered) <= 2:
            return cls(np.array(ordered))
        lower = _half_hull(ordered)
        upper = _half_hull(ordered[::-1])
        # Each chain ends where the other starts; drop those repeats.  The chains keep strict
        # left turns only, so the result is convex and counter-clockwise by construction.
        return cls._convex(np.array(lower[:-1] + upper[:-1]))

    @classmethod
    def _convex(cls, vertices: FloatArray) -> SupportPolygon:
        """A polygon of k >= 3 vertices known to be convex and counter-clockwise (a hull's):
        ``__post_init__``'s checks, ~2/3 of building a polygon, skipped."""
        polygon = object.__new__(cls)
        halfplanes = _edge_halfplanes(vertices)
        for array in (vertices, *halfplanes):
            array.flags.writeable = False
        object.__setattr__(polygon, "vertices", vertices)
        object.__setattr__(polygon, "_halfplanes", halfplanes)
        return polygon

    @property
    def area(self) -> float:
        """Enclosed area [m^2] (shoelace formula); 0 for a segment or a point."""
        if self.vertices.shape[0] < 3:
            return 0.0
        x, y = self.vertices.T
        return float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))

    @property
    def centroid(self) -> FloatArray:
        """Area centroid (x, y) [m], shape (2,); the midpoint of a segment, the point itself for
        a point."""
        if self.vertices.shape[0] < 3:
            return self.vertices.mean(axis=0)
        # Shift to the first vertex so that large world coordinates do not cost precision.
        origin = self.vertices[0]
        x, y = (self.vertices - origin).T
        x_next, y_next = np.roll(x, -1), np.roll(y, -1)
        cross = x * y_next - x_next * y
        area = 0.5 * np.sum(cross)
        moments = np.array([np.sum((x + x_next) * cross), np.sum((y + y_next) * cross)])
        return origin + moments / (6.0 * area)

    def edge_halfplanes(self) -> tuple[FloatArray, FloatArray]:
        """Return (normals, offsets): unit inward normals (k, 2) and offsets (k,) [m] of the edges.

        For a point p, normals[i] @ p - offsets[i] is its signed distance [m] to
        the line through edge i, positive on the polygon's side. Edge i runs from
        vertex i to vertex i + 1.

        Relation to ``signed_distance`` (d below) with h(p) = min_i(normals[i] @ p - offsets[i]):
        inside and on the boundary h(p) = d(p); outside, h(p) < 0 but h(p) >= d(p),
        with strict inequality near vertices (unit square at (2, 2): h = -1,
        d = -sqrt(2)), because d is the true Euclidean distance. So a constraint
        h(p) >= margin with margin >= 0 is exactly d(p) >= margin, and is a set of
        linear inequalities usable in an NLP; h is not a distance outside.

        Degenerate polygons get half-planes whose intersection is the polygon
        itself, so h <= 0 everywhere and h = 0 exactly on it: a segment gives its
        line's two sides plus one cap at each end (4 rows), a point gives the
        four axis-aligned sides through it (4 rows, h = -max(|dx|, |dy|)).
        """
        return self._halfplanes

    def signed_distance(self, point_or_points: ArrayLike) -> float | FloatArray:
        """Return the signed distance [m] from ground point(s) (x, y) [m], world frame, to the
        polygon.

        Positive inside (distance to the nearest edge), 0 on the boundary,
        negative outside (minus the Euclidean distance to the polygon, so near a
        vertex it is the distance to that vertex). For a segment or a point it is
        minus the distance to it, hence <= 0 everywhere.

        Args:
            point_or_points: Shape (2,) for one point, (m, 2) for m points.

        Returns:
            A float for one point, shape (m,) for m points.
        """
        points, is_single = _query_points(point_or_points)
        following = np.roll(self.vertices, -1, axis=0)
        if self.vertices.shape[0] >= 3:
            normals, offsets = self.edge_halfplanes()
            # Inside a convex polygon the nearest boundary point is a perpendicular foot on an
            # edge, so the smallest half-plane distance is the exact distance there; only the
            # points outside need the distance to the edges.
            result = np.min(points @ normals.T - offsets, axis=1)
            outside = result < 0.0
            if outside.any():
                result[outside] = -_distance_to_edges(points[outside], self.vertices, following)
        else:
            result = -_distance_to_edges(points, self.vertices, following)
        return float(result[0]) if is_single else result

    def contains(
        self, point_or_points: ArrayLike, tolerance: float = 1e-12
    ) -> bool | NDArray[np.bool_]:
        """Return whether ground point(s) (x, y) [m] lie in the closed polygon, within
        ``tolerance`` [m] >= 0.

        The default tolerance absorbs round-off for points on an edge. A bool for
        one point of shape (2,), a bool array of shape (m,) for points of shape (m, 2).
        """
        if not (np.isfinite(tolerance) and tolerance >= 0.0):
            raise ValueError(f"tolerance must be finite and >= 0 [m], got {tolerance!r}")
        distance = self.signed_distance(point_or_points)
        return bool(distance >= -tolerance) if np.ndim(distance) == 0 else distance >= -tolerance


@lru_cache(maxsize=512)
def _cached_hull(cls: type, count: int, points: bytes) -> SupportPolygon:
    return cls._hull(np.frombuffer(points, dtype=float).reshape(count, 2))


def _edge_halfplanes(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return (unit inward normals (r, 2), offsets (r,) [m]) of half-planes that intersect to
    the polygon."""
    k = vertices.shape[0]
    if k == 1:
        normals = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
        return normals, normals @ vertices[0]
    if k == 2:
        direction = (vertices[1] - vertices[0]) / np.linalg.norm(vertices[1] - vertices[0])
        left = np.array([-direction[1], direction[0]])
        normals = np.stack([left, -left, direction, -direction])
        anchors = np.stack([vertices[0], vertices[0], vertices[0], vertices[1]])
        return normals, np.sum(normals * anchors, axis=1)
    edges = np.roll(vertices, -1, axis=0) - vertices
    # The left normal (-e_y, e_x) of a counter-clockwise edge points into the polygon.
    normals = (
        np.stack([-edges[:, 1], edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1)[:, None]
    )
    return normals, np.sum(normals * vertices, axis=1)


def _query_points(value: ArrayLike) -> tuple[FloatArray, bool]:
    """Return query points as shape (m, 2) and whether a single point of shape (2,) was given."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise ValueError(f"point_or_points must be numeric: {error}") from error
    is_single = array.shape == (2,)
    if is_single:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"point_or_points must have shape (2,) or (m, 2), got {np.shape(value)}")
    if not np.all(np.isfinite(array)):
        raise ValueError("point_or_points must contain only finite values")
    return array, is_single
