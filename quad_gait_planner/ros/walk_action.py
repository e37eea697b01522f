"""The planner's ``walk`` action (``quad_gait_msgs/Walk``): a sequence of step commands (or one
command and a cycle count) walked cycle by cycle, each planned under the exact ZMP constraints
by the planner's worker, published like a topic command and executed by the plant; then a
stopping motion (``planning.stopping``, itself ZMP-checked) leaves the robot at rest on four
feet.

Feedback after every executed cycle (its index, planned and measured margin, the distance so
far, its events); the result says whether the walk succeeded, how far it went and why it ended.
Each cycle is planned while the one before it executes (it follows without a pause), so a
cancel ends the walk after the cycle in hand and the one planned after it, with the stopping
motion.  A cycle the planner
refuses ends the walk (stopping first, when the robot is moving); a plant answer other than a
"done" without falls ends it at once (the robot's state is then unknown).  One walk at a time:
a goal sent while one runs is rejected.

The action server lives on a node of its own (``<planner>_walk``, in the planner's namespace)
spun by a two-thread executor in a thread of its own: a walk blocks its thread for as long as it
runs, while goals and cancels are answered on the other, and the planner's executor is never
held.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import rclpy
from quad_gait_msgs.action import Walk
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor

from .stamps import seconds_of

MAX_CYCLES = 1000
"""The longest walk one goal may ask for."""
ANSWER_MARGIN = 30.0
"""[s] how long after a trajectory's planned end the plant's answer may come."""
POLL = 0.1
"""[s] how often a waiting walk looks at its cancel request and the node."""


@dataclass
class WalkJob:
    """A walk's command for the planner's worker (``stop``: the stopping motion); ``answer`` is
    the GaitPlan published (None: the planner stopped, or with a ``route`` arrived), set before
    ``done``.  A walk_to's job has no command but a ``route``: the next cycle's command from the
    state the cycle starts in (None: arrived, and the worker sets ``arrived``); ``slower`` is
    told a command the worker slowed down to a feasible speed."""

    command: Optional[StepCommandMsg]
    stop: bool = False
    answer: Optional[GaitPlanMsg] = None
    done: threading.Event = field(default_factory=threading.Event)
    route: Optional[Callable] = None
    slower: Optional[Callable] = None
    arrived: bool = False


class WalkServer:
    """The ``walk`` action of a planner node (see the module docstring)."""

    def __init__(self, planner_node):
        self.planner = planner_node
        self.busy = False
        self.closing = False
        self.node = rclpy.create_node(
            f"{planner_node.get_name()}_walk",
            namespace=planner_node.get_namespace(),
            context=planner_node.context,
        )
        self.server = ActionServer(
            self.node,
            Walk,
            "walk",
            execute_callback=self.execute,
            goal_callback=self.on_goal,
            cancel_callback=lambda handle: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
        )
        from .walk_to_action import WalkToServer  # it builds on this module's jobs

        self.walk_to = WalkToServer(self)
        self.executor = MultiThreadedExecutor(num_threads=2, context=planner_node.context)
        self.executor.add_node(self.node)
        self.thread = threading.Thread(target=self.spin, name="walk-action", daemon=True)
        self.thread.start()

    def spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - the context went at shutdown
            pass

    def close(self) -> None:
        """End a walk in hand (its result says why) and stop serving."""
        self.closing = True
        self.executor.shutdown(timeout_sec=1.0)
        try:
            self.server.destroy()
            self.walk_to.destroy()
            self.node.destroy_node()
        except Exception:  # noqa: BLE001 - the context may be gone at shutdown
            pass

    def on_goal(self, goal) -> GoalResponse:
        return GoalResponse.REJECT if self.busy or self.closing else GoalResponse.ACCEPT

    # --- one walk ------------------------------------------------------------------------------
    def run(self, command: StepCommandMsg, stop: bool = False) -> Optional[GaitPlanMsg]:
        """Plan (and publish) one command through the planner's worker; its GaitPlan."""
        return self.run_job(WalkJob(command, stop))

    def run_job(self, job: WalkJob) -> Optional[GaitPlanMsg]:
        """Hand a job to the planner's worker and wait for it; its GaitPlan."""
        if not self.planner.submit(job):
            return None
        while not job.done.wait(POLL):
            if self.closing:
                return None
        return job.answer

    def wait(self, plan: GaitPlanMsg):
        """The plant's terminal answer about ``plan``'s trajectory (None: none in time, or the
        node is stopping)."""
        ahead = seconds_of(plan.execution_start) - self.planner.now()
        deadline = time.monotonic() + max(ahead, 0.0) + plan.time[-1] + ANSWER_MARGIN
        key = (plan.execution_start.sec, plan.execution_start.nanosec)
        while time.monotonic() < deadline and not self.closing:
            answer = self.planner.starts.wait_answer(key, POLL)
            if answer is not None:
                return answer
        return None

    def execute(self, goal_handle) -> Walk.Result:
        self.busy = True
        try:
            return self.walk(goal_handle)
        finally:
            self.busy = False

    def walk(self, goal_handle) -> Walk.Result:
        goal, result = goal_handle.request, Walk.Result()
        commands = list(goal.commands) or [goal.command] * max(int(goal.cycles), 0)
        if not commands or len(commands) > MAX_CYCLES:
            result.reason = (
                "commands: none given, and cycles is not positive"
                if not commands
                else f"commands: {len(commands)} cycles, more than {MAX_CYCLES}"
            )
            goal_handle.abort()
            return result

        def plan_next(cycle: int):
            if cycle >= len(commands):
                return None, None
            return commands[cycle], self.run(commands[cycle])

        def feedback(cycle: int, tag, plan, answer):
            return Walk.Feedback(
                cycle=cycle,
                cycles=len(commands),
                planned_margin=plan.min_zmp_margin,
                measured_margin=answer.min_cop_margin,
                distance=result.distance,
                events=list(answer.events),
            )

        return self.cycles(goal_handle, result, plan_next, feedback, commands[0])

    def cycles(self, goal_handle, result, plan_next, feedback, first_command):
        """Walk the cycles that ``plan_next(cycle)`` plans and publishes, as (tag, its GaitPlan;
        None: the planner stopped), or (None, None) when there are no more, or (None, reason)
        when the walk is to end there for that reason; then stop.

        Each cycle's successor is planned as soon as the cycle is published, before its
        plant's answer is awaited: it is chained to the cycle's planned end and follows it
        without a pause (a pause would leave the robot at rest where the plan has it moving).
        A cancel therefore ends the walk after the cycle in hand and the one already planned
        after it.  ``feedback(cycle, tag, plan, answer)`` is published after every executed
        cycle."""
        moving, last, cycle = False, first_command, 0
        if goal_handle.is_cancel_requested:
            return self.end(goal_handle, result, last, moving, "cancelled", cancel=True)
        tag, plan = plan_next(0)
        while True:
            if tag is None:
                cancel = goal_handle.is_cancel_requested and plan is None
                reason = plan or ("cancelled" if cancel else "")
                return self.end(goal_handle, result, last, moving, reason, cancel=cancel)
            if plan is None:
                return self.fail(goal_handle, result, "the planner stopped")
            if not plan.success:
                return self.end(goal_handle, result, last, moving, f"cycle {cycle}: {plan.reason}")
            cancelled = goal_handle.is_cancel_requested
            following = (None, None) if cancelled else plan_next(cycle + 1)
            answer = self.wait(plan)
            if answer is None:
                return self.fail(goal_handle, result, f"cycle {cycle}: no answer from the plant")
            self.add(result, answer)
            if answer.state != "done" or answer.falls:
                return self.fail(
                    goal_handle, result, f"cycle {cycle}: plant {answer.state}: {answer.reason}"
                )
            moving, last = True, plan.command
            result.cycles_walked = cycle + 1
            goal_handle.publish_feedback(feedback(cycle, tag, plan, answer))
            (tag, plan), cycle = following, cycle + 1

    @staticmethod
    def add(result: Walk.Result, answer) -> None:
        result.distance += answer.distance
        result.events = list(result.events) + list(answer.events)

    def fail(self, goal_handle, result: Walk.Result, reason: str) -> Walk.Result:
        result.success, result.reason = False, reason
        goal_handle.abort()
        return result

    def end(
        self, goal_handle, result, command, moving: bool, reason: str, cancel: bool = False
    ) -> Walk.Result:
        """Stop on four feet (when the robot walked), then answer: succeeded (no reason),
        cancelled or aborted (the reason)."""
        if moving:
            stop = self.run(command, stop=True)
            answer = None if stop is None or not stop.success else self.wait(stop)
            if answer is not None:
                self.add(result, answer)
            if answer is None or answer.state != "done" or answer.falls:
                why = "no stopping motion" if stop is None else stop.reason
                if answer is not None:
                    why = f"plant {answer.state}: {answer.reason}"
                return self.fail(goal_handle, result, f"{reason or 'walked'}; stop: {why}")
        if cancel:
            result.success = False
            result.reason = f"cancelled: at rest on four feet after {result.cycles_walked} cycles"
            goal_handle.canceled()
        elif reason:
            result.success, result.reason = False, reason
            goal_handle.abort()
        else:
            result.success = True
            goal_handle.succeed()
        return result
