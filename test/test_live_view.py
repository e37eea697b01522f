"""The live 3D view's scene (ROS-free): named nodes exist and follow the state they are given.

A real viser server on a free localhost port, no browser: the checks read the server-side
handles that viser sends to browsers, for both robots.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
import viser

from quad_gait_planner.viz.live_view import COLOURS, NODE_NAMES, LiveView, Trail, polyline_segments


@pytest.fixture(scope="module")
def server():
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    yield server
    server.stop()


@pytest.fixture
def view(server, robots):
    server.scene.reset()
    server.gui.reset()
    return LiveView(server, robots)


def feet_of(robot, q):
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array([data.oMf[f].translation for f in robot.foot_frame_ids])


def test_every_named_node_is_in_the_scene(view, server):
    names = set(server.scene._handle_from_node_name)
    assert set(NODE_NAMES) <= names, f"missing {sorted(set(NODE_NAMES) - names)}"
    assert set(view.handles) == set(NODE_NAMES)
    # Nothing recorded yet: the routes are hidden, the standing robot has all four feet down.
    assert not any(
        view.handles[n].visible for n in ("/planned_zmp", "/measured_zmp", "/body_path")
    )
    assert view.handles["/support_polygon"].visible
    assert np.array_equal(
        view.handles["/robot/feet"].colors, np.tile(COLOURS["foot_contact"], (4, 1))
    )


def test_the_drawing_is_the_robots_kinematics(view, robots):
    """Legs end at pinocchio's foot frames; the box sits between the hips."""
    robot = robots
    legs = view.handles["/robot/legs"].points
    feet = feet_of(robot, robot.q_standing)
    ends = legs[:, 1, :]
    for foot in feet:
        assert (
            np.min(np.linalg.norm(ends - foot, axis=1)) < 1e-5
        ), "a leg segment ends at each foot"
    assert len(legs) >= 2 * len(feet), "at least thigh and shank per leg"
    assert np.allclose(view.handles["/robot/feet"].points, feet, atol=1e-5)
    base = view.handles["/robot/base"]
    assert min(view.sketch.box_dimensions) > 0.0
    assert robot.q_standing[2] - 0.2 < base.position[2] < robot.q_standing[2] + 0.2


def test_the_robot_moves_when_the_state_changes(view, robots):
    robot = robots
    q = robot.q_standing.copy()
    q[0] += 0.3  # 0.3 m forward
    q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, 0.5)).coeffs()  # yawed 0.5 rad
    leg = robot.leg_q_indices(0)
    q[leg[1]] += 0.3  # lf hip and knee bent: the foot lifts
    q[leg[2]] += 0.3 * np.sign(q[leg[2]])
    before = {name: np.array(view.handles[name].points) for name in ("/robot/legs", "/robot/feet")}
    box_before = np.array(view.handles["/robot/base"].position)
    view.show_robot(q, contact=[False, True, True, True], stamp=1.25)
    assert np.array_equal(
        view.handles["/robot/feet"].points, before["/robot/feet"]
    ), "only render() sends"
    view.render()
    feet = feet_of(robot, q)
    assert np.allclose(view.handles["/robot/feet"].points, feet, atol=1e-5)
    assert not np.allclose(view.handles["/robot/legs"].points, before["/robot/legs"])
    box = np.array(view.handles["/robot/base"].position)
    assert box[0] - box_before[0] == pytest.approx(0.3, abs=0.1)
    wxyz = np.array(view.handles["/robot/base"].wxyz)
    assert np.allclose(
        wxyz, [np.cos(0.25), 0.0, 0.0, np.sin(0.25)], atol=1e-6
    ), "viser's w x y z order"
    colours = view.handles["/robot/feet"].colors
    assert (
        tuple(colours[0]) == COLOURS["foot_swing"] and tuple(colours[1]) == COLOURS["foot_contact"]
    )
    # The support polygon is the triangle of the three feet still down.
    polygon = view.support_vertices()
    assert len(polygon) == 3
    for vertex in polygon:
        assert np.min(np.linalg.norm(feet[1:, :2] - vertex, axis=1)) < 1e-9
    segments = view.handles["/support_polygon"].points
    assert segments.shape == (3, 2, 3) and np.allclose(
        segments[:, 1, :2], np.roll(segments[:, 0, :2], -1, axis=0)
    )
    assert "t = 1.250 s" in view.status.content and "in the air: lf" in view.status.content
    assert (
        "base x = 0.300 m" in view.status.content
        or f"base x = {q[0]:.3f} m" in view.status.content
    )


def test_routes_grow_and_are_shown(view):
    route = np.column_stack([np.linspace(0.0, 0.2, 50), 0.05 * np.sin(np.linspace(0.0, 3.0, 50))])
    view.add_planned_zmp(route)
    for point in route[:20] + 0.01:
        view.add_measured_zmp(point)
    view.add_measured_zmp(None)  # no load: the current point goes, the route stays
    view.add_body_position([0.0, 0.0, 0.3])
    view.add_body_position([0.1, 0.0, 0.3])
    view.render()
    planned = view.handles["/planned_zmp"]
    assert planned.visible and planned.points.shape == (49, 2, 3)
    assert np.allclose(planned.points[:, 0, :2], route[:-1], atol=1e-6)
    measured = view.handles["/measured_zmp"]
    assert measured.visible and measured.points.shape == (19, 2, 3)
    assert (
        measured.points[..., 2].min() > planned.points[..., 2].max()
    ), "drawn above each other, not fighting"
    assert "measured ZMP: none" in view.status.content
    assert "planned zmp 50, measured zmp 20, body path 2" in view.status.content
    path = view.handles["/body_path"]
    assert path.visible and np.allclose(
        path.points[0, :, :2], [[0.0, 0.0], [0.1, 0.0]]
    ), "on the ground"


def test_routes_can_wait_for_a_later_render(view):
    view.add_planned_zmp(np.array([[0.0, 0.0], [0.1, 0.0]]))
    view.show_robot(view.robot.q_standing, contact=[True, True, True, False])
    view.render(trails=False)
    assert not view.handles["/planned_zmp"].visible, "the route waits"
    assert (
        tuple(view.handles["/robot/feet"].colors[3]) == COLOURS["foot_swing"]
    ), "the robot does not"
    view.render()
    assert view.handles["/planned_zmp"].visible and view.handles["/planned_zmp"].points.shape == (
        1,
        2,
        3,
    )


def test_bad_input_is_rejected_naming_the_field(view, robots):
    with pytest.raises(ValueError, match="^q: expected"):
        view.show_robot(np.zeros(5))
    q = robots.q_standing.copy()
    q[8] = np.nan
    with pytest.raises(ValueError, match="^q: non-finite"):
        view.show_robot(q)
    q = robots.q_standing.copy()
    q[3:7] = 0.0
    with pytest.raises(ValueError, match=r"^q\[3:7\]: the base quaternion"):
        view.show_robot(q)
    with pytest.raises(ValueError, match="^contact: expected 4"):
        view.set_contact([True, False])
    with pytest.raises(ValueError, match="^route: expected K x 2"):
        view.add_planned_zmp(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="^points: expected"):
        view.trails["body_path"].extend(np.zeros((3, 3, 3)))
    with pytest.raises(ValueError):
        view.add_body_position([0.0, 1.0])


def test_trail_keeps_spaced_points_and_drops_the_oldest():
    trail = Trail(max_points=5, spacing=0.01)
    trail.extend(np.array([[0.0, 0.0], [0.005, 0.0], [0.02, 0.0], [np.nan, 0.0]]))
    assert np.allclose(
        trail.points, [[0.0, 0.0, 0.0], [0.02, 0.0, 0.0]]
    ), "too close and non-finite dropped"
    version = trail.version
    trail.extend(np.array([[0.02, 0.0, 0.0]]))
    assert trail.version == version, "nothing kept, nothing to resend"
    trail.extend(np.column_stack([np.arange(1, 8) * 0.1, np.zeros(7)]))
    assert len(trail.points) == 5 and trail.points[-1, 0] == pytest.approx(0.7)
    with pytest.raises(ValueError, match="^max_points"):
        Trail(1, 0.0)


def test_polyline_segments():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    closed = polyline_segments(square, 0.5, closed=True)
    assert closed.shape == (4, 2, 3) and np.all(closed[..., 2] == 0.5)
    assert np.allclose(closed[-1], [[0.0, 1.0, 0.5], [0.0, 0.0, 0.5]])
    assert polyline_segments(square, 0.0).shape == (3, 2, 3)
    assert polyline_segments(square[:1], 0.0).shape == (1, 2, 3), "a placeholder, drawn hidden"


def test_the_heading_arrow_follows_the_base_yaw(view, robots) -> None:
    q = robots.q_standing.copy()
    yaw = 2.5
    q[3:7] = [0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)]
    view.show_robot(q)
    view.render()
    shaft = np.array(view.handles["/robot/heading"].points)[0]
    direction = shaft[1] - shaft[0]
    np.testing.assert_allclose(shaft[0], q[:3], atol=1e-6)
    assert direction[2] == pytest.approx(0.0, abs=1e-6)
    assert np.arctan2(direction[1], direction[0]) == pytest.approx(yaw, abs=1e-5)
    assert "heading 143.2 deg" in view.status.content
