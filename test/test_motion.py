"""Key points -> whole-body motion (paper section 3): q, v and a are consistent with one another
and put the feet where they were asked to be.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from quad_gait_planner.model.kinematics import UnreachableError
from quad_gait_planner.gait.motion import whole_body_motion

SAMPLES = 501  # 1 s at a 2 ms step


@pytest.fixture(scope="module")
def planned(robots, geometries_of, key_points):
    points = key_points(robots, np.linspace(0.0, 1.0, SAMPLES))
    return points, whole_body_motion(robots, geometries_of(robots), *points.arguments())


def _richardson(central_1, central_2):
    """(4 D_h - D_2h) / 3: central differences with steps h and 2h, error O(h^4)."""
    return (4.0 * central_1 - central_2) / 3.0


def test_shapes_and_base(robots, planned) -> None:
    points, motion = planned
    model = robots.model
    assert motion.q.shape == (SAMPLES, model.nq)
    assert motion.v.shape == (SAMPLES, model.nv) and motion.a.shape == (SAMPLES, model.nv)
    np.testing.assert_array_equal(motion.time, points.time)
    np.testing.assert_array_equal(motion.q[:, :3], points.base_position)
    np.testing.assert_array_equal(motion.q[:, 3:7], np.tile([0.0, 0.0, 0.0, 1.0], (SAMPLES, 1)))
    np.testing.assert_array_equal(motion.v[:, :3], points.base_velocity)
    np.testing.assert_array_equal(motion.v[:, 3:6], 0.0)
    np.testing.assert_array_equal(motion.a[:, :3], points.base_acceleration)
    np.testing.assert_array_equal(motion.a[:, 3:6], 0.0)
    joints = motion.q[:, robots.joint_q_indices()]
    assert np.all(joints >= robots.lower_limit) and np.all(joints <= robots.upper_limit)


def test_velocity_is_derivative_of_q(robots, planned) -> None:
    _, motion = planned
    model, step = robots.model, motion.time[1] - motion.time[0]
    interior = range(2, SAMPLES - 2)
    estimate = np.array(
        [
            _richardson(
                pin.difference(model, motion.q[k - 1], motion.q[k + 1]) / (2 * step),
                pin.difference(model, motion.q[k - 2], motion.q[k + 2]) / (4 * step),
            )
            for k in interior
        ]
    )
    reference = motion.v[2:-2]
    assert np.abs(reference[:, 6:]).max() > 0.5  # the joints move briskly
    np.testing.assert_allclose(estimate, reference, atol=1e-7 * np.abs(reference).max(), rtol=0)


def test_acceleration_is_derivative_of_v(robots, planned) -> None:
    _, motion = planned
    step = motion.time[1] - motion.time[0]
    v = motion.v
    estimate = _richardson((v[3:-1] - v[1:-3]) / (2 * step), (v[4:] - v[:-4]) / (4 * step))
    reference = motion.a[2:-2]
    assert np.abs(reference[:, 6:]).max() > 3.0
    np.testing.assert_allclose(estimate, reference, atol=1e-6 * np.abs(reference).max(), rtol=0)


def test_feet_follow_the_key_points(robots, planned) -> None:
    points, motion = planned
    model = robots.model
    data = model.createData()
    worst_position = worst_velocity = 0.0
    for k in range(0, SAMPLES, 5):
        pin.forwardKinematics(model, data, motion.q[k], motion.v[k])
        pin.updateFramePlacements(model, data)
        for leg, frame in enumerate(robots.foot_frame_ids):
            worst_position = max(
                worst_position,
                np.abs(data.oMf[frame].translation - points.foot_position[k, leg]).max(),
            )
            velocity = pin.getFrameVelocity(
                model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
            worst_velocity = max(
                worst_velocity, np.abs(velocity.linear - points.foot_velocity[k, leg]).max()
            )
    assert worst_position < 1e-9
    assert worst_velocity < 1e-9
    # The swing foot really swings: it leaves the ground by the requested lift.
    assert points.foot_position[:, 0, 2].max() > 0.03


def test_unreachable_foot_names_the_time(robots, geometries_of, key_points) -> None:
    time = np.linspace(0.0, 1.0, 51)
    points = key_points(robots, time)
    points.foot_position[37, 2, 2] = -1.0  # left-hind foot a metre below the ground at t = 0.74 s
    with pytest.raises(UnreachableError, match=r"t = 0\.740 s: leg lh\b.*beyond"):
        whole_body_motion(robots, geometries_of(robots), *points.arguments())
