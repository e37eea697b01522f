"""crocoddyl's side of ``bench/bench_crocoddyl.py``: build and solve its Solo-12 walking problem.

Runs ONLY inside ``.venv-crocoddyl`` (crocoddyl 3.2.1 + pin 4.0.0: crocoddyl crashes beside the
project's pin 4.1.0), so it imports nothing from quad_gait_planner.  It builds
``SimpleQuadrupedalGaitProblem.createWalkingProblem`` for Solo-12 (one gait cycle: double
support, rh and rf steps, double support, lh and lf steps), solves it ``--runs`` times with FDDP
from crocoddyl's usual initial guess (x0 everywhere, quasi-static controls) and ``--runs`` times
warm (from its own previous solution), and writes everything the comparison needs to one .npz:

    xs            (K+1) x 37   states at the knots (q: nq 19, pinocchio order; v: nv 18)
    us            K x 12       joint torques [N m], held over each knot (zero-order control;
                               nan at impulse knots, which have no control)
    dt            K            knot durations [s] (0 for the impulse knots at touchdown)
    impulse       K            True for an impulse (touchdown) knot
    contact       K x 4        feet held by the knot's contact (or impulse) model, lf rf lh rh
    terminal_contact  4        the same for the terminal model
    build_time    N            createWalkingProblem [s], a new helper each time
    solve_time, iterations, converged, cost        N each, cold solves
    warm_solve_time, warm_iterations               N each, warm solves
    joint_names, foot_names, meta (a JSON string: versions, settings, threads)

Initial state: Solo-12's SRDF standing pose ("standing"), lowered so that its feet touch z = 0,
at rest.  The model's "standing" reference (the helper's state regulariser) is lowered the same
way, so the problem is exactly the SRDF one translated onto the plant's ground.

    .venv-crocoddyl/bin/python bench/crocoddyl_worker.py --out FILE [--runs 7]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import numpy as np

try:
    import crocoddyl
    import example_robot_data
    import pinocchio
    from crocoddyl.utils.quadruped import SimpleQuadrupedalGaitProblem
except ImportError as error:  # the one command creates the venv; say so when run elsewhere
    sys.exit(
        f"crocoddyl_worker.py: {error}; run it with .venv-crocoddyl/bin/python "
        "(bench/bench_crocoddyl.py creates that venv)"
    )

# Solo-12's feet in the project's leg order lf, rf, lh, rh (the URDF's FL, FR, HL, HR).
FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")


def standing_state(model: "pinocchio.Model") -> np.ndarray:
    """The SRDF standing pose with its lowest foot on z = 0, at rest (nq + nv)."""
    data = model.createData()
    q = np.array(model.referenceConfigurations["standing"])
    pinocchio.framesForwardKinematics(model, data, q)
    q[2] -= min(data.oMf[model.getFrameId(f)].translation[2] for f in FEET)
    return np.concatenate([q, np.zeros(model.nv)])


def build(model, x0, args) -> tuple["crocoddyl.ShootingProblem", float]:
    """A fresh helper and its walking problem, and the time it took [s].

    A fresh helper each time: it keeps a ``firstStep`` flag that changes what its next call
    builds (the first rh and rf steps are half a stride unless it is cleared)."""
    start = time.perf_counter()
    gait = SimpleQuadrupedalGaitProblem(model, *FEET)
    gait.firstStep = args.first_step == "half"
    problem = gait.createWalkingProblem(
        x0, args.length, args.height, args.time_step, args.step_knots, args.support_knots
    )
    return problem, time.perf_counter() - start


def feet_of(node) -> list[bool]:
    """Which feet (FEET order) a running or terminal model holds by a contact or an impulse."""
    items = (
        node.impulses.impulses
        if hasattr(node, "impulses")
        else node.differential.contacts.contacts
    )
    names = [item.key() for item in items]
    return [any(name.startswith(foot) for name in names) for foot in FEET]


def knot_schedule(problem) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(dt [s], impulse flags, contact K x 4) of the problem's running models, and the terminal
    model's contact (4)."""
    impulses = [hasattr(node, "impulses") for node in problem.runningModels]
    dts = [
        0.0 if impulse else float(node.dt)
        for node, impulse in zip(problem.runningModels, impulses)
    ]
    contacts = [feet_of(node) for node in problem.runningModels]
    return (
        np.array(dts),
        np.array(impulses),
        np.array(contacts),
        np.array(feet_of(problem.terminalModel)),
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="the .npz to write")
    parser.add_argument("--runs", type=int, default=7, help="solves of each kind (cold, warm)")
    parser.add_argument("--length", type=float, default=0.15, help="stepLength [m]")
    parser.add_argument("--height", type=float, default=0.05, help="stepHeight [m]")
    parser.add_argument("--time-step", type=float, default=0.01, help="timeStep [s]")
    parser.add_argument("--step-knots", type=int, default=25)
    parser.add_argument("--support-knots", type=int, default=2)
    parser.add_argument("--max-iterations", type=int, default=100)
    parser.add_argument(
        "--first-step",
        choices=("full", "half"),
        default="full",
        help="full: every foot steps the whole stride, as the project's planner "
        "does from standing; half: the helper's default, whose first rh and rf "
        "steps are half a stride",
    )
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs: must be at least 1")

    model = example_robot_data.load("solo12").model
    x0 = standing_state(model)
    model.referenceConfigurations["standing"] = x0[: model.nq].copy()

    build_times, cold, warm = [], [], []
    solver = None
    for run in range(args.runs):
        problem, build_time = build(model, x0, args)
        build_times.append(build_time)
        solver = crocoddyl.SolverFDDP(problem)
        # crocoddyl's examples start from x0 at every knot and quasi-static controls.
        xs_init = [x0] * (problem.T + 1)
        us_init = problem.quasiStatic([x0] * problem.T)
        start = time.perf_counter()
        converged = solver.solve(xs_init, us_init, args.max_iterations, False)
        cold.append((time.perf_counter() - start, solver.iter, bool(converged), solver.cost))
        print(
            f"  crocoddyl cold solve {run + 1}/{args.runs}: {cold[-1][0]:.3f} s, "
            f"{solver.iter} iterations, converged {bool(converged)}",
            flush=True,
        )
    xs = np.array(solver.xs)
    # Impulse knots have no control: nan there keeps the array rectangular and unmistakable.
    us = np.array([u if len(u) else np.full(model.nv - 6, np.nan) for u in solver.us])
    for run in range(args.runs):
        start = time.perf_counter()
        solver.solve(list(solver.xs), list(solver.us), args.max_iterations, True)
        warm.append((time.perf_counter() - start, solver.iter))

    dt, impulse, contact, terminal_contact = knot_schedule(solver.problem)
    meta = {
        "crocoddyl": crocoddyl.__version__,
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "threads": int(solver.problem.nthreads),
        "solver": "FDDP",
        "length": args.length,
        "height": args.height,
        "time_step": args.time_step,
        "step_knots": args.step_knots,
        "support_knots": args.support_knots,
        "first_step": args.first_step,
        "max_iterations": args.max_iterations,
        "knots": int(solver.problem.T),
        "cycle_duration": float(dt.sum()),
        "initial_guess": "x0 at every knot, quasi-static controls",
    }
    joint_names = [model.names[j] for j in range(2, model.njoints)]  # after universe, root_joint
    np.savez(
        args.out,
        xs=xs,
        us=us,
        dt=dt,
        impulse=impulse,
        contact=contact,
        terminal_contact=terminal_contact,
        build_time=np.array(build_times),
        solve_time=np.array([c[0] for c in cold]),
        iterations=np.array([c[1] for c in cold]),
        converged=np.array([c[2] for c in cold]),
        cost=np.array([c[3] for c in cold]),
        warm_solve_time=np.array([w[0] for w in warm]),
        warm_iterations=np.array([w[1] for w in warm]),
        joint_names=np.array(joint_names),
        foot_names=np.array(FEET),
        meta=np.array(json.dumps(meta)),
    )
    print(
        f"  crocoddyl: {solver.problem.T} knots over {dt.sum():.3f} s, wrote {args.out}",
        flush=True,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
