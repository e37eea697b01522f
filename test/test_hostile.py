"""Hostile input against the installed executables, finding by finding: every message gets
exactly one answer, no node stops serving because of what it was sent, memory stays bounded, and
a bad input gets one line naming the field (never a traceback).

  1 bursts            test_a_burst_gets_exactly_one_answer_per_command
  2, 3 plant input    test_hostile_input_gets_one_answer_naming_the_field (hostile_inputs.CASES)
  4 full disk         test_a_full_disk_stops_only_the_recording, test_a_removed_directory_...,
                      test_bad_start_up_input_is_one_line_and_exit_code_2 (/dev/full)
  5 robot files       test_bad_start_up_input_is_one_line_and_exit_code_2; generated files:
                      test_robot_file_hostile.py (hypothesis, in-process)
  6 CLI               test_every_bad_invocation_of_the_installed_cli_is_one_line; generated
                      argument lists: test_cli.py (hypothesis, in-process)
  7 two planners      test_a_second_planner_is_reported_once
  8 planner memory    test_planner_memory_stays_bounded_under_a_hostile_stream
  9 signals           test_a_signal_during_a_solve_..., _during_start_up_..., _during_execution_
 10 markers, reason   test_measured_zmp_markers_reuse_a_bounded_set_of_ids; reason "ok" on
                      success (GaitPlan.msg) in the burst test

Nodes run on private ROS domains; every wait has a deadline.
"""

from __future__ import annotations

import os
import re
import resource
import shutil
import signal
import subprocess
import tempfile
import time

import pytest
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
from quad_gait_msgs.msg import GaitPlan, PlantStatus, StepCommand
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from hostile_inputs import CASES, alias_bomb, bad_invocations, hold_plan, hold_trajectory
from quad_gait_planner.evaluation.command_streams import hostile_stream
from quad_gait_planner.ros.markers import ROUTE_PIECES
from quad_gait_planner.ros.node_processes import node_output
from quad_gait_planner.ros.soak import peak_rss_mb, rss_mb
from ros_harness import (
    close_client,
    domain_id,
    make_client,
    start_node,
    stop_node,
    wait_for_planner,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]

KEEP_ALL = QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
)
BURST = 5000


def command(number: int, length=0.2, height=0.05, speed=0.05) -> StepCommand:
    """A command carrying its sequence number in header.stamp.sec (echoed by its GaitPlan)."""
    msg = StepCommand(length=length, height=height, speed=speed)
    msg.header.stamp.sec = number
    return msg


def wait_process(process: subprocess.Popen, timeout: float) -> float:
    """Wait for the process to exit; the seconds it took (fails after timeout)."""
    start = time.monotonic()
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        output = stop_node(process)
        pytest.fail(f"the node did not exit within {timeout} s:\n{output[-3000:]}")
    return time.monotonic() - start


def wait_log(process: subprocess.Popen, pattern: str, timeout: float) -> str:
    """Wait until the node's output matches pattern; the output."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        output = node_output(process)
        if re.search(pattern, output):
            return output
        if process.poll() is not None:
            break
        time.sleep(0.05)
    output = stop_node(process)
    pytest.fail(f"no {pattern!r} in the node's output within {timeout} s:\n{output[-3000:]}")


def assert_clean(output: str) -> None:
    assert "Traceback" not in output and "ERROR" not in output, output[-3000:]
    assert "KeyboardInterrupt" not in output, output[-3000:]


@pytest.fixture(scope="module")
def session():
    domain = domain_id(23)
    process = start_node("planner", domain)
    client = make_client(domain, "hostile_planner_test")
    plans: list = []
    client.node.create_subscription(GaitPlan, "gait_plan", plans.append, KEEP_ALL)
    publisher = client.node.create_publisher(StepCommand, "step_command", KEEP_ALL)
    wait_for_planner(client, publisher, process)
    try:
        yield domain, client, process, publisher, plans
    finally:
        close_client(client)
        stop_node(process)


def test_a_burst_gets_exactly_one_answer_per_command(session):
    _, client, process, publisher, plans = session
    plans.clear()
    for number in range(1, BURST + 1):
        publisher.publish(command(number))
        if number % 200 == 0:
            client.executor.spin_once(timeout_sec=0.0)
    client.wait_for(lambda: len(plans) >= BURST, 420, f"{BURST} GaitPlans", process)
    client.spin_for(1.0)  # nothing more may come
    numbers = [plan.command.header.stamp.sec for plan in plans]
    missing = sorted(set(range(1, BURST + 1)) - set(numbers))
    assert not missing and len(numbers) == BURST, (
        f"{BURST} sent, {len(set(numbers))} answered, {len(missing)} lost, "
        f"{len(numbers) - len(set(numbers))} answered twice"
    )
    rejected = [plan for plan in plans if not plan.success]
    print(f"burst: {BURST} sent, {len(set(numbers))} answered ({len(rejected)} rejected), 0 lost")
    assert rejected, "a burst of 5,000 must overflow the queue of 8"
    for plan in rejected:
        assert plan.reason.startswith("queue_length: 8 commands already waiting"), plan.reason
    assert all(plan.reason == "ok" for plan in plans if plan.success)
    # still serving
    plans.clear()
    publisher.publish(command(BURST + 1))
    client.wait_for(lambda: plans, 60, "the GaitPlan after the burst", process)
    assert plans[0].command.header.stamp.sec == BURST + 1
    assert "Traceback" not in node_output(process)


def test_a_second_planner_is_reported_once(session):
    domain, client, process, _, _ = session
    second = start_node("planner", domain)
    try:
        output = wait_log(process, r"another publisher on /gait_plan: /planner", 120)
        client.spin_for(3.0)  # checked every second: still one line
        output = node_output(process)
        assert output.count("another publisher on /gait_plan") == 1, output[-3000:]
        wait_log(second, r"another publisher on /gait_plan: /planner", 30)
    finally:
        stop_node(second)


def start_solving(tmp_path, domain: int, *args: str):
    """A planner node (recording to tmp_path/plan.mcap) that has just started a long solve (a
    new step-duration class: its NLP is built first, ~0.7 s)."""
    process = start_node("planner", domain, "-p", f"mcap_path:={tmp_path / 'plan.mcap'}", *args)
    client = make_client(domain, "hostile_signal_test")
    try:
        publisher = client.node.create_publisher(StepCommand, "step_command", KEEP_ALL)
        client.wait_for(lambda: publisher.get_subscription_count() > 0, 120, "the node", process)
        publisher.publish(command(1, speed=0.02))  # 2.5 s steps: not the prepared class
        client.spin_for(0.3)
    finally:
        close_client(client)
    return process


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_a_solve_stops_cleanly_within_a_second(tmp_path, signum):
    process = start_solving(tmp_path, domain_id(24 + signum))
    process.send_signal(signum)
    took = wait_process(process, 10.0)
    output = stop_node(process)
    assert process.returncode == 0, output[-3000:]
    assert took < 1.0, f"exit took {took:.2f} s"
    assert_clean(output)
    assert re.search(r"\[planner\] wrote \d+ messages to .*plan\.mcap", output), output[-3000:]
    assert (tmp_path / "plan.mcap").read_bytes()[-8:] == b"\x89MCAP0\r\n"  # closed: the footer


@pytest.mark.parametrize("when", ["imports", "robot"])
def test_a_signal_during_start_up_stops_cleanly(when):
    process = start_node("planner", domain_id(31), "-p", "prepare_step_duration:=5.0")
    if when == "imports":
        time.sleep(0.3)  # rclpy, casadi, pinocchio are being imported
    else:
        wait_log(process, "loading robot", 60)
    process.send_signal(signal.SIGINT)
    took = wait_process(process, 10.0)
    output = stop_node(process)
    assert process.returncode == 0, output[-3000:]
    assert took < 1.0, f"exit took {took:.2f} s"
    assert_clean(output)


# --- the plant: hostile trajectories and plans (findings 2, 3), signals (9) ---------------------

RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
READY_TIMEOUT = 120.0  # [s] the plant loads its robot
ANSWER_TIMEOUT = 60.0  # [s] one trajectory answered
TERMINAL = ("done", "rejected", "aborted")


class Plant:
    """A plant process and the test's client."""

    def __init__(self, domain: int, real_time: bool, *ros_args: str, **popen):
        self.real_time = real_time
        self.process = start_node(
            "plant",
            domain,
            "-p",
            f"real_time:={'true' if real_time else 'false'}",
            *ros_args,
            **popen,
        )
        self.client = make_client(domain, f"hostile_plant_test_{int(real_time)}")
        self.status = self.client.collect(PlantStatus, "plant_status")
        node = self.client.node
        self.trajectories = node.create_publisher(JointTrajectory, "joint_trajectory", RELIABLE)
        self.plans = node.create_publisher(GaitPlan, "gait_plan", RELIABLE)
        self.next_stamp = 1000  # [s] unique header.stamps, in the past of the node clock
        self.client.wait_for(
            lambda: self.trajectories.get_subscription_count() > 0
            and self.plans.get_subscription_count() > 0
            and node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the plant node",
            self.process,
        )

    def stamp(self) -> Time:
        self.next_stamp += 1
        return Time(sec=self.next_stamp)

    def of(self, stamp: Time, *states: str) -> list:
        return [
            s
            for s in self.status
            if s.trajectory_stamp == stamp and (not states or s.state in states)
        ]

    def wait_terminal(self, stamp: Time, timeout: float = ANSWER_TIMEOUT) -> PlantStatus:
        """The one terminal status of a trajectory (after a moment to see that no second
        one follows)."""
        self.client.wait_for(
            lambda: self.of(stamp, *TERMINAL), timeout, "a terminal plant_status", self.process
        )
        self.client.spin_for(0.3)
        answers = self.of(stamp, *TERMINAL)
        assert len(answers) == 1, [(a.state, a.reason) for a in answers]
        return answers[0]

    def close(self) -> str:
        close_client(self.client)
        return stop_node(self.process)


@pytest.fixture(scope="module", params=[True, False], ids=["real_time", "fast"])
def plant(request):
    plant = Plant(domain_id(61 + int(request.param)), request.param)
    try:
        yield plant
    finally:
        output = plant.close()
        assert "Traceback" not in output, output[-3000:]


@pytest.mark.parametrize(
    "spoil_plan, spoil_trajectory, field",
    [case[1:] for case in CASES],
    ids=[case[0] for case in CASES],
)
def test_hostile_input_gets_one_answer_naming_the_field(
    plant, spoil_plan, spoil_trajectory, field
):
    stamp = plant.stamp()
    trajectory = hold_trajectory(stamp)
    if spoil_trajectory is not None:
        spoil_trajectory(trajectory)
    plan = hold_plan(trajectory.header.stamp)
    if spoil_plan is not None:
        spoil_plan(plan)
    plant.plans.publish(plan)
    plant.trajectories.publish(trajectory)
    answer = plant.wait_terminal(trajectory.header.stamp)
    if field is None:
        assert answer.state == "aborted", (answer.state, answer.reason)
        assert answer.reason and "\n" not in answer.reason
    elif field == "header.stamp:" and not plant.real_time:
        # As fast as possible a stamp only identifies the trajectory: it runs at once.
        assert answer.state == "done", (answer.state, answer.reason)
    else:
        assert answer.state == "rejected", (answer.state, answer.reason)
        assert answer.reason.startswith(field), answer.reason
        assert "\n" not in answer.reason
    # And a valid trajectory with its valid plan runs afterwards.
    stamp = plant.stamp()
    plant.plans.publish(hold_plan(stamp))
    plant.trajectories.publish(hold_trajectory(stamp))
    done = plant.wait_terminal(stamp)
    assert done.state == "done", (done.state, done.reason)
    assert done.duration == pytest.approx(0.4, abs=2e-3) and done.falls == 0
    executing = plant.of(stamp, "executing")
    assert executing and "contact schedule" in executing[0].reason, executing


@pytest.mark.parametrize("signal_number", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
@pytest.mark.parametrize("real_time", [True, False], ids=["real_time", "fast"])
def test_a_signal_during_execution_stops_the_plant_cleanly(real_time, signal_number):
    directory = tempfile.mkdtemp(prefix="hostile-plant-")
    mcap = os.path.join(directory, "plant.mcap")
    salt = 63 + 2 * int(real_time) + int(signal_number == signal.SIGTERM)
    plant = Plant(domain_id(salt), real_time, "-p", f"mcap_path:={mcap}")
    try:
        stamp = plant.stamp()
        message = hold_trajectory(stamp)
        message.points[-1].time_from_start = Duration(sec=55)  # long enough to be in hand
        plant.trajectories.publish(message)
        plant.client.wait_for(
            lambda: plant.of(stamp, "executing"), ANSWER_TIMEOUT, "executing", plant.process
        )
        plant.client.spin_for(0.5)
        plant.process.send_signal(signal_number)
        start = time.monotonic()
        try:
            code = plant.process.wait(timeout=5.0)
        except Exception:  # noqa: BLE001 - reported below with the output
            code = None
        elapsed = time.monotonic() - start
        output = node_output(plant.process)
    finally:
        plant.close()
    assert code == 0, (code, output[-3000:])
    assert elapsed < 1.0, (elapsed, output[-3000:])
    assert "Traceback" not in output and "ERROR" not in output, output[-3000:]
    assert "wrote" in output and os.path.getsize(mcap) > 0, output[-3000:]
    with open(mcap, "rb") as file:
        data = file.read()
    assert data[:8] == data[-8:] == b"\x89MCAP0\r\n", "the MCAP file is closed (footer magic)"


# --- full disk (finding 4): a write failure stops only the recording ---------------------------

FILE_LIMIT = 96_000
"""[bytes] the largest file a node under ``limit_file_size`` may write (RLIMIT_FSIZE): its MCAP
fills that 'disk' after a few answers; its log stays far below."""


def limit_file_size() -> None:
    """In the node's process before exec: writes past FILE_LIMIT fail with EFBIG ('File too
    large'), as on a full disk, instead of killing the process (SIGXFSZ ignored)."""
    resource.setrlimit(resource.RLIMIT_FSIZE, (FILE_LIMIT, FILE_LIMIT))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def recording_status(client, node: str) -> str:
    """The message of ``node``'s recording status on /diagnostics (waits for the next one)."""
    arrays = client.collect(DiagnosticArray, "/diagnostics")
    name = f"/{node}: recording"
    client.wait_for(
        lambda: any(s.name == name for a in arrays for s in a.status), 30, "/diagnostics"
    )
    return [s for a in arrays for s in a.status if s.name == name][-1].message


def assert_stopped_once(output: str) -> None:
    lines = [line for line in output.splitlines() if "recording: stopped: File too large" in line]
    assert len(lines) == 1, output[-3000:]
    assert "Traceback" not in output, output[-3000:]


def test_a_full_disk_stops_only_the_recording_of_the_planner(tmp_path):
    domain = domain_id(71)
    mcap = tmp_path / "plan.mcap"
    process = start_node("planner", domain, "-p", f"mcap_path:={mcap}", preexec_fn=limit_file_size)
    client = make_client(domain, "hostile_full_disk_planner")
    try:
        plans: list = []
        client.node.create_subscription(GaitPlan, "gait_plan", plans.append, KEEP_ALL)
        publisher = client.node.create_publisher(StepCommand, "step_command", KEEP_ALL)
        wait_for_planner(client, publisher, process)
        assert recording_status(client, "planner").startswith("recording to ")
        sent = 0
        while "recording: stopped" not in node_output(process) and sent < 60:
            sent += 1
            publisher.publish(command(sent))
            client.wait_for(lambda: len(plans) >= sent, 60, f"answer {sent}", process)
        assert "recording: stopped" in node_output(process), f"{sent} answers still recorded"
        for _ in range(3):  # and it keeps serving
            sent += 1
            publisher.publish(command(sent))
        client.wait_for(lambda: len(plans) >= sent, 60, "the answers after the stop", process)
        assert [plan.command.header.stamp.sec for plan in plans] == list(range(1, sent + 1))
        assert recording_status(client, "planner") == "recording: stopped: File too large"
        print(f"full disk, planner: {sent} commands, {len(plans)} answered, recording stopped")
    finally:
        close_client(client)
        output = stop_node(process)
    assert process.returncode == 0, output[-3000:]
    assert_stopped_once(output)
    assert mcap.read_bytes()[:8] == b"\x89MCAP0\r\n" and mcap.stat().st_size <= FILE_LIMIT


def test_a_full_disk_stops_only_the_recording_of_the_plant(tmp_path):
    mcap = tmp_path / "plant.mcap"
    plant = Plant(domain_id(72), False, "-p", f"mcap_path:={mcap}", preexec_fn=limit_file_size)
    try:
        answered = 0
        while "recording: stopped" not in node_output(plant.process) and answered < 40:
            stamp = plant.stamp()
            message = hold_trajectory(stamp)
            message.points[-1].time_from_start = Duration(sec=3)
            plant.trajectories.publish(message)
            assert plant.wait_terminal(stamp).state == "done"
            answered += 1
        assert "recording: stopped" in node_output(plant.process), f"{answered} still recorded"
        stamp = plant.stamp()
        plant.plans.publish(hold_plan(stamp))
        plant.trajectories.publish(hold_trajectory(stamp))
        assert plant.wait_terminal(stamp).state == "done"  # still executing
        assert recording_status(plant.client, "plant") == "recording: stopped: File too large"
        print(f"full disk, plant: {answered + 1} trajectories, {answered + 1} done")
    finally:
        output = plant.close()
    assert plant.process.returncode == 0, output[-3000:]
    assert_stopped_once(output)
    assert mcap.read_bytes()[:8] == b"\x89MCAP0\r\n" and mcap.stat().st_size <= FILE_LIMIT


def test_a_directory_removed_while_recording_is_one_line_at_the_end(tmp_path):
    directory = tmp_path / "recordings"
    process = start_node("planner", domain_id(73), "-p", f"mcap_path:={directory / 'p.mcap'}")
    try:
        wait_log(process, "ready: robot", 120)
        shutil.rmtree(directory)
    finally:
        output = stop_node(process)
    assert process.returncode == 0, output[-3000:]
    lines = [line for line in output.splitlines() if "recording: stopped" in line]
    assert len(lines) == 1 and "was removed while recording" in lines[0], output[-3000:]
    assert "Traceback" not in output, output[-3000:]


# --- bad start-up input (findings 4, 5, 9): one line naming it, exit code 2 --------------------


def _start_up_cases(directory) -> list:
    binary = directory / "binary.yaml"
    binary.write_bytes(bytes(range(256)))
    mass_true = directory / "mass_true.yaml"
    mass_true.write_text(
        open(os.path.join(os.path.dirname(__file__), "..", "config", "robots", "default.yaml"))
        .read()
        .replace("mass: 24.0", "mass: true", 1)
    )
    return [
        ("planner", "robot:=nope", "parameter robot: unknown robot name 'nope'"),
        ("planner", "queue_length:=0", "queue_length"),
        ("planner", "sequence:=Z", "sequence"),
        ("planner", f"robot:={binary}", "binary.yaml: not a UTF-8 text"),
        ("planner", f"robot:={alias_bomb(directory)}", "bomb.yaml: more than 64"),
        ("planner", f"robot:={mass_true}", "mass"),
        ("planner", "mcap_path:=/dev/full", "No space left on device"),
        ("plant", "mcap_path:=/etc/passwd/x.mcap", "cannot write '/etc/passwd/x.mcap': Not a"),
        ("plant", f"robot:={binary}", "binary.yaml: not a UTF-8 text"),
    ]


def test_bad_start_up_input_is_one_line_and_exit_code_2(tmp_path):
    cases = _start_up_cases(tmp_path)
    failures = []
    for batch in range(0, len(cases), 3):
        started = [
            (start_node(node, domain_id(74 + index), "-p", argument), node, argument, named)
            for index, (node, argument, named) in enumerate(cases[batch : batch + 3])
        ]
        for process, node, argument, named in started:
            wait_process(process, 90.0)
            output = stop_node(process)
            lines = [line for line in output.splitlines() if "start-up failed" in line]
            if (
                process.returncode != 2
                or "Traceback" in output
                or len(lines) != 1
                or named not in lines[0]
            ):
                failures.append(f"{node} -p {argument}: exit {process.returncode}\n{output}")
    assert not failures, "\n\n".join(failures)
    print(f"start-up: {len(cases)} bad inputs, {len(cases)} one-line exits with code 2")


# --- the CLI (finding 6): every bad invocation of the console script is one line, exit 2 -------


def test_every_bad_invocation_of_the_installed_cli_is_one_line(tmp_path):
    script = shutil.which("quad-gait")
    assert script, "the console script quad-gait is on PATH (scripts/with_env.sh)"
    cases = bad_invocations(tmp_path)
    failures = []
    for batch in range(0, len(cases), 4):
        started = [
            (
                subprocess.Popen(
                    [script, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
                ),
                argv,
                expected,
            )
            for argv, expected in cases[batch : batch + 4]
        ]
        for process, argv, expected in started:
            stdout, stderr = process.communicate(timeout=120)
            lines = stderr.strip().splitlines()
            if process.returncode != 2 or len(lines) != 1 or expected not in lines[0]:
                failures.append(f"quad-gait {' '.join(argv)}: exit {process.returncode}\n{stderr}")
            elif "cycle 1" in stdout:
                failures.append(f"quad-gait {' '.join(argv)}: solved before refusing")
    assert not failures, "\n\n".join(failures)
    assert not list(tmp_path.glob("*.json"))
    print(f"CLI: {len(cases)} bad invocations, {len(cases)} one-line exits with code 2")


# --- planner memory (finding 8) and bounded markers (finding 10) -------------------------------

PLANNER_MEMORY_LIMIT = 320.0
"""[MB] the planner's resident memory after each answer, under any command stream (measured 288
MB: the friction rows and the planned contact forces added ~20 MB)."""
PLANNER_PEAK_LIMIT = 380.0
"""[MB] its high-water mark: the 1 kHz re-check of a 36 s cycle holds ~60 MB while it runs
(measured 358 MB)."""


def test_planner_memory_stays_bounded_under_a_hostile_stream():
    domain = domain_id(78)
    process = start_node("planner", domain)
    client = make_client(domain, "hostile_memory_test")
    try:
        plans: list = []
        client.node.create_subscription(GaitPlan, "gait_plan", plans.append, KEEP_ALL)
        publisher = client.node.create_publisher(StepCommand, "step_command", KEEP_ALL)
        wait_for_planner(client, publisher, process)
        stream = hostile_stream() * 2
        after_answers = []
        for number, (_, (length, height, speed)) in enumerate(stream, start=1):
            publisher.publish(command(number, length, height, speed))
            client.wait_for(lambda: len(plans) >= number, 120, f"answer {number}", process)
            after_answers.append(rss_mb(process.pid))
        peak = peak_rss_mb(process.pid)
    finally:
        close_client(client)
        stop_node(process)
    assert [plan.command.header.stamp.sec for plan in plans] == list(range(1, len(stream) + 1))
    assert any(plan.success for plan in plans) and not all(plan.success for plan in plans)
    print(
        f"hostile stream: {len(stream)} commands, RSS after answers at most "
        f"{max(after_answers):.0f} MB, high-water mark {peak:.0f} MB"
    )
    assert max(after_answers) <= PLANNER_MEMORY_LIMIT, after_answers
    assert peak <= PLANNER_PEAK_LIMIT, f"high-water mark {peak:.0f} MB"


def test_measured_zmp_markers_reuse_a_bounded_set_of_ids(plant):
    markers = plant.client.collect(MarkerArray, "measured_zmp_markers")
    for _ in range(3):
        stamp = plant.stamp()
        message = hold_trajectory(stamp)
        message.points[-1].time_from_start = Duration(sec=1)
        plant.trajectories.publish(message)
        plant.wait_terminal(stamp)
    plant.client.spin_for(0.5)
    ids = {(m.ns, m.id) for array in markers for m in array.markers}
    assert markers and all(m.lifetime.sec == 0 for array in markers for m in array.markers)
    route = {marker_id for ns, marker_id in ids if ns == "measured_zmp"}
    assert route and max(route) < ROUTE_PIECES, sorted(route)[-5:]
