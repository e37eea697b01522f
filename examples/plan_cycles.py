"""Plan a few cycles of one step command and print each cycle's gait parameters and margins.

    scripts/with_env.sh python examples/plan_cycles.py [--robot default|solo12|FILE] [--cycles 3]
        [--length 0.2] [--height 0.05] [--speed 0.05]

Each cycle starts where the one before ended; a command repeated from its own end state is the
previous plan moved on by a stride (no solve), so only the first cycle takes solver iterations.
"""

from __future__ import annotations

import argparse
import sys

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.planner import Planner, PlannerConfig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--robot", default="default", help="a shipped robot's name or a robot file"
    )
    parser.add_argument("--cycles", type=int, default=3)
    parser.add_argument("--length", type=float, default=0.2, help="stride per cycle [m]")
    parser.add_argument("--height", type=float, default=0.05, help="swing apex [m]")
    parser.add_argument("--speed", type=float, default=0.05, help="mean forward speed [m/s]")
    args = parser.parse_args(argv)

    planner = Planner(PlannerConfig(robot=args.robot))
    command = StepCommand(length=args.length, height=args.height, speed=args.speed)
    state, warm_start, previous = GaitState.standing(planner.robot), None, None
    print("cycle   per  yh [m]  T [s]  margin at 1 kHz  iterations  base x at the end [m]")
    for cycle in range(1, args.cycles + 1):
        plan = planner.plan(command, state, warm_start, previous=previous)
        if not plan.success:
            print(f"cycle {cycle}: {plan.reason}")
            return 1
        print(
            f"{cycle:>5} {plan.per:.3f} {plan.yh:>7.4f} {plan.step_duration:>6.3f} "
            f"{plan.recheck_margin * 1000:>13.1f} mm {plan.iterations:>11} "
            f"{plan.end_state.body_position[0]:>22.4f}"
        )
        state, warm_start, previous = plan.end_state, plan.warm_start, plan
    return 0


if __name__ == "__main__":
    sys.exit(main())
