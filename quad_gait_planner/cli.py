"""``quad-gait``: the planner without ROS.

    quad-gait plan [--robot go2] [--length L] [--height H] [--speed V] [--sequence B]
                   [--cycles N] [--margin M] --json out.json --plot out.png
    quad-gait analyze [--robot NAME|both] [--out DIR]

--length, --height and --speed default to the robot's default command (its robot file's
``command``).

Every error is one line on stderr and a non-zero exit (2: a bad argument, checked before any
solve: --cycles in [1, 1000], --margin in [0, 0.2] m, the robot loadable, the output paths
writable; 1: a write that failed after the solve).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from .gait.crawl import SEQUENCES, GaitState, StepCommand
from .model.robot_file import RobotSpecError
from .model.robot_model import ROBOT_NAMES, load_robot
from .planning.nlp import NlpOptions
from .planning.plan_io import plot_plan, write_json
from .planning.planner import Planner, PlannerConfig

CYCLES = (1, 1000)
"""--cycles bounds."""

MARGIN = (0.0, 0.2)
"""--margin bounds [m]: the planner node's zmp_margin range."""


class UsageError(Exception):
    """A bad argument: one line, exit status 2."""


def fail(prog: str, message: str, status: int = 2) -> int:
    """Print ``<prog>: error: <message>`` as one line on stderr and return the exit status."""
    print(f"{prog}: error: {' '.join(str(message).split())}", file=sys.stderr, flush=True)
    return status


def check_output_file(option: str, value: str) -> Path:
    """The path of a file option, refused (UsageError naming the option) unless it can be
    written: not a directory, its parent an existing writable folder or creatable in one."""
    path = Path(value)
    if not value or "\0" in value:
        raise UsageError(f"{option}: not a file path: {value!r}")
    if path.is_dir():
        raise UsageError(f"{option}: {value!r} is a directory")
    if path.exists() and not os.access(path, os.W_OK):
        raise UsageError(f"{option}: cannot write {value!r}: permission denied")
    check_output_folder(option, path.parent, value)
    return path


def check_output_folder(option: str, folder: Path, value: str | None = None) -> Path:
    """folder, refused (UsageError naming the option) unless it is a writable folder or can be
    created in one (a file is created and removed in the nearest existing folder)."""
    value = str(folder) if value is None else value
    ancestor = Path(os.path.abspath(folder))
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise UsageError(f"{option}: cannot write {value!r}: {ancestor} is not a directory")
    try:  # the real test (permissions, read-only or virtual file systems): create a file there
        with tempfile.TemporaryFile(dir=ancestor, prefix=".quad-gait-probe-"):
            pass
    except OSError as error:
        raise UsageError(f"{option}: cannot write {value!r}: {error.strerror or error}") from None
    return folder


def _check_plan_arguments(args: argparse.Namespace) -> None:
    """Raise UsageError for an argument that cannot be planned with, before anything is built."""
    low, high = CYCLES
    if not low <= args.cycles <= high:
        raise UsageError(f"--cycles: must be in [{low}, {high}], got {args.cycles}")
    low, high = MARGIN
    if not (math.isfinite(args.margin) and low <= args.margin <= high):
        raise UsageError(
            f"--margin: must be a finite margin in [{low:g}, {high:g}] m, got {args.margin}"
        )
    for option in ("json", "plot"):
        if getattr(args, option) is not None:
            check_output_file(f"--{option}", getattr(args, option))


def _plan(args: argparse.Namespace) -> int:
    prog = "quad-gait plan"
    try:
        _check_plan_arguments(args)
    except UsageError as error:
        return fail(prog, error)
    print(
        f"loading {args.robot} and building the NLP (the first run compiles C code) ...",
        flush=True,
    )
    try:
        robot = load_robot(args.robot)
        config = PlannerConfig(
            robot=args.robot,
            sequence=args.sequence,
            nlp=replace(NlpOptions(), zmp_margin=args.margin),
        )
        planner = Planner(config, robot=robot)
    except RobotSpecError as error:
        text = str(error)
        return fail(prog, f"--robot: {text[7:] if text.startswith('robot: ') else text}")
    except (ValueError, RuntimeError) as error:  # a robot the planner cannot use (its IK)
        return fail(prog, f"--robot {args.robot}: {error}")
    try:
        return _run(planner, args, config.nlp.for_robot(robot).min_foot_load)
    except OSError as error:
        where = f" {error.filename}" if error.filename else ""
        return fail(prog, f"cannot write{where}: {error.strerror or error}", status=1)


def _run(planner: Planner, args: argparse.Namespace, min_foot_load: float = 0.0) -> int:
    state, warm_start, plans = GaitState.standing(planner.robot), None, []
    defaults = planner.robot.default_command
    given = (args.length, args.height, args.speed)
    args.length, args.height, args.speed = (
        default if value is None else value for value, default in zip(given, defaults)
    )
    command = StepCommand(
        args.length, args.height, args.speed, lateral=args.lateral, turn=args.turn
    )
    if None in given:
        print(f"command: length {args.length} m, height {args.height} m, speed {args.speed} m/s")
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
            + (
                f", ends at x {plan.end_state.body_position[0]:.3f} m, "
                f"y {plan.end_state.body_position[1]:.3f} m, yaw {plan.end_state.yaw:.3f} rad"
                if command.steers
                else ""
            )
        )
        state, warm_start = plan.end_state, plan.warm_start
    if args.json:
        write_json(plans, planner.robot, Path(args.json), min_foot_load)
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
    default = "(default: the robot's default command)"
    plan.add_argument("--length", type=float, help=f"stride per cycle [m] {default}")
    plan.add_argument("--height", type=float, help=f"swing apex height [m] {default}")
    plan.add_argument(
        "--speed",
        type=float,
        help=f"the feet's mean speed (straight: the body's) [m/s] {default}",
    )
    plan.add_argument(
        "--lateral", type=float, default=0.0, help="sideways stride per cycle, left positive [m]"
    )
    plan.add_argument(
        "--turn",
        type=float,
        default=0.0,
        help="yaw change per cycle, counter-clockwise positive [rad] (--length 0: turn in place)",
    )
    plan.add_argument(
        "--robot",
        default="default",
        help=f"a shipped robot's name ({', '.join(ROBOT_NAMES)}) or a robot file path",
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
