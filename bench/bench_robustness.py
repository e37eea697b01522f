"""Robustness sweep: success under model error and pushes against the planner's ZMP margin.

For each robot and each ZMP margin parameter m, two plans (nominal model, sequence B, one
cycle from standing) are executed in a plant with model error and a lateral push at the
plan's most critical instant (``quad_gait_planner.evaluation.robustness``):

- typical: the demo's typical command (default 0.2 m / 0.05 m / 0.05 m/s, Solo-12 0.1 m /
  0.03 m / 0.03 m/s).  The NLP maximises the margin and m is only its lower bound, so this plan
  is the same for every m it can meet, and refused above;
- fastest: the same length and height at the largest speed the planner accepts with margin m
  (its plan has about m of margin: the least robust plan that m lets through).

Every plan runs against the same seeded model errors (body mass +-20 %, link masses +-10 %,
body COM moved up to 2 cm horizontally) and push impulses J = m_robot dv (the velocity change
dv it would give the whole robot; 0.1 s window toward the nearest support edge).  A run
succeeds when it has no tip, slip or fall; "upright" counts runs without tip or fall.
Identical plans are simulated once.  Prints a table per robot and writes the plot.

    scripts/with_env.sh python bench/bench_robustness.py [--quick] [--models 6] [--seed 0]
        [--robot both|all|NAME ...] [--physics pinocchio|mujoco] [--mu 0.8] [--min-foot-load 0.0]
        [--out docs/figures/robustness.png]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from quad_gait_planner.evaluation.command_streams import COMMANDS
from quad_gait_planner.evaluation.robustness import (
    PreparedPlan,
    Scenario,
    critical_push,
    critical_sample,
    run_trial,
)
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot
from quad_gait_planner.planning.nlp import NlpOptions
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.engines import PHYSICS

TYPICAL = {name: StepCommand(*command) for name, command in COMMANDS.items()}
"""The typical command of the paper's robot and Solo-12 (``command_streams.COMMANDS``, the demo's
first); any other robot's is its default command (its robot file's ``command``)."""
SPEED_SEARCH = 3.0
"""The fastest command tried is this times the typical speed: the planner searches the largest
feasible speed down to a third of a refused command's."""
MARGINS = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)
DELTA_V = (0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 0.4)
QUICK_MARGINS, QUICK_DELTA_V, QUICK_MODELS = (0.0, 0.02, 0.04), (0.0, 0.05, 0.2), 3


def plan_for(robot, margin: float, command: StepCommand, min_foot_load: float | None = None):
    """Plan ``command`` from standing with ZMP margin ``margin`` [m] and ``min_foot_load``
    (None: the robot file's)."""
    options = replace(NlpOptions(), zmp_margin=margin, min_foot_load=min_foot_load)
    planner = Planner(PlannerConfig(robot=robot.name, nlp=options), robot=robot)
    return planner, planner.plan(command, GaitState.standing(robot))


def fastest_plan(robot, margin: float, typical: StepCommand, min_foot_load: float | None = None):
    """The plan at the largest speed (typical length and height) the planner accepts with
    ``margin``, or a refused plan when none down to the search's floor is feasible."""
    fast = StepCommand(typical.length, typical.height, SPEED_SEARCH * typical.speed)
    planner, plan = plan_for(robot, margin, fast, min_foot_load)
    # Planned a hair below the limit the speed search found, which the dense re-check then meets.
    factor = 0.995
    while not plan.success and plan.max_feasible_speed is not None and factor > 0.95:
        speed = factor * plan.max_feasible_speed
        plan = planner.plan(
            StepCommand(typical.length, typical.height, speed), GaitState.standing(robot)
        )
        factor -= 0.02
    return plan


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 margins, 3 models, 3 pushes")
    parser.add_argument("--models", type=int, help="model errors per plan [default 6, quick 3]")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--robot",
        nargs="+",
        choices=(*ROBOT_NAMES, "both", "all"),
        default=["both"],
        help="robots (both: default and solo12; all: every shipped robot)",
    )
    parser.add_argument("--physics", choices=PHYSICS, default="pinocchio")
    parser.add_argument("--mu", type=float, default=PlantConfig().mu, help="the plant's friction")
    parser.add_argument(
        "--min-foot-load",
        type=float,
        default=NlpOptions().min_foot_load,
        help="the planner's min_foot_load (default: each robot file's)",
    )
    parser.add_argument("--out", type=Path, default=Path("docs/figures/robustness.png"))
    args = parser.parse_args()
    plant = PlantConfig(mu=args.mu)
    margins = QUICK_MARGINS if args.quick else MARGINS
    delta_v = QUICK_DELTA_V if args.quick else DELTA_V
    models = args.models or (QUICK_MODELS if args.quick else 6)
    robots = tuple(args.robot)
    if robots == ("both",):
        robots = tuple(COMMANDS)
    elif robots == ("all",):
        robots = ROBOT_NAMES
    wall = time.perf_counter()

    results = {}  # (robot, kind, margin) -> dict
    for name in robots:
        robot = load_robot(name)
        TYPICAL.setdefault(name, StepCommand(*robot.default_command))
        impulses = tuple(robot.total_mass * dv for dv in delta_v)
        scenario = Scenario(impulses, model_count=models, seed=args.seed)
        errors = scenario.model_errors()
        share = robot.min_foot_load if args.min_foot_load is None else args.min_foot_load
        print(
            f"\n{name} in {args.physics} (mu {args.mu:g}, min_foot_load {share:g}): "
            f"{robot.total_mass:.2f} kg, typical command {TYPICAL[name]}, "
            f"{len(errors)} model errors (seed {args.seed}), impulses "
            f"{', '.join(f'{j:.3g}' for j in impulses)} N s",
            flush=True,
        )
        simulated = {}  # plan identity -> trial outcomes (identical plans are run once)
        for margin in margins:
            for kind in ("typical", "fastest"):
                start = time.perf_counter()
                plan = (
                    plan_for(robot, margin, TYPICAL[name], args.min_foot_load)[1]
                    if kind == "typical"
                    else fastest_plan(robot, margin, TYPICAL[name], args.min_foot_load)
                )
                planned = time.perf_counter() - start
                entry = dict(plan=plan, impulses=impulses, outcome=None)
                results[(name, kind, margin)] = entry
                if not plan.success:
                    print(
                        f"  m {margin * 1e3:4.0f} mm {kind:8}: refused ({plan.reason[:90]}...) "
                        f"[{planned:.1f} s]",
                        flush=True,
                    )
                    continue
                key = (round(plan.command.speed, 6), round(plan.per, 6), round(plan.yh, 6))
                if key not in simulated:
                    prepared = PreparedPlan.of(robot, plan)
                    simulated[key] = [
                        [
                            run_trial(
                                robot,
                                prepared,
                                error,
                                critical_push(plan, impulse, scenario.push_duration),
                                plant,
                                args.physics,
                            )
                            for error in errors
                        ]
                        for impulse in impulses
                    ]
                entry["outcome"] = simulated[key]
                clean = [np.mean([t.success for t in row]) for row in simulated[key]]
                k = critical_sample(plan)
                print(
                    f"  m {margin * 1e3:4.0f} mm {kind:8}: speed {plan.command.speed:.4f} m/s, "
                    f"plan margin {plan.recheck_margin * 1e3:5.1f} mm, "
                    f"critical t {plan.samples.time[k]:.2f} of {plan.samples.time[-1]:.2f} s; "
                    "success per push "
                    f"{' '.join(f'{c:.2f}' for c in clean)} [{time.perf_counter() - start:.1f} s]",
                    flush=True,
                )

    for name in robots:
        print_table(name, results, margins, delta_v)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot(results, robots, margins, delta_v, args.out)
    print(f"\nwrote {args.out}; total {time.perf_counter() - wall:.0f} s")
    return 0


def _fractions(entry, field: str) -> list[float]:
    if entry["outcome"] is None:
        return []
    if field == "clean":
        return [float(np.mean([t.success for t in row])) for row in entry["outcome"]]
    return [float(np.mean([t.tips + t.falls == 0 for t in row])) for row in entry["outcome"]]


def print_table(name, results, margins, delta_v) -> None:
    """Markdown: one row per (margin, plan), success (no tip/slip/fall) / upright (no tip/fall)
    per push."""
    impulses = next(e["impulses"] for (r, _, _), e in results.items() if r == name)
    pushes = " | ".join(f"{j:.3g} N s ({dv:g} m/s)" for j, dv in zip(impulses, delta_v))
    print(f"\n{name}: fraction of runs without tip, slip or fall / without tip or fall")
    print(f"| margin m | plan | speed [m/s] | plan margin | {pushes} |")
    print("|---|---|---|---|" + "---|" * len(impulses))
    for margin in margins:
        for kind in ("typical", "fastest"):
            entry = results[(name, kind, margin)]
            plan = entry["plan"]
            if entry["outcome"] is None:
                print(f"| {margin * 1e3:.0f} mm | {kind} | — | refused |" + " — |" * len(impulses))
                continue
            cells = " | ".join(
                f"{c:.2f} / {u:.2f}"
                for c, u in zip(_fractions(entry, "clean"), _fractions(entry, "upright"))
            )
            print(
                f"| {margin * 1e3:.0f} mm | {kind} | {plan.command.speed:.4f} | "
                f"{plan.recheck_margin * 1e3:.1f} mm | {cells} |"
            )


def plot(results, robots, margins, delta_v, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(len(robots), 2, figsize=(13, 3.6 * len(robots)), squeeze=False)
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, len(delta_v)))
    for row, name in enumerate(robots):
        impulses = results[(name, "typical", margins[0])]["impulses"]
        for column, field in enumerate(("clean", "upright")):
            axis = axes[row, column]
            for index, (impulse, dv) in enumerate(zip(impulses, delta_v)):
                for kind, style in (("fastest", "-o"), ("typical", "--s")):
                    xs, ys = [], []
                    for margin in margins:
                        fractions = _fractions(results[(name, kind, margin)], field)
                        if fractions:
                            xs.append(margin * 1e3)
                            ys.append(fractions[index])
                    axis.plot(
                        xs,
                        ys,
                        style,
                        color=colours[index],
                        ms=4,
                        lw=1.2,
                        label=f"{impulse:.3g} N s ({dv:g} m/s)" if kind == "fastest" else None,
                    )
            refused = [
                margin * 1e3
                for margin in margins
                if results[(name, "typical", margin)]["outcome"] is None
            ]
            if refused:
                axis.axvspan(
                    min(refused) - 2.0,
                    max(refused) + 2.0,
                    color="0.85",
                    label="typical command refused" if column == 1 else None,
                )
            axis.set_xlim(min(margins) * 1e3 - 2.0, max(margins) * 1e3 + 2.0)
            axis.set_ylim(-0.05, 1.05)
            axis.set_xlabel("planner ZMP margin parameter m [mm]")
            axis.set_ylabel("no tip, slip or fall" if field == "clean" else "no tip or fall")
            axis.set_title(
                f"{name}: solid = fastest accepted speed, dashed = typical command", fontsize=9
            )
            axis.grid(alpha=0.3)
        axes[row, 1].legend(
            title="push impulse",
            fontsize=7,
            title_fontsize=7,
            loc="center left",
            bbox_to_anchor=(1.02, 0.5),
        )
    figure.suptitle(
        "Success fraction under model error (seeded) and a lateral push at the critical instant",
        fontsize=10,
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


if __name__ == "__main__":
    sys.exit(main())
