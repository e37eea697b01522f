"""Benchmark steering commands: the README's steering table and the cost of a new turning command.

For the paper's robot, Solo-12 and Go2, four commands scaled from each robot's default command
(length L, height H, speed V): straight (L, V), sideways (lateral L/3), turning in place (a turn
of pi/16 per cycle) and an arc (L/2 with a turn of pi/20).  A command found too fast is planned
at 95 % of the largest feasible speed the planner names (at half its speed when it names
none).  Printed
per command: the speed used, per, yh, the 1 kHz re-checked ZMP margin, plan()'s wall time from
standing without a warm start (its NLP built), then 3 chained cycles executed in the pinocchio
plant (tips, slips, falls; the planned and walked change of x, y and yaw).

Then the cost of a new command at one step duration: per robot, two chains of 22 commands that
each differ from the one before, each planned from its chain's previous end with its warm start,
the chains taking turns (so that both see the machine's same periods), all at the turn in place's
step duration T (speeds set to it): straight strides of 0.6-1.0 L, and turns in place of 0.6-1.0
x pi/16; plan() p50 and p95 of each (the first two left out) and the ratio of the p50s.

It draws the arc's 3 cycles of each robot (support polygons, planned ZMP, body path, heading).

    scripts/with_env.sh python bench/bench_steering.py [--robot go2 ...] [--out FIGURE.png]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from quad_gait_planner.evaluation.robot_walks import execute, plan_route
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.plan_io import draw_route
from quad_gait_planner.planning.planner import Planner, PlannerConfig

ROBOTS = ("default", "solo12", "go2")
CYCLES = 3
NEW_COMMANDS = 22


def commands(planner: Planner) -> dict[str, StepCommand]:
    length, height, speed = planner.robot.default_command
    return {
        "straight": StepCommand(length, height, speed),
        "sideways": StepCommand(0.0, height, speed, lateral=length / 3),
        "turn in place": StepCommand(0.0, height, speed, turn=math.pi / 16),
        "arc": StepCommand(length / 2, height, speed, turn=math.pi / 20),
    }


SLOWER_TRIES = 3
"""A command found too fast is planned again at most this many times, slower each time."""


def feasible(planner: Planner, command: StepCommand):
    """(the command at a feasible speed, its plan from standing, plan()'s wall time with the
    NLP built)."""
    standing = GaitState.standing(planner.robot)
    plan = planner.plan(command, standing)
    for _ in range(SLOWER_TRIES):
        if plan.success:
            break
        # The speed search looks down to a third of the speed: below that, try half the speed.
        speed = 0.95 * plan.max_feasible_speed if plan.max_feasible_speed else command.speed / 2
        command = replace(command, speed=speed, travel=None)
        plan = planner.plan(command, standing)
    began = time.perf_counter()
    plan = planner.plan(command, standing)
    elapsed = time.perf_counter() - began
    return (plan.command if plan.success else command), plan, elapsed


def scaled_chain(planner: Planner, base: StepCommand, step_duration: float) -> list:
    """NEW_COMMANDS commands that each differ from the one before: ``base`` scaled 0.6-1.0 (its
    stride, sideways stride and turn), each at ``step_duration`` [s]."""
    chain = []
    for factor in (0.6, 0.8, 1.0, 0.7, 0.9):
        scaled = replace(
            base,
            length=base.length * factor,
            lateral=base.lateral * factor,
            turn=base.turn * factor,
            travel=None,
        )
        if scaled.steers:
            scaled = planner.command_checks.validate(scaled, GaitState.standing(planner.robot))
        chain.append(replace(scaled, speed=scaled.foot_travel / (4.0 * step_duration)))
    return (chain * (NEW_COMMANDS // len(chain) + 1))[:NEW_COMMANDS]


def new_command_times(planner: Planner, bases: dict, step_duration: float) -> dict:
    """plan() wall times [s] of each base's chain (``scaled_chain``), each command planned from
    its chain's previous end with its warm start; the chains take turns command by command, so
    that they share the machine's periods (its speed swings), and the first two of each are left
    out (they build NLPs)."""
    chains = {kind: scaled_chain(planner, base, step_duration) for kind, base in bases.items()}
    starts = {kind: (GaitState.standing(planner.robot), None) for kind in bases}
    times: dict = {kind: [] for kind in bases}
    for index in range(NEW_COMMANDS):
        for kind, chain in chains.items():
            state, warm = starts[kind]
            began = time.perf_counter()
            plan = planner.plan(chain[index], state, warm)
            times[kind].append(time.perf_counter() - began)
            if plan.success:
                starts[kind] = (plan.end_state, plan.warm_start)
    return {kind: np.array(values[2:]) for kind, values in times.items()}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="*", default=list(ROBOTS))
    parser.add_argument("--out", default="docs/figures/steering.png")
    args = parser.parse_args()
    rows, costs, routes = [], [], []
    for name in args.robot:
        planner = Planner(PlannerConfig(robot=name))
        print(f"{name}: planning ...", file=sys.stderr, flush=True)
        used = {}
        for kind, command in commands(planner).items():
            command, plan, elapsed = feasible(planner, command)
            used[kind] = command
            if not plan.success:
                rows.append(f"| {name} | {kind} | refused: {plan.reason[:80]} | | | | | |")
                continue
            plans = plan_route(planner, [command] * CYCLES, stop=False)
            walked = execute(planner, plans)
            events = f"{walked.tips} / {walked.slips} / {walked.falls}"
            planned, moved = walked.planned_pose, walked.walked_pose
            rows.append(
                f"| {name} | {kind}: {command.length:.3g} m, lateral {command.lateral:.3g} m, "
                f"turn {command.turn:.3g} rad | {command.speed:.3f} | {plan.per:.3f} | "
                f"{plan.yh * 1000:.1f} | {plan.recheck_margin * 1000:.1f} | "
                f"{elapsed * 1000:.0f} | {events} | "
                f"({planned[0]:.3f}, {planned[1]:.3f}, {math.degrees(planned[2]):.1f} deg) / "
                f"({moved[0]:.3f}, {moved[1]:.3f}, {math.degrees(moved[2]):.1f} deg) |"
            )
            if kind == "arc":
                routes.append((name, plans))
        duration = used["turn in place"].step_duration
        kinds = {"straight": used["straight"], "turn in place": used["turn in place"]}
        times = new_command_times(planner, kinds, duration)
        straight, turning = times["straight"], times["turn in place"]
        costs.append(
            f"| {name} | {duration:.2f} | {np.median(straight) * 1000:.0f} / "
            f"{np.percentile(straight, 95) * 1000:.0f} "
            f"| {np.median(turning) * 1000:.0f} / {np.percentile(turning, 95) * 1000:.0f} "
            f"| {np.median(turning) / np.median(straight):.2f} |"
        )
    print(
        "| robot | command | speed [m/s] | per | yh [mm] | margin [mm] | solve [ms] | "
        f"tips / slips / falls ({CYCLES} cycles) | planned / walked (x [m], y [m], yaw) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print()
    print(
        "| robot | T [s] | new straight command p50 / p95 [ms] | new turn p50 / p95 [ms] | ratio |"
    )
    print("|---|---|---|---|---|")
    print("\n".join(costs))
    if routes:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        figure, axes = plt.subplots(1, len(routes), figsize=(5 * len(routes), 5))
        for axis, (name, plans) in zip(np.atleast_1d(axes), routes):
            draw_route(axis, list(plans))
            axis.set_title(f"{name}: arc, {CYCLES} cycles")
        np.atleast_1d(axes)[0].legend(loc="upper left", fontsize=7)
        figure.tight_layout()
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        figure.savefig(args.out, dpi=100)
        print(f"\nwrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
