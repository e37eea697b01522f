"""The ``planner`` node: step commands in; joint trajectories, gait plans and markers out.

Topics (relative, so remappable):
    step_command      quad_gait_msgs/StepCommand   in
    joint_trajectory  trajectory_msgs/JointTrajectory   out, one per feasible command
                      (trajectory_points)
    gait_plan         quad_gait_msgs/GaitPlan      out, exactly one per command
    latest_gait_plan  quad_gait_msgs/GaitPlan      out (latched): the newest feasible plan, for
                      a viewer that joins late
    zmp_markers       visualization_msgs/MarkerArray   out (latched): ZMP route, support
                      polygons, COM path
    planned_path      nav_msgs/Path                out (latched): the planned base path
    /diagnostics      diagnostic_msgs/DiagnosticArray  out, every second: queue, answers,
                      last solve, recording (``ros.diagnostics``)
    odom, joint_states  nav_msgs/Odometry, sensor_msgs/JointState  in: the measured state
                      (parameters odom_topic, joint_states_topic)
    plant_status      quad_gait_msgs/PlantStatus   in: the plant's answers

Services: ``~/reset`` (std_srvs/Trigger) ends the chain of cycles; ``~/plan``
(quad_gait_msgs/Plan) plans a command, from a given start state or the next command's, without
publishing or executing anything.  The planning parameters can be set at runtime
(``on_parameters``).

With the parameter mcap_path set, the node records the four topics it publishes into that MCAP
file (closed when the node stops).

Commands are planned one after another, each from the state where the previous plan ends or,
when that no longer describes the robot, from its measured state (``ros.cycle_starts``), and
each solve starts from the remembered answer nearest to its command and start state
(``warm_starts``); a command repeated from where its own cycle ended is the previous plan moved
on (``Planner.plan``).
Commands that arrive while one is being solved wait, in order, in a bounded queue; a command
that finds the queue full is answered at once with success = false (reason ``queue_length: ...``).
Solving happens on a worker thread so that the subscription keeps accepting (and answering)
commands; the subscription is reliable KEEP_ALL, so that no command is dropped before the node's
own queue sees it (a fast reliable publisher is held back by DDS flow control instead; the
callback only queues or rejects, so the DDS history drains as fast as commands come).
gait_plan is reliable KEEP_ALL as well, so that a burst's answers are not overwritten; a
transient-local depth-1 history would drop them (and the plant's contact schedules), hence the
separate latched latest_gait_plan.

Robustness: a second publisher on gait_plan (another planner on the domain) is reported with one
WARN line per appearance (checked at start and every second).  On SIGINT/SIGTERM (``run_node``)
the worker gets STOP_GRACE to finish the command in hand; an answer not published by then is
dropped, and nothing is published after ``stop()``.
"""

from __future__ import annotations

# First: a signal while the modules below load ends the planner executable quietly.
from .. import quiet_start  # noqa: F401

import math
import threading
import time
from collections import Counter, deque
from dataclasses import replace

from nav_msgs.msg import Path
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import StepCommand as StepCommandMsg
from quad_gait_msgs.srv import Plan as PlanSrv
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from ...gait.crawl import SEQUENCES
from ...model.robot_file import MAX_MIN_FOOT_LOAD
from ...model.robot_model import ROBOT_NAMES
from ...model.spec_fields import RobotSpecError
from ...planning.contact_forces import planned_contacts
from ...planning.nlp import NlpOptions
from ...planning.planner import TRAJECTORY_POINTS, GaitPlan, Planner, PlannerConfig, relative_start
from ...planning.routes import SLOWER_FRACTION
from ...planning.start_states import MEASURED, Start, measured_gait_state
from ...planning.stopping import STOP_STATUS, plan_stop
from ...planning.warm_starts import WarmStartMemory
from ..cycle_starts import CycleStarts
from ..diagnostics import OK, WARN, Health, Status, recording_status
from ..markers import zmp_markers
from ..measured_state import base_state, joint_positions
from ..parameters import ParameterSpec, declare, run_node
from ..planner_messages import (
    base_path_msg,
    command_from_msg,
    command_msg,
    gait_plan_msg,
    joint_trajectory_msg,
)
from ..recording import MCAP_PATH_PARAMETER, close_recording, record_published
from ..walk_action import WalkJob, WalkServer

ROBOT_FILE_MIN_FOOT_LOAD = -1.0
"""The min_foot_load parameter's default: any negative value takes the robot file's."""

PARAMETERS = (
    ParameterSpec(
        "robot",
        "default",
        f"a shipped robot's name ({', '.join(ROBOT_NAMES)}) or a robot file path",
    ),
    ParameterSpec(
        "sequence",
        "B",
        "leg swing sequence of the paper's fig. 7",
        choices=tuple(sorted(SEQUENCES)),
        runtime=True,
    ),
    ParameterSpec(
        "zmp_margin",
        0.03,
        "required ZMP distance inside the support polygon [m]",
        0.0,
        0.2,
        runtime=True,
    ),
    ParameterSpec(
        "min_foot_load",
        ROBOT_FILE_MIN_FOOT_LOAD,
        "the smallest share of the vertical contact force every stance foot must be able to "
        "carry (the ZMP kept inside the support polygon shrunk about its feet's centroid) [-]; "
        "negative: the robot file's min_foot_load",
        ROBOT_FILE_MIN_FOOT_LOAD,
        MAX_MIN_FOOT_LOAD,
        runtime=True,
    ),
    ParameterSpec(
        "mu_plan",
        NlpOptions().mu_plan,
        "friction coefficient the planned contact force may use, below the ground's (the "
        "plant's mu) [-]",
        0.01,
        2.0,
        runtime=True,
    ),
    ParameterSpec(
        "sample_rate",
        100.0,
        "NLP constraint samples per second in every phase [Hz]",
        100.0,
        1000.0,
        runtime=True,
    ),
    ParameterSpec(
        "output_rate",
        100.0,
        "gait_plan, marker and path samples per second [Hz]",
        10.0,
        1000.0,
        runtime=True,
    ),
    ParameterSpec(
        "recheck_rate",
        1000.0,
        "dense re-check rate, a multiple of output_rate [Hz]",
        100.0,
        10000.0,
        runtime=True,
    ),
    ParameterSpec(
        "trajectory_points",
        "adaptive",
        "joint_trajectory points: 'adaptive' (as few re-check samples "
        "as keep the quintic through them within {:g} rad, {:g} rad/s and {:g} rad/s^2 of the "
        "planned motion, at most {:g} s apart) or 'uniform' (one per output_rate sample, each "
        "with the planned joint torques as its effort)".format(
            *PlannerConfig().trajectory_tolerance, PlannerConfig().trajectory_spacing
        ),
        choices=TRAJECTORY_POINTS,
        runtime=True,
    ),
    ParameterSpec(
        "queue_length", 8, "commands that may wait while one is solved", 1, 1000, runtime=True
    ),
    ParameterSpec(
        "start_delay",
        0.5,
        "from the first trajectory's publication to its start [s]",
        0.0,
        10.0,
        runtime=True,
    ),
    ParameterSpec(
        "prepare_step_duration",
        1.0,
        "build at start-up the NLP whose class covers this step "
        "duration, so its first command does not wait ~0.7 s for it [s]; 0 = none",
        0.0,
        10.0,
    ),
    ParameterSpec("frame_id", "odom", "world frame of markers, paths and poses"),
    ParameterSpec("odom_topic", "odom", "the robot's measured base (nav_msgs/Odometry)"),
    ParameterSpec(
        "joint_states_topic",
        "joint_states",
        "the robot's measured joints (sensor_msgs/JointState)",
    ),
    ParameterSpec(
        "state_timeout",
        0.5,
        "a measured state older than this is not used (the cycle chains from the planned end "
        "state); 0: never plan from the measured state [s]",
        0.0,
        10.0,
        runtime=True,
    ),
    ParameterSpec(
        "state_tolerance",
        0.005,
        "a robot at rest further than this from the planned end state (base or a foot), or "
        "a drift measured at a cycle's end beyond it, moves the next start to the measured "
        "state [m]",
        0.0,
        1.0,
        runtime=True,
    ),
    MCAP_PATH_PARAMETER,
)
STOP_GRACE = 0.5
"""[s] how long stop() waits for the command being solved before dropping its answer."""
DUPLICATE_CHECK_PERIOD = 1.0
"""[s] how often the node looks for another publisher on gait_plan."""
TRAJECTORY_DEPTH = 10
"""joint_trajectory's history: trajectories not yet acknowledged by a slow reliable reader."""
INTERNAL_ERROR = "internal error: "
"""How the reason of a command that failed unexpectedly begins."""
PUBLISHED_TOPICS = (
    ("joint_trajectory", JointTrajectory),
    ("gait_plan", GaitPlanMsg),
    ("zmp_markers", MarkerArray),
    ("planned_path", Path),
)


PLANNER_PARAMETERS = (
    "sequence",
    "zmp_margin",
    "min_foot_load",
    "mu_plan",
    "sample_rate",
    "output_rate",
    "recheck_rate",
    "trajectory_points",
)
"""The runtime parameters that are the Planner's configuration."""


def planner_config(p: dict) -> PlannerConfig:
    """The PlannerConfig of the node's parameters."""
    return PlannerConfig(
        robot=p["robot"],
        sequence=p["sequence"],
        output_rate=p["output_rate"],
        recheck_rate=p["recheck_rate"],
        trajectory_points=p["trajectory_points"],
        nlp=replace(
            NlpOptions(),
            zmp_margin=p["zmp_margin"],
            min_foot_load=p["min_foot_load"] if p["min_foot_load"] >= 0.0 else None,
            mu_plan=p["mu_plan"],
            sample_rate=p["sample_rate"],
        ),
    )


class PlannerNode(Node):
    """Plans each step command from the end of the previous plan and publishes the results."""

    def __init__(self) -> None:
        super().__init__("planner")
        self.settings = declare(self, PARAMETERS, on_change=self.on_parameters)
        p = self.settings
        config = planner_config(p)
        self.get_logger().info(
            f"loading robot {p['robot']!r} (the first run on a machine compiles C code)"
        )
        try:
            self.planner = Planner(config)
        except RobotSpecError as error:
            raise ValueError(f"parameter robot: {str(error).removeprefix('robot: ')}") from None
        if p["prepare_step_duration"] > 0.0:
            self.planner.nlp(p["prepare_step_duration"])
        self.warm_starts = WarmStartMemory()
        self.queue: deque = deque()
        self.condition = threading.Condition()
        self.stopping = False
        self.publishing = threading.Lock()  # held while an answer is published; stop() takes it
        self.closed = False  # set by stop(): nothing is published after that
        self.planning = threading.Lock()  # the Planner, the chain: one solve at a time
        reliable = QoSProfile(depth=TRAJECTORY_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        # The last markers and path, for a viewer that joins late (and never more: a long
        # cycle's are megabytes).
        latched = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        every_command = QoSProfile(
            history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
        )
        self.trajectory_pub = self.create_publisher(JointTrajectory, "joint_trajectory", reliable)
        # KEEP_ALL too: a burst's rejections come as fast as its commands, and a KEEP_LAST
        # history would overwrite answers not yet acknowledged; KEEP_ALL holds only those.
        self.plan_pub = self.create_publisher(GaitPlanMsg, "gait_plan", every_command)
        self.latest_plan_pub = self.create_publisher(GaitPlanMsg, "latest_gait_plan", latched)
        self.marker_pub = self.create_publisher(MarkerArray, "zmp_markers", latched)
        self.path_pub = self.create_publisher(Path, "planned_path", latched)
        self.answers = Counter()  # gait_plan answers sent: planned, rejected, queue_full, failed
        self.last_answer: GaitPlan | None = None
        self.health = Health(self, self.health_report)
        self.recorder = record_published(
            self, p["mcap_path"], PUBLISHED_TOPICS, on_stopped=lambda _: self.health.publish()
        )
        self.create_subscription(StepCommandMsg, "step_command", self.on_command, every_command)
        self.starts = CycleStarts(self, self.planner.robot, self.settings)
        self.create_service(Trigger, "~/reset", self.on_reset)
        self.create_service(PlanSrv, "~/plan", self.on_plan_request)
        self.worker = threading.Thread(target=self.work, name="planner-worker", daemon=True)
        self.worker.start()
        self.walks = WalkServer(self)
        self.other_planners: frozenset = frozenset()
        self.check_other_planners()
        self.create_timer(DUPLICATE_CHECK_PERIOD, self.check_other_planners)
        self.get_logger().info(
            f"ready: robot {self.planner.robot.name}, sequence {p['sequence']}, "
            f"min_foot_load {self.planner.config.nlp.min_foot_load:g}"
        )

    def on_parameters(self, changed: dict) -> None:
        """Runtime parameters: a change of the planning ones builds a new Planner (the next
        command waits for a solve in hand; warm starts and the repeat shortcut start afresh);
        a ValueError (e.g. recheck_rate not a multiple of output_rate) rejects the change."""
        if changed.keys() & set(PLANNER_PARAMETERS):
            with self.planning:
                try:
                    planner = Planner(planner_config(self.settings), robot=self.planner.robot)
                except (ValueError, RobotSpecError) as error:
                    raise ValueError(str(error)) from None
                self.planner, self.warm_starts = planner, WarmStartMemory()
                self.starts.chain.previous = None
        if "state_tolerance" in changed:
            self.starts.chain.tolerance = changed["state_tolerance"]
        self.get_logger().info(
            "parameters set: "
            + ", ".join(f"{name} = {value!r}" for name, value in changed.items())
        )

    def on_reset(self, request, response):
        """~/reset: end the chain; the next command starts from the measured state."""
        self.starts.reset("reset (~/reset)")
        response.success = True
        response.message = (
            "chain ended: the next command starts from the measured state (when it is fresh "
            "and away from the plan; without one, from the standing pattern)"
        )
        return response

    def next_start(self) -> Start:
        """Where the next cycle starts (``CycleStarts.next_start``)."""
        return self.starts.next_start(self.now())

    def check_other_planners(self) -> None:
        """One WARN line when another node starts publishing on gait_plan (each would answer
        every command: two answers per command); again only after it has gone and come back."""
        if self.count_publishers("gait_plan") <= 1:
            self.other_planners = frozenset()
            return
        names = [
            f"{info.node_namespace.rstrip('/')}/{info.node_name}"
            for info in self.get_publishers_info_by_topic("gait_plan")
        ]
        me = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        if me in names:
            names.remove(me)  # this node's own publisher (another may have the same name)
        others = frozenset(names or ["an unnamed node"])
        if others - self.other_planners:
            topic = self.resolve_topic_name("gait_plan")
            self.get_logger().warning(
                f"another publisher on {topic}: {', '.join(sorted(others))}; two planners on "
                "one domain both answer every step_command (remap or use another ROS_DOMAIN_ID)"
            )
        self.other_planners = others

    def health_report(self) -> list:
        """/diagnostics: the command queue, the answers so far and the last solve; the
        recording."""
        last = self.last_answer
        values = {
            "queue": len(self.queue),
            "queue_length": self.settings["queue_length"],
            **{
                kind: self.answers[kind]
                for kind in ("planned", "rejected", "queue_full", "failed")
            },
            "last_solve_time": math.nan if last is None else last.solve_time,
            "last_iterations": 0 if last is None else last.iterations,
            "last_reason": "" if last is None else last.reason,
        }
        failed = self.answers["failed"]
        message = f"{sum(self.answers.values())} commands answered, {len(self.queue)} waiting" + (
            f"; {failed} failed with an internal error" if failed else ""
        )
        return [
            Status("planning", WARN if failed else OK, message, values),
            self.measured_status(),
            recording_status(self.recorder),
        ]

    def measured_status(self) -> Status:
        """/diagnostics: whether a measured state (odom and joint_states) is fresh."""
        timeout, listener = self.settings["state_timeout"], self.starts.listener
        if timeout <= 0.0:
            return Status("measured state", OK, "not used (state_timeout 0)", {})
        age = listener.age(self.now())
        values = {"age": age, "state_timeout": timeout}
        if age <= timeout:
            return Status("measured state", OK, f"fresh ({age:.3f} s old)", values)
        why = listener.problem or (
            "none received" if age == math.inf else f"{age:.1f} s old, over state_timeout"
        )
        return Status("measured state", WARN, f"not fresh: {why}", values)

    def now(self) -> float:
        """The node clock [s] (simulated time when use_sim_time is set)."""
        return self.get_clock().now().nanoseconds * 1e-9

    def on_command(self, msg: StepCommandMsg) -> None:
        """Queue a command, or answer at once when the queue is full."""
        with self.condition:
            if self.stopping:
                return
            if len(self.queue) >= self.settings["queue_length"]:
                full = True
            else:
                full = False
                self.queue.append(msg)
                self.condition.notify()
        if full:
            rejection = self.queue_full(msg)
            with self.publishing:
                if self.closed:
                    return
                try:
                    self.plan_pub.publish(
                        gait_plan_msg(rejection, msg, self.now(), self.settings["frame_id"])
                    )
                    self.answers["queue_full"] += 1
                except Exception as error:  # noqa: BLE001 - e.g. a subscriber that stopped reading
                    self.get_logger().warning(f"gait_plan: rejection not published: {error!r}")

    def submit(self, job: WalkJob) -> bool:
        """Queue a walk's command for the worker (past queue_length: a walk sends one at a
        time); false when the node is stopping."""
        with self.condition:
            if self.stopping:
                return False
            self.queue.append(job)
            self.condition.notify()
        return True

    def queue_full(self, msg: StepCommandMsg) -> GaitPlan:
        """The answer to a command that finds the queue full."""
        return GaitPlan(
            command=command_from_msg(msg),
            success=False,
            sequence=self.settings["sequence"],
            reason=f"queue_length: {self.settings['queue_length']} commands already "
            "waiting; command rejected, nothing planned",
        )

    def on_plan_request(self, request: PlanSrv.Request, response: PlanSrv.Response):
        """~/plan: plan one command from the request's start state, or from where the next
        command would start, and answer with the plan and its trajectory; nothing is published
        or executed, and the chain does not change.  Solved in the executor's thread, between
        two commands of the worker (PLANNING)."""
        with self.planning:
            self.answer_plan_request(request, response)
        return response

    def answer_plan_request(self, request: PlanSrv.Request, response: PlanSrv.Response) -> None:
        """Plan a ~/plan request into its response."""
        frame = self.settings["frame_id"]
        command = command_from_msg(request.command)
        try:
            start = self.requested_start(request) if request.use_start_state else None
        except ValueError as error:
            plan = GaitPlan(
                command=command,
                success=False,
                sequence=self.settings["sequence"],
                reason=f"start state: {error}; nothing planned",
            )
            response.plan = gait_plan_msg(plan, request.command, self.now(), frame)
            return
        start = start or self.next_start()
        plan = self.solve(command, start, relative_start(start.state))
        now = self.now()
        response.plan = gait_plan_msg(
            plan, request.command, now, frame, 0.0, start.source, self.planned_forces(plan)
        )
        if plan.success:
            response.trajectory = joint_trajectory_msg(
                plan, self.planner.robot, 0.0, frame, self.planned_efforts(plan)
            )

    def planned_forces(self, plan: GaitPlan):
        """The planned contact forces at a feasible plan's samples (``planned_contacts``; about
        0.1 ms a sample), else None."""
        return self._planned(plan, points=False)

    def planned_efforts(self, plan: GaitPlan):
        """The joint torques at a feasible plan's trajectory points when they are uniform, else
        None: between the adaptive points, as few as the joints' quintic needs (tenths of a
        second apart), a linear effort misses the load changes (measured: the demo's plant
        slipped once in each of its last two cycles), and the plant computes the same torques
        along the gait_plan's samples instead."""
        if self.planner.config.trajectory_points != "uniform":
            return None
        return self._planned(plan, points=True)

    def _planned(self, plan: GaitPlan, points: bool):
        if not plan.success:
            return None
        try:
            contacts = planned_contacts(
                self.planner.robot, plan, self.planner.config.nlp.min_foot_load, points
            )
        except Exception as error:  # noqa: BLE001 - the plan is still answered, without them
            self.get_logger().warning(f"contact forces: not computed: {error!r}")
            return None
        return contacts.torques if points else contacts.forces

    def requested_start(self, request: PlanSrv.Request) -> Start:
        """The start state a ~/plan request gives (ValueError naming what is wrong)."""
        robot = self.planner.robot
        try:
            position, quaternion, velocity = base_state(request.base_pose, request.base_twist)
        except ValueError as error:
            raise ValueError(f"base_pose, base_twist: {error}") from None
        try:
            joints = joint_positions(request.joints, list(robot.joint_names))
        except ValueError as error:
            raise ValueError(f"joints: {error}") from None
        state = measured_gait_state(robot, position, quaternion, velocity, joints)
        return Start(replace(state, time=self.starts.chain.state.time), MEASURED)

    def work(self) -> None:
        """The worker thread: plan queued commands in order until the node stops."""
        while True:
            with self.condition:
                while not self.queue and not self.stopping:
                    self.condition.wait()
                if self.stopping:
                    return
                msg = self.queue.popleft()
            job = msg if isinstance(msg, WalkJob) else None
            try:
                with self.planning:
                    if job is None:
                        self.plan_command(msg)
                    elif job.route is None:
                        job.answer = self.plan_command(job.command, job.stop)
                    else:
                        job.answer = self.plan_route_step(job)
            except Exception as error:  # noqa: BLE001 - the worker must outlive any one command
                if not self.closed:
                    self.get_logger().error(f"answering a command failed: {error!r}")
            finally:
                if job is not None:
                    job.done.set()
            time.sleep(0)  # hand the GIL to the executor: the commands' intake keeps pace

    def solve(self, command, start: Start, relative: tuple, stop: bool = False) -> GaitPlan:
        """The plan of ``command`` from ``start`` (``stop``: the stopping motion instead,
        ``planning.stopping``); an unexpected failure is an answer too (INTERNAL_ERROR)."""
        try:
            if stop:
                return plan_stop(self.planner, start.state, command)
            return self.planner.plan(
                command,
                start.state,
                self.warm_starts.for_command(command, relative),
                previous=start.previous,
            )
        except Exception as error:  # noqa: BLE001 - the node must answer and keep serving
            self.get_logger().error(f"planning failed unexpectedly: {error!r}")
            return GaitPlan(
                command=command,
                success=False,
                sequence=self.settings["sequence"],
                reason=f"{INTERNAL_ERROR}{error!r}",
            )

    def plan_route_step(self, job: WalkJob) -> GaitPlanMsg | None:
        """A walk_to's next cycle: its command from where the cycle starts (``job.route``; None:
        arrived, ``job.arrived``), at a feasible speed (a command found too fast is planned
        again at SLOWER_FRACTION of its largest feasible speed, which the route then keeps),
        planned and published as a command's."""
        start = self.next_start()
        command = job.route(start.state)
        if command is None:
            job.arrived = True
            return None
        relative = relative_start(start.state)
        plan = self.solve(command, start, relative)
        if not plan.success and plan.max_feasible_speed:
            command = replace(command, speed=SLOWER_FRACTION * plan.max_feasible_speed)
            plan = self.solve(command, start, relative)
            if plan.success and job.slower is not None:
                job.slower(command)
        msg = command_msg(command)
        efforts = self.planned_efforts(plan)
        with self.publishing:
            if not self.closed:
                return self.publish_plan(plan, msg, command, relative, start, efforts)
        return None

    def plan_command(self, msg: StepCommandMsg, stop: bool = False) -> GaitPlanMsg | None:
        """Plan one command (or the stopping motion) and publish everything it produces
        (exactly one GaitPlan, returned; None once closed)."""
        command = command_from_msg(msg)
        start = self.next_start()
        relative = relative_start(start.state)
        plan = self.solve(command, start, relative, stop)
        efforts = self.planned_efforts(plan)
        with self.publishing:
            if not self.closed:
                return self.publish_plan(plan, msg, command, relative, start, efforts)
        return None

    def publish_plan(
        self, plan: GaitPlan, msg: StepCommandMsg, command, relative, source: Start, efforts
    ) -> GaitPlanMsg:
        """Publish a plan: its trajectory (with ``efforts``), markers and path if feasible, then
        its GaitPlan (with the planned contact forces, computed once the trajectory is out)
        always."""
        frame = self.settings["frame_id"]
        now = self.now()
        start = 0.0
        if plan.success:
            start = self.starts.published(plan, source, now)
            self.trajectory_pub.publish(
                joint_trajectory_msg(plan, self.planner.robot, start, frame, efforts)
            )
            self.marker_pub.publish(zmp_markers(plan, now, frame))
            self.path_pub.publish(base_path_msg(plan, start, frame))
            if plan.warm_start is not None:
                self.warm_starts.remember(plan.command, plan.warm_start, relative)
            what = (
                f"a stop in {plan.step_duration:.2f} s"
                if plan.solver_status == STOP_STATUS
                else f"length {command.length} m, height {command.height} m, "
                f"speed {command.speed} m/s"
                + (
                    f", lateral {command.lateral} m, turn {command.turn} rad"
                    if command.steers
                    else ""
                )
                + f": per {plan.per:.3f}, yh {plan.yh:.4f} m"
            )
            self.get_logger().info(
                f"planned {what}, margin {plan.recheck_margin * 1000:.1f} mm, "
                f"{plan.solve_time * 1000:.0f} ms"
            )
        else:
            self.get_logger().warning(f"command rejected: {plan.reason}")
        forces = self.planned_forces(plan)
        answer = gait_plan_msg(plan, msg, now, frame, start, source.source, forces)
        self.plan_pub.publish(answer)
        if plan.success:
            self.latest_plan_pub.publish(answer)
        failed = plan.reason.startswith(INTERNAL_ERROR)
        self.answers["planned" if plan.success else "failed" if failed else "rejected"] += 1
        self.last_answer = plan
        return answer

    def stop(self) -> None:
        """Stop the worker thread (STOP_GRACE for the command in hand, else its answer is
        dropped), then finish the recording: nothing is published after that."""
        with self.condition:
            self.stopping = True
            self.queue.clear()
            self.condition.notify()
        self.walks.close()
        self.worker.join(timeout=STOP_GRACE)
        self.abandoned_work = self.worker.is_alive()  # run_node then exits without finalizing
        with self.publishing:
            self.closed = True
        close_recording(self, self.recorder)


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``ros2 run quad_gait_planner planner``."""
    run_node(PlannerNode, "planner", argv)


if __name__ == "__main__":
    main()
