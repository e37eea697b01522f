"""Benchmark the nodes end to end: step command -> JointTrajectory latency, and the plant's speed.

Starts the installed ``planner`` node (and, unless --no-plant, the ``plant`` with
real_time:=false, i.e. as fast as it can on simulated time at time_step 0.001 s, or with
--real-time-plant in its default real-time mode, as deployed) as processes on a private ROS
domain, then publishes StepCommands from this process:

    paced  --count commands, each published only after the previous one's trajectory arrived:
           the latency is planning plus transport (the first one is the cold start: it solves
           without a warm start); first the robot's command repeated, then --varied commands
           drawn (seeded) from ``command_streams.VARIED``, so that every solve starts from another
           command's answer;
    burst  --burst commands published at once: the later ones wait in the planner's queue, so
           their latency grows with their place in it.

Latency = time from publishing a command to receiving its JointTrajectory in this process
(monotonic clock of the subscription callback).  The plant's real-time factor is read from its
"done" summaries (simulated seconds per wall-clock second of executing the trajectory: its
feed-forward, the 1 kHz physics and publishing every output at 100 Hz simulated; the summary's
reason also states the physics alone), first while the planner solves the next commands on the
same machine, then alone: the planner is stopped and the last trajectory is replayed --replays
times (a steady-state cycle starts and ends in the same joint angles).  A real-time plant
executes the trajectories at their stamps, long after the latencies are measured: it is only
load beside the planner, and no real-time factor is reported for it.

This machine's speed varies by up to 2x from one period to the next, so the run also times a
fixed workload before the nodes start and after they stop (the speed probe: the compiled
key-point model at the 4,001 samples of a 4 s cycle, on one thread): compare runs by it.

    scripts/with_env.sh python bench/bench_latency.py [--robot default|solo12] [--count 20]
        [--varied 20] [--burst 8] [--no-plant | --real-time-plant] [--plot PATH]
"""

from __future__ import annotations

import argparse
import gc
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import TextIO

import numpy as np
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import GaitPlan
from rclpy.qos import QoSProfile, ReliabilityPolicy
from trajectory_msgs.msg import JointTrajectory

from quad_gait_planner.evaluation.command_streams import COMMANDS, varied_stream
from quad_gait_planner.gait.crawl import GaitState, cycle_segments, keypoint_columns, sample_cycle
from quad_gait_planner.gait.crawl import StepCommand as GaitCommand
from quad_gait_planner.model.kinematics import leg_geometries
from quad_gait_planner.model.robot_model import load_robot
from quad_gait_planner.planning.batch_eval import BatchFunction
from quad_gait_planner.planning.codegen import compiled
from quad_gait_planner.planning.symbolic_model import keypoint_function
from quad_gait_planner.ros.bench_client import BenchClient
from quad_gait_planner.ros.node_processes import start_node, stop_node

READY_TIMEOUT = 300.0  # [s] the planner's first start on a machine compiles its C code
ANSWER_TIMEOUT = 120.0  # [s] for one answer


class CollectorPauses:
    """This process's garbage collections while ``counting``: (generation, duration [s]) each."""

    def __init__(self):
        self.counting = False
        self.pauses: list[tuple[int, float]] = []
        self._started = 0.0
        gc.callbacks.append(self._callback)

    def _callback(self, phase: str, info: dict) -> None:
        if phase == "start":
            self._started = time.perf_counter()
        elif self.counting:
            self.pauses.append((info["generation"], time.perf_counter() - self._started))

    def summary(self) -> str:
        full = [duration for generation, duration in self.pauses if generation == 2]
        longest = max((duration for _, duration in self.pauses), default=0.0)
        return (
            f"this process's garbage collections during the series: {len(self.pauses)}, "
            f"{len(full)} of them full; longest {longest * 1e3:.1f} ms"
        )


def stop_into(process: subprocess.Popen, log: TextIO) -> None:
    """Stop a node started by start_node and append what it printed to ``log`` (start_node's
    own log file is removed): one file holds every node's output of the run."""
    output = stop_node(process)
    if output:
        log.write(f"--- {Path(process.args[0]).name}\n{output}")
        log.flush()


def speed_probe() -> float:
    """Median time [ms] of a fixed workload: the default robot's compiled key-point model at the
    4,001 samples of the (0.2, 0.05, 0.05) cycle at 1 kHz, on one thread (~5 ms in this machine's
    fast periods)."""
    robot = load_robot("default")
    model = BatchFunction(
        compiled(keypoint_function(robot, leg_geometries(robot)), directions=()), chunks=1
    )
    sampled = sample_cycle(
        cycle_segments(GaitCommand(0.2, 0.05, 0.05), GaitState.standing(robot), "B", 0.58, 0.11),
        0.0,
        1000.0,
    )
    inputs = keypoint_columns(*sampled.keypoints())
    times = []
    for _ in range(31):
        started = time.perf_counter()
        model(*inputs)
        times.append(time.perf_counter() - started)
    return float(np.median(times[1:])) * 1e3


def percentiles(values) -> str:
    values = np.asarray(values) * 1e3
    return (
        f"{len(values):>4d} {np.percentile(values, 50):>8.1f} {np.percentile(values, 95):>8.1f} "
        f"{values.min():>8.1f} {values.max():>8.1f}"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="default", choices=sorted(COMMANDS))
    parser.add_argument("--count", type=int, default=20, help="paced commands, repeated")
    parser.add_argument("--varied", type=int, default=20, help="paced commands, drawn from VARIED")
    parser.add_argument("--burst", type=int, default=8, help="commands published at once")
    plant = parser.add_mutually_exclusive_group()
    plant.add_argument("--no-plant", action="store_true", help="start the planner only")
    plant.add_argument(
        "--real-time-plant",
        action="store_true",
        help="the plant in its default real-time mode (latency only)",
    )
    parser.add_argument(
        "--replays",
        type=int,
        default=8,
        help="trajectories the plant runs alone at the end (the last one, replayed)",
    )
    parser.add_argument(
        "--plot", type=Path, help="write the per-command latencies as a figure (PNG)"
    )
    args = parser.parse_args()
    command = COMMANDS[args.robot]
    varied = varied_stream(args.robot, args.varied, seed=0)
    total = args.count + args.varied + args.burst
    fast_plant = not (args.no_plant or args.real_time_plant)
    domain = os.getpid() % 100 + 101

    probe_before = speed_probe()
    log = tempfile.NamedTemporaryFile("w+", prefix="bench_latency_", suffix=".log", delete=False)
    processes = [
        start_node("planner", domain, "-p", f"robot:={args.robot}", "-p", f"queue_length:={total}")
    ]
    if not args.no_plant:
        processes.append(
            start_node(
                "plant",
                domain,
                "-p",
                f"robot:={args.robot}",
                "-p",
                f"real_time:={'false' if fast_plant else 'true'}",
                "-p",
                f"queue_length:={total + args.replays}",
            )
        )
    bench = BenchClient(domain, processes, "bench_latency")
    # As the nodes do (``run_node``): what start-up built (modules, the probe's compiled model,
    # rclpy) is frozen, so that this process's full collections, which pause its callbacks, do
    # not scan it.
    gc.collect()
    gc.freeze()
    collector = CollectorPauses()
    alone: list = []
    try:
        bench.wait(
            lambda: bench.publisher.get_subscription_count() > 0
            and (args.no_plant or bench.node.count_publishers("plant_status") > 0),
            READY_TIMEOUT,
            "the nodes",
        )
        collector.counting = True
        paced, paced_planning = paced_latencies(bench, [command] * args.count)
        paced_varied, varied_planning = paced_latencies(bench, varied)
        before = len(bench.trajectories)
        sent = [bench.send(command) for _ in range(args.burst)]
        bench.wait(
            lambda: len(bench.trajectories) >= before + args.burst,
            ANSWER_TIMEOUT * max(1, args.burst),
            "the burst's trajectories",
        )
        burst = [received - s for received, s in zip(bench.trajectories[before:], sent)]
        collector.counting = False
        done = []
        if fast_plant:
            bench.wait(
                lambda: len([s for s in bench.status if s.state == "done"]) >= total,
                ANSWER_TIMEOUT * 4,
                "the plant's summaries",
            )
            done = [s for s in bench.status if s.state == "done"]
        solve = [p.solve_time for p in bench.plans if p.success]
        if fast_plant:
            alone = replay_alone(bench, processes, args.replays, log)
    finally:
        bench.close()
        for process in processes:
            stop_into(process, log)

    probe_after = speed_probe()
    beside = (
        "planner alone"
        if args.no_plant
        else "beside the real-time plant" if args.real_time_plant else "beside the fast-mode plant"
    )
    print(
        f"Latency: StepCommand published -> JointTrajectory received, robot {args.robot}, command "
        f"{command}, {beside} (node output: {log.name})"
    )
    header = f"{'series':<28} {'n':>4} {'p50 ms':>8} {'p95 ms':>8} {'min ms':>8} {'max ms':>8}"
    print(header + "\n" + "-" * len(header))
    print(f"{'paced (first is cold)':<28} {percentiles(paced)}")
    if len(paced) > 1:
        print(f"{'paced, warm (2nd on)':<28} {percentiles(paced[1:])}")
        print_parts(paced[1:], paced_planning[1:])
    if paced_varied:
        print(f"{'paced, varied':<28} {percentiles(paced_varied)}")
        print_parts(paced_varied, varied_planning)
    if burst:
        print(f"{f'burst of {args.burst} (queued)':<28} {percentiles(burst)}")
    print(f"{'NLP solve (GaitPlan)':<28} {percentiles(solve)}")
    print(
        f"speed probe before / after: {probe_before:.1f} / {probe_after:.1f} ms (~5 ms in this "
        "machine's fast periods, up to ~11 ms in its slow ones)"
    )
    print(collector.summary())
    if args.plot:
        plot_latencies(
            args.plot,
            f"robot {args.robot}, {beside}",
            [command] * args.count + varied,
            paced + paced_varied,
            solve[: len(paced) + len(paced_varied)],
        )
        print(f"wrote {args.plot}")
    if done:
        print(
            "\nPlant at 1 kHz, real_time:=false (target: real-time factor >= 20x); "
            "whole = feed-forward, physics and publishing at 100 Hz simulated; "
            "physics = PlantSimulator.run alone"
        )
        header = (
            f"{'series':<30} {'n':>3} {'sim [s]':>7} {'whole p50':>9} {'min':>6} {'max':>6} "
            f"{'physics p50':>11} {'walked [m]':>10} {'t/s/f':>5} {'CoP margin':>10}"
        )
        print(header + "\n" + "-" * len(header))
        for label, rows in (
            ("with the planner solving", done),
            ("alone (planner stopped)", alone),
        ):
            if not rows:
                continue
            whole = np.array([s.real_time_factor for s in rows])
            physics = np.array([physics_factor(s.reason) for s in rows])
            bad = sum(s.tips + s.slips + s.falls for s in rows)
            print(
                f"{label:<30} {len(rows):>3} {rows[0].duration:>7.2f} {np.median(whole):>8.1f}x "
                f"{whole.min():>5.1f}x {whole.max():>5.1f}x {np.nanmedian(physics):>10.1f}x "
                f"{sum(s.distance for s in rows):>10.3f} {bad:>5d} "
                f"{min(s.min_cop_margin for s in rows) * 1000:>7.1f} mm"
            )
    return 0


def print_parts(latencies: list[float], planning: list[float]) -> None:
    """The two parts of a series' latencies: until the planner had the plan (the command's
    delivery, its wait and the planning), and from there (the trajectory message built,
    published, delivered and taken by this process)."""
    print(f"{'  to the plan':<28} {percentiles(planning)}")
    print(f"{'  from the plan on':<28} {percentiles(np.subtract(latencies, planning))}")


def plot_latencies(
    out: Path, title: str, commands: list, latencies: list[float], solves: list[float]
) -> None:
    """Latency and NLP solve time per paced command [ms] against the 50 ms target, commands not
    sent before marked (they start from another command's answer, not their own)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    index = np.arange(len(latencies))
    first = np.array([command not in commands[:k] for k, command in enumerate(commands)])
    figure, axis = plt.subplots(figsize=(9, 4))
    axis.bar(index, np.asarray(latencies) * 1e3, color="tab:blue", label="command -> trajectory")
    axis.bar(
        index, np.asarray(solves) * 1e3, color="tab:orange", width=0.5, label="of it: NLP solve"
    )
    axis.plot(index[first], np.asarray(latencies)[first] * 1e3, "kv", label="first time sent")
    axis.axhline(50.0, color="tab:red", linestyle="--", label="target p95 50 ms")
    axis.set_yscale("log")
    axis.set_xlabel("paced command (repeated, then varied)")
    axis.set_ylabel("[ms]")
    axis.set_title(f"Latency per command, {title}")
    axis.legend(fontsize=8)
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    plt.close(figure)


def paced_latencies(
    bench: BenchClient, commands: list[tuple[float, float, float]]
) -> tuple[list[float], list[float]]:
    """Publish each command once the previous one's trajectory has arrived; the latencies [s],
    and of each the part until the planner had the plan (its GaitPlan's stamp, on the system
    clock that this process reads too: the nodes here run on it)."""
    latencies, planning = [], []
    for index, command in enumerate(commands):
        before = len(bench.trajectories), len(bench.plans)
        sent_wall = time.time()
        sent = bench.send(command)
        bench.wait(
            lambda: len(bench.plans) > before[1], ANSWER_TIMEOUT, f"the plan of command {index}"
        )
        if not bench.plans[-1].success:
            raise RuntimeError(
                f"command {index} {command} was not planned: {bench.plans[-1].reason}"
            )
        bench.wait(
            lambda: len(bench.trajectories) > before[0],
            ANSWER_TIMEOUT,
            f"the trajectory of command {index}",
        )
        latencies.append(bench.trajectories[before[0]] - sent)
        planning.append(bench.plans[-1].stamp - sent_wall)
    return latencies, planning


def physics_factor(reason: str) -> float:
    """The physics-only real-time factor a fast-mode "done" summary states in its reason."""
    match = re.search(r"physics alone ran at ([0-9.]+)x", reason)
    return float(match.group(1)) if match else math.nan


def replay_alone(
    bench: BenchClient, processes: list[subprocess.Popen], count: int, log: TextIO
) -> list:
    """Stop the planner, then send the plant the last planned trajectory (and its plan) ``count``
    times under fresh stamps: a steady-state cycle starts and ends in the same joint angles, so
    the robot walks on; returns the plant's summaries of them.  The planner's output goes to
    ``log``."""
    if count <= 0 or not bench.messages:
        return []
    stop_into(processes[0], log)
    bench.processes = processes[1:]
    trajectory = bench.messages[-1]
    plan = next(
        p
        for p in reversed(bench.last_plans)
        if p.success and p.execution_start == trajectory.header.stamp
    )
    plans = bench.node.create_publisher(
        GaitPlan, "gait_plan", QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    )
    trajectories = bench.node.create_publisher(
        JointTrajectory,
        "joint_trajectory",
        QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE),
    )
    bench.wait(
        lambda: plans.get_subscription_count() > 0 and trajectories.get_subscription_count() > 0,
        ANSWER_TIMEOUT,
        "the plant's subscriptions",
    )
    before = len([s for s in bench.status if s.state == "done"])
    for index in range(count):
        stamp = Time(sec=10_000 + index)
        plan.execution_start = trajectory.header.stamp = stamp
        plans.publish(plan)
        trajectories.publish(trajectory)
    bench.wait(
        lambda: len([s for s in bench.status if s.state == "done"]) >= before + count,
        ANSWER_TIMEOUT * 2,
        "the replayed trajectories' summaries",
    )
    return [s for s in bench.status if s.state == "done"][before:]


if __name__ == "__main__":
    sys.exit(main())
