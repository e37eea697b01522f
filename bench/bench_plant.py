"""Benchmark the plant simulator: its real-time factor at 1 kHz on a planned gait cycle.

For each robot one crawl cycle is planned (``Planner.plan``), then executed in the plant
``--repeats`` times per feed-forward mode, and the median is reported:

- planned: the plan's inverse-dynamics torques as the trajectory's efforts (computed once,
  before the run; the time that takes is printed separately);
- online:  the contact-consistent inverse dynamics recomputed at every step from the state;
- none:    PD only (the robot then does not walk cleanly; timing only).

The real-time factor is simulated seconds per wall-clock second of ``PlantSimulator.run``.

    scripts/with_env.sh python bench/bench_plant.py [--repeats 3] [--profile]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import sys
import time

from quad_gait_planner.evaluation.command_streams import COMMANDS
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.contact_schedule import ContactSchedule
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget

MODES = ("planned", "online", "none")
TARGET = 20.0  # real-time factor the plant should reach at 1 kHz


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--profile",
        action="store_true",
        help="also print a cProfile of one run per robot and mode",
    )
    args = parser.parse_args()

    rows = []
    profiles = []
    for name in COMMANDS:  # the robots with a typical command
        planner = Planner(PlannerConfig(robot=name))
        robot = planner.robot
        command = StepCommand(*COMMANDS[name])
        plan = planner.plan(command, GaitState.standing(robot))
        if not plan.success:
            print(f"{name}: planning failed: {plan.reason}")
            return 1
        schedule = ContactSchedule.from_samples(plan.samples)
        start = time.perf_counter()
        with_efforts = JointTrajectoryTarget.from_motion(robot, plan.motion, plan.samples.stance)
        efforts_time = time.perf_counter() - start
        without = JointTrajectoryTarget.from_motion(robot, plan.motion)
        for mode in MODES:
            target = with_efforts if mode == "planned" else without
            simulator = PlantSimulator(robot, PlantConfig(feedforward=mode != "none"))

            def run():
                return simulator.run(
                    target, schedule, initial_q=plan.motion.q[0], initial_v=plan.motion.v[0]
                )

            reports = [run() for _ in range(args.repeats)]
            wall = statistics.median(r.wall_time for r in reports)
            report = reports[0]
            simulated = report.time[-1] - report.initial_time
            bad = len(report.events_of("tip", "slip", "fall"))
            rows.append(
                (
                    name,
                    mode,
                    simulated,
                    wall,
                    simulated / wall,
                    1e6 * wall / len(report.time),
                    report.status,
                    bad,
                    report.q[-1, 0] - report.initial_q[0],
                    command.length,
                    efforts_time if mode == "planned" else 0.0,
                )
            )
            if args.profile:
                profile = cProfile.Profile()
                profile.runcall(run)
                profiles.append((name, mode, profile))

    header = (
        f"{'robot':8} {'feed-forward':12} {'sim [s]':>8} {'wall [s]':>9} {'RTF':>7} "
        f"{'us/step':>8} {'status':>7} {'tip/slip/fall':>13} {'walked [m]':>10} "
        f"{'stride [m]':>10} {'efforts [s]':>11}"
    )
    print(
        f"Plant at 1 kHz on one planned crawl cycle, median of {args.repeats} runs "
        f"(target: RTF >= {TARGET:.0f})"
    )
    print(header)
    print("-" * len(header))
    for (
        name,
        mode,
        simulated,
        wall,
        factor,
        per_step,
        status,
        bad,
        walked,
        stride,
        efforts,
    ) in rows:
        print(
            f"{name:8} {mode:12} {simulated:8.2f} {wall:9.3f} {factor:7.1f} {per_step:8.1f} "
            f"{status:>7} {bad:13d} {walked:10.4f} {stride:10.4f} "
            f"{(f'{efforts:.3f}' if mode == 'planned' else '-'):>11}"
        )
    for name, mode, profile in profiles:
        print(
            f"\n--- profile: {name}, feed-forward {mode} "
            "(cProfile inflates Python-level calls) ---"
        )
        pstats.Stats(profile).sort_stats("tottime").print_stats(12)
    return 0


if __name__ == "__main__":
    sys.exit(main())
