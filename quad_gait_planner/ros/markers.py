"""visualization_msgs markers on the ground plane: the planned ZMP route, support polygons and
COM projection of a plan (planner node), and the measured centre-of-pressure route and contact
polygon (plant node).

Frame: the world frame (``frame_id`` given by the caller, "odom" by default), REP 103; x, y in
metres, each kind of line drawn at its own small height z [m] above the ground; stamps in
seconds [s].
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..planning.planner import GaitPlan
from .stamps import split_seconds, time_msg


def _color(r: float, g: float, b: float, a: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=r, g=g, b=b, a=a)


def _points(points: np.ndarray, z: float | None = None) -> list[Point]:
    """A Point per row (x, y, and z from the row or, when given, ``z``)."""
    if z is not None:
        return [Point(x=x, y=y, z=z) for x, y in np.asarray(points, dtype=float)[:, :2].tolist()]
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(points, dtype=float)[:, :3].tolist()]


def zmp_markers(
    plan: GaitPlan, stamp: float, frame_id: str, namespace: str = "planned"
) -> MarkerArray:
    """The planned ZMP route (line strip), every support polygon (closed line strips) and the
    COM's ground projection (line strip), on the ground plane."""
    header = Header(stamp=time_msg(stamp), frame_id=frame_id)
    markers = MarkerArray()
    route = Marker(
        header=header, ns=f"{namespace}_zmp", id=0, type=Marker.LINE_STRIP, action=Marker.ADD
    )
    route.scale.x, route.color = 0.005, _color(0.85, 0.1, 0.1)
    route.pose.orientation.w = 1.0
    route.points = _points(plan.zmp, 0.002)
    markers.markers.append(route)
    samples = plan.samples
    seen, index = set(), 0
    for k, key in enumerate(zip(samples.step.tolist(), samples.phase.tolist())):
        if key in seen:
            continue
        seen.add(key)
        vertices = samples.support_polygon(k).vertices
        polygon = Marker(
            header=header,
            ns=f"{namespace}_support_polygon",
            id=index,
            type=Marker.LINE_STRIP,
            action=Marker.ADD,
        )
        polygon.scale.x, polygon.color = 0.003, _color(0.1, 0.3, 0.9, 0.6)
        polygon.pose.orientation.w = 1.0
        polygon.points = _points(np.vstack([vertices, vertices[:1]]), 0.001)
        markers.markers.append(polygon)
        index += 1
    com = Marker(
        header=header,
        ns=f"{namespace}_com_ground",
        id=0,
        type=Marker.LINE_STRIP,
        action=Marker.ADD,
    )
    com.scale.x, com.color = 0.004, _color(0.1, 0.1, 0.1, 0.8)
    com.pose.orientation.w = 1.0
    com.points = _points(samples.body_position[:, :2], 0.0)
    markers.markers.append(com)
    return markers


def route_point(x: float, y: float) -> Point:
    """A point [m] of the measured CoP route, just above the ground."""
    return Point(x=float(x), y=float(y), z=0.003)


ROUTE_PIECES = 3000
"""Marker ids the measured CoP route's pieces cycle through: a piece replaces the one
ROUTE_PIECES before it, so a viewer keeps a bounded route (at the default marker_rate of 10 Hz,
the last 300 s: dozens of strides) however long the plant runs."""


class MeasuredZmpMarkers:
    """measured_zmp_markers: the measured CoP route's newest piece (``route_point``s, line strip
    of namespace measured_zmp with id ``piece`` modulo ``window``: the pieces, each starting
    where the previous one ended, draw the route's last ``window`` pieces while each message
    stays small; none when it has fewer than 2 points) and the current contact polygon (k x 2
    vertices in order [m], closed line strip; deleted when it has fewer than 2).  Its two Marker
    objects are made once and refilled for every message (a Marker builds about twenty default
    sub-messages when constructed)."""

    def __init__(self, frame_id: str, window: int = ROUTE_PIECES):
        if window < 1:
            raise ValueError(f"window: must be at least 1, got {window}")
        self.window = int(window)
        self.line = Marker(ns="measured_zmp", type=Marker.LINE_STRIP, action=Marker.ADD)
        self.line.scale.x, self.line.color = 0.004, _color(0.1, 0.6, 0.1)
        self.outline = Marker(ns="measured_contact_polygon", id=0, type=Marker.LINE_STRIP)
        self.outline.scale.x, self.outline.color = 0.003, _color(0.9, 0.5, 0.0, 0.8)
        for marker in (self.line, self.outline):
            marker.header.frame_id = frame_id
            marker.pose.orientation.w = 1.0

    def message(
        self, stamp: float, route: list[Point], piece: int, polygon: np.ndarray
    ) -> MarkerArray:
        """The MarkerArray at ``stamp`` [s]; it holds this object's markers, so it is valid until
        the next call."""
        sec, nanosec = split_seconds(stamp)
        markers = MarkerArray()
        if len(route) >= 2:
            line = self.line
            line.header.stamp.sec, line.header.stamp.nanosec = sec, nanosec
            line.id = int(piece) % self.window
            line.points = list(route)
            markers.markers.append(line)
        outline = self.outline
        outline.header.stamp.sec, outline.header.stamp.nanosec = sec, nanosec
        vertices = np.asarray(polygon).reshape(-1, 2)
        if len(vertices) >= 2:
            outline.action = Marker.ADD
            outline.points = _points(np.vstack([vertices, vertices[:1]]), 0.002)
        else:
            outline.action = Marker.DELETE
            outline.points = []
        markers.markers.append(outline)
        return markers
