"""Benchmark every shipped robot at its default command: the README's robot table.

For each robot (``config/robots/*.yaml``): its mass and standing base height, its default
command (the robot file's ``command``), then

- build: the first plan's wall time, the Planner built and its model compiled (a cold disk cache
  compiles C code; a warm one loads it), and the NLP of that step duration built;
- 3 chained cycles of the command from standing (``evaluation.robot_walks``): per, yh and the
  1 kHz re-checked ZMP margin of the first and the solver's time of the first (cold: no warm
  start); warm: the same cycle solved again from its own answer (the latency bench's warm);
- the largest feasible speed at that stride and height (the planner's own search, started from
  three times the command's speed);
- the 3 cycles executed in the plant: tips, slips, falls, the distance walked against the plan;
- and in the MuJoCo plant (``sim/mujoco_plant.py``): its events (a slip there: a stance foot
  sliding 5 mm), the farthest a stance foot slid, the longest a planned stance foot was out of
  contact, the distance against the plan.

It prints a Markdown table and draws each robot's first cycle (support polygons, planned ZMP,
body path) into one figure.

    scripts/with_env.sh python bench/bench_robots.py [--robot go2 ...] [--out FIGURE.png]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from quad_gait_planner.evaluation.robot_walks import walk
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.robot_model import ROBOT_NAMES
from quad_gait_planner.planning.plan_io import draw_route
from quad_gait_planner.planning.planner import Planner, PlannerConfig

CYCLES = 3
SPEED_SEARCH = 3.0
"""The speed search starts from this times the command's speed (the planner then searches down
to a third of it)."""
BISECTIONS = 7
"""Halvings of [speed, SPEED_SEARCH x speed] when the planner's search finds nothing (1 %)."""


def largest_speed(planner: Planner, command: StepCommand) -> str:
    """The largest speed [m/s] at the command's stride and height that the planner accepts
    from standing: its own search from SPEED_SEARCH x the speed, else a bisection of accepted
    plans between the command's speed and that (BISECTIONS halvings)."""
    standing = GaitState.standing(planner.robot)

    def accepted(speed: float):
        return planner.plan(StepCommand(command.length, command.height, speed), standing)

    fast = accepted(SPEED_SEARCH * command.speed)
    if fast.success:
        return f">= {SPEED_SEARCH * command.speed:.3f}"
    if fast.max_feasible_speed is not None:
        return f"{fast.max_feasible_speed:.3f}"
    low, high = command.speed, SPEED_SEARCH * command.speed
    for _ in range(BISECTIONS):
        middle = 0.5 * (low + high)
        low, high = (middle, high) if accepted(middle).success else (low, middle)
    return f"{low:.3f}"


def bench_robot(name: str) -> tuple[dict, list]:
    started = time.perf_counter()
    planner = Planner(PlannerConfig(robot=name))
    robot = planner.robot
    command = StepCommand(*robot.default_command)
    planner.nlp(command.step_duration)  # compiles (or loads) the model and builds the NLP
    build = time.perf_counter() - started
    result = walk(planner, command, CYCLES)
    first = result.plans[0]
    warm = (
        planner.plan(command, GaitState.standing(robot), first.warm_start)
        if first.success
        else None
    )
    row = {
        "robot": name,
        "mass [kg]": f"{robot.total_mass:.1f}",
        "height [m]": f"{robot.q_standing[2]:.3f}",
        "command L / H [m], V [m/s]": (
            f"{command.length:g} / {command.height:g}, {command.speed:g}"
        ),
        "per": f"{first.per:.3f}",
        "yh [mm]": f"{first.yh * 1000:.1f}",
        "margin [mm]": f"{first.recheck_margin * 1000:.1f}" if first.success else "refused",
        "max V [m/s]": largest_speed(planner, command),
        "build [s]": f"{build:.1f}",
        "solve cold / warm [ms]": (
            f"{first.solve_time * 1000:.0f} / "
            + (f"{warm.solve_time * 1000:.0f}" if warm is not None else "-")
        ),
        "plant: tips, slips, falls": f"{result.tips}, {result.slips}, {result.falls}",
        "walked / planned [m]": f"{result.walked:.3f} / {result.planned:.3f}",
        "distance error": (
            f"{100 * result.distance_error:+.1f} %"
            if math.isfinite(result.distance_error)
            else "-"
        ),
    }
    if not result.refused:
        soft = walk(planner, command, CYCLES, physics="mujoco")
        row["MuJoCo: tips, slips, falls"] = f"{soft.tips}, {soft.slips}, {soft.falls}"
        row["MuJoCo: slide [mm], unloaded [ms]"] = (
            f"{soft.max_slide * 1000:.1f}, {soft.unloaded * 1000:.0f}"
        )
        row["MuJoCo: distance error"] = f"{100 * soft.distance_error:+.1f} %"
    if result.refused:
        row["plant: tips, slips, falls"] = f"refused: {result.plans[-1].reason[:60]}"
    return row, [p for p in result.plans[:1] if p.success]


def draw(routes: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = 5
    rows = math.ceil(len(routes) / columns)
    figure, axes = plt.subplots(rows, columns, figsize=(4 * columns, 3.6 * rows), squeeze=False)
    for axis, (name, plans) in zip(axes.flat, routes.items()):
        draw_route(axis, plans)
        axis.set_title(name)
    for axis in list(axes.flat)[len(routes) :]:
        axis.axis("off")
    axes.flat[0].legend(loc="upper left", fontsize=7)
    figure.suptitle("First cycle of each robot's default command: planned ZMP over the support")
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=90)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", choices=ROBOT_NAMES, default=list(ROBOT_NAMES))
    parser.add_argument("--out", type=Path, default=Path("docs/figures/robots.png"))
    args = parser.parse_args()
    rows, routes = [], {}
    for name in args.robot:
        print(f"{name} ...", flush=True)
        row, plans = bench_robot(name)
        rows.append(row)
        routes[name] = plans
        print("  " + ", ".join(f"{key}: {value}" for key, value in row.items()), flush=True)
    print()
    print("| " + " | ".join(rows[0]) + " |")
    print("|" + "---|" * len(rows[0]))
    for row in rows:
        print("| " + " | ".join(row.values()) + " |")
    draw(routes, args.out)
    print(f"\nwrote {args.out}")
    failed = [row["robot"] for row in rows if row["margin [mm]"] == "refused"]
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
