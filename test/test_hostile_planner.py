"""The planner node's promise under hostile input: every step_command gets exactly one gait_plan,
the node keeps serving, a second planner on the domain is reported, and signals or a bad
parameter end it with one clear line (no traceback, no ERROR line)."""

from __future__ import annotations

import re
import signal
import subprocess
import time

import pytest
from quad_gait_msgs.msg import GaitPlan, StepCommand
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from quad_gait_planner.ros.node_processes import node_output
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
    client.wait_for(lambda: len(plans) >= BURST, 180, f"{BURST} GaitPlans", process)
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


@pytest.mark.parametrize(
    "argument, named",
    [("robot:=nope", "robot"), ("queue_length:=0", "queue_length"), ("sequence:=Z", "sequence")],
)
def test_a_bad_parameter_is_one_line_and_exit_code_2(argument, named):
    process = start_node("planner", domain_id(32), "-p", argument)
    wait_process(process, 60.0)
    output = stop_node(process)
    assert process.returncode == 2, output[-3000:]
    assert "Traceback" not in output, output
    failures = [line for line in output.splitlines() if "start-up failed" in line]
    assert len(failures) == 1 and named in failures[0], output
