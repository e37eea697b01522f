"""Benchmark the gait planner: NLP solve time per command (cold and warm) and plan() end to end.

A spread of commands per robot (default robot: lengths 0.10-0.22 m, heights 0.03-0.06 m, speeds
0.02-0.08 m/s; Solo-12: the same grid scaled to its size), each planned from standing with
sequence B.  Building an NLP (one per step-duration class, 0.7-1.1 s each on this machine; the
run prints its own per robot) is not what is measured: every class is built first, untimed.
Then, per command,

    cold  GaitNlp.solve without a warm start (on the already-built NLP);
    warm  GaitNlp.solve warm-started from the previous command's solution (the commands run in
          a fixed order: length-major, then height, then speed);
    plan  Planner.plan end to end (validation, solve, 1 kHz re-check, 100 Hz output; an
          infeasible command also runs the largest-feasible-speed search), timed on a second
          call so that its speed-search NLP is built too;
    plan+ the same, over the successful commands only (no speed search).

Reported per (robot, mode): n, p50 and p95 of the wall time [ms], mean solver iterations (SQP,
plus IPOPT's where it took over), and how many commands succeeded.

    scripts/with_env.sh python bench/bench_planner.py [--quick] [--robot default|solo12|both]
"""

from __future__ import annotations

import argparse
import itertools
import time
from dataclasses import dataclass

import numpy as np

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.planner import Planner, PlannerConfig

GRID = {
    "full": {
        "length": (0.10, 0.14, 0.18, 0.22),
        "height": (0.03, 0.045, 0.06),
        "speed": (0.02, 0.04, 0.06, 0.08),
    },
    "quick": {"length": (0.14, 0.20), "height": (0.04, 0.05), "speed": (0.04, 0.05)},
}
SCALE = {"default": (1.0, 1.0, 1.0), "solo12": (0.6, 0.8, 0.6)}
"""(length, height, speed) factors: Solo-12's reference command (0.12, 0.04, 0.03) is the default
robot's (0.2, 0.05, 0.05) scaled by these."""


@dataclass
class Row:
    robot: str
    mode: str
    times: list[float]
    iterations: list[int]
    successes: int

    def line(self) -> str:
        ms = np.array(self.times) * 1e3
        return (
            f"{self.robot:<8} {self.mode:<5} {len(ms):>4d} {np.percentile(ms, 50):>9.1f} "
            f"{np.percentile(ms, 95):>9.1f} {np.mean(self.iterations):>10.1f} "
            f"{self.successes:>4d}/{len(ms):<4d}"
        )


HEADER = (
    f"{'robot':<8} {'mode':<5} {'n':>4} {'p50 ms':>9} {'p95 ms':>9} {'mean iter':>10} "
    f"{'success':>9}"
)


def commands_for(robot: str, grid: dict) -> list[StepCommand]:
    sl, sh, sv = SCALE[robot]
    return [
        StepCommand(round(length * sl, 4), round(height * sh, 4), round(speed * sv, 4))
        for length, height, speed in itertools.product(
            grid["length"], grid["height"], grid["speed"]
        )
    ]


def bench_robot(robot: str, grid: dict, verbose: bool) -> tuple[list[Row], dict]:
    started = time.perf_counter()
    planner = Planner(PlannerConfig(robot=robot))
    setup = {"planner": time.perf_counter() - started}
    state = GaitState.standing(planner.robot)
    margin = planner.config.nlp.zmp_margin
    commands = []
    for command in commands_for(robot, grid):
        try:
            commands.append(planner.command_checks.validate(command, state))
        except ValueError as error:
            print(f"  skipped {command}: {error}")
    # Build every duration class first (untimed in the solve rows).
    started = time.perf_counter()
    built = {id(planner.nlp(command.step_duration)) for command in commands}
    setup["nlp builds"] = time.perf_counter() - started
    setup["classes"] = len(built)

    rows = {mode: Row(robot, mode, [], [], 0) for mode in ("cold", "warm", "plan", "plan+")}
    previous = None
    for command in commands:
        nlp = planner.nlp(command.step_duration)
        cold = nlp.solve(command, state, margin)
        rows["cold"].times.append(cold.solve_time)
        rows["cold"].iterations.append(cold.iterations)
        rows["cold"].successes += cold.success
        if previous is not None:
            warm = nlp.solve(command, state, margin, warm_start=previous.warm_start)
            rows["warm"].times.append(warm.solve_time)
            rows["warm"].iterations.append(warm.iterations)
            rows["warm"].successes += warm.success
        previous = cold
        planner.plan(command, state)  # builds the speed-search NLP of an infeasible command
        started = time.perf_counter()
        plan = planner.plan(command, state)
        rows["plan"].times.append(time.perf_counter() - started)
        rows["plan"].iterations.append(plan.iterations)
        rows["plan"].successes += plan.success
        if plan.success:
            rows["plan+"].times.append(rows["plan"].times[-1])
            rows["plan+"].iterations.append(plan.iterations)
            rows["plan+"].successes += 1
        if verbose:
            print(
                f"  {robot} L={command.length} H={command.height} V={command.speed} "
                f"T={command.step_duration:.3f} s: "
                f"cold {cold.solve_time * 1e3:.0f} ms/{cold.iterations} it "
                f"[{cold.status}], plan {rows['plan'].times[-1] * 1e3:.0f} ms "
                f"{'ok' if plan.success else plan.reason[:70]}"
            )
    return [row for row in rows.values() if row.times], setup


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a small grid (8 commands per robot)")
    parser.add_argument("--robot", choices=("default", "solo12", "both"), default="both")
    parser.add_argument("--verbose", action="store_true", help="one line per command")
    args = parser.parse_args(argv)
    grid = GRID["quick" if args.quick else "full"]
    robots = ("default", "solo12") if args.robot == "both" else (args.robot,)
    all_rows = []
    for robot in robots:
        rows, setup = bench_robot(robot, grid, args.verbose)
        all_rows += rows
        print(
            f"{robot}: Planner() {setup['planner']:.1f} s, {setup['classes']} NLP duration "
            f"classes built in {setup['nlp builds']:.1f} s (not in the table)"
        )
    print()
    print(
        "solve time per command (cold: no warm start, built NLP; warm: from the previous "
        "command's solution; plan: Planner.plan end to end)"
    )
    print(HEADER)
    print("-" * len(HEADER))
    for row in all_rows:
        print(row.line())


if __name__ == "__main__":
    main()
