"""``quad-gait``: the planner without ROS.

    quad-gait plan --length L --height H --speed V [--robot solo12] [--sequence B]
                   [--cycles N] [--margin M] --json out.json --plot out.png
    quad-gait analyze [--robot default|solo12|both] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from .gait.crawl import SEQUENCES, GaitState, StepCommand
from .planning.nlp import NlpOptions
from .planning.plan_io import plot_plan, write_json
from .planning.planner import Planner, PlannerConfig


def _plan(args: argparse.Namespace) -> int:
    config = PlannerConfig(
        robot=args.robot, sequence=args.sequence, nlp=replace(NlpOptions(), zmp_margin=args.margin)
    )
    print(
        f"loading {args.robot} and building the NLP (the first run compiles C code) ...",
        flush=True,
    )
    planner = Planner(config)
    state, warm_start, plans = GaitState.standing(planner.robot), None, []
    command = StepCommand(args.length, args.height, args.speed)
    for cycle in range(args.cycles):
        plan = planner.plan(command, state, warm_start, previous=plans[-1] if plans else None)
        plans.append(plan)
        if not plan.success:
            print(f"cycle {cycle + 1}: rejected: {plan.reason}")
            break
        print(
            f"cycle {cycle + 1}: per = {plan.per:.4f}, yh = {plan.yh:.4f} m, "
            f"T = {plan.step_duration:.3f} s, min ZMP margin {plan.min_margin * 1000:.1f} mm "
            f"(1 kHz re-check {plan.recheck_margin * 1000:.1f} mm), "
            f"{plan.iterations} iterations, {plan.solve_time * 1000:.0f} ms [{plan.solver_status}]"
        )
        state, warm_start = plan.end_state, plan.warm_start
    if args.json:
        write_json(plans, planner.robot, Path(args.json))
        print(f"wrote {args.json}")
    if args.plot and any(p.success for p in plans):
        plot_plan(
            plans,
            Path(args.plot),
            f"{planner.robot.name}, sequence {args.sequence}: "
            f"length {args.length} m, height {args.height} m, speed {args.speed} m/s",
        )
        print(f"wrote {args.plot}")
    return 0 if plans[-1].success else 2


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="quad-gait", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    commands = parser.add_subparsers(dest="command", required=True)
    plan = commands.add_parser("plan", help="plan gait cycles for one step command")
    plan.add_argument("--length", type=float, required=True, help="stride per cycle [m]")
    plan.add_argument("--height", type=float, required=True, help="swing apex height [m]")
    plan.add_argument("--speed", type=float, required=True, help="mean forward speed [m/s]")
    plan.add_argument(
        "--robot",
        default="default",
        help="a shipped robot's name (default, solo12) or a robot file path",
    )
    plan.add_argument("--sequence", default="B", choices=sorted(SEQUENCES))
    plan.add_argument("--cycles", type=int, default=1, help="consecutive cycles of this command")
    plan.add_argument(
        "--margin",
        type=float,
        default=NlpOptions().zmp_margin,
        help="required ZMP margin inside the support polygon [m]",
    )
    plan.add_argument("--json", help="write the planned cycles here (README: the JSON plan)")
    plan.add_argument("--plot", help="write the ZMP route plot (PNG) here")
    commands.add_parser(
        "analyze", help="reproduce the paper's analyses (quad-gait analyze --help)"
    )
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["analyze"]:
        from .evaluation.analysis_cli import (
            analyze_main,
        )  # heavy sweeps; loaded only when asked for

        return analyze_main(argv[1:])
    return _plan(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
