"""The planner's ``walk_to`` action (``quad_gait_msgs/WalkTo``): walk to a goal pose in odom, or
through the poses of a ``nav_msgs/Path``, cycle by cycle, then stop at rest on four feet.

Every cycle's command comes from where that cycle starts (``planning.routes``: turn in place to
face the waypoint, walk straight to it, turn in place to the goal's yaw), so a robot the plant
moved off the plan (the planner then starts from its measured state) is routed from where it is.
A command found too fast is walked at 75 % of its largest feasible speed
(``routes.SLOWER_FRACTION``), which the route keeps for the rest of the walk.  Feedback after
every executed cycle; the result gives the final pose (measured when the planner has a fresh
measured state) and its error.  It shares the ``walk`` action's node, worker, stopping and
cancelling (``walk_action``), and one walk runs at a time.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import cached_property
from types import SimpleNamespace
from typing import Optional

import numpy as np

from quad_gait_msgs.action import WalkTo
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup

from ..gait.crawl import GaitState
from ..gait.motion import quaternion_yaw
from ..planning.routes import pose_error, rest_offset, route_commands, route_limits, wrapped
from .walk_action import MAX_CYCLES, WalkJob


def _yaw_of(x: float, y: float, z: float, w: float) -> Optional[float]:
    """The heading [rad] of a quaternion (None: all zero, no orientation)."""
    return None if x == y == z == w == 0.0 else quaternion_yaw(x, y, z, w)


def _key(command) -> tuple:
    """A route command's stride and turn, rounded: the same cycle of a route recomputed from the
    next start differs in the last digits."""
    return (round(command.length, 6), round(command.turn, 6))


def waypoints(goal, frame_id: str) -> list[tuple]:
    """The goal's waypoints (x, y, yaw; yaw None on a path's inner poses); ValueError naming the
    field when one is not finite or the path is in another frame."""
    poses = list(goal.path.poses)
    if not poses:
        values = (("x", goal.x), ("y", goal.y), ("yaw", goal.yaw))
        for name, value in values:
            if not math.isfinite(value):
                raise ValueError(f"{name}: must be finite, got {value}")
        return [(goal.x, goal.y, goal.yaw)]
    frame = goal.path.header.frame_id
    if frame not in ("", frame_id):
        raise ValueError(f"path.header.frame_id: {frame!r} is not the planner's {frame_id!r}")
    if len(poses) > MAX_CYCLES:
        raise ValueError(f"path.poses: {len(poses)} poses, more than {MAX_CYCLES}")
    points = []
    for index, stamped in enumerate(poses):
        p, o = stamped.pose.position, stamped.pose.orientation
        if not all(math.isfinite(v) for v in (p.x, p.y, o.x, o.y, o.z, o.w)):
            raise ValueError(f"path.poses[{index}]: not finite")
        points.append((p.x, p.y, None))
    o = poses[-1].pose.orientation
    last = _yaw_of(o.x, o.y, o.z, o.w)
    points[-1] = (points[-1][0], points[-1][1], last)
    return points


class WalkToServer:
    """The ``walk_to`` action beside a planner node's ``walk`` (see the module docstring)."""

    def __init__(self, walks):
        self.walks = walks
        self.offset = rest_offset(GaitState.standing(walks.planner.planner.robot))
        self.server = ActionServer(
            walks.node,
            WalkTo,
            "walk_to",
            execute_callback=self.execute,
            goal_callback=walks.on_goal,
            cancel_callback=lambda handle: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
        )

    @cached_property
    def limits(self):
        """The planner's route limits (``routes.route_limits``), found at the first goal."""
        return route_limits(self.walks.planner.planner)

    def destroy(self) -> None:
        self.server.destroy()

    def execute(self, goal_handle) -> WalkTo.Result:
        self.walks.busy = True
        try:
            return self.walk_to(goal_handle)
        finally:
            self.walks.busy = False

    def route(self, goal: tuple, speeds: dict):
        """The next cycle's command toward ``goal`` from a start state (None: there)."""

        def next_command(state: GaitState):
            commands = route_commands(state, goal, self.offset, self.limits)
            if not commands:
                return None
            command = commands[0]
            return replace(command, speed=speeds.get(_key(command), command.speed))

        return next_command

    def walk_to(self, goal_handle) -> WalkTo.Result:
        walks, result = self.walks, WalkTo.Result()
        try:
            points = waypoints(goal_handle.request, walks.planner.settings["frame_id"])
        except ValueError as error:
            result.reason = str(error)
            goal_handle.abort()
            return result
        speeds: dict = {}

        def slower(command) -> None:
            speeds[_key(command)] = command.speed

        waypoint = [0]

        def plan_next(cycle: int):
            """The next cycle toward the current waypoint, moving on to the next waypoint when
            the route says it is there."""
            if cycle >= MAX_CYCLES:
                return None, f"cycles: the goal not reached in {MAX_CYCLES} cycles"
            while True:
                job = WalkJob(None, route=self.route(points[waypoint[0]], speeds), slower=slower)
                plan = walks.run_job(job)
                if not job.arrived:
                    return waypoint[0], plan
                if waypoint[0] + 1 == len(points):
                    return None, None
                waypoint[0] += 1

        def feedback(cycle: int, tag, plan, answer):
            planned = SimpleNamespace(  # the cycle's planned end
                feet=np.reshape(plan.foot_positions[-12:], (4, 3)),
                yaw=_yaw_of(*plan.base_orientations[-4:]),
            )
            return WalkTo.Feedback(
                cycle=cycle,
                waypoint=tag,
                planned_margin=plan.min_zmp_margin,
                measured_margin=answer.min_cop_margin,
                distance_to_goal=pose_error(planned, points[tag], self.offset)[0],
                events=list(answer.events),
            )

        return self.finish(walks.cycles(goal_handle, result, plan_next, feedback, None), points)

    def finish(self, result: WalkTo.Result, points: list) -> WalkTo.Result:
        """The result with the final pose (measured if fresh, else planned) and its error."""
        node = self.walks.planner
        latest = node.starts.listener.fresh(node.now(), node.settings["state_timeout"])
        state = latest[1] if latest is not None else node.starts.chain.state
        result.x, result.y = (float(v) for v in state.body_position[:2])
        result.yaw = float(state.yaw)
        if points:
            goal = points[-1]
            result.position_error = math.hypot(goal[0] - result.x, goal[1] - result.y)
            result.yaw_error = 0.0 if goal[2] is None else wrapped(goal[2] - result.yaw)
        return result
