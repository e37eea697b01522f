"""A live 3D view of the walking robot in a web browser, for people without RViz.

viser (PyPI) serves its own three.js client on a local port, so the view needs no internet and
no ROS: this module takes plain arrays (configurations, contact flags, ZMP points) and keeps a
viser scene up to date.  The ``viewer`` node (``ros/nodes/viewer.py``) feeds it from the topics.

The scene, in the world frame (the planner's ``odom``; REP 103: x forward, y left, z up, the
ground at z = 0; viser's own up axis is +z too).  The names are viser scene-tree paths, which
the browser lists in its "Scene tree" panel:

    /ground            a grid on the ground plane
    /robot/base        a box spanning the hips, posed by the floating base
    /robot/legs        line segments hip -> ... -> knee -> foot, from pinocchio's placements
                       (joint placements and foot frames: no meshes, so any RobotModel works)
    /robot/feet        one point per foot: dark in contact, light in the air
    /robot/heading     an arrow from the base along its x axis (the heading), level
    /support_polygon   outline of the feet in contact (closed line strip on the ground)
    /planned_zmp       the planned ZMP route (every gait plan's, appended)
    /measured_zmp      the measured ZMP (the plant's centre of pressure) route
    /body_path         the base's path (where the shown base has been), on the ground

Updating is two-stage: the ``show_*``/``add_*`` methods only record state (cheap, at any
message rate); ``render`` sends what changed to the browsers, at a rate the caller chooses
(the node uses a timer), so a fast plant cannot flood the websocket.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np
import pinocchio as pin
import viser

from ..gait.motion import quaternion_yaw
from ..model.robot_model import RobotModel
from ..gait.support_polygon import SupportPolygon

NODE_NAMES: tuple[str, ...] = (
    "/ground",
    "/robot",
    "/robot/base",
    "/robot/legs",
    "/robot/feet",
    "/robot/heading",
    "/support_polygon",
    "/planned_zmp",
    "/measured_zmp",
    "/body_path",
)
"""Every scene node this view creates."""

COLOURS: dict[str, tuple[int, int, int]] = {
    "base": (235, 125, 20),  # orange
    "legs": (45, 60, 85),  # dark slate
    "foot_contact": (20, 20, 20),  # near black
    "foot_swing": (150, 200, 255),  # light blue
    "support_polygon": (30, 90, 235),  # blue
    "planned_zmp": (215, 25, 25),  # red
    "measured_zmp": (20, 165, 40),  # green
    "body_path": (150, 50, 200),  # purple
    "heading": (240, 190, 0),  # amber
}
"""RGB of each element; saturated and distinct so that a screenshot shows which are drawn."""

# Heights [m] of the ground drawings: above the grid (z = 0) and apart from each other, so
# that the lines do not flicker into the grid (depth fighting).
_Z = {"support_polygon": 0.002, "body_path": 0.004, "planned_zmp": 0.006, "measured_zmp": 0.008}
# Line thickness [screen pixels]: visible at any zoom.  The routes lie close together (at a crawl
# the ZMP stays near the COM's ground path), so each is narrower than the one below it and all
# three show where they coincide.
_PIXELS = {"support_polygon": 3.0, "body_path": 10.0, "planned_zmp": 6.0, "measured_zmp": 3.0}


class Trail:
    """A bounded polyline that grows point by point (a ZMP route, a body path).

    A point closer than ``spacing`` [m] to the last kept one is not kept (a robot standing
    still would otherwise fill the trail with copies); past ``max_points`` the oldest go.
    """

    def __init__(self, max_points: int, spacing: float) -> None:
        if max_points < 2:
            raise ValueError(f"max_points: need at least 2, got {max_points}")
        if not spacing >= 0.0:
            raise ValueError(f"spacing: must be >= 0 m, got {spacing}")
        self.max_points, self.spacing = int(max_points), float(spacing)
        self._points = np.zeros((0, 3))
        self.version = 0  # counts changes, so a renderer knows when to resend

    @property
    def points(self) -> np.ndarray:
        """The kept points (K x 3) [m], oldest first (a copy)."""
        return self._points.copy()

    def extend(self, points: np.ndarray) -> None:
        """Append points (K x 3, or K x 2 on the ground, z = 0) [m]; non-finite rows are
        skipped."""
        points = np.asarray(points, dtype=float)
        if points.ndim != 2 or points.shape[1] not in (2, 3):
            raise ValueError(f"points: expected K x 2 or K x 3, got shape {points.shape}")
        if points.shape[1] == 2:
            points = np.column_stack([points, np.zeros(len(points))])
        kept, last = [], self._points[-1] if len(self._points) else None
        for point in points[np.all(np.isfinite(points), axis=1)]:
            if last is None or np.linalg.norm(point - last) >= self.spacing:
                kept.append(point)
                last = point
        if kept:
            self._points = np.vstack([self._points, kept])[-self.max_points :]
            self.version += 1

    def clear(self) -> None:
        self._points = np.zeros((0, 3))
        self.version += 1


def polyline_segments(points: np.ndarray, z: float, closed: bool = False) -> np.ndarray:
    """The (K-1) x 2 x 3 segments of a polyline (K x 2 or K x 3) drawn at height z [m]
    (closed: also back to the first point); (1 x 2 x 3) zeros when there are fewer than 2."""
    points = np.asarray(points, dtype=float)[:, :2]
    if closed and len(points) >= 3:
        points = np.vstack([points, points[:1]])
    if len(points) < 2:
        return np.zeros((1, 2, 3))
    ground = np.column_stack([points, np.full(len(points), z)])
    return np.stack([ground[:-1], ground[1:]], axis=1)


@dataclass(frozen=True)
class RobotDrawing:
    """The robot's drawing at one configuration, all in the world frame [m]:
    base position (3) and orientation (w, x, y, z, viser's order), the box centre (3), the leg
    segments (S x 2 x 3), the feet (4 x 3), the heading arrow (3 x 2 x 3: the shaft and two
    barbs, level at the base's height) and the heading's yaw [rad]."""

    base_position: np.ndarray
    base_wxyz: np.ndarray
    box_centre: np.ndarray
    leg_segments: np.ndarray
    feet: np.ndarray
    heading: np.ndarray
    yaw: float


class RobotSketch:
    """How to draw a RobotModel from pinocchio placements: a box over the hips, one line per
    link (between consecutive leg joints and from the knee to the foot frame)."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.data = robot.model.createData()
        # The box: the hips' extent in the base frame at the standing configuration (the
        # hips do not move in the base frame, so one configuration suffices).
        pin.forwardKinematics(robot.model, self.data, robot.q_standing)
        base = self.data.oMi[1]
        hips = np.array(
            [base.actInv(self.data.oMi[ids[0]]).translation for ids in robot.leg_joint_ids]
        )
        low, high = hips.min(axis=0), hips.max(axis=0)
        span = np.maximum(high - low, 1e-3)
        self.box_offset = (low + high) / 2.0  # box centre in the base frame [m]
        self.box_dimensions = (float(span[0]), float(span[1]), float(0.25 * min(span[0], span[1])))
        self.size = float(max(span[0], span[1]))  # a length scale for the drawing [m]

    def draw(self, q: np.ndarray) -> RobotDrawing:
        """The drawing at configuration q (nq: base position, quaternion x y z w, 12 joints)."""
        model = self.robot.model
        q = np.asarray(q, dtype=float)
        if q.shape != (model.nq,):
            raise ValueError(
                f"q: expected {model.nq} values for robot {self.robot.name!r}, got shape {q.shape}"
            )
        if not np.all(np.isfinite(q)):
            raise ValueError("q: non-finite value")
        if not 0.5 < np.linalg.norm(q[3:7]) < 1.5:
            raise ValueError(
                f"q[3:7]: the base quaternion is not a unit quaternion "
                f"(norm {np.linalg.norm(q[3:7]):.3g})"
            )
        q = q.copy()
        q[3:7] /= np.linalg.norm(q[3:7])  # tolerate a message's rounding of the quaternion
        pin.framesForwardKinematics(model, self.data, q)
        segments = []
        for ids, foot in zip(self.robot.leg_joint_ids, self.robot.foot_frame_ids):
            chain = [self.data.oMi[j].translation for j in ids] + [self.data.oMf[foot].translation]
            segments += [
                (a, b) for a, b in zip(chain[:-1], chain[1:]) if np.linalg.norm(b - a) > 1e-6
            ]
        base = self.data.oMi[1]  # joint 1: the free-flyer root of every RobotModel
        x, y, z, w = pin.Quaternion(base.rotation).coeffs()
        forward = base.rotation[:, 0]
        yaw = float(np.arctan2(forward[1], forward[0]))
        return RobotDrawing(
            base_position=base.translation.copy(),
            base_wxyz=np.array([w, x, y, z]),
            box_centre=base.act(self.box_offset),
            leg_segments=np.array(segments, dtype=float).reshape(-1, 2, 3),
            feet=np.array([self.data.oMf[f].translation for f in self.robot.foot_frame_ids]),
            heading=self.arrow(base.translation, yaw),
            yaw=yaw,
        )

    def arrow(self, origin: np.ndarray, yaw: float) -> np.ndarray:
        """The heading arrow (3 x 2 x 3): a shaft of 0.75 x the robot's size from ``origin``
        along ``yaw`` [rad], level, and two barbs at its tip."""
        length = 0.75 * self.size

        def along(angle: float, distance: float) -> np.ndarray:
            return np.array([np.cos(angle), np.sin(angle), 0.0]) * distance

        tip = origin + along(yaw, length)
        barbs = [tip + along(yaw + np.pi + side * 0.5, 0.2 * length) for side in (1.0, -1.0)]
        return np.array([[origin, tip], [tip, barbs[0]], [tip, barbs[1]]], dtype=float)


class LiveView:
    """The robot, its support polygon, the planned and measured ZMP and the body path in a
    viser scene (see the module docstring for the scene's nodes).

    server: the viser server to draw into (the caller owns it and stops it).
    max_trail_points, trail_spacing [m]: bounds of the ZMP routes and the body path (Trail).
    """

    def __init__(
        self,
        server: viser.ViserServer,
        robot: RobotModel,
        max_trail_points: int = 5000,
        trail_spacing: float = 0.002,
    ) -> None:
        self.server, self.robot = server, robot
        self.sketch = RobotSketch(robot)
        self.trails = {
            name: Trail(max_trail_points, trail_spacing)
            for name in ("planned_zmp", "measured_zmp", "body_path")
        }
        self._rendered = {name: -1 for name in self.trails}
        self.q = robot.q_standing.copy()
        self.contact = np.ones(len(robot.leg_names), dtype=bool)
        self.measured_zmp: Optional[np.ndarray] = None
        self.stamp = float("nan")
        self._state_version, self._rendered_state = 0, -1
        self.handles = self._build_scene()
        self.render()  # the standing robot's support polygon, before any state arrives

    # --- the scene ---------------------------------------------------------------------------
    def _build_scene(self) -> dict:
        scene, sketch = self.server.scene, self.sketch
        size = sketch.size
        drawing = sketch.draw(self.q)
        handles = {
            "/ground": scene.add_grid(
                "/ground",
                width=max(4.0, 8.0 * size),
                height=max(4.0, 8.0 * size),
                cell_size=0.1,
                section_size=0.5,
            ),
            "/robot": scene.add_frame("/robot", show_axes=False),
            # See-through, so that the ZMP routes under the body stay visible from above.
            "/robot/base": scene.add_box(
                "/robot/base",
                color=COLOURS["base"],
                dimensions=sketch.box_dimensions,
                opacity=0.6,
                position=drawing.box_centre,
                wxyz=drawing.base_wxyz,
            ),
            "/robot/legs": scene.add_line_segments(
                "/robot/legs", drawing.leg_segments, COLOURS["legs"], thickness=0.05 * size
            ),
            "/robot/feet": scene.add_point_cloud(
                "/robot/feet",
                drawing.feet,
                self._foot_colours(),
                point_size=0.07 * size,
                point_shape="circle",
                precision="float32",
            ),
            "/robot/heading": scene.add_line_segments(
                "/robot/heading", drawing.heading, COLOURS["heading"], thickness=0.04 * size
            ),
        }
        for name in ("support_polygon", "planned_zmp", "measured_zmp", "body_path"):
            handles["/" + name] = scene.add_line_segments(
                "/" + name,
                np.zeros((1, 2, 3)),
                COLOURS[name],
                thickness=_PIXELS[name],
                thickness_units="screen",
                visible=False,
            )
        # Start the camera to the right of and above the robot, looking a little ahead along +x,
        # the way it walks, steeply enough to see the routes on the ground between the legs;
        # "Reset View" in the browser returns here.
        ahead = drawing.base_position * np.array([1.0, 1.0, 0.0]) + np.array(
            [0.5 * size, 0.0, 0.0]
        )
        self.server.initial_camera.look_at = ahead
        self.server.initial_camera.position = ahead + size * np.array([-0.6, -1.4, 2.4])
        self.status = self.server.gui.add_markdown(self.status_text(), order=0)
        self._support_vertices = self._polygon(drawing.feet)
        return handles

    def _foot_colours(self) -> np.ndarray:
        return np.array(
            [COLOURS["foot_contact"] if c else COLOURS["foot_swing"] for c in self.contact],
            dtype=np.uint8,
        )

    def _polygon(self, feet: np.ndarray) -> np.ndarray:
        """Vertices (k x 2) [m] of the support polygon of the feet in contact (none: 0 x 2)."""
        if not self.contact.any():
            return np.zeros((0, 2))
        return SupportPolygon.from_points(feet[self.contact][:, :2]).vertices

    # --- recording state (cheap, at message rate) -------------------------------------------
    def show_robot(
        self, q: np.ndarray, contact: Optional[Sequence[bool]] = None, stamp: float = float("nan")
    ) -> None:
        """The robot at configuration q (nq) with these feet in contact (4 bools, leg_names order;
        None: unchanged); stamp [s]: the time it shows, for the status panel."""
        q = np.asarray(q, dtype=float)
        drawing = self.sketch.draw(q)  # validates q before anything is recorded
        if contact is not None:
            self.set_contact(contact)
        self.q, self.stamp = q.copy(), float(stamp)
        self.trails["body_path"].extend(drawing.base_position[None, :])
        self._state_version += 1

    def set_contact(self, contact: Sequence[bool]) -> None:
        """Which feet are in contact (4 bools, leg_names order)."""
        contact = np.asarray(contact, dtype=bool).reshape(-1)
        if contact.shape != (len(self.robot.leg_names),):
            raise ValueError(
                f"contact: expected {len(self.robot.leg_names)} flags "
                f"({', '.join(self.robot.leg_names)}), got {contact.shape[0]}"
            )
        if not np.array_equal(contact, self.contact):
            self.contact = contact
            self._state_version += 1

    def add_body_position(self, position: Sequence[float]) -> None:
        """A base position (x, y, z) [m] for the body path, without redrawing the robot (a
        source faster than the redraws gives every pose here; show_robot adds its own)."""
        self.trails["body_path"].extend(np.asarray(position, dtype=float).reshape(1, 3))

    def add_planned_zmp(self, route: np.ndarray) -> None:
        """Append a plan's ZMP route (K x 2) [m, world ground plane]."""
        route = np.asarray(route, dtype=float)
        if route.ndim != 2 or route.shape[1] != 2:
            raise ValueError(f"route: expected K x 2 ZMP points (x, y), got shape {route.shape}")
        self.trails["planned_zmp"].extend(route)

    def add_measured_zmp(self, point: Optional[Sequence[float]]) -> None:
        """The measured ZMP now (x, y) [m]; None or non-finite: no foot carries load."""
        if point is None or not np.all(np.isfinite(point)):
            self.measured_zmp = None
            return
        self.measured_zmp = np.asarray(point, dtype=float)[:2].copy()
        self.trails["measured_zmp"].extend(self.measured_zmp[None, :])

    # --- sending to the browsers (at the render rate) ---------------------------------------
    def render(self, trails: bool = True) -> None:
        """Send what changed since the last render to every connected browser; trails=False
        leaves the routes for a later render (each resend carries the whole route: a caller
        redrawing the robot often can send the routes less often)."""
        handles = self.handles
        if self._rendered_state != self._state_version:
            drawing = self.sketch.draw(self.q)
            handles["/robot/base"].position = drawing.box_centre
            handles["/robot/base"].wxyz = drawing.base_wxyz
            handles["/robot/legs"].points = drawing.leg_segments
            handles["/robot/feet"].points = drawing.feet
            handles["/robot/feet"].colors = self._foot_colours()
            handles["/robot/heading"].points = drawing.heading
            self._support_vertices = self._polygon(drawing.feet)
            polygon = handles["/support_polygon"]
            polygon.points = polyline_segments(
                self._support_vertices, _Z["support_polygon"], closed=True
            )
            polygon.visible = len(self._support_vertices) >= 2
            self._rendered_state = self._state_version
        for name, trail in self.trails.items():
            if trails and self._rendered[name] != trail.version:
                points = trail.points
                handle = handles["/" + name]
                handle.points = polyline_segments(points, _Z[name])
                handle.visible = len(points) >= 2
                self._rendered[name] = trail.version
        text = self.status_text()
        if text != self.status.content:  # an assignment is a message to every browser
            self.status.content = text

    def status_text(self) -> str:
        """The status panel (markdown): what is shown, in numbers."""
        x, y, z = self.q[:3]
        yaw = quaternion_yaw(*self.q[3:7])
        down = [leg for leg, c in zip(self.robot.leg_names, self.contact) if c]
        up = [leg for leg, c in zip(self.robot.leg_names, self.contact) if not c]
        zmp = (
            "none"
            if self.measured_zmp is None
            else f"({self.measured_zmp[0]:.3f}, {self.measured_zmp[1]:.3f}) m"
        )
        stamp = "-" if not np.isfinite(self.stamp) else f"{self.stamp:.3f} s"
        counts = ", ".join(
            f"{name.replace('_', ' ')} {len(trail.points)}" for name, trail in self.trails.items()
        )
        return (
            f"**robot** {self.robot.name} at t = {stamp}  \n"
            f"base x = {x:.3f} m, y = {y:.3f} m, z = {z:.3f} m, "
            f"heading {np.degrees(yaw):.1f} deg  \n"
            f"feet in contact: {' '.join(down) or 'none'}; "
            f"in the air: {' '.join(up) or 'none'}  \n"
            f"measured ZMP: {zmp}  \n"
            f"points: {counts}"
        )

    def support_vertices(self) -> np.ndarray:
        """The support polygon last sent to the browsers (k x 2) [m]."""
        return self._support_vertices.copy()
