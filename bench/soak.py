"""Soak: many consecutive step commands through the running planner and plant nodes.

Starts the installed ``planner`` and ``plant`` (real_time:=false: as fast as it can on simulated
time, publishing /clock) as processes on a private ROS domain with localhost discovery, then
sends --commands step commands one after another, a seeded mix of feasible commands (length,
height and speed drawn from MIX).  Each command is tagged with a unique header.stamp, which its
GaitPlan echoes, and waits (every wait bounded) for

    its GaitPlan (the answer), for a feasible plan its JointTrajectory, and the plant's "done"
    summary of that trajectory: the plant executes every trajectory, so the robot walks the
    whole soak (about 0.2 m per command).

A command whose GaitPlan, JointTrajectory or summary does not come within its timeout is lost (the
soak goes on; a late answer is recognised by its stamp and not credited to a later command).  After every command the
resident memory of each node is read from /proc/<pid>/status (VmRSS).  The report: commands
sent / answered / lost, each node's RSS after the warm-up, at the end and its growth, latency
(StepCommand published -> JointTrajectory received) p50 / p95 of the first and the last 10 % of
the commands after the warm-up and the drift of p95, the plant's events; and a plot of RSS and
latency over the command index.  Exit status 0 when nothing was lost and the targets (growth
<= 20 MB per node, p95 drift <= 20 %) are met.  ``kill -USR1 <pid>`` ends a soak early: it stops
sending and reports the commands sent so far (SIGINT and SIGTERM belong to rclpy).

    scripts/with_env.sh python bench/soak.py [--commands 1000] [--out docs/figures/soak.png]
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from builtin_interfaces.msg import Time
from quad_gait_msgs.msg import StepCommand

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from bench_latency import Bench  # noqa: E402  (bench/ is this script's own folder)
from quad_gait_planner.ros.node_processes import node_output, start_node, stop_node  # noqa: E402

MIX = {"length": (0.2,), "height": (0.04, 0.05, 0.06), "speed": (0.045, 0.05)}
"""Values each command's length [m], height [m] and speed [m/s] are drawn from, independently
(steps of 1.0 and 1.11 s).  Every combination chains feasibly after any other on the default
robot in a warm solve; a longer stride after a shorter one (0.16 or 0.18 -> 0.2 m) or a faster
step (0.055 m/s) sometimes costs the planner 10-20 s of re-solving, which would measure the mix
rather than the nodes."""
READY_TIMEOUT = 600.0      # [s] the first start on a machine compiles the symbolic model to C
ANSWER_TIMEOUT = 120.0     # [s] a GaitPlan (and then its JointTrajectory) for one command (the first:
                           # READY_TIMEOUT, as the planner compiles its C code at the first solve)
EXECUTION_TIMEOUT = 120.0  # [s] the plant's summary of one trajectory
GROWTH_TARGET = 20.0       # [MB] resident memory growth of each node
DRIFT_TARGET = 20.0        # [%] p95 latency, last 10 % of the commands against the first 10 %
NODES = ("planner", "plant")
LOST = ("no plan", "no trajectory", "no summary")
OUTCOMES = ("executed", "not planned", "rejected by the plant") + LOST


def rss_mb(pid: int) -> float:
    """Resident memory of a process [MB] (VmRSS of /proc/<pid>/status, kB / 1024)."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"/proc/{pid}/status: no VmRSS line (has the process exited?)")


@dataclass
class SoakResult:
    """Per command: its (length, height, speed), the latency [s] (nan when it had no trajectory),
    the outcome (one of OUTCOMES), and each node's RSS [MB] after it; the plant's summaries."""

    commands: list = field(default_factory=list)
    latency: list = field(default_factory=list)
    solve_time: list = field(default_factory=list)  # [s] the planner's own (GaitPlan.solve_time), nan without plan
    outcome: list = field(default_factory=list)     # one of OUTCOMES per command
    rss: dict = field(default_factory=lambda: {name: [] for name in NODES})
    done: list = field(default_factory=list)        # (tips, slips, falls, min CoP margin [m], distance [m])
    rejected: list = field(default_factory=list)    # reasons of "rejected" / "fell" answers
    unscheduled: int = 0                            # trajectories run without their gait_plan
    warmup: int = 0
    wall_time: float = 0.0                          # [s] the commands, without start-up

    def count(self, *outcomes: str) -> int:
        return sum(outcome in outcomes for outcome in self.outcome)

    @property
    def lost(self) -> int:
        """Commands whose GaitPlan, JointTrajectory or plant summary did not come in time."""
        return self.count(*LOST)

    def windows(self, series: str = "latency") -> tuple[np.ndarray, np.ndarray]:
        """Latencies (or another per-command series) [s] of the first and the last 10 % of the
        commands after the warm-up."""
        measured = np.asarray(getattr(self, series)[self.warmup:])
        size = max(1, len(measured) // 10)
        first, last = measured[:size], measured[-size:]
        return first[np.isfinite(first)], last[np.isfinite(last)]

    def growth(self, name: str) -> float:
        """RSS at the end minus RSS after the warm-up [MB]."""
        values = self.rss[name]
        return values[-1] - values[max(0, self.warmup - 1)]

    def largest_step(self, name: str) -> tuple[float, int]:
        """The largest RSS rise from one command to the next after the warm-up [MB], and the
        command (1-based) after which it was read: a leak climbs steadily, a cache fills in a step."""
        values = np.asarray(self.rss[name][max(0, self.warmup - 1):])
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
        return (self.lost == 0 and all(self.growth(n) <= GROWTH_TARGET for n in NODES)
                and self.drift() <= DRIFT_TARGET)


def draw_commands(count: int, seed: int) -> list[tuple[float, float, float]]:
    """``count`` (length, height, speed) drawn from MIX with a seeded generator."""
    rng = np.random.default_rng(seed)
    return [tuple(float(rng.choice(MIX[key])) for key in ("length", "height", "speed")) for _ in range(count)]


def run_soak(count: int, seed: int = 0, warmup: int | None = None, progress=print, stop=None,
             domain: int | None = None) -> SoakResult:
    """Start both nodes on ROS domain ``domain`` (default: one from the pid), send ``count``
    commands one after another (fewer once the event ``stop`` is set), stop the nodes."""
    domain = 150 + os.getpid() % 50 if domain is None else domain
    processes = [start_node("planner", domain), start_node("plant", domain, "-p", "real_time:=false")]
    # The first commands allocate once (the publishers' histories fill, parts are built lazily):
    # the warm-up, 10 % of the commands by default, keeps that out of the growth.  A later
    # one-time step (the planner's speed-search NLP, built at its first stalled solve) shows in
    # the report as the largest single rise.
    result = SoakResult(warmup=count // 10 if warmup is None else min(warmup, count // 5))
    bench = Bench(domain, processes)
    try:
        bench.wait(lambda: bench.publisher.get_subscription_count() > 0
                   and bench.node.count_publishers("plant_status") > 0, READY_TIMEOUT, "the nodes")
        started = time.monotonic()
        for index, command in enumerate(draw_commands(count, seed)):
            if stop is not None and stop.is_set():
                if progress:
                    progress(f"stopped early (SIGUSR1) after {index} of {count} commands")
                break
            run_command(bench, result, index, command)
            for name, process in zip(NODES, processes):
                result.rss[name].append(rss_mb(process.pid))
            if progress and ((index + 1) % max(1, count // 40) == 0 or index + 1 == count):
                progress(progress_line(result, index + 1, count, time.monotonic() - started))
        result.wall_time = time.monotonic() - started
    except (RuntimeError, TimeoutError) as error:
        logs = "\n".join(f"--- {name}:\n{node_output(p)[-3000:]}" for name, p in zip(NODES, processes))
        raise RuntimeError(f"soak stopped after {len(result.outcome)} commands: {error}\n{logs}") from error
    finally:
        bench.close()
        for process in processes:
            stop_node(process)
    return result


def run_command(bench: Bench, result: SoakResult, index: int, command: tuple) -> None:
    """Send one command, wait for its answer, its trajectory and the plant's summary, and record
    the outcome; a missing piece is recorded as lost and the soak goes on."""
    # Only this command's messages are kept: the lists would otherwise hold every plan of the soak.
    for bucket in (bench.plans, bench.trajectories, bench.messages, bench.status):
        bucket.clear()
    tag = Time(sec=index + 1)  # echoed in GaitPlan.command: a late answer is not taken for this one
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

    if not arrived(bench, plan, READY_TIMEOUT if index == 0 else ANSWER_TIMEOUT,
                   f"the GaitPlan of command {index + 1}"):
        result.outcome.append("no plan")
        return
    answer = bench.plans[plan()]
    result.solve_time[-1] = answer.solve_time
    if not answer.success:
        result.outcome.append("not planned")
        return

    def trajectory():
        return first(bench.messages, lambda m: m.header.stamp == answer.execution_start)

    if not arrived(bench, trajectory, ANSWER_TIMEOUT, f"the JointTrajectory of command {index + 1}"):
        result.outcome.append("no trajectory")
        return
    result.latency[-1] = bench.trajectories[trajectory()] - sent

    def summary():
        return first(bench.status, lambda s: s.state in ("done", "rejected")
                     and s.trajectory_stamp == answer.execution_start)

    if not arrived(bench, summary, EXECUTION_TIMEOUT, f"the plant's summary of command {index + 1}"):
        result.outcome.append("no summary")
        return
    done = bench.status[summary()]
    if done.state == "rejected":
        result.outcome.append("rejected by the plant")
        result.rejected.append(done.reason)
        return
    result.outcome.append("executed")
    result.done.append((done.tips, done.slips, done.falls, done.min_cop_margin, done.distance))
    result.unscheduled += "no gait_plan" in done.reason


def arrived(bench: Bench, found, timeout: float, what: str) -> bool:
    """Spin until found() is not None; False after ``timeout`` (a node exiting still raises)."""
    try:
        bench.wait(lambda: found() is not None, timeout, what)
    except TimeoutError as error:
        print(f"LOST: {error}", flush=True)
        return False
    return True


def progress_line(result: SoakResult, done: int, count: int, elapsed: float) -> str:
    recent = np.asarray(result.latency[-max(1, count // 40):]) * 1e3
    recent = recent[np.isfinite(recent)]
    latency = (f"p50 {np.percentile(recent, 50):6.0f} ms p95 {np.percentile(recent, 95):6.0f} ms"
               if len(recent) else "no latencies")
    return (f"{done:>5}/{count} {elapsed:7.0f} s | recent {latency} | RSS planner "
            f"{result.rss['planner'][-1]:6.1f} MB plant {result.rss['plant'][-1]:6.1f} MB | lost {result.lost}")


def report(result: SoakResult) -> str:
    """The markdown table of a soak."""
    first, last = result.windows()
    done = np.array(result.done).reshape(-1, 5)
    start = max(0, result.warmup - 1)
    sent = len(result.outcome)
    rows = [("commands sent / answered / lost",
             f"{sent} / {sent - result.count('no plan')} / {result.lost}", "none lost"),
            ("executed by the plant / not planned / rejected by the plant",
             f"{result.count('executed')} / {result.count('not planned')} / "
             f"{result.count('rejected by the plant')}", "")]
    if result.lost:
        rows.append(("lost: no plan / no trajectory / no summary",
                     " / ".join(str(result.count(kind)) for kind in LOST), ""))
    for name in NODES:
        values = result.rss[name]
        rows.append((f"{name} RSS after command 1 / after warm-up (command {start + 1}) / peak / end",
                     f"{values[0]:.1f} / {values[start]:.1f} / {max(values):.1f} / {values[-1]:.1f} MB", ""))
        rows.append((f"{name} RSS growth, warm-up to end", f"{result.growth(name):+.1f} MB",
                     f"≤ {GROWTH_TARGET:.0f} MB"))
        step, after = result.largest_step(name)
        rows.append((f"{name} RSS: largest rise between two commands after warm-up, and the rest",
                     f"{step:+.1f} MB at command {after}; {result.growth(name) - step:+.1f} MB", ""))
    rows.append((f"latency p50 / p95, first {len(first)} commands after warm-up",
                 f"{np.percentile(first, 50) * 1e3:.0f} / {np.percentile(first, 95) * 1e3:.0f} ms", ""))
    rows.append((f"latency p50 / p95, last {len(last)} commands",
                 f"{np.percentile(last, 50) * 1e3:.0f} / {np.percentile(last, 95) * 1e3:.0f} ms", ""))
    rows.append(("p95 drift", f"{result.drift():+.1f} %", f"≤ {DRIFT_TARGET:.0f} %"))
    # The NLP's own time per window: tells a slower node from a harder stretch of the command mix.
    solve_first, solve_last = result.windows("solve_time")
    rows.append(("NLP solve p50 / p95 (GaitPlan.solve_time), first / last window",
                 f"{np.percentile(solve_first, 50) * 1e3:.0f} / {np.percentile(solve_first, 95) * 1e3:.0f} ms, "
                 f"{np.percentile(solve_last, 50) * 1e3:.0f} / {np.percentile(solve_last, 95) * 1e3:.0f} ms", ""))
    if len(done):
        rows.append(("plant: tips / slips / falls", f"{int(done[:, 0].sum())} / {int(done[:, 1].sum())} / "
                     f"{int(done[:, 2].sum())}", ""))
        rows.append(("plant: smallest CoP margin, distance walked",
                     f"{np.nanmin(done[:, 3]) * 1e3:.1f} mm, {done[:, 4].sum():.1f} m", ""))
        rows.append(("plant: trajectories run without their gait_plan", f"{result.unscheduled}", ""))
    rows.append(("wall time of the commands", f"{result.wall_time:.0f} s "
                 f"({result.wall_time / max(1, len(result.outcome)):.2f} s per command)", ""))
    lines = ["| what | measured | target |", "|---|---|---|"]
    lines += [f"| {what} | {value} | {target} |" for what, value, target in rows]
    return "\n".join(lines)


def plot(result: SoakResult, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    index = np.arange(1, len(result.outcome) + 1)
    figure, (memory, latency) = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for name in NODES:
        memory.plot(index, result.rss[name], label=name)
    memory.axvline(result.warmup, color="grey", ls=":", lw=1, label="end of warm-up")
    memory.set_ylabel("resident memory [MB]")
    memory.legend(fontsize=8)
    memory.set_title(f"soak: {len(index)} step commands through the planner and plant nodes")
    latency.plot(index, np.asarray(result.latency) * 1e3, ".", ms=2, color="tab:blue")
    latency.set_yscale("log")
    latency.set_ylabel("command -> trajectory [ms]")
    latency.set_xlabel("command")
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(out, dpi=110)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1000, help="step commands to send")
    parser.add_argument("--seed", type=int, default=0, help="seed of the command mix")
    parser.add_argument("--warmup", type=int,
                        help="commands before the RSS baseline and the first latency window [default: 10 %%]")
    parser.add_argument("--data", type=Path, default=Path("out/soak/soak.json"),
                        help="per-command measurements (JSON), for a later look")
    parser.add_argument("--out", type=Path, default=Path("docs/figures/soak.png"), help="plot to write")
    parser.add_argument("--from-data", action="store_true",
                        help="run nothing: report and plot the measurements in --data again")
    args = parser.parse_args()
    if args.from_data:
        result = SoakResult(**json.loads(args.data.read_text()))
        print(report(result))
        plot(result, args.out)
        return 0 if result.targets_met() else 1
    if args.commands < 10:
        parser.error(f"--commands: {args.commands} is fewer than 10 (10 % windows need at least one)")
    print(f"soak: {args.commands} commands, seed {args.seed}, mix {MIX}", flush=True)
    stop = threading.Event()
    signal.signal(signal.SIGUSR1, lambda *_: stop.set())
    print(f"pid {os.getpid()}: kill -USR1 {os.getpid()} ends the soak early, with a report", flush=True)
    result = run_soak(args.commands, args.seed, args.warmup, lambda line: print(line, flush=True), stop)
    print("\n" + report(result))
    for reason in sorted(set(result.rejected)):
        print(f"plant rejected: {reason}")
    plot(result, args.out)
    args.data.parent.mkdir(parents=True, exist_ok=True)
    args.data.write_text(json.dumps(asdict(result)))
    print(f"\nwrote {args.out} and {args.data}")
    return 0 if result.targets_met() else 1


if __name__ == "__main__":
    sys.exit(main())
