"""The interfaces of the closed-loop ROS work: tf2_msgs/TFMessage (msg_defs/tf2_msgs where the
environment has none), the quad_gait_msgs Walk action and Plan service, GaitPlan.start_state.

Serialisation needs rclpy but no context, so these run in ``make test-fast`` too (after
``make build``, inside scripts/with_env.sh).
"""

from __future__ import annotations

import pytest

LEG_NAMES = ["lf", "rf", "lh", "rh"]
JOINT_NAMES = [f"{leg}_{joint}" for leg in LEG_NAMES for joint in ("haa", "hfe", "kfe")]


def _round_trip(message):
    from rclpy.serialization import deserialize_message, serialize_message

    data = serialize_message(message)
    assert isinstance(data, bytes) and len(data) > 0
    back = deserialize_message(data, type(message))
    assert back is not message
    return back


def _step_command(length: float = 0.15):
    from quad_gait_msgs.msg import StepCommand

    command = StepCommand()
    command.header.stamp.sec = 7
    command.header.stamp.nanosec = 250_000_000
    command.header.frame_id = "base_link"
    command.length = length
    command.height = 0.05
    command.speed = 0.1
    return command


def _tf_message():
    from geometry_msgs.msg import TransformStamped
    from tf2_msgs.msg import TFMessage

    transforms = []
    for k, child in enumerate(["base_link", "lf_foot"]):
        transform = TransformStamped()
        transform.header.stamp.sec = 3
        transform.header.stamp.nanosec = 1_000 * k
        transform.header.frame_id = "odom" if k == 0 else "base_link"
        transform.child_frame_id = child
        transform.transform.translation.x = 0.1 + k
        transform.transform.translation.y = -0.02
        transform.transform.translation.z = 0.235
        transform.transform.rotation.z = 0.0998334
        transform.transform.rotation.w = 0.9950042
        transforms.append(transform)
    return TFMessage(transforms=transforms)


def _walk_goal():
    from quad_gait_msgs.action import Walk

    return Walk.Goal(
        commands=[_step_command(0.1), _step_command(0.15)],
        command=_step_command(0.12),
        cycles=3,
    )


def _walk_result():
    from quad_gait_msgs.action import Walk

    return Walk.Result(
        success=False,
        reason="fall: base height below 0.12 m",
        cycles_walked=2,
        distance=0.287,
        events=["tip lf t=1.250: foot left the ground in stance", "fall t=2.900: base height"],
    )


def _walk_feedback():
    from quad_gait_msgs.action import Walk

    return Walk.Feedback(
        cycle=1,
        cycles=3,
        planned_margin=0.021,
        measured_margin=0.017,
        distance=0.29,
        events=["slip rh t=1.730: |f_t| > mu f_n"],
    )


def _plan_request():
    from quad_gait_msgs.srv import Plan

    request = Plan.Request(command=_step_command(), use_start_state=True)
    request.base_pose.position.x = 0.4
    request.base_pose.position.z = 0.235
    request.base_pose.orientation.w = 1.0
    request.base_twist.linear.x = 0.1
    request.base_twist.angular.z = -0.01
    request.joints.header.stamp.sec = 9
    request.joints.name = list(JOINT_NAMES)
    request.joints.position = [0.1, 0.8, -1.6] * 4
    request.joints.velocity = [0.0] * 12
    return request


def _plan_response():
    from quad_gait_msgs.msg import GaitPlan
    from quad_gait_msgs.srv import Plan
    from trajectory_msgs.msg import JointTrajectoryPoint

    plan = GaitPlan(command=_step_command(), success=True, reason="ok", start_state="measured")
    plan.header.frame_id = "odom"
    plan.sequence = "A"
    plan.time = [0.0, 0.01, 0.02]
    plan.planned_zmp_x = [0.0, 0.001, 0.002]
    plan.planned_zmp_y = [0.0, -0.001, -0.002]
    plan.contact_mask = [0b1111, 0b1110, 0b1110]
    plan.leg_names = list(LEG_NAMES)
    response = Plan.Response(plan=plan)
    response.trajectory.header.frame_id = "odom"
    response.trajectory.joint_names = list(JOINT_NAMES)
    for k in range(3):
        point = JointTrajectoryPoint(positions=[0.1 * k] * 12, velocities=[0.0] * 12)
        point.time_from_start.nanosec = 10_000_000 * k
        response.trajectory.points.append(point)
    return response


def test_tf_message_is_the_standard_definition():
    from tf2_msgs.msg import TFMessage

    assert TFMessage.get_fields_and_field_types() == {
        "transforms": "sequence<geometry_msgs/TransformStamped>"
    }


def test_walk_action_fields():
    from quad_gait_msgs.action import Walk

    assert Walk.Goal.get_fields_and_field_types() == {
        "commands": "sequence<quad_gait_msgs/StepCommand>",
        "command": "quad_gait_msgs/StepCommand",
        "cycles": "int32",
    }
    assert Walk.Result.get_fields_and_field_types() == {
        "success": "boolean",
        "reason": "string",
        "cycles_walked": "int32",
        "distance": "double",
        "events": "sequence<string>",
    }
    assert Walk.Feedback.get_fields_and_field_types() == {
        "cycle": "int32",
        "cycles": "int32",
        "planned_margin": "double",
        "measured_margin": "double",
        "distance": "double",
        "events": "sequence<string>",
    }


def test_walk_is_an_action_rclpy_can_serve():
    """The generated action plumbing (send_goal, get_result, feedback) carries these types."""
    from quad_gait_msgs.action import Walk

    send_goal = Walk.Impl.SendGoalService.Request.get_fields_and_field_types()
    assert send_goal["goal"] == "quad_gait_msgs/Walk_Goal"
    get_result = Walk.Impl.GetResultService.Response.get_fields_and_field_types()
    assert get_result["result"] == "quad_gait_msgs/Walk_Result"
    assert Walk.Impl.FeedbackMessage.get_fields_and_field_types()["feedback"] == (
        "quad_gait_msgs/Walk_Feedback"
    )


def test_plan_service_fields():
    from quad_gait_msgs.srv import Plan

    assert Plan.Request.get_fields_and_field_types() == {
        "command": "quad_gait_msgs/StepCommand",
        "use_start_state": "boolean",
        "base_pose": "geometry_msgs/Pose",
        "base_twist": "geometry_msgs/Twist",
        "joints": "sensor_msgs/JointState",
    }
    assert Plan.Response.get_fields_and_field_types() == {
        "plan": "quad_gait_msgs/GaitPlan",
        "trajectory": "trajectory_msgs/JointTrajectory",
    }


def test_gait_plan_has_start_state():
    from quad_gait_msgs.msg import GaitPlan

    assert GaitPlan.get_fields_and_field_types()["start_state"] == "string"
    assert GaitPlan().start_state == ""
    assert _round_trip(GaitPlan(start_state="chained")).start_state == "chained"


@pytest.mark.parametrize(
    "make_msg",
    [_tf_message, _walk_goal, _walk_result, _walk_feedback, _plan_request, _plan_response],
    ids=[
        "TFMessage", "Walk.Goal", "Walk.Result", "Walk.Feedback", "Plan.Request", "Plan.Response"
    ],
)
def test_serialisation_round_trip(make_msg):
    message = make_msg()
    assert _round_trip(message) == message
