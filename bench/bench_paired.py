"""Paired A/B of Planner.plan: the working tree against another revision, in one process.

This machine's speed swings by up to 2x from one minute to the next, so two runs of a
benchmark compare periods more than code.  Here both versions plan the same varied command
streams (as the planner node does: each command from where the previous plan ended, warm
starts from a WarmStartMemory, a repeated command as the previous plan moved on), one command
after the other in alternating order, so that both see the same periods.  The revision's
``quad_gait_planner`` package is exported with ``git archive`` into a temporary folder and
imported from there under another name (its imports are relative, so it runs beside the working
tree's, which comes from the environment as in every bench).

Printed per version: plan() p50 / p95 / mean [ms] and mean SQP iterations over the commands after
each stream's fifth; then the median and mean of the per-command differences (working tree
minus revision) and how many commands got another answer (per, yh or margin beyond 1e-9).

    scripts/with_env.sh python bench/bench_paired.py --base HEAD~1 [--robot default|solo12]
        [--streams 8]
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import io
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

# The command streams come from the working tree's package (the environment's), whatever the base.
from quad_gait_planner.evaluation.command_streams import VARIED, varied_stream

ROOT = Path(__file__).resolve().parent.parent

WORKING, BASE = "quad_gait_planner", "quad_gait_planner_base"
LAYOUTS = (
    ("gait.crawl", "planning.planner", "planning.warm_starts"),
    ("gait", "planner", "warm_starts"),
)
"""The (gait, planner, warm starts) modules in subpackages, and in the flat layout before them."""
STREAM_LENGTH = 30
"""Commands per varied stream."""
SKIPPED = 5
"""Commands at the start of each stream left out of the statistics (the memory is empty)."""


def export_base(revision: str, folder: Path) -> Path:
    """The revision's package as ``folder / BASE`` (and its config, which it reads relative to
    itself); returns that package folder."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "quad_gait_planner", "config"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return (folder / "quad_gait_planner").rename(folder / BASE)


def import_base(package: Path) -> None:
    """Import the exported package folder as the top-level package BASE: its submodules are found
    through the package's own __path__, so the temporary folder need not be on the import path."""
    spec = importlib.util.spec_from_file_location(
        BASE, package / "__init__.py", submodule_search_locations=[str(package)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[BASE] = module
    spec.loader.exec_module(module)


def load(package: str, robot: str):
    """(gait, planner, warm_starts) modules of a package and a Planner for the robot, its
    varied commands' duration class built."""
    names = LAYOUTS[0] if importlib.util.find_spec(f"{package}.planning") else LAYOUTS[1]
    gait, planner, warm = (importlib.import_module(f"{package}.{name}") for name in names)
    instance = planner.Planner(planner.PlannerConfig(robot=robot))
    fields = VARIED[robot]
    instance.plan(
        gait.StepCommand(*(values[-1] for values in fields.values())),
        gait.GaitState.standing(instance.robot),
    )
    return gait, planner, warm, instance


def plan_once(version, command_fields, run):
    """One command of a stream: the plan, the time [s] and the stream's next (state, memory,
    plan)."""
    gait, planner, warm, instance = version
    state, memory, previous = run
    command = gait.StepCommand(*command_fields)
    # Revisions before warm starts by start state (b72e23d) have neither relative_start nor the
    # memory's start argument: they plan as their node did.
    start = planner.relative_start(state) if hasattr(planner, "relative_start") else ()
    warm_start = memory.for_command(command, start) if start != () else memory.for_command(command)
    begun = time.perf_counter()
    plan = instance.plan(command, state, warm_start, previous)
    elapsed = time.perf_counter() - begun
    if not plan.success:
        raise RuntimeError(f"{command} was not planned: {plan.reason}")
    if start != ():
        memory.remember(command, plan.warm_start, start)
    else:
        memory.remember(command, plan.warm_start)
    return plan, elapsed, (plan.end_state, memory, plan)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--base", required=True, help="git revision to compare the working tree with"
    )
    parser.add_argument("--robot", choices=sorted(VARIED), default="default")
    parser.add_argument(
        "--streams",
        type=int,
        default=8,
        help=f"varied streams of {STREAM_LENGTH} commands (seeds 1..N)",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        import_base(export_base(args.base, Path(folder)))
        versions = {name: load(name, args.robot) for name in (BASE, WORKING)}
        times = {name: [] for name in versions}
        iterations = {name: [] for name in versions}
        differences, other_answers = [], 0
        for seed in range(1, args.streams + 1):
            fields = varied_stream(args.robot, STREAM_LENGTH, seed)
            runs = {
                name: (
                    version[0].GaitState.standing(version[3].robot),
                    version[2].WarmStartMemory(),
                    None,
                )
                for name, version in versions.items()
            }
            print(f"stream {seed}/{args.streams}", file=sys.stderr)
            for index, command in enumerate(fields):
                answers, elapsed = {}, {}
                for name in (list(versions) if index % 2 else list(versions)[::-1]):
                    plan, elapsed[name], runs[name] = plan_once(
                        versions[name], command, runs[name]
                    )
                    answers[name] = (plan.per, plan.yh, plan.recheck_margin)
                    if index >= SKIPPED:
                        times[name].append(elapsed[name] * 1e3)
                        iterations[name].append(plan.iterations)
                if not np.allclose(answers[BASE], answers[WORKING], atol=1e-9, rtol=0.0):
                    other_answers += 1
                if index >= SKIPPED:
                    differences.append((elapsed[WORKING] - elapsed[BASE]) * 1e3)
    print(
        f"Planner.plan, robot {args.robot}, {args.streams} varied streams of {STREAM_LENGTH} "
        f"commands (the first {SKIPPED} of each left out)"
    )
    print(f"{'version':<22} {'p50 ms':>8} {'p95 ms':>8} {'mean ms':>8} {'SQP iter.':>10}")
    for name, label in ((BASE, args.base), (WORKING, "working tree")):
        values = np.array(times[name])
        print(
            f"{label:<22} {np.percentile(values, 50):>8.1f} {np.percentile(values, 95):>8.1f} "
            f"{values.mean():>8.1f} {np.mean(iterations[name]):>10.2f}"
        )
    print(
        f"working tree - {args.base}: median {np.median(differences):+.2f} ms, "
        f"mean {np.mean(differences):+.2f} ms per command; "
        f"{other_answers} of {len(fields) * args.streams} commands answered differently"
    )


if __name__ == "__main__":
    main()
