"""The planner closes the loop over standard interfaces: it plans from the robot's measured state
(odom, joint_states) when the chain of planned cycles no longer describes the robot, follows the
plant's answers and restarts, ends the chain on ~/reset (std_srvs/Trigger), answers ~/plan
(quad_gait_msgs/Plan) without executing anything, takes its planning parameters at runtime, and
walks goals of the walk action (quad_gait_msgs/Walk) to rest, cancelled or not, and walks to a
goal pose or through a path's poses (quad_gait_msgs/WalkTo), turning in place on the way.

Installed planner and plant nodes (real time, so that the plant publishes its state between
trajectories, as a robot does) on a private ROS domain.
"""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import Pose, PoseStamped, Quaternion
from diagnostic_msgs.msg import DiagnosticArray
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry, Path
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from action_msgs.msg import GoalStatus
from quad_gait_msgs.action import Walk as WalkAction
from quad_gait_msgs.action import WalkTo as WalkToAction
from quad_gait_msgs.srv import Plan as PlanSrv
from rclpy.action import ActionClient
from sensor_msgs.msg import JointState
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.ros.node_processes import node_output
from ros_harness import close_client, domain_id, make_client, start_node, stop_node

pytestmark = [pytest.mark.ros, pytest.mark.slow]

OK = DiagnosticStatus.OK
KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
COMMAND = (0.2, 0.05, 0.05)  # a 4 s cycle


class Walk:
    """The planner and a (restartable) plant, and the test's client."""

    def __init__(self, domain: int):
        self.domain = domain
        self.planner = start_node("planner", domain, "-p", "start_delay:=0.3")
        self.plant = start_node("plant", domain)
        self.client = make_client(domain, "closed_loop_test")
        node = self.client.node
        self.plans: list = []
        node.create_subscription(GaitPlan, "gait_plan", self.plans.append, KEEP_ALL)
        self.status = self.client.collect(PlantStatus, "plant_status")
        self.odom = self.client.collect(Odometry, "odom", depth=10)
        self.health = self.client.collect(DiagnosticArray, "/diagnostics", depth=10)
        self.commands = node.create_publisher(StepCommand, "step_command", KEEP_ALL)
        self.reset = node.create_client(Trigger, "planner/reset")
        self.wait_plant()
        self.client.wait_for(
            lambda: self.commands.get_subscription_count() > 0, 120, "the planner", self.planner
        )

    def wait_plant(self) -> None:
        self.client.wait_for(
            lambda: self.client.node.count_publishers("odom") > 0
            and self.client.node.count_subscribers("joint_trajectory") > 0,
            120,
            "the plant",
            self.plant,
        )

    def send(self) -> GaitPlan:
        """Send COMMAND once the planner has a fresh measured state (its /diagnostics say so);
        its GaitPlan."""
        count = len(self.health)

        def fresh() -> bool:
            return any(
                status.name == "/planner: measured state" and status.level == OK
                for array in self.health[count:]
                for status in array.status
            )

        self.client.wait_for(fresh, 30, "a fresh measured state at the planner", self.plant)
        before = len(self.plans)
        msg = StepCommand(length=COMMAND[0], height=COMMAND[1], speed=COMMAND[2])
        self.commands.publish(msg)
        self.client.wait_for(lambda: len(self.plans) > before, 60, "a GaitPlan", self.planner)
        plan = self.plans[-1]
        assert plan.success, plan.reason + "\n" + node_output(self.planner)[-3000:]
        return plan

    def answer(self, plan: GaitPlan, *states: str, timeout: float = 30.0) -> PlantStatus:
        """The plant's first status in ``states`` about ``plan``'s trajectory."""

        def found():
            return [
                s
                for s in self.status
                if s.trajectory_stamp == plan.execution_start and s.state in states
            ]

        self.client.wait_for(found, timeout, f"plant_status {states}", self.plant)
        return found()[0]

    def close(self) -> str:
        close_client(self.client)
        return stop_node(self.planner) + stop_node(self.plant)


@pytest.fixture(scope="module")
def walk():
    walk = Walk(domain_id(91))
    try:
        yield walk
    finally:
        output = walk.close()
        assert "Traceback" not in output, output[-3000:]


def test_a_plant_restarted_mid_walk_is_walked_on_from_where_it_stands(walk):
    first = walk.send()
    assert first.start_state == "nominal"
    second = walk.send()  # while the first executes: it chains
    assert second.start_state == "chained"
    done = walk.answer(first, "done")
    assert done.tips == done.slips == done.falls == 0
    walk.answer(second, "executing")
    walk.client.spin_for(1.0)  # mid-cycle: the robot is swaying over three feet
    stop_node(walk.plant)
    walk.plant = start_node("plant", walk.domain)  # standing at the origin again
    walk.wait_plant()
    walk.client.spin_for(2.0)  # the planner looks for a new plant every second
    third = walk.send()
    assert third.start_state == "measured", node_output(walk.planner)[-3000:]
    assert abs(third.base_positions[0]) < 0.01, third.base_positions[:3]  # from the origin
    result = walk.answer(third, "done", "rejected", "aborted", timeout=30.0)
    assert result.state == "done", result.reason
    assert (result.tips, result.slips, result.falls) == (0, 0, 0), result.events
    assert result.distance == pytest.approx(COMMAND[0], rel=0.1)


def test_reset_ends_the_chain_and_the_walk_goes_on(walk):
    walk.client.wait_for(lambda: walk.reset.service_is_ready(), 30, "~/reset")
    future = walk.reset.call_async(Trigger.Request())
    walk.client.wait_for(future.done, 30, "the ~/reset answer")
    assert future.result().success and "measured state" in future.result().message
    plan = walk.send()
    # the robot has stopped where the chain ended, which planned it to walk on
    assert plan.start_state == "measured", plan.start_state
    result = walk.answer(plan, "done", "rejected", "aborted")
    assert result.state == "done", result.reason
    assert (result.tips, result.slips, result.falls) == (0, 0, 0), (
        plan.start_state,
        result.events,
    )


def plan_request(walk: Walk, **fields) -> PlanSrv.Response:
    client = walk.client.node.create_client(PlanSrv, "planner/plan")
    walk.client.wait_for(client.service_is_ready, 30, "~/plan")
    request = PlanSrv.Request(command=StepCommand(length=0.2, height=0.05, speed=0.05))
    for name, value in fields.items():
        setattr(request, name, value)
    future = client.call_async(request)
    walk.client.wait_for(future.done, 60, "the ~/plan answer")
    return future.result()


def standing_joints() -> JointState:
    robot = load_robot("default")
    angles = robot.q_standing[robot.joint_q_indices()].tolist()
    return JointState(name=list(robot.joint_names), position=angles)


def test_the_plan_service_answers_without_executing(walk):
    executing = len([s for s in walk.status if s.state == "executing"])
    answer = plan_request(walk)
    assert answer.plan.success, answer.plan.reason
    assert answer.trajectory.points and answer.plan.min_zmp_margin >= 0.03
    assert answer.plan.start_state in ("chained", "measured")
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = 1.0, -2.0, 0.2909
    pose.orientation.w = 1.0
    given = plan_request(walk, use_start_state=True, base_pose=pose, joints=standing_joints())
    assert given.plan.success and given.plan.start_state == "measured", given.plan.reason
    assert given.plan.base_positions[:2] == pytest.approx([1.0, -2.0], abs=1e-9)
    walk.client.spin_for(1.0)
    assert len([s for s in walk.status if s.state == "executing"]) == executing  # nothing ran


@pytest.mark.parametrize(
    "fields, reason",
    [
        (
            {"use_start_state": True, "base_pose": Pose(orientation=Quaternion(w=0.0))},
            "start state: base_pose, base_twist: orientation: not a rotation",
        ),
        ({"use_start_state": True, "base_pose": Pose(orientation=Quaternion(w=1.0))}, "joints:"),
        ({"command": StepCommand(length=-1.0, height=0.05, speed=0.05)}, "length:"),
    ],
    ids=["zero_quaternion", "no_joints", "bad_length"],
)
def test_a_bad_plan_request_is_answered_naming_the_field(walk, fields, reason):
    answer = plan_request(walk, **fields)
    assert not answer.plan.success and reason in answer.plan.reason, answer.plan.reason
    assert not answer.trajectory.points


def set_parameters(walk: Walk, **values) -> list:
    """Set the planner's parameters; the SetParametersResult of each."""
    client = AsyncParameterClient(walk.client.node, "planner")
    walk.client.wait_for(lambda: client.wait_for_services(timeout_sec=0.0), 30, "parameters")
    future = client.set_parameters([Parameter(name, value=v) for name, v in values.items()])
    walk.client.wait_for(future.done, 30, "set_parameters")
    return future.result().results


def test_planning_parameters_change_at_runtime_with_validation(walk):
    (result,) = set_parameters(walk, zmp_margin=0.06)  # more than the command's best 48.9 mm
    assert result.successful, result.reason
    try:
        answer = plan_request(walk)
        assert not answer.plan.success and "margin" in answer.plan.reason, answer.plan.reason
    finally:  # the later tests walk at the default margin
        (result,) = set_parameters(walk, zmp_margin=0.03)
    assert result.successful and plan_request(walk).plan.success
    refused = {
        "recheck_rate": (150.0, "recheck_rate"),  # not a multiple of output_rate
        "sequence": ("Z", "sequence"),
        "zmp_margin": (0.5, "zmp_margin"),
        "robot": ("solo12", "read-only"),
    }
    for name, (value, reason) in refused.items():
        (result,) = set_parameters(walk, **{name: value})
        assert not result.successful and reason in result.reason, (name, result.reason)
    assert plan_request(walk).plan.success  # the planner still plans as before


class WalkClient:
    """The walk action's client on the test's node."""

    def __init__(self, walk: Walk, action=WalkAction, name: str = "walk"):
        self.walk, self.action = walk, action
        self.client = ActionClient(walk.client.node, action, name)
        walk.client.wait_for(lambda: self.client.server_is_ready(), 30, f"the {name} action")
        self.feedback: list = []

    def send(self, **goal):
        future = self.client.send_goal_async(
            self.action.Goal(**goal), feedback_callback=lambda m: self.feedback.append(m.feedback)
        )
        self.walk.client.wait_for(future.done, 30, "the goal's acceptance")
        handle = future.result()
        assert handle.accepted
        return handle

    def result(self, handle, timeout: float = 90.0):
        future = handle.get_result_async()
        self.walk.client.wait_for(future.done, timeout, "the walk's result", self.walk.planner)
        return future.result()


def at_rest(walk: Walk) -> bool:
    """The robot's last measured base speed is below 1 mm/s."""
    walk.client.spin_for(0.5)
    twist = walk.odom[-1].twist.twist.linear
    return (twist.x**2 + twist.y**2 + twist.z**2) ** 0.5 < 1e-3


def test_a_walk_goes_its_cycles_and_stops_at_rest(walk):
    actions = WalkClient(walk)
    command = StepCommand(length=COMMAND[0], height=COMMAND[1], speed=COMMAND[2])
    answer = actions.result(actions.send(command=command, cycles=2))
    assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.reason
    result = answer.result
    assert result.success and result.reason == "" and result.cycles_walked == 2
    assert [f.cycle for f in actions.feedback] == [0, 1]
    assert all(f.planned_margin >= 0.03 and f.measured_margin > 0.0 for f in actions.feedback)
    assert result.distance == pytest.approx(2 * COMMAND[0], rel=0.1)
    assert not [e for e in result.events if e.startswith(("tip", "slip", "fall"))]
    assert at_rest(walk)


def test_a_cancelled_walk_stops_at_rest_on_four_feet(walk):
    actions = WalkClient(walk)
    command = StepCommand(length=COMMAND[0], height=COMMAND[1], speed=COMMAND[2])
    handle = actions.send(command=command, cycles=5)
    walk.client.wait_for(lambda: actions.feedback, 60, "the first cycle's feedback")
    cancel = handle.cancel_goal_async()
    walk.client.wait_for(cancel.done, 30, "the cancel's answer")
    answer = actions.result(handle)
    assert answer.status == GoalStatus.STATUS_CANCELED, answer.result.reason
    result = answer.result
    assert not result.success and result.reason.startswith("cancelled: at rest on four feet")
    assert 1 <= result.cycles_walked < 5
    assert not [e for e in result.events if e.startswith(("tip", "slip", "fall"))]
    assert at_rest(walk)


def test_a_walk_without_commands_is_aborted_naming_the_field(walk):
    actions = WalkClient(walk)
    answer = actions.result(actions.send(cycles=0))
    assert answer.status == GoalStatus.STATUS_ABORTED
    assert answer.result.reason.startswith("commands:"), answer.result.reason


def rest_pose(walk: Walk) -> tuple[float, float, float]:
    """The base's last measured x, y [m] and yaw [rad]."""
    pose = walk.odom[-1].pose.pose
    q = pose.orientation
    yaw = math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))
    return pose.position.x, pose.position.y, yaw


def test_walk_to_walks_to_a_goal_pose_turning_in_place_and_stops_at_rest(walk):
    actions = WalkClient(walk, WalkToAction, "walk_to")
    x0, y0, yaw0 = rest_pose(walk)
    goal = (x0 + 0.2 * math.cos(yaw0), y0 + 0.2 * math.sin(yaw0), yaw0 + math.pi / 10)
    answer = actions.result(actions.send(x=goal[0], y=goal[1], yaw=goal[2]), timeout=120.0)
    assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.reason
    result = answer.result
    assert result.success and result.reason == ""
    assert result.cycles_walked == len(actions.feedback) >= 2  # a stride, a turn (or two)
    assert all(f.planned_margin >= 0.03 for f in actions.feedback)
    assert not [e for e in result.events if e.startswith(("tip", "slip", "fall"))]
    assert at_rest(walk)
    x, y, yaw = rest_pose(walk)
    assert math.hypot(x - goal[0], y - goal[1]) <= 0.05
    assert abs(math.remainder(yaw - goal[2], 2 * math.pi)) <= math.radians(3)
    assert result.position_error <= 0.05 and abs(result.yaw_error) <= math.radians(3)
    assert result.x == pytest.approx(x, abs=0.01) and result.yaw == pytest.approx(yaw, abs=0.01)


def test_walk_to_follows_a_path_through_its_poses(walk):
    actions = WalkClient(walk, WalkToAction, "walk_to")
    x0, y0, yaw0 = rest_pose(walk)
    ahead = (math.cos(yaw0), math.sin(yaw0))
    path = Path()
    path.header.frame_id = "odom"
    for distance, yaw in ((0.1, None), (0.2, yaw0)):
        stamped = PoseStamped()
        stamped.pose.position.x = x0 + distance * ahead[0]
        stamped.pose.position.y = y0 + distance * ahead[1]
        if yaw is not None:
            stamped.pose.orientation = Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2))
        else:
            stamped.pose.orientation = Quaternion(x=0.0, y=0.0, z=0.0, w=0.0)
        path.poses.append(stamped)
    answer = actions.result(actions.send(path=path), timeout=120.0)
    assert answer.status == GoalStatus.STATUS_SUCCEEDED, answer.result.reason
    reached = [f.waypoint for f in actions.feedback]
    assert reached == sorted(reached) and reached[0] == 0 and reached[-1] == 1, reached
    assert answer.result.position_error <= 0.05
    assert abs(answer.result.yaw_error) <= math.radians(3)


@pytest.mark.parametrize(
    "goal, field",
    [
        ({"x": math.nan}, "x:"),
        (
            {"path": Path(header=Header(frame_id="map"), poses=[PoseStamped()])},
            "path.header.frame_id:",
        ),
    ],
)
def test_a_bad_walk_to_goal_is_aborted_naming_the_field(walk, goal, field):
    actions = WalkClient(walk, WalkToAction, "walk_to")
    answer = actions.result(actions.send(**goal))
    assert answer.status == GoalStatus.STATUS_ABORTED
    assert answer.result.reason.startswith(field), answer.result.reason
