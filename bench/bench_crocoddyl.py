"""Side by side with crocoddyl: solve time, and each solution executed in the project's plant.

The one command for issue 5's comparison (Solo-12, stride 0.15 m, swing height 0.05 m):

1. crocoddyl's side runs in its own venv, ``.venv-crocoddyl`` (created here from PyPI on first
   use, with the versions pinned below: crocoddyl 3.2.1 crashes beside the project's pin 4.1.0,
   and works with pin 4.0.0).  ``bench/crocoddyl_worker.py`` builds
   ``SimpleQuadrupedalGaitProblem.createWalkingProblem`` (time step 0.01 s, 25 step knots,
   2 support knots: one gait cycle) and solves it ``--runs`` times with FDDP.
2. Our side runs here: ``Planner.plan`` at the speed that gives the same cycle duration
   (4 T = cycle, T = length / (4 speed)), ``--runs`` times cold and warm.  If that speed is
   infeasible, the rejection is reported and the largest feasible speed the planner names is
   planned instead (labelled so in the table).
3. Every solution is executed in ``PlantSimulator`` from the same state (Solo-12's SRDF standing
   pose with its feet on the ground, at rest): ours as the plant node does (inverse-dynamics
   feed-forward along its gait plan), crocoddyl's with its own torques ``us`` as the
   feed-forward and, for reference, with the plant node's inverse-dynamics feed-forward.
4. Prints one markdown table, writes it with the raw numbers (``--out``, JSON) and one figure.

    scripts/with_env.sh python bench/bench_crocoddyl.py [--runs 7] [--out bench_out/crocoddyl]
        [--figure docs/figures/crocoddyl_side_by_side.png]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from quad_gait_planner.evaluation.trajectory_replay import (
    ShootingSolution,
    knot_motion,
    replay_trajectory,
)
from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.gait.support_polygon import SupportPolygon
from quad_gait_planner.gait.zmp import zmp_trajectory
from quad_gait_planner.planning.planner import Planner, PlannerConfig
from quad_gait_planner.sim.config import PlantConfig
from quad_gait_planner.sim.contact_schedule import ContactSchedule
from quad_gait_planner.sim.execution import Execution, PlanSchedule, planned_feedforward
from quad_gait_planner.sim.simulator import PlantSimulator
from quad_gait_planner.sim.targets import JointTrajectoryTarget

ROOT = Path(__file__).resolve().parent.parent
"""The repository (its .venv-crocoddyl, bench/ and docs/ folders)."""
VENV = ROOT / ".venv-crocoddyl"
WORKER = ROOT / "bench" / "crocoddyl_worker.py"
# Everything the worker imports, pinned (crocoddyl 3.2.1 needs pin 4.0.0; the loaders wheel
# brings Solo-12's description, example-robot-data 5.0.0, the project's version too).
PINNED = (
    "crocoddyl==3.2.1",
    "libcrocoddyl==3.2.1",
    "pin==4.0.0",
    "libpinocchio==4.0.0",
    "example-robot-data-loaders==5.0.0",
    "example-robot-data==5.0.0",
    "numpy==2.4.6",
)
VERSIONS = {"crocoddyl": "3.2.1", "pinocchio": "4.0.0"}
TARGET_SPEEDUP = 10.0


# --- crocoddyl's venv and worker --------------------------------------------------------------


def clean_environment() -> dict:
    """This process's environment without what points Python at the project venv or the ROS
    overlay: their pin 4.1.0 on the path is exactly what makes crocoddyl crash."""
    drop = (
        "PYTHONPATH",
        "PYTHONHOME",
        "VIRTUAL_ENV",
        "LD_LIBRARY_PATH",
        "AMENT_PREFIX_PATH",
        "CMAKE_PREFIX_PATH",
        "COLCON_PREFIX_PATH",
    )
    return {key: value for key, value in os.environ.items() if key not in drop}


def venv_versions(python: Path) -> dict | None:
    """crocoddyl's and pinocchio's versions in the venv, or None when it cannot import them."""
    probe = (
        "import json, crocoddyl, pinocchio; print(json.dumps({'crocoddyl': crocoddyl.__version__, "
        "'pinocchio': pinocchio.__version__}))"
    )
    try:
        out = subprocess.run(
            [str(python), "-c", probe],
            env=clean_environment(),
            capture_output=True,
            text=True,
            timeout=120,
        )
    except (OSError, subprocess.TimeoutExpired):
        return None
    if out.returncode != 0:
        return None
    return json.loads(out.stdout.strip().splitlines()[-1])


def ensure_venv(recreate: bool) -> Path:
    """The venv's python, after creating or repairing the venv if needed."""
    python = VENV / "bin" / "python"
    if not recreate and python.exists() and venv_versions(python) == VERSIONS:
        print(
            f"[1/4] reusing {VENV.name} (crocoddyl {VERSIONS['crocoddyl']}, "
            f"pin {VERSIONS['pinocchio']})",
            flush=True,
        )
        return python
    # The interpreter this venv was made from (the project venv's own python is a venv python).
    base = getattr(sys, "_base_executable", None) or sys.executable
    print(
        f"[1/4] creating {VENV.name} from PyPI with {base} ({', '.join(PINNED)}); about a minute",
        flush=True,
    )
    env = clean_environment()
    subprocess.run([base, "-m", "venv", "--clear", str(VENV)], check=True, env=env)
    subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", *PINNED],
        check=True,
        env=env,
    )
    found = venv_versions(python)
    if found != VERSIONS:
        raise SystemExit(f"{VENV.name}: expected {VERSIONS} after installing, found {found}")
    return python


def run_worker(python: Path, out: Path, runs: int, extra: list[str]) -> dict:
    """Run the worker in crocoddyl's venv; its .npz as a dict of arrays (meta decoded)."""
    command = [str(python), str(WORKER), "--out", str(out), "--runs", str(runs), *extra]
    subprocess.run(command, check=True, env=clean_environment())
    with np.load(out) as data:
        result = {key: data[key] for key in data.files}
    result["meta"] = json.loads(str(result["meta"]))
    return result


# --- measuring and executing ------------------------------------------------------------------


@dataclass
class Row:
    """One line of the table: a solution, how it was solved and what the plant made of it."""

    label: str
    cycle: float  # [s]
    solve: list  # wall times [s] of the repeated solves
    solve_note: str
    metrics: dict  # Execution.counts() of the plant run, plus extras
    report: object = None  # the PlantReport
    margins: object = None  # CoP margin per plant step [m]
    robot: object = None  # the RobotModel it ran on


def spread(times: list) -> str:
    """'median [min, max]' in ms."""
    return (
        f"{1e3 * statistics.median(times):.0f} [{1e3 * min(times):.0f}, {1e3 * max(times):.0f}]"
        if times
        else "-"
    )


def execute(
    robot, target: JointTrajectoryTarget, schedule: ContactSchedule, initial_q: np.ndarray
) -> tuple:
    """Run one trajectory in the plant from initial_q at rest; (counts, report, margins), with the
    plant node's own accounting (``Execution.absorb``: CoP margin over steps with >= 3 contacts).
    """
    config = PlantConfig()
    report = PlantSimulator(robot, config).run(
        target, schedule, initial_q=initial_q, initial_v=np.zeros(robot.model.nv)
    )
    execution = Execution(
        queued=None,
        target=target,
        schedule=schedule,
        note="",
        start=0.0,
        start_x=float(report.initial_q[0]),
        wall_start=0.0,
        count=len(report.time),
    )
    margins = execution.absorb(report)
    counts = execution.counts()
    counts["status"] = report.status
    return counts, report, margins


def our_side(args, runs: int, cycle: float) -> tuple[list, dict]:
    """Plan at the crocoddyl cycle's speed (or the largest feasible one) and time it; rows."""
    start = time.perf_counter()
    planner = Planner(PlannerConfig(robot="solo12"))
    build = time.perf_counter() - start
    robot, state = planner.robot, GaitState.standing(planner.robot)
    speed = args.length / cycle
    info = {"planner_build_s": build, "requested_speed": speed, "requested_cycle": cycle}
    # The first plan builds (and on a new machine compiles) the NLP of its duration class.
    start = time.perf_counter()
    plan = planner.plan(StepCommand(args.length, args.height, speed), state)
    info["first_plan_s"] = time.perf_counter() - start
    label = "ours (quad_gait_planner)"
    if not plan.success:
        info["rejected"] = plan.reason
        info["rejected_plan_s"] = info["first_plan_s"]
        print(f"  ours at {speed:.4f} m/s (cycle {cycle:.3f} s): {plan.reason}", flush=True)
        if plan.max_feasible_speed is None:
            raise SystemExit("our planner found no feasible speed for this stride and height")
        largest = plan.max_feasible_speed
        # The largest speed sits on the constraint boundary; a hair below it if the 1 kHz
        # re-check or a stalled solve rejects the boundary itself.
        for factor in (1.0, 0.99, 0.97, 0.95):
            speed = largest * factor
            start = time.perf_counter()
            plan = planner.plan(StepCommand(args.length, args.height, speed), state)
            info["first_feasible_plan_s"] = time.perf_counter() - start
            if plan.success:
                break
            print(f"  ours at {speed:.4f} m/s: {plan.reason}", flush=True)
        else:
            raise SystemExit(
                f"our planner rejected its own largest feasible speed {largest:.4f} m/s "
                f"and up to 5 % below it: {plan.reason}"
            )
        label = (
            f"ours at its largest feasible speed, {speed:.4f} m/s"
            if factor == 1.0
            else f"ours at {speed:.4f} m/s ({factor:.2f} x its largest feasible speed)"
        )
    command = StepCommand(args.length, args.height, speed)
    cold, warm, solver_times, iterations = [], [], [], []
    for run in range(runs):
        start = time.perf_counter()
        result = planner.plan(command, state)
        cold.append(time.perf_counter() - start)
        solver_times.append(result.solve_time)
        iterations.append(result.iterations)
        start = time.perf_counter()
        again = planner.plan(command, state, warm_start=result.warm_start)
        warm.append(time.perf_counter() - start)
        print(
            f"  ours plan {run + 1}/{runs}: cold {cold[-1]:.3f} s "
            f"({result.iterations} iterations), warm {warm[-1]:.3f} s "
            f"({again.iterations} iterations)",
            flush=True,
        )
    info.update(
        speed=speed,
        step_duration=command.step_duration,
        per=plan.per,
        yh=plan.yh,
        recheck_margin=plan.recheck_margin,
        cold_iterations=iterations,
        warm_plan_s=warm,
        cold_plan_s=cold,
        cold_ipopt_s=solver_times,
    )

    # What the plant node does with a plan: the trajectory's joints, and the inverse-dynamics
    # feed-forward of the gait plan's (differentiated) base poses with those joints.
    motion, samples = plan.motion, plan.samples
    trajectory = JointTrajectoryTarget.from_motion(robot, motion)
    trajectory = planned_feedforward(
        robot, trajectory, PlanSchedule(motion.time, motion.q[:, :7], samples.stance)
    )
    info["start_pose_difference"] = float(np.max(np.abs(motion.q[0] - robot.q_standing)))
    counts, report, margins = execute(
        robot, trajectory, ContactSchedule.from_samples(samples), robot.q_standing
    )
    counts["planned_peak_torque"] = float(np.abs(trajectory.efforts).max())
    counts["planned_zmp_margin"] = float(plan.recheck_margin)
    row = Row(
        label,
        4 * command.step_duration,
        cold,
        f"cold plan(); warm {spread(warm)} ms; the NLP solve alone {spread(solver_times)} ms; "
        f"per {plan.per:.3f}, yh {1e3 * plan.yh:.1f} mm",
        counts,
        report,
        margins,
        robot,
    )
    return [row], info


def planned_zmp_margin(robot, solution: ShootingSolution) -> float:
    """Smallest margin [m] of the exact multibody ZMP of crocoddyl's own knot motion inside the
    polygon of its stance feet (knots with >= 3 of them): what the plan itself promises, before
    any tracking error (a negative value means a tip is in the plan)."""
    import pinocchio as pin

    knots = knot_motion(solution, robot.model.nq)
    motion = knots.motion
    zmp = zmp_trajectory(robot, motion.q, motion.v, motion.a)
    data = robot.model.createData()
    margins = []
    for k in np.flatnonzero(knots.stance.sum(axis=1) >= 3):
        pin.framesForwardKinematics(robot.model, data, motion.q[k])
        feet = np.array([data.oMf[f].translation[:2] for f in robot.foot_frame_ids])
        margins.append(
            SupportPolygon.from_points(feet[knots.stance[k]]).signed_distance(zmp[k][None])[0]
        )
    return float(min(margins))


def crocoddyl_rows(robot, data: dict, label: str) -> list:
    """Rows for one crocoddyl solution: its torques as feed-forward, and the node's ID one."""
    names = [str(n) for n in data["joint_names"]]
    if names != list(robot.joint_names):
        raise SystemExit(
            f"crocoddyl's joints {names} are not the project's {list(robot.joint_names)}"
        )
    solution = ShootingSolution(
        data["xs"],
        data["us"],
        data["dt"],
        data["impulse"],
        data["contact"],
        data["terminal_contact"],
    )
    q0 = solution.xs[0, : robot.model.nq]
    difference = float(np.max(np.abs(q0 - robot.q_standing)))
    if difference > 1e-9:
        raise SystemExit(
            f"crocoddyl's initial state differs from the project's standing pose by {difference}"
        )
    solve = [float(t) for t in data["solve_time"]]
    planned_margin = planned_zmp_margin(robot, solution)
    note = (
        f"cold FDDP, {int(np.median(data['iterations']))} iterations; "
        f"warm {spread(list(data['warm_solve_time']))} ms; "
        f"build {spread(list(data['build_time']))} ms"
    )
    rows = []
    for mode, suffix in (
        ("controls", "its torques us as feed-forward"),
        ("inverse_dynamics", "the plant node's inverse-dynamics feed-forward"),
    ):
        target, schedule, _ = replay_trajectory(robot, solution, mode)
        counts, report, margins = execute(robot, target, schedule, q0)
        counts["planned_peak_torque"] = float(np.abs(target.efforts).max())
        counts["planned_zmp_margin"] = planned_margin
        rows.append(
            Row(
                f"{label}, {suffix}",
                solution.duration,
                solve if mode == "controls" else [],
                note if mode == "controls" else "same solution",
                counts,
                report,
                margins,
            )
        )
    return rows


# --- output ------------------------------------------------------------------------------------


def table(rows: list) -> str:
    header = (
        "| solver | cycle [s] | solve, median [min, max] [ms] | planned ZMP margin [mm] | "
        "measured CoP margin [mm] | tip / slip / fall | walked [m] | "
        "peak joint torque, applied (planned) [N m] |"
    )
    lines = [header, "|" + "---|" * 8]
    for row in rows:
        m = row.metrics
        margin = m["min_cop_margin"]
        lines.append(
            f"| {row.label} | {row.cycle:.2f} | {spread(row.solve)} | "
            f"{1e3 * m['planned_zmp_margin']:.1f} | "
            f"{'-' if math.isnan(margin) else f'{1e3 * margin:.1f}'} | "
            f"{m['tips']} / {m['slips']} / {m['falls']} | {m['distance']:.3f} | "
            f"{m['max_torque']:.2f} ({m['planned_peak_torque']:.2f}) |"
        )
    return "\n".join(lines)


def plot(rows: list, path: Path, limit: float) -> None:
    """Base x over time and the measured CoP margin over time (tips marked), side by side, for
    ours and crocoddyl with its own torques (the inverse-dynamics rows are in the table only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    shown_rows = [row for row in rows if "inverse-dynamics" not in row.label]
    figure, (walk, margin) = plt.subplots(1, 2, figsize=(13, 4.6))
    for row, color in zip(shown_rows, ("tab:blue", "tab:red", "tab:green", "tab:purple")):
        report = row.report
        time_s = report.time - report.initial_time
        walk.plot(
            time_s, report.q[:, 0] - report.initial_q[0], color=color, lw=1.5, label=row.label
        )
        three = report.contact.sum(axis=1) >= 3
        margin.plot(
            time_s,
            1e3 * np.where(three, row.margins, np.nan),
            color=color,
            lw=0.8,
            label=f"{row.label}: {row.metrics['tips']} tips",
        )
        tips = [event.time - report.initial_time for event in report.events_of("tip")]
        margin.plot(tips, np.zeros(len(tips)), "x", color=color, ms=7)
    walk.set(xlabel="time [s]", ylabel="base x − start [m]", title="distance walked")
    walk.legend(fontsize=7, loc="upper left")
    margin.axhline(0.0, color="k", lw=0.8)
    margin.axhline(
        1e3 * limit,
        color="gray",
        lw=0.8,
        ls=":",
        label=f"our planner's ZMP margin, {1e3 * limit:.0f} mm",
    )
    margin.set(
        xlabel="time [s]",
        ylabel="CoP margin [mm], >= 3 feet in contact",
        title="measured CoP margin to the contact polygon (x: tip events)",
    )
    margin.legend(fontsize=7, loc="upper right")
    figure.suptitle(
        "Solo-12, stride 0.15 m, swing 0.05 m: each solution executed in the plant from standing"
    )
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="solves of each solver and kind")
    parser.add_argument("--length", type=float, default=0.15, help="stride [m]")
    parser.add_argument("--height", type=float, default=0.05, help="swing height [m]")
    parser.add_argument("--out", type=Path, default=ROOT / "bench_out" / "crocoddyl")
    parser.add_argument(
        "--figure", type=Path, default=ROOT / "docs" / "figures" / "crocoddyl_side_by_side.png"
    )
    parser.add_argument(
        "--recreate-venv", action="store_true", help="rebuild .venv-crocoddyl from PyPI"
    )
    parser.add_argument(
        "--no-matched",
        action="store_true",
        help="skip the crocoddyl run stretched to our cycle when ours differs",
    )
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs: must be at least 1")
    args.out.mkdir(parents=True, exist_ok=True)

    python = ensure_venv(args.recreate_venv)
    print(
        f"[2/4] crocoddyl: {args.runs} cold and {args.runs} warm FDDP solves "
        f"(load average {os.getloadavg()[0]:.1f})",
        flush=True,
    )
    geometry = ["--length", str(args.length), "--height", str(args.height)]
    croc = run_worker(python, args.out / "crocoddyl.npz", args.runs, geometry)
    cycle = croc["meta"]["cycle_duration"]

    print(
        f"[3/4] ours: Planner.plan for a {cycle:.3f} s cycle, {args.runs} cold and "
        f"{args.runs} warm (load average {os.getloadavg()[0]:.1f})",
        flush=True,
    )
    ours, info = our_side(args, args.runs, cycle)
    robot = ours[0].robot
    rows = ours + crocoddyl_rows(robot, croc, "crocoddyl FDDP")
    matched = None
    if not args.no_matched and abs(ours[0].cycle - cycle) > 0.02:
        # The same comparison at our feasible cycle: crocoddyl's knots stretched to its duration
        # (time step kept; 2 double-support phases of --support-knots, 4 steps of n knots).
        knots = max(
            1,
            round(
                (ours[0].cycle / croc["meta"]["time_step"] - 2 * croc["meta"]["support_knots"]) / 4
            ),
        )
        print(
            f"  crocoddyl again with {knots} step knots, for our {ours[0].cycle:.2f} s cycle",
            flush=True,
        )
        matched = run_worker(
            python,
            args.out / "crocoddyl_matched.npz",
            args.runs,
            geometry + ["--step-knots", str(knots)],
        )
        rows += crocoddyl_rows(robot, matched, f"crocoddyl FDDP, {knots} step knots (our cycle)")
    print("[4/4] executed every solution in the plant", flush=True)

    text = table(rows)
    print()
    print(text)
    median_ours = statistics.median(ours[0].solve)
    median_croc = statistics.median(rows[1].solve)
    ok = all(r.metrics["tips"] == r.metrics["slips"] == r.metrics["falls"] == 0 for r in ours)
    # The issue compares the two over the same cycle: crocoddyl's own where ours plans it, else
    # ours (crocoddyl solved again, stretched to it).
    same_cycle = rows[3] if matched is not None else rows[1]
    speedup = statistics.median(same_cycle.solve) / median_ours
    verdict = (
        f"target: >= {TARGET_SPEEDUP:.0f}x faster than crocoddyl's solve over the same cycle "
        f"({same_cycle.cycle:.2f} s) with no tip, slip or fall: {speedup:.1f}x, "
        f"{'no' if ok else 'with'} tip/slip/fall -> "
        f"{'met' if ok and speedup >= TARGET_SPEEDUP else 'NOT met'}"
    )
    print()
    for row in rows:
        print(f"  {row.label}: {row.solve_note}; plant: {row.metrics['status']}")
    if "rejected" in info:
        print(
            f"  ours at crocoddyl's cycle ({info['requested_speed']:.4f} m/s) was rejected in "
            f"{info['rejected_plan_s']:.2f} s: {info['rejected']}"
        )
    print(
        f"  our start pose vs Solo-12's SRDF standing pose (feet on the ground): max |dq| = "
        f"{info['start_pose_difference']:.2e}"
    )
    print(f"  {verdict}")
    if matched is not None:
        print(
            f"  crocoddyl's solve at its own cycle / our plan() at ours = "
            f"{median_croc / median_ours:.1f}x"
        )

    plot(rows, args.figure, PlannerConfig().nlp.zmp_margin)
    summary = {
        "table": text,
        "verdict": verdict,
        "ours": info,
        "crocoddyl": {
            "meta": croc["meta"],
            **{
                k: croc[k].tolist()
                for k in ("solve_time", "iterations", "warm_solve_time", "build_time")
            },
        },
        "crocoddyl_matched": (
            None
            if matched is None
            else {
                "meta": matched["meta"],
                "solve_time": matched["solve_time"].tolist(),
                "iterations": matched["iterations"].tolist(),
            }
        ),
        "rows": [
            {
                "label": r.label,
                "cycle": r.cycle,
                "solve_s": r.solve,
                "note": r.solve_note,
                **r.metrics,
            }
            for r in rows
        ],
    }
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2))
    (args.out / "table.md").write_text(text + "\n")
    print(f"  wrote {args.figure}, {args.out / 'table.md'} and {args.out / 'summary.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
