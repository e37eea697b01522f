"""Robustness targets per robot: its default command under model error, friction and pushes, in
both plants.

For each robot, its default command (the robot file's ``command``; the paper's robot and Solo-12:
the demo's typical command) is planned once from standing with the nominal model
(``--min-foot-load``, by default each robot file's, and ``--zmp-margin``) and executed in each
plant (``--physics``) at each friction coefficient (``--mu``) under the same seeded model errors
(body mass +-20 %, link masses +-10 %, body COM moved up to 2 cm) and lateral pushes of dv in {0,
0.025, 0.05} m/s (J = m_robot dv over 0.1 s at the plan's most critical instant, toward the nearest
support edge; ``quad_gait_planner.evaluation.robustness``). Per robot, plant and friction: the runs
without a fall, without a tip and without a tip, slip or fall, over all pushes and per push. The
targets: at least 95 % without a fall and 90 % without a tip over the runs up to dv = 0.05 m/s.

    scripts/with_env.sh python bench/bench_robustness_targets.py [--robot all|NAME ...]
        [--physics pinocchio mujoco] [--mu 0.8 0.5] [--models 10] [--seed 0]
        [--min-foot-load SHARE] [--zmp-margin 0.03] [--out docs/figures/robustness_targets.png]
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
    run_trial,
)
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.model.robot_model import ROBOT_NAMES, load_robot
from quad_gait_planner.planning.nlp import NlpOptions
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.engines import PHYSICS

DELTA_V = (0.0, 0.025, 0.05)
"""[m/s] The pushes' velocity changes: the targets hold up to 0.05 m/s."""
NO_FALL, NO_TIP = 0.95, 0.90
"""The targets: the fraction of runs without a fall, and without a tip."""


def default_command(robot) -> StepCommand:
    """The demo's typical command for the paper's robot and Solo-12, else the robot file's."""
    return StepCommand(*COMMANDS.get(robot.name, robot.default_command))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", nargs="+", choices=(*ROBOT_NAMES, "all"), default=["all"])
    parser.add_argument("--physics", nargs="+", choices=PHYSICS, default=list(PHYSICS))
    parser.add_argument("--mu", nargs="+", type=float, default=[PlantConfig().mu, 0.5])
    parser.add_argument("--models", type=int, default=10, help="model errors per push")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--min-foot-load",
        type=float,
        default=NlpOptions().min_foot_load,
        help="the planner's min_foot_load (default: each robot file's)",
    )
    parser.add_argument("--zmp-margin", type=float, default=NlpOptions().zmp_margin)
    parser.add_argument("--out", type=Path, default=Path("docs/figures/robustness_targets.png"))
    args = parser.parse_args()
    robots = ROBOT_NAMES if args.robot == ["all"] else tuple(args.robot)
    options = replace(NlpOptions(), min_foot_load=args.min_foot_load, zmp_margin=args.zmp_margin)
    print(
        f"{len(robots)} robots, plants {' '.join(args.physics)}, mu {args.mu}, "
        f"{args.models} model errors (seed {args.seed}) x pushes {DELTA_V} m/s; "
        "min_foot_load "
        + ("each robot file's" if args.min_foot_load is None else f"{args.min_foot_load:g}")
        + f", zmp_margin {args.zmp_margin:g} m",
        flush=True,
    )
    wall = time.perf_counter()
    rows = []  # (robot, physics, mu, plan, trials per push)
    for name in robots:
        robot = load_robot(name)
        command = default_command(robot)
        planner = Planner(PlannerConfig(robot=name, nlp=options), robot=robot)
        plan = planner.plan(command, GaitState.standing(robot))
        print(f"{name}: {command}, min_foot_load {planner.config.nlp.min_foot_load:g}", flush=True)
        if not plan.success:
            print(f"{name}: {command} refused: {plan.reason}", flush=True)
            rows.append((name, None, None, plan, None))
            continue
        prepared = PreparedPlan.of(robot, plan)
        scenario = Scenario(
            tuple(robot.total_mass * dv for dv in DELTA_V), model_count=args.models, seed=args.seed
        )
        errors = scenario.model_errors()
        for physics in args.physics:
            for mu in args.mu:
                start = time.perf_counter()
                trials = [
                    [
                        run_trial(
                            robot,
                            prepared,
                            error,
                            critical_push(plan, impulse, scenario.push_duration),
                            PlantConfig(mu=mu),
                            physics,
                        )
                        for error in errors
                    ]
                    for impulse in scenario.impulses
                ]
                rows.append((name, physics, mu, plan, trials))
                no_tip = _fraction(trials, "tip")
                print(
                    f"{name:9} {physics:9} mu {mu:g}: no fall {_fraction(trials, 'fall'):.2f}, "
                    f"no tip {no_tip:.2f}, clean {_fraction(trials, 'clean'):.2f} "
                    f"[{time.perf_counter() - start:.0f} s]",
                    flush=True,
                )
    print_table(rows)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot(rows, args.out)
    print(f"\nwrote {args.out}; total {time.perf_counter() - wall:.0f} s")
    return 0


def _ok(trial, what: str) -> bool:
    if what == "fall":
        return trial.falls == 0
    if what == "tip":
        return trial.tips == 0
    return trial.success


def _fraction(trials, what: str, push: int | None = None) -> float:
    """The fraction of runs without ``what`` (fall, tip; clean: no tip, slip or fall), over all
    pushes or at one."""
    pushes = trials if push is None else [trials[push]]
    return float(np.mean([_ok(t, what) for row in pushes for t in row]))


def print_table(rows) -> None:
    """Markdown: one row per (robot, plant, friction)."""
    per_push = " | ".join(f"no tip at {dv:g} m/s" for dv in DELTA_V)
    print(
        f"\n| robot | plant | mu | plan margin [mm] | no fall | no tip | no tip, slip or fall "
        f"| {per_push} | targets |"
    )
    print("|---|---|---|---|---|---|---|" + "---|" * len(DELTA_V) + "---|")
    for name, physics, mu, plan, trials in rows:
        if trials is None:
            print(f"| {name} | — | — | refused | |||" + " |" * len(DELTA_V) + " |")
            continue
        no_fall, no_tip = _fraction(trials, "fall"), _fraction(trials, "tip")
        cells = " | ".join(f"{_fraction(trials, 'tip', k):.2f}" for k in range(len(DELTA_V)))
        met = "met" if no_fall >= NO_FALL and no_tip >= NO_TIP else "**not met**"
        print(
            f"| {name} | {physics} | {mu:g} | {plan.recheck_margin * 1e3:.1f} | {no_fall:.2f} | "
            f"{no_tip:.2f} | {_fraction(trials, 'clean'):.2f} | {cells} | {met} |"
        )


def plot(rows, path: Path) -> None:
    """The fraction of runs without a tip per robot (rows) and plant and friction (columns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = list(dict.fromkeys(row[0] for row in rows))
    columns = list(dict.fromkeys((row[1], row[2]) for row in rows if row[4] is not None))
    grid = np.full((len(robots), len(columns)), np.nan)
    for name, physics, mu, _, trials in rows:
        if trials is not None:
            grid[robots.index(name), columns.index((physics, mu))] = _fraction(trials, "tip")
    figure, axis = plt.subplots(figsize=(2.0 + 1.6 * len(columns), 1.0 + 0.45 * len(robots)))
    image = axis.imshow(grid, vmin=0.5, vmax=1.0, cmap="RdYlGn", aspect="auto")
    for (i, j), value in np.ndenumerate(grid):
        text = "refused" if np.isnan(value) else f"{value:.2f}"
        axis.text(j, i, text, ha="center", va="center", fontsize=8)
    axis.set_xticks(range(len(columns)), [f"{p}\nmu {m:g}" for p, m in columns], fontsize=8)
    axis.set_yticks(range(len(robots)), robots, fontsize=8)
    axis.set_title(
        f"runs without a tip (model error, pushes up to {DELTA_V[-1]:g} m/s); target "
        f"{NO_TIP:.2f}",
        fontsize=9,
    )
    figure.colorbar(image, ax=axis, fraction=0.05)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


if __name__ == "__main__":
    sys.exit(main())
