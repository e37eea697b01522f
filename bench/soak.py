"""Soak: many consecutive step commands through the running planner and plant nodes.

The engine is ``quad_gait_planner.ros.soak.run_soak``: it starts the installed ``planner`` and
``plant`` (real_time:=false: as fast as it can on simulated time, publishing /clock) as processes
on a private ROS domain with localhost discovery, then sends --commands step commands one after
another, a seeded mix of feasible commands (length, height and speed drawn from
``command_streams.SOAK_MIX``).  Each command is tagged with a unique header.stamp, which its
GaitPlan echoes, and waits (every wait bounded) for

    its GaitPlan (the answer), for a feasible plan its JointTrajectory, and the plant's "done"
    summary of that trajectory: the plant executes every trajectory, so the robot walks the
    whole soak (about 0.2 m per command).

A command whose GaitPlan, JointTrajectory or summary does not come within its timeout is lost
(the soak goes on; a late answer is recognised by its stamp and not credited to a later
command).  After every command the resident memory of each node is read from
/proc/<pid>/status (VmRSS).  This script's report: commands sent / answered / lost, each node's
RSS after the warm-up, at the end and its growth, latency (StepCommand published ->
JointTrajectory received) p50 / p95 of the first and the last 10 % of the commands after the
warm-up and the drift of p95, the plant's events; and a plot of RSS and latency over the
command index.  Exit status 0 when nothing was lost and the targets (growth <= 20 MB per node,
p95 drift <= 20 %) are met.  ``kill -USR1 <pid>`` ends a soak early: it stops sending and
reports the commands sent so far (SIGINT and SIGTERM belong to rclpy).

    scripts/with_env.sh python bench/soak.py [--commands 1000] [--out docs/figures/soak.png]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import threading
from dataclasses import asdict
from pathlib import Path

import numpy as np

from quad_gait_planner.evaluation.command_streams import SOAK_MIX
from quad_gait_planner.ros.soak import (
    DRIFT_TARGET,
    GROWTH_TARGET,
    LOST,
    NODES,
    SoakResult,
    run_soak,
)


def report(result: SoakResult) -> str:
    """The markdown table of a soak."""
    first, last = result.windows()
    done = np.array(result.done).reshape(-1, 5)
    start = max(0, result.warmup - 1)
    sent = len(result.outcome)
    rows = [
        (
            "commands sent / answered / lost",
            f"{sent} / {sent - result.count('no plan')} / {result.lost}",
            "none lost",
        ),
        (
            "executed by the plant / not planned / rejected by the plant",
            f"{result.count('executed')} / {result.count('not planned')} / "
            f"{result.count('rejected by the plant')}",
            "",
        ),
    ]
    if result.lost:
        rows.append(
            (
                "lost: no plan / no trajectory / no summary",
                " / ".join(str(result.count(kind)) for kind in LOST),
                "",
            )
        )
    for name in NODES:
        values = result.rss[name]
        rows.append(
            (
                f"{name} RSS after command 1 / after warm-up (command {start + 1}) / peak / end",
                f"{values[0]:.1f} / {values[start]:.1f} / {max(values):.1f} / {values[-1]:.1f} MB",
                "",
            )
        )
        rows.append(
            (
                f"{name} RSS growth, warm-up to end",
                f"{result.growth(name):+.1f} MB",
                f"≤ {GROWTH_TARGET:.0f} MB",
            )
        )
        step, after = result.largest_step(name)
        rows.append(
            (
                f"{name} RSS: largest rise between two commands after warm-up, and the rest",
                f"{step:+.1f} MB at command {after}; {result.growth(name) - step:+.1f} MB",
                "",
            )
        )
    rows.append(
        (
            f"latency p50 / p95, first {len(first)} commands after warm-up",
            f"{np.percentile(first, 50) * 1e3:.0f} / {np.percentile(first, 95) * 1e3:.0f} ms",
            "",
        )
    )
    rows.append(
        (
            f"latency p50 / p95, last {len(last)} commands",
            f"{np.percentile(last, 50) * 1e3:.0f} / {np.percentile(last, 95) * 1e3:.0f} ms",
            "",
        )
    )
    rows.append(("p95 drift", f"{result.drift():+.1f} %", f"≤ {DRIFT_TARGET:.0f} %"))
    # The NLP's own time per window: tells a slower node from a harder stretch of the command mix.
    solve_first, solve_last = result.windows("solve_time")
    rows.append(
        (
            "NLP solve p50 / p95 (GaitPlan.solve_time), first / last window",
            f"{np.percentile(solve_first, 50) * 1e3:.0f} / "
            f"{np.percentile(solve_first, 95) * 1e3:.0f} ms, "
            f"{np.percentile(solve_last, 50) * 1e3:.0f} / "
            f"{np.percentile(solve_last, 95) * 1e3:.0f} ms",
            "",
        )
    )
    if len(done):
        rows.append(
            (
                "plant: tips / slips / falls",
                f"{int(done[:, 0].sum())} / {int(done[:, 1].sum())} / " f"{int(done[:, 2].sum())}",
                "",
            )
        )
        rows.append(
            (
                "plant: smallest CoP margin, distance walked",
                f"{np.nanmin(done[:, 3]) * 1e3:.1f} mm, {done[:, 4].sum():.1f} m",
                "",
            )
        )
        rows.append(
            ("plant: trajectories run without their gait_plan", f"{result.unscheduled}", "")
        )
    rows.append(
        (
            "wall time of the commands",
            f"{result.wall_time:.0f} s "
            f"({result.wall_time / max(1, len(result.outcome)):.2f} s per command)",
            "",
        )
    )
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
    parser.add_argument(
        "--warmup",
        type=int,
        help="commands before the RSS baseline and the first latency window [default: 10 %%]",
    )
    parser.add_argument(
        "--data",
        type=Path,
        default=Path("out/soak/soak.json"),
        help="per-command measurements (JSON), for a later look",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("docs/figures/soak.png"), help="plot to write"
    )
    parser.add_argument(
        "--from-data",
        action="store_true",
        help="run nothing: report and plot the measurements in --data again",
    )
    args = parser.parse_args()
    if args.from_data:
        result = SoakResult(**json.loads(args.data.read_text()))
        print(report(result))
        plot(result, args.out)
        return 0 if result.targets_met() else 1
    if args.commands < 10:
        parser.error(
            f"--commands: {args.commands} is fewer than 10 (10 % windows need at least one)"
        )
    print(f"soak: {args.commands} commands, seed {args.seed}, mix {SOAK_MIX}", flush=True)
    stop = threading.Event()
    signal.signal(signal.SIGUSR1, lambda *_: stop.set())
    print(
        f"pid {os.getpid()}: kill -USR1 {os.getpid()} ends the soak early, with a report",
        flush=True,
    )
    result = run_soak(
        args.commands, args.seed, args.warmup, lambda line: print(line, flush=True), stop
    )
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
