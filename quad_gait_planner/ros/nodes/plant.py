"""The ``plant`` node: joint trajectories in; the simulated robot's motion, contacts and
events out.

Topics (relative, so remappable):
    joint_trajectory      trajectory_msgs/JointTrajectory   in: what to execute
    gait_plan             quad_gait_msgs/GaitPlan           in: the contact schedule (and base
                          motion) of the trajectory whose header.stamp is the plan's
                          execution_start
    joint_states          sensor_msgs/JointState            out, publish_rate per simulated second
    odom                  nav_msgs/Odometry                 out, the base (frame_id -> base_frame)
    contact_state         quad_gait_msgs/ContactState       out: contacts, forces, CoP, its margin
    measured_zmp          geometry_msgs/PointStamped        out: the CoP (when a foot carries load)
    measured_zmp_markers  visualization_msgs/MarkerArray    out, marker_rate: the measured CoP
                          route (line strips, one piece per message, ids cycling over
                          markers.ROUTE_PIECES) and the current contact polygon
    plant_status          quad_gait_msgs/PlantStatus        out: "executing" at a trajectory's
                          start, one per tip, slip or fall as it happens, one "done" summary
                          per executed trajectory, "rejected" and "aborted" answers, "idle"
                          when the queue has run empty
    clock                 rosgraph_msgs/Clock               out when real_time is false
                          (resolves to /clock in the root namespace)
    /diagnostics          diagnostic_msgs/DiagnosticArray   out, every second: execution state,
                          answers, events, recording (``ros.diagnostics``)
    robot_description     std_msgs/String                   out once at start (reliable,
                          transient local, depth 1): the robot's URDF (``robot_urdf``)
    /tf_static            tf2_msgs/TFMessage                out once at start (reliable,
                          transient local, depth 1): every fixed URDF joint, parent -> child
                          link, in one message (``ros.transforms``)
    /tf                   tf2_msgs/TFMessage                out with joint_states, stamped like
                          it (reliable, volatile): frame_id -> base_frame at odom's pose and
                          every moving URDF joint, parent -> child link, as
                          robot_state_publisher would publish them

/tf and /tf_static are absolute, as everywhere in ROS (remap them, or give frame_id and
base_frame a prefix, to run several robots).  RViz and Foxglove draw the robot from
robot_description and these transforms.

With the parameter mcap_path set, the node records the topics it publishes into that MCAP file
(closed when the node stops).

Every trajectory gets exactly one last status: "done", "rejected" or "aborted".  It is validated
on arrival (a bad one, or one beyond max_trajectory_points, max_trajectory_duration or, in real
time, max_start_delay, is answered "rejected", naming the field, and nothing runs), then queued;
a bad gait_plan is kept in its place and its trajectory rejected ("gait_plan.<field>: ...");
an exception while one trajectory executes ends it "aborted" and the next one runs.  Queued
trajectories run back-to-back from where the previous one ended, starting from the robot
standing at the origin.  real_time: each starts at its header.stamp on
the node clock (a zero stamp: at once) and a worker thread steps the physics to the clock every
publish period, holding the last pose between trajectories.  Otherwise the worker thread runs
each as soon as it is dequeued, as fast as it can, on a simulated clock that starts at 0 and
stands still between trajectories.

A trajectory runs against the GaitPlan whose execution_start equals its header.stamp (it waits up
to plan_timeout for that plan: the planner publishes the plan just after the trajectory).  Without
one it runs without a contact schedule: no tip checks, and its status reasons say so.  After a
fall the run ends: every later trajectory is rejected ("fell: ...") until the node is restarted.

Parameters set while the node runs (``set`` runtime in the table): the trajectory limits
(max_trajectory_points, max_trajectory_duration, max_start_delay) apply to trajectories that
arrive afterwards, plan_timeout to trajectories waiting for their plan from then on, and the
physics checks (mu, fall_height_fraction, fall_tilt) from the next trajectory that starts: a
change during a trajectory does not touch it.  body_mass_scale (read-only) simulates a robot
whose base body is heavier or lighter than the robot file says, while the trajectories it
receives, the PD gains and the feed-forward are the nominal robot's (``evaluation.robustness``).

physics (read-only) chooses the engine: ``sim.simulator.PlantSimulator`` ('pinocchio': rigid
point contacts, friction checked, not enforced) or ``sim.mujoco_plant.MujocoPlant`` ('mujoco':
MuJoCo's soft contacts with friction mu enforced; a slip is a stance foot sliding 5 mm); both
take the same trajectories, feed-forward and model error and report the same way.

Over 500 lines as one node: its parameter table, and its two ways of executing (as fast as
possible, or paced to the node clock) sharing its publishers, simulator and current execution;
what needs no node is in ``sim.execution`` and ``sim.trajectory_queue``.
"""

from __future__ import annotations

from .. import quiet_start  # noqa: F401

import math
import threading
import time
from collections import Counter, deque
from dataclasses import replace
from typing import Optional

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Odometry
from quad_gait_msgs.msg import ContactState as ContactStateMsg
from quad_gait_msgs.msg import GaitPlan as GaitPlanMsg
from quad_gait_msgs.msg import PlantStatus as PlantStatusMsg
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from ...evaluation.robustness import ROOT_JOINT, ModelError, perturbed_model
from ...sim.execution import Execution, PlanSchedule, QueuedTrajectory, Samples, cop_margins
from ...sim.config import PlantConfig, default_gains
from ...sim.events import STATUS_OK, STATUS_STOPPED, EventKind, PlantEvent
from ...sim.engines import PHYSICS, plant_engine
from ...sim.trajectory_queue import BadPlan, TrajectoryQueue
from ...model.robot_model import ROBOT_NAMES, load_robot
from ...model.urdf_export import robot_urdf
from ...model.spec_fields import RobotSpecError
from ..markers import MeasuredZmpMarkers, route_point
from ..plant_messages import (
    PlantSampleMessages,
    clock_msg,
    plan_schedule_from_msg,
    plant_event_text,
    plant_status_msg,
    trajectory_limit_error,
    trajectory_target_from_msg,
)
from ..stamps import seconds_of, split_stamps, time_msg
from ..transforms import RobotTransforms
from ..diagnostics import OK, WARN, Health, Status, recording_status
from ..recording import MCAP_PATH_PARAMETER, close_recording, record_published
from ..parameters import ParameterSpec, declare, run_node
from ...gait.support_polygon import SupportPolygon

PARAMETERS = (
    ParameterSpec(
        "robot",
        "default",
        f"a shipped robot's name ({', '.join(ROBOT_NAMES)}) or a robot file path; "
        "must be the planner's",
    ),
    ParameterSpec("time_step", 0.001, "physics integration step [s]", 1e-4, 0.01),
    ParameterSpec(
        "physics",
        "pinocchio",
        "the plant's dynamics: 'pinocchio' (rigid point contacts, constraint dynamics; "
        "sim.simulator) or 'mujoco' (MuJoCo's soft contacts, foot spheres, noslip; "
        "sim.mujoco_plant)",
        choices=PHYSICS,
    ),
    ParameterSpec(
        "real_time",
        True,
        "true: run each trajectory at its header.stamp on the node clock; "
        "false: as fast as possible on simulated time, publishing clock",
    ),
    ParameterSpec(
        "publish_rate",
        100.0,
        "joint_states, odom, contact_state, measured_zmp (and clock) "
        "per simulated second; at most 1 / time_step [Hz]",
        1.0,
        10000.0,
    ),
    ParameterSpec(
        "marker_rate", 10.0, "measured_zmp_markers per simulated second [Hz]", 0.1, 1000.0
    ),
    ParameterSpec(
        "feedforward",
        "plan",
        "joint feed-forward torque: 'plan' (the trajectory's efforts, "
        "else inverse dynamics along its GaitPlan's whole-body motion, "
        "else online), 'online' (contact-consistent inverse dynamics at "
        "every step; about 4x slower), 'none' (PD only)",
        choices=("plan", "online", "none"),
    ),
    ParameterSpec(
        "gain_scale",
        1.0,
        "factor on the robot-scaled PD stiffness kp (kd stays critically " "damping) [-]",
        0.01,
        100.0,
    ),
    ParameterSpec(
        "body_mass_scale",
        1.0,
        "model error: the simulated base body's mass and rotational inertia are this factor "
        "times the robot file's (trajectories, PD gains and feed-forward stay the nominal "
        "robot's) [-]",
        0.5,
        2.0,
    ),
    ParameterSpec(
        "mu",
        0.8,
        "friction coefficient: a contact force outside its cone is a slip [-]",
        0.0,
        10.0,
        runtime=True,
    ),
    ParameterSpec(
        "fall_height_fraction",
        0.5,
        "a fall: the base lower than this fraction of its standing " "height [-]",
        0.05,
        0.95,
        runtime=True,
    ),
    ParameterSpec(
        "fall_tilt",
        0.5,
        "a fall: the base tilted more than this from the vertical [rad]",
        0.01,
        3.0,
        runtime=True,
    ),
    ParameterSpec(
        "plan_timeout",
        1.0,
        "how long a trajectory waits for its gait_plan before it runs "
        "without a contact schedule (wall clock) [s]",
        0.0,
        60.0,
        runtime=True,
    ),
    ParameterSpec("queue_length", 16, "trajectories that may wait while one is executed", 1, 1000),
    ParameterSpec(
        "max_trajectory_points",
        10000,
        "a trajectory with more points is rejected (a point costs ~2.5 kB in memory)",
        2,
        1000000,
        runtime=True,
    ),
    ParameterSpec(
        "max_trajectory_duration",
        60.0,
        "a trajectory whose last time_from_start is later is rejected (the targets of all its "
        "steps are computed at once) [s]",
        0.01,
        3600.0,
        runtime=True,
    ),
    ParameterSpec(
        "max_start_delay",
        60.0,
        "real_time: a trajectory whose header.stamp is further ahead of the node clock is "
        "rejected (it would hold every later one back) [s]",
        0.0,
        86400.0,
        runtime=True,
    ),
    ParameterSpec(
        "frame_id", "odom", "world frame of odom, contact_state, measured_zmp and markers"
    ),
    ParameterSpec("base_frame", "base_link", "child_frame_id of odom (the base)"),
    ParameterSpec(
        "frame_prefix",
        "",
        "put in front of every URDF link frame on /tf and /tf_static (several robots in one "
        "TF tree: e.g. 'r1/' with base_frame 'r1/base_link' and frame_id 'r1/odom')",
    ),
    MCAP_PATH_PARAMETER,
)

_PROBLEMS = (EventKind.TIP, EventKind.SLIP, EventKind.FALL)
CHECK_SETTINGS = ("mu", "fall_height_fraction", "fall_tilt")
"""Runtime parameters that are ``PlantConfig`` fields: taken when the next trajectory starts."""


# --- the node ------------------------------------------------------------------------------


class PlantNode(Node):
    """Validates, queues and executes joint trajectories in the simulated plant."""

    def __init__(self) -> None:
        super().__init__("plant")
        self.settings = p = declare(self, PARAMETERS, self.on_parameters)
        dt = p["time_step"]
        if p["publish_rate"] * dt > 1.0 + 1e-9:
            raise ValueError(
                f"parameter publish_rate: {p['publish_rate']} Hz exceeds the physics rate "
                f"1 / time_step = {1.0 / dt:.0f} Hz"
            )
        self.get_logger().info(f"loading robot {p['robot']!r}")
        try:
            self.robot = load_robot(p["robot"])
        except RobotSpecError as error:
            raise ValueError(f"parameter robot: {str(error).removeprefix('robot: ')}") from None
        kp, _ = default_gains(self.robot)  # the nominal robot's, whatever body_mass_scale is
        self.config = PlantConfig(
            time_step=dt,
            kp=(kp * p["gain_scale"]).tolist(),
            feedforward=p["feedforward"] != "none",
            **{name: p[name] for name in CHECK_SETTINGS},
        )
        self.plant_model = None  # the nominal robot's dynamics
        if p["body_mass_scale"] != 1.0:
            self.plant_model = perturbed_model(
                self.robot, ModelError(body_mass_scale=p["body_mass_scale"])
            )
            self.get_logger().info(
                f"model error: the simulated base body's mass and rotational inertia are "
                f"{p['body_mass_scale']:g} x the robot file's "
                f"({self.robot.model.inertias[ROOT_JOINT].mass:.3f} kg -> "
                f"{self.plant_model.inertias[ROOT_JOINT].mass:.3f} kg); trajectories, PD gains "
                "and feed-forward are the nominal robot's"
            )
        self.trajectories = TrajectoryQueue(p["queue_length"], p["plan_timeout"])
        self.simulator = self.make_simulator()  # standing at the origin, t = 0
        self.before = self.simulator.state  # where the trajectory in hand started
        self.publish_every = max(1, int(round(1.0 / (p["publish_rate"] * dt))))
        self.marker_every = max(1, int(round(1.0 / (p["marker_rate"] * dt))))
        self.joint_q, self.joint_v = self.robot.joint_q_indices(), self.robot.joint_v_indices()
        # Simulated time is origin + step * dt: real time follows the node clock, fast time
        # starts at 0.
        self.origin = self.now() if p["real_time"] else 0.0
        self.step = 0
        self.execution: Optional[Execution] = None
        self.route: list = []  # the CoP route's piece not yet in a marker
        self.piece = 0  # its marker id
        self.polygon: tuple = (
            None,
            np.zeros((0, 2)),
        )  # (contacts and feet, contact polygon vertices)
        # Reused for every published sample (see PlantSampleMessages) and marker.
        self.messages = PlantSampleMessages(self.robot.joint_names, p["frame_id"], p["base_frame"])
        self.markers = MeasuredZmpMarkers(p["frame_id"])
        self.hold: Optional[tuple] = None
        try:
            self.urdf = robot_urdf(self.robot)
            self.transforms = RobotTransforms(
                self.urdf,
                self.robot.joint_names,
                p["frame_id"],
                p["base_frame"],
                p["frame_prefix"],
            )
        except ValueError as error:
            raise ValueError(f"parameter robot: no URDF of it: {error}") from None

        reliable = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        # Fast mode publishes a trajectory's samples in one burst: a deep history keeps a reliable
        # reader that is a little slower from losing them.
        depth = 10 if p["real_time"] else 1000
        self.status_pub = self.create_publisher(PlantStatusMsg, "plant_status", reliable)
        self.joint_pub = self.create_publisher(JointState, "joint_states", depth)
        self.odom_pub = self.create_publisher(Odometry, "odom", depth)
        self.contact_pub = self.create_publisher(ContactStateMsg, "contact_state", depth)
        self.zmp_pub = self.create_publisher(PointStamped, "measured_zmp", depth)
        self.marker_pub = self.create_publisher(MarkerArray, "measured_zmp_markers", depth)
        self.clock_pub = None if p["real_time"] else self.create_publisher(Clock, "clock", depth)
        # tf2's QoS: /tf reliable and volatile (depth 100, deeper in fast mode's bursts),
        # /tf_static and robot_description latched for late subscribers.
        latched = QoSProfile(
            depth=1,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        self.description_pub = self.create_publisher(String, "robot_description", latched)
        self.tf_static_pub = self.create_publisher(TFMessage, "/tf_static", latched)
        self.tf_pub = self.create_publisher(
            TFMessage,
            "/tf",
            QoSProfile(depth=max(100, depth), reliability=ReliabilityPolicy.RELIABLE),
        )
        published = [
            ("plant_status", PlantStatusMsg),
            ("joint_states", JointState),
            ("odom", Odometry),
            ("contact_state", ContactStateMsg),
            ("measured_zmp", PointStamped),
            ("measured_zmp_markers", MarkerArray),
            ("robot_description", String),
            ("/tf_static", TFMessage),
            ("/tf", TFMessage),
        ] + ([] if p["real_time"] else [("clock", Clock)])
        self.answers: Counter = Counter()  # plant_status messages sent, by state
        self.totals: Counter = Counter()  # tips, slips, falls of the finished trajectories
        self.last_real_time_factor = math.nan
        self.health = Health(self, self.health_report)
        self.recorder = record_published(
            self, p["mcap_path"], published, on_stopped=lambda _: self.health.publish()
        )
        # After the recorder: it records them too (its subscriptions to them are latched).
        self.description_pub.publish(String(data=self.urdf))
        self.tf_static_pub.publish(self.transforms.static_message(time_msg(self.origin)))
        self.create_subscription(GaitPlanMsg, "gait_plan", self.on_plan, reliable)
        self.create_subscription(JointTrajectory, "joint_trajectory", self.on_trajectory, reliable)
        if not p["real_time"]:
            self.clock_pub.publish(clock_msg(0.0))
        self.worker = threading.Thread(
            target=self.pace if p["real_time"] else self.work, name="plant-worker", daemon=True
        )
        self.worker.start()
        self.get_logger().info(
            f"ready: robot {self.robot.name}, {1.0 / dt:.0f} Hz {p['physics']} physics, "
            f"{'real time' if p['real_time'] else 'as fast as possible'}, "
            f"feed-forward {p['feedforward']}"
        )

    def make_simulator(self, state=None):
        """A simulator (``PlantSimulator``, or ``MujocoPlant`` when physics is 'mujoco') with
        ``self.config`` and the plant's dynamics, at ``state`` (a ``PlantState``; None:
        standing at the origin at t = 0)."""
        engine = plant_engine(self.settings["physics"])
        if state is None:
            simulator = engine(self.robot, self.config, plant_model=self.plant_model)
        else:
            simulator = engine(
                self.robot,
                self.config,
                state.q,
                state.v,
                state.time,
                plant_model=self.plant_model,
            )
        simulator.cancel = lambda: self.trajectories.stopping  # a stop cuts a run short
        return simulator

    # --- runtime parameters ----------------------------------------------------------------
    def on_parameters(self, changed: dict) -> None:
        """Runtime parameters: the trajectory limits are read from ``settings`` as each
        trajectory arrives; plan_timeout applies to trajectories waiting for their plan from
        now on; the checks of the physics (mu, fall_height_fraction, fall_tilt) apply from the
        next trajectory that starts (``begin``), never inside one."""
        if "plan_timeout" in changed:
            self.trajectories.plan_timeout = changed["plan_timeout"]
        shown = ", ".join(f"{name} {value:g}" for name, value in sorted(changed.items()))
        self.get_logger().info(f"set: {shown}")

    def take_runtime_checks(self) -> None:
        """In the worker, before a trajectory starts: the physics checks set at runtime (mu,
        fall_height_fraction, fall_tilt) go into ``config`` and a new simulator at the current
        state."""
        values = dict(self.settings)  # one request's values together
        config = replace(self.config, **{name: values[name] for name in CHECK_SETTINGS})
        if config != self.config:
            self.config = config
            self.simulator = self.make_simulator(self.simulator.state)

    # --- time ------------------------------------------------------------------------------
    def now(self) -> float:
        """The node clock [s]."""
        return self.get_clock().now().nanoseconds * 1e-9

    def sim_time(self) -> float:
        """The simulator's time [s] (relative to ``origin``)."""
        return self.step * self.settings["time_step"]

    # --- inputs ----------------------------------------------------------------------------
    def on_plan(self, msg: GaitPlanMsg) -> None:
        """Keep the latest successful plans by execution_start (a bad one as a ``BadPlan``: its
        trajectory is rejected, naming the plan's field)."""
        if not msg.success:
            return
        try:
            # At most one sample per physics step over the longest trajectory.
            longest = self.settings["max_trajectory_duration"]
            samples = int(longest / self.settings["time_step"]) + 2
            plan = PlanSchedule(*plan_schedule_from_msg(msg, samples, longest))
        except ValueError as error:
            plan = BadPlan(f"gait_plan.{error}")
            self.get_logger().warning(f"{plan.reason}; its trajectory will be rejected")
        self.trajectories.add_plan((msg.execution_start.sec, msg.execution_start.nanosec), plan)

    def on_trajectory(self, msg: JointTrajectory) -> None:
        """Validate and queue a trajectory, or answer "rejected" at once."""
        stamp, p = msg.header.stamp, self.settings
        reason = trajectory_limit_error(
            msg, p["max_trajectory_points"], p["max_trajectory_duration"]
        )
        if reason is None and p["real_time"]:
            ahead = seconds_of(stamp) - self.now()
            if ahead > p["max_start_delay"]:
                reason = (
                    f"header.stamp: {ahead:.9g} s ahead of the node clock, beyond "
                    f"max_start_delay ({p['max_start_delay']:g} s); nothing executed"
                )
        if reason is not None:
            self.reject(stamp, reason)
            return
        try:
            target = trajectory_target_from_msg(msg, self.robot)
        except ValueError as error:
            self.reject(stamp, str(error))
            return
        duration, dt = float(target.time[-1] - target.time[0]), self.settings["time_step"]
        if duration < dt:
            self.reject(
                stamp,
                f"points[{len(target.time) - 1}].time_from_start: the trajectory lasts "
                f"{duration:.6f} s, less than one time_step ({dt} s)",
            )
            return
        reason = self.trajectories.add(
            QueuedTrajectory(target, seconds_of(stamp), stamp, time.monotonic())
        )
        if reason is not None:
            self.reject(stamp, reason)

    def send_status(self, msg: PlantStatusMsg) -> None:
        """Publish a PlantStatus and count it (diagnostics)."""
        self.answers[msg.state] += 1
        if msg.state in ("done", "aborted"):
            self.totals.update(tips=msg.tips, slips=msg.slips, falls=msg.falls)
        if msg.state == "done":
            self.last_real_time_factor = msg.real_time_factor
        self.status_pub.publish(msg)

    def health_report(self) -> list:
        """/diagnostics: the execution's state and counts, and the recording."""
        fell = self.trajectories.ended is not None
        running = "executing" if self.execution is not None else "idle"
        answers = {state: self.answers[state] for state in ("done", "rejected", "aborted")}
        values = {
            "physics": self.settings["physics"],
            "queued": len(self.trajectories),
            **answers,
            **{kind: self.totals[kind] for kind in ("tips", "slips", "falls")},
            "real_time_factor": self.last_real_time_factor,
        }
        summary = ", ".join(f"{count} {state}" for state, count in answers.items())
        message = f"fell: restart the node ({summary})" if fell else f"{running} ({summary})"
        return [Status("execution", WARN if fell else OK, message, values)] + [
            recording_status(self.recorder)
        ]

    def reject(self, stamp: Time, reason: str) -> None:
        self.get_logger().warning(f"trajectory rejected: {reason}")
        self.send_status(
            plant_status_msg(self.origin + self.sim_time(), "rejected", reason, stamp)
        )

    def abort(self, stamp: Time, reason: str, execution: Optional[Execution] = None) -> None:
        """End a trajectory whose execution failed with "aborted" (with its counts so far when
        it had begun); the node goes on with the next one, from the state the robot is in (the
        one the trajectory started from, if the failure left it non-finite)."""
        self.get_logger().warning(f"trajectory aborted: {reason}")
        self.recover()
        if execution is not None:
            self.publish_status(execution, "aborted", reason)
        else:
            self.send_status(
                plant_status_msg(self.origin + self.sim_time(), "aborted", reason, stamp)
            )

    def recover(self) -> None:
        """Back to the state the last trajectory started from if the simulator's is no longer
        finite (after an exception in the physics), so that the node can go on."""
        state, before = self.simulator.state, self.before
        if not (np.all(np.isfinite(state.q)) and np.all(np.isfinite(state.v))):
            self.simulator.reset(before.q, before.v, self.sim_time())

    # --- execution -------------------------------------------------------------------------
    def begin(self, queued: QueuedTrajectory) -> Optional[Execution]:
        """Prepare a dequeued trajectory at the current simulated time and announce it; None
        when it was answered instead: "rejected" (its gait_plan is bad) or "aborted" (preparing
        it failed)."""
        wall_start = time.monotonic()
        plan, note = self.trajectories.plan_for(queued)
        if isinstance(plan, BadPlan):
            self.reject(queued.stamp_msg, plan.reason)
            return None
        self.take_runtime_checks()
        self.before = self.simulator.state  # restored if the trajectory fails non-finite
        state_x = float(self.simulator.state.q[0])
        try:
            execution = Execution.prepare(
                queued,
                plan,
                note,
                self.robot,
                self.settings["feedforward"],
                self.sim_time(),
                state_x,
                self.config,
                wall_start,
            )
        except Exception as error:  # noqa: BLE001 - answered, and the node goes on
            self.abort(queued.stamp_msg, f"preparing it failed: {one_line(error)}")
            return None
        # Fast mode keeps its own clock: a stamp there only identifies the trajectory.
        late = (
            self.origin + execution.start - queued.stamp
            if self.settings["real_time"] and queued.stamp > 0.0
            else 0.0
        )
        lateness = f"; started {late:.3f} s after its stamp" if late > 0.01 else ""
        self.publish_status(
            execution,
            "executing",
            f"{len(queued.target.time)} points, "
            f"{execution.duration:.3f} s; {execution.note}{lateness}",
        )
        return execution

    def publish_status(self, execution: Execution, state: str, reason: str, events=()) -> None:
        """A PlantStatus about ``execution`` with its counts so far."""
        self.send_status(
            plant_status_msg(
                self.origin + self.sim_time(),
                state,
                reason,
                execution.queued.stamp_msg,
                events,
                duration=execution.index * self.settings["time_step"],
                event_origin=execution.start,
                **execution.counts(),
            )
        )

    def emit(self, execution: Optional[Execution], samples: Samples, first_step: int) -> None:
        """Publish the outputs of executed steps (first_step: the global index of the first) and,
        in time order with them, every tip, slip and fall."""
        margins = execution.absorb(samples) if execution is not None else cop_margins(samples)
        problems = deque(e for e in samples.events if e.kind in _PROBLEMS)
        count = len(samples.time)
        offset = (-first_step - 1) % self.publish_every
        marker_offset = (-first_step - 1) % self.marker_every
        rows = sorted(
            set(range(offset, count, self.publish_every))
            | set(range(marker_offset, count, self.marker_every))
        )
        if rows:
            # The published rows' values as Python lists, one numpy call per field for all of
            # them (per sample, numpy indexing and conversions would cost more than filling).
            index = np.array(rows)
            q, v = samples.q[index], samples.v[index]
            values = zip(
                rows,
                samples.time[index].tolist(),
                *split_stamps(self.origin + samples.time[index]),
                q[:, self.joint_q].tolist(),
                v[:, self.joint_v].tolist(),
                samples.torque[index].tolist(),
                q[:, :7].tolist(),
                v[:, :6].tolist(),
                samples.contact[index].tolist(),
                samples.contact_force[index].reshape(len(rows), 12).tolist(),
                samples.cop[index].tolist(),
                margins[index].tolist(),
            )
            for k, time_k, *sample in values:
                while problems and problems[0].time <= time_k + 1e-12:
                    self.publish_event(execution, problems.popleft())
                self.publish_sample(
                    samples,
                    k,
                    sample,
                    (first_step + k + 1) % self.publish_every == 0,
                    (first_step + k + 1) % self.marker_every == 0,
                )
        while problems:
            self.publish_event(execution, problems.popleft())

    def publish_event(self, execution: Optional[Execution], event: PlantEvent) -> None:
        """A tip, slip or fall as it happens (state "fell" for a fall), with the running counts."""
        state = "fell" if event.kind == EventKind.FALL else "executing"
        if execution is None:
            self.send_status(
                plant_status_msg(
                    self.origin + event.time,
                    state,
                    "while holding between trajectories: " + event.detail,
                    Time(),
                    (event,),
                    falls=int(event.kind == EventKind.FALL),
                )
            )
        else:
            self.publish_status(
                execution, state, plant_event_text(event, execution.start), (event,)
            )

    def publish_sample(
        self, samples: Samples, k: int, values: list, sample: bool, marker: bool
    ) -> None:
        """Publish step k's outputs (values: its stamp's sec and nanosec, then the rest of
        ``PlantSampleMessages.fill``'s arguments): the sample topics when ``sample``, the
        markers when ``marker``."""
        cop_x, cop_y = values[-2]
        if sample:
            messages = self.messages
            messages.fill(*values)
            if self.clock_pub is not None:
                self.clock_pub.publish(messages.clock)
            self.joint_pub.publish(messages.joint_state)
            self.odom_pub.publish(messages.odometry)
            # values: sec, nanosec, joint positions, ..., base pose (fill's arguments)
            self.tf_pub.publish(self.transforms.serialized(*values[:2], values[5], values[2]))
            self.contact_pub.publish(messages.contact_state)
            if math.isfinite(cop_x):
                self.zmp_pub.publish(messages.zmp)
                self.route.append(route_point(cop_x, cop_y))
        if marker:
            legs = samples.contact[k]
            points = samples.foot_position[k][legs][:, :2]
            key = (tuple(legs.tolist()), tuple(np.round(points, 4).ravel().tolist()))
            if (
                self.polygon[0] != key
            ):  # stuck feet do not move: the polygon changes with the contacts
                vertices = (
                    SupportPolygon.from_points(points).vertices if legs.any() else np.zeros((0, 2))
                )
                self.polygon = (key, vertices)
            stamp = self.origin + float(samples.time[k])
            self.marker_pub.publish(
                self.markers.message(stamp, self.route, self.piece, self.polygon[1])
            )
            if len(self.route) >= 2:
                self.route, self.piece = self.route[-1:], self.piece + 1

    def finish(self, execution: Execution, status: str, reason: str) -> None:
        """The "done" summary; after a fall the run ends and the queue is rejected."""
        wall = time.monotonic() - execution.wall_start
        duration = execution.index * self.settings["time_step"]
        if status != STATUS_OK:
            reason = f"{reason}; the run has ended: restart the node to execute trajectories again"
        elif execution.schedule is None:
            reason = f"{reason}; {execution.note}"
        summary = execution.counts()
        self.send_status(
            plant_status_msg(
                self.origin + self.sim_time(),
                "done",
                reason,
                execution.queued.stamp_msg,
                execution.events,
                duration=duration,
                real_time_factor=duration / wall if wall > 0.0 else math.inf,
                event_origin=execution.start,
                **summary,
            )
        )
        self.get_logger().info(
            f"done: {duration:.3f} s in {wall:.3f} s "
            f"({duration / max(wall, 1e-9):.1f}x real time), walked "
            f"{summary['distance']:.4f} m, {summary['tips']} tips, {summary['slips']} slips, "
            f"{summary['falls']} falls, min CoP margin {summary['min_cop_margin'] * 1000:.1f} mm"
        )
        if status != STATUS_OK:
            self.end_run("fell: " + reason.removeprefix("fell "))
        elif not self.trajectories:
            self.send_status(
                plant_status_msg(
                    self.origin + self.sim_time(),
                    "idle",
                    "queue empty",
                    execution.queued.stamp_msg,
                )
            )

    def end_run(self, reason: str) -> None:
        """After a fall: reject what waits, and every trajectory from now on, with ``reason``."""
        for queued in self.trajectories.end(reason):
            self.reject(queued.stamp_msg, reason)

    # --- as fast as possible: a worker thread -----------------------------------------------
    def work(self) -> None:
        """Run queued trajectories one after another until the node stops."""
        while True:
            queued = self.trajectories.next_settled()
            if queued is None:
                return
            self.execution = None
            try:
                self.run_fast(queued)
            except Exception as error:  # noqa: BLE001 - the worker must outlive any one trajectory
                if self.stopping():
                    return
                try:
                    self.abort(queued.stamp_msg, one_line(error), self.execution)
                except Exception as failure:  # noqa: BLE001 - and still the worker goes on
                    self.get_logger().warning(f"answering a failure failed: {one_line(failure)}")
            self.execution = None

    def run_fast(self, queued: QueuedTrajectory) -> None:
        execution = self.execution = self.begin(queued)
        if execution is None or self.trajectories.stopping:
            return
        state = self.simulator.state
        report = self.simulator.run(
            execution.target, execution.schedule, initial_q=state.q, initial_v=state.v
        )
        first, self.step = self.step, self.step + len(report.time)
        if report.status == STATUS_STOPPED:  # the node is stopping: the trajectory is dropped
            self.get_logger().info("stopping: the trajectory in hand is dropped")
            return
        self.emit(execution, report, first)
        physics = (
            f"; the physics alone ran at {report.real_time_factor:.1f}x real time"
            if report.wall_time > 0.0
            else ""
        )
        self.finish(execution, report.status, report.reason + physics)

    # --- real time: a worker thread steps the physics to the node clock --------------------
    def pace(self) -> None:
        """Call ``on_tick`` every publish period (monotonic clock) until the node stops.

        A thread of its own rather than an rclpy timer: every timer callback costs the
        executor a full pass over the node's entities (a wait set of its subscriptions,
        services, timers and publisher events), which took about as much CPU as the physics
        and its publishing; the executor now wakes only for incoming messages."""
        period = self.publish_every * self.settings["time_step"]
        tick = time.monotonic()
        while True:
            if self.trajectories.wait_stopped(max(0.0, tick - time.monotonic())):
                return
            try:
                self.on_tick()
            except Exception as error:  # noqa: BLE001 - the worker must outlive any one tick
                if self.stopping():
                    return
                execution, self.execution, self.hold = self.execution, None, None
                try:
                    if execution is not None:
                        self.abort(execution.queued.stamp_msg, one_line(error), execution)
                    else:
                        self.get_logger().warning(
                            f"holding the pose failed: {one_line(error)}",
                            throttle_duration_sec=10.0,
                        )
                        self.recover()
                except Exception as failure:  # noqa: BLE001 - and still the worker goes on
                    self.get_logger().warning(
                        f"answering a failure failed: {one_line(failure)}",
                        throttle_duration_sec=10.0,
                    )
            # The next period's tick; after a stall, from now (on_tick catches up on the clock).
            tick = max(tick + period, time.monotonic())

    def on_tick(self) -> None:
        """Step the physics up to the node clock (catching up at most a few periods per tick),
        in runs of steps (``PlantSimulator.steps``): holding until the next trajectory's stamp,
        or executing until its end."""
        if self.trajectories.ended is not None:
            return
        dt = self.settings["time_step"]
        due = int(math.floor((self.now() - self.origin) / dt + 1e-6)) - self.step
        due = min(due, 4 * self.publish_every)
        while due > 0:
            if self.execution is None:
                self.execution = self.start_due()
            execution = self.execution
            if execution is None:
                report = self.hold_steps(min(due, self.steps_before_next_stamp()))
            else:
                q, v, a, efforts, tip = execution.step_targets(self.config)
                chosen = slice(execution.index, min(execution.index + due, execution.count))
                report = self.simulator.steps(
                    q[chosen],
                    v[chosen],
                    a[chosen],
                    None if tip is None else tip[chosen],
                    None if efforts is None else efforts[chosen],
                )
            first = self.step
            self.step += len(report.time)
            due -= len(report.time)
            self.emit(execution, report, first)
            if execution is not None and (
                execution.index >= execution.count or report.status != STATUS_OK
            ):
                self.end_real_time(execution, report.status)
                self.execution = None
                if self.trajectories.ended is not None:
                    return
            elif report.status != STATUS_OK:  # fell while holding
                self.end_run(
                    "fell: while holding the pose between trajectories; the run has ended: "
                    "restart the node to execute trajectories again"
                )
                return

    def steps_before_next_stamp(self) -> int:
        """Steps to hold before the queued trajectory's stamp comes (at least 1; a large number
        when none is queued): ``start_due`` is asked again then."""
        stamp = self.trajectories.next_stamp()
        dt = self.settings["time_step"]
        remaining = (stamp - self.origin - 1e-9) / dt - self.step
        return max(1, int(math.ceil(remaining))) if math.isfinite(remaining) else 1 << 30

    def start_due(self) -> Optional[Execution]:
        """The next trajectory, when its stamp has come and its plan is settled."""
        now = self.origin + self.sim_time() + 1e-9  # on the step grid, never before the stamp
        queued = self.trajectories.pop_due(now)
        if queued is None:
            return None
        self.hold = None
        return self.begin(queued)

    def end_real_time(self, execution: Execution, status: str) -> None:
        reason = "ran to the end of the trajectory"
        if status != STATUS_OK:
            fall = next((e for e in reversed(execution.events) if e.kind == EventKind.FALL), None)
            reason = (
                f"fell at t = {fall.time:.4f} s: {fall.detail}"
                if fall is not None
                else "the state became non-finite"
            )
        self.finish(execution, status, reason)
        q, _, _, efforts, _ = execution.step_targets(self.config)
        self.hold = (q[-1].copy(), None if efforts is None else efforts[-1].copy())

    def hold_steps(self, count: int):
        """``count`` steps holding the last commanded pose (standing, before the first
        trajectory), with the static feed-forward of the pose (the last efforts of a trajectory
        that had them)."""
        if self.hold is None or (self.hold[1] is None and self.config.feedforward):
            state = self.simulator.state
            target = state.q[self.joint_q].copy() if self.hold is None else self.hold[0]
            effort = None
            if self.config.feedforward:
                effort = self.simulator.feedforward_torque(
                    state.q, np.zeros(self.robot.model.nv), np.zeros(12), state.contact.tolist()
                )
            self.hold = (target, effort)
        target, effort = self.hold
        zeros = np.zeros((count, 12))
        return self.simulator.steps(
            np.tile(target, (count, 1)),
            zeros,
            zeros,
            None,
            None if effort is None else np.tile(effort, (count, 1)),
        )

    def stopping(self) -> bool:
        """The node is stopping (``stop``, or the context shut down by a signal): what fails
        now is not reported (the publishers may be gone)."""
        return self.trajectories.stopping or not self.context.ok()

    def stop(self) -> None:
        """Stop the worker thread (a run in hand is cut short within ~100 steps; the real-time
        worker within a tick), then finish the recording (nothing is published after that)."""
        self.trajectories.stop()
        self.worker.join(timeout=5.0)
        close_recording(self, self.recorder)


def one_line(error: BaseException) -> str:
    """An exception as one line of at most 200 characters: its type and first line."""
    text = str(error).strip().splitlines()
    line = f"{type(error).__name__}: {text[0]}" if text else type(error).__name__
    return line if len(line) <= 200 else line[:197] + "..."


def main(argv: list[str] | None = None) -> None:
    """Entry point of ``ros2 run quad_gait_planner plant``."""
    run_node(PlantNode, "plant", argv)


if __name__ == "__main__":
    main()
