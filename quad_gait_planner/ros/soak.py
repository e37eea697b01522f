"""The soak engine: many consecutive step commands through the running planner and plant nodes.

``run_soak`` starts the installed ``planner`` and ``plant`` (real_time:=false: as fast as it can on
simulated time, publishing /clock) as processes on a private ROS domain with localhost discovery,
then sends a seeded stream drawn from ``command_streams.SOAK_MIX``, one command after another.
Each command is tagged with a unique header.stamp, which its GaitPlan echoes, and waits (every
wait bounded) for its GaitPlan (the answer), for a feasible plan its JointTrajectory, and the
plant's "done" summary of that trajectory.  A command whose GaitPlan, JointTrajectory or summary
does not come within its timeout is lost (the soak goes on; a late answer is recognised by its
stamp and not credited to a later command).  After every command the resident memory of each
node is read.  ``SoakResult`` holds the per-command record and its accounting (lost commands, RSS
growth, latency windows and drift); ``bench/soak.py`` reports and plots it, ``test/test_soak.py``
runs a short soak.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import StepCommand

from ..evaluation.command_streams import SOAK_MIX, Command, draw_commands
from .bench_client import BenchClient
from .node_processes import node_output, start_node, stop_node

READY_TIMEOUT = 600.0  # [s] the first start on a machine compiles the symbolic model to C
ANSWER_TIMEOUT = 120.0  # [s] a GaitPlan (and then its JointTrajectory) for one command (the first:
# READY_TIMEOUT, as the planner compiles its C code at the first solve)
EXECUTION_TIMEOUT = 120.0  # [s] the plant's summary of one trajectory
GROWTH_TARGET = 20.0  # [MB] resident memory growth of each node
DRIFT_TARGET = 20.0  # [%] p95 latency, last 10 % of the commands against the first 10 %
NODES = ("planner", "plant")
LOST = ("no plan", "no trajectory", "no summary")
OUTCOMES = ("executed", "not planned", "rejected by the plant") + LOST


def rss_mb(pid: int, field: str = "VmRSS") -> float:
    """Resident memory of a process [MB] (VmRSS of /proc/<pid>/status, kB / 1024)."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith(f"{field}:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"/proc/{pid}/status: no {field} line (has the process exited?)")


def peak_rss_mb(pid: int) -> float:
    """The largest resident memory a process has had [MB] (VmHWM of /proc/<pid>/status)."""
    return rss_mb(pid, "VmHWM")


@dataclass
class SoakResult:
    """Per command: its (length, height, speed), the latency [s] (nan when it had no trajectory),
    the outcome (one of OUTCOMES), and each node's RSS [MB] after it; the plant's summaries."""

    commands: list = field(default_factory=list)
    latency: list = field(default_factory=list)
    solve_time: list = field(
        default_factory=list
    )  # [s] the planner's own (GaitPlan.solve_time), nan without plan
    outcome: list = field(default_factory=list)  # one of OUTCOMES per command
    rss: dict = field(default_factory=lambda: {name: [] for name in NODES})
    done: list = field(
        default_factory=list
    )  # (tips, slips, falls, min CoP margin [m], distance [m])
    rejected: list = field(default_factory=list)  # reasons of "rejected" / "aborted" answers
    unscheduled: int = 0  # trajectories run without their gait_plan
    warmup: int = 0
    wall_time: float = 0.0  # [s] the commands, without start-up

    def count(self, *outcomes: str) -> int:
        return sum(outcome in outcomes for outcome in self.outcome)

    @property
    def lost(self) -> int:
        """Commands whose GaitPlan, JointTrajectory or plant summary did not come in time."""
        return self.count(*LOST)

    def windows(self, series: str = "latency") -> tuple[np.ndarray, np.ndarray]:
        """Latencies (or another per-command series) [s] of the first and the last 10 % of the
        commands after the warm-up."""
        measured = np.asarray(getattr(self, series)[self.warmup :])
        size = max(1, len(measured) // 10)
        first, last = measured[:size], measured[-size:]
        return first[np.isfinite(first)], last[np.isfinite(last)]

    def growth(self, name: str) -> float:
        """RSS at the end minus RSS after the warm-up [MB]."""
        values = self.rss[name]
        return values[-1] - values[max(0, self.warmup - 1)]

    def largest_step(self, name: str) -> tuple[float, int]:
        """The largest RSS rise from one command to the next after the warm-up [MB], and the
        command (1-based) after which it was read: a leak climbs steadily, a cache fills in a step.
        """
        values = np.asarray(self.rss[name][max(0, self.warmup - 1) :])
        if len(values) < 2:
            return 0.0, self.warmup
        rises = np.diff(values)
        k = int(np.argmax(rises))
        return float(rises[k]), max(1, self.warmup) + k + 1

    def drift(self) -> float:
        """p95 of the last window against the first [%]."""
        first, last = self.windows()
        return 100.0 * (np.percentile(last, 95) / np.percentile(first, 95) - 1.0)

    def targets_met(self) -> bool:
        return (
            self.lost == 0
            and all(self.growth(n) <= GROWTH_TARGET for n in NODES)
            and self.drift() <= DRIFT_TARGET
        )


def run_soak(
    count: int,
    seed: int = 0,
    warmup: Optional[int] = None,
    progress: Optional[Callable[[str], None]] = print,
    stop: Optional[threading.Event] = None,
    domain: Optional[int] = None,
) -> SoakResult:
    """Start both nodes on ROS domain ``domain`` (default: one from the pid), send ``count``
    commands drawn from SOAK_MIX with ``seed`` one after another (fewer once the event ``stop``
    is set), stop the nodes.  ``warmup``: commands before the RSS baseline and the first latency
    window (default 10 % of ``count``, at most 20 %); ``progress`` receives about 40 status lines
    (None: quiet).  Raises RuntimeError, with the nodes' output, when a node exits."""
    domain = 150 + os.getpid() % 50 if domain is None else domain
    processes = [
        start_node("planner", domain),
        start_node("plant", domain, "-p", "real_time:=false"),
    ]
    # The first commands allocate once (the publishers' histories fill, parts are built lazily):
    # the warm-up, 10 % of the commands by default, keeps that out of the growth.  A later
    # one-time step (the planner's speed-search NLP, built at its first stalled solve) shows in
    # the report as the largest single rise.
    result = SoakResult(warmup=count // 10 if warmup is None else min(warmup, count // 5))
    bench = BenchClient(domain, processes, "soak")
    try:
        bench.wait(
            lambda: bench.publisher.get_subscription_count() > 0
            and bench.node.count_publishers("plant_status") > 0,
            READY_TIMEOUT,
            "the nodes",
        )
        started = time.monotonic()
        for index, command in enumerate(draw_commands(SOAK_MIX, count, seed)):
            if stop is not None and stop.is_set():
                if progress:
                    progress(f"stopped early after {index} of {count} commands")
                break
            run_command(bench, result, index, command)
            for name, process in zip(NODES, processes):
                result.rss[name].append(rss_mb(process.pid))
            if progress and ((index + 1) % max(1, count // 40) == 0 or index + 1 == count):
                progress(progress_line(result, index + 1, count, time.monotonic() - started))
        result.wall_time = time.monotonic() - started
    except (RuntimeError, TimeoutError) as error:
        logs = "\n".join(
            f"--- {name}:\n{node_output(p)[-3000:]}" for name, p in zip(NODES, processes)
        )
        raise RuntimeError(
            f"soak stopped after {len(result.outcome)} commands: {error}\n{logs}"
        ) from error
    finally:
        bench.close()
        for process in processes:
            stop_node(process)
    return result


def run_command(bench: BenchClient, result: SoakResult, index: int, command: Command) -> None:
    """Send one command, wait for its answer, its trajectory and the plant's summary, and record
    the outcome; a missing piece is recorded as lost and the soak goes on."""
    # Only this command's messages are kept: the lists would otherwise hold every plan of the soak.
    for bucket in (bench.plans, bench.trajectories, bench.messages, bench.status):
        bucket.clear()
    tag = Time(
        sec=index + 1
    )  # echoed in GaitPlan.command: a late answer is not taken for this one
    length, height, speed = command
    message = StepCommand(length=length, height=height, speed=speed)
    message.header.stamp, message.header.frame_id = tag, "base_link"
    sent = time.monotonic()
    bench.publisher.publish(message)
    result.commands.append(command)
    result.latency.append(float("nan"))
    result.solve_time.append(float("nan"))

    def first(items, predicate):
        return next((k for k, item in enumerate(items) if predicate(item)), None)

    def plan():
        return first(bench.plans, lambda p: p.command_stamp == tag)

    if not arrived(
        bench,
        plan,
        READY_TIMEOUT if index == 0 else ANSWER_TIMEOUT,
        f"the GaitPlan of command {index + 1}",
    ):
        result.outcome.append("no plan")
        return
    answer = bench.plans[plan()]
    result.solve_time[-1] = answer.solve_time
    if not answer.success:
        result.outcome.append("not planned")
        return

    def trajectory():
        return first(bench.messages, lambda m: m.header.stamp == answer.execution_start)

    if not arrived(
        bench, trajectory, ANSWER_TIMEOUT, f"the JointTrajectory of command {index + 1}"
    ):
        result.outcome.append("no trajectory")
        return
    result.latency[-1] = bench.trajectories[trajectory()] - sent

    def summary():
        return first(
            bench.status,
            lambda s: s.state in ("done", "rejected", "aborted")
            and s.trajectory_stamp == answer.execution_start,
        )

    if not arrived(
        bench, summary, EXECUTION_TIMEOUT, f"the plant's summary of command {index + 1}"
    ):
        result.outcome.append("no summary")
        return
    done = bench.status[summary()]
    if done.state in ("rejected", "aborted"):
        result.outcome.append("rejected by the plant")
        result.rejected.append(done.reason)
        return
    result.outcome.append("executed")
    result.done.append((done.tips, done.slips, done.falls, done.min_cop_margin, done.distance))
    result.unscheduled += "no gait_plan" in done.reason


def arrived(bench: BenchClient, found, timeout: float, what: str) -> bool:
    """Spin until found() is not None; False after ``timeout`` (a node exiting still raises)."""
    try:
        bench.wait(lambda: found() is not None, timeout, what)
    except TimeoutError as error:
        print(f"LOST: {error}", flush=True)
        return False
    return True


def progress_line(result: SoakResult, done: int, count: int, elapsed: float) -> str:
    """One status line: commands done, elapsed [s], the recent latencies, each node's RSS, lost."""
    recent = np.asarray(result.latency[-max(1, count // 40) :]) * 1e3
    recent = recent[np.isfinite(recent)]
    latency = (
        f"p50 {np.percentile(recent, 50):6.0f} ms p95 {np.percentile(recent, 95):6.0f} ms"
        if len(recent)
        else "no latencies"
    )
    return (
        f"{done:>5}/{count} {elapsed:7.0f} s | recent {latency} | RSS planner "
        f"{result.rss['planner'][-1]:6.1f} MB plant {result.rss['plant'][-1]:6.1f} MB "
        f"| lost {result.lost}"
    )
