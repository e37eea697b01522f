"""The gait NLP: solve the crawl gait's free parameters under exact ZMP-in-polygon constraints.

Decision variables  w = (per, yh, T, s)
    per [-]: fraction of a step with four feet down (the paper's free parameter);
    yh [m]: lateral body offset during a swing (the paper's free parameter);
    T [s]: step duration, fixed to the command's length / (4 speed) when planning, free when
        searching for the largest feasible speed;
    s [m]: the smallest ZMP margin over all constraint samples (an epigraph variable).
Objective
    plan mode: maximise s (the most stable gait), with a small penalty on yh^2 that breaks ties
        toward less sway;  speed mode: minimise T (the fastest gait) subject to s >= margin.
Constraints, at every constraint sample (>= the configured rate, in every phase)
    zmp: n_e . zmp - o_e >= s for every edge e of the current support polygon (exact multibody
        ZMP of ``symbolic_model``), and s >= margin through its bound;
    joint limits on the IK angles;  reach: ``leg_reach_residuals`` >= a small margin;
    knee clearance: every knee above the ground by the configured clearance.
Parameters p: the command (length, height), the start state (body x, y, z with rates), the feet,
and the support polygons' half-planes, so one compiled NLP serves every command with the same
sample counts.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np

from .gait import PHASES_PER_STEP, SEQUENCES, GaitState, StepCommand, cycle_segments
from .kinematics import LegGeometry
from .robot_model import RobotModel
from .robot_spec import LEG_NAMES
from .support_polygon import SupportPolygon
from .symbolic_model import keypoint_function

SEGMENTS_PER_CYCLE = PHASES_PER_STEP * len(LEG_NAMES)
EDGES = 4
"""Half-planes per support polygon (a triangle repeats one edge)."""

VARIABLES = ("per", "yh", "T", "s")
CONSTRAINT_FAMILIES = ("zmp", "joint_limits", "reach", "knee_clearance")


@dataclass(frozen=True)
class NlpOptions:
    """Settings of the gait NLP.

    zmp_margin [m]: required ZMP distance inside the support polygon; sample_rate [Hz]: constraint
    samples per second in every phase (>= 100); knee_clearance [m]; reach_margin [-]: on the
    knee's cos(gamma) residuals; per_bounds [-]; yh_max [m]; max_iterations; jit: compile the NLP
    to C (faster solves, slower first build); yh_regularisation [1/m]: weight of yh^2.
    """

    zmp_margin: float = 0.02
    sample_rate: float = 100.0
    knee_clearance: float = 0.02
    reach_margin: float = 1e-3
    per_bounds: tuple[float, float] = (0.1, 0.9)
    yh_max: float = 0.15
    max_iterations: int = 100
    jit: bool = False
    yh_regularisation: float = 0.01


@dataclass(frozen=True)
class NlpResult:
    """One solve: success (IPOPT converged to a feasible point), status (IPOPT's return status),
    per, yh, T [s], s [m] (smallest sampled margin), iterations, solve_time [s], and the primal
    and dual values for a warm start."""

    success: bool
    status: str
    per: float
    yh: float
    step_duration: float
    min_margin: float
    iterations: int
    solve_time: float
    warm_start: tuple[np.ndarray, np.ndarray, np.ndarray]
    constraints: dict[str, np.ndarray]


def polygon_halfplanes(feet: np.ndarray, stance: tuple[int, ...]) -> np.ndarray:
    """EDGES x 3 rows (n_x, n_y, offset) of the support polygon of the stance feet [m]."""
    normals, offsets = SupportPolygon.from_points(np.asarray(feet)[list(stance), :2]).edge_halfplanes()
    rows = np.column_stack([normals, offsets])
    return np.vstack([rows, np.repeat(rows[-1:], EDGES - len(rows), axis=0)])


class GaitNlp:
    """The NLP for one robot, sequence and constraint-sample count; built once, solved often."""

    def __init__(self, robot: RobotModel, geometries: tuple[LegGeometry, ...], sequence: str,
                 max_step_duration: float, options: NlpOptions, mode: str = "plan"):
        if sequence not in SEQUENCES:
            raise ValueError(f"sequence: unknown sequence {sequence!r}; expected one of {list(SEQUENCES)}")
        if mode not in ("plan", "speed"):
            raise ValueError(f"mode: expected 'plan' or 'speed', got {mode!r}")
        self.robot, self.sequence, self.options, self.mode = robot, sequence, options, mode
        per_low, per_high = options.per_bounds
        # Sample counts fixed by the longest phase durations any allowed (per, T) can give.
        self.phase1_count = max(2, int(np.ceil(per_high * max_step_duration * options.sample_rate)))
        self.swing_count = max(2, int(np.ceil((1 - per_low) * max_step_duration / 2 * options.sample_rate)))
        self.max_step_duration = max_step_duration
        self._build(keypoint_function(robot, geometries))

    # --- decision variables and parameters ------------------------------------------------
    def _parameter_count(self) -> int:
        return 2 + 9 + 12 + SEGMENTS_PER_CYCLE * EDGES * 3

    def _unpack(self, p):
        command = SimpleNamespace(length=p[0], height=p[1])
        state = SimpleNamespace(body_position=[p[2], p[5], p[8]], body_velocity=[p[3], p[6], 0.0],
                                body_acceleration=[p[4], p[7], 0.0],
                                feet=[[p[11 + 3 * leg + k] for k in range(3)] for leg in range(4)])
        return command, state, 23

    def parameters(self, command: StepCommand, state: GaitState) -> np.ndarray:
        """The numeric parameter vector for a command from a state."""
        halfplanes = []
        numeric = cycle_segments(command, state, self.sequence, 0.5, 0.0)
        for segment in numeric:
            halfplanes.append(polygon_halfplanes(np.array(segment.feet, dtype=float), segment.stance_legs()))
        b, v, a = state.body_position, state.body_velocity, state.body_acceleration
        return np.concatenate([[command.length, command.height, b[0], v[0], a[0], b[1], v[1], a[1],
                                b[2], 0.0, 0.0], np.asarray(state.feet, dtype=float).ravel(),
                               np.concatenate(halfplanes).ravel()])

    def sample_layout(self) -> list[tuple[int, float]]:
        """(segment index, phase fraction u) of every constraint sample, the cycle end included."""
        layout = []
        for index in range(SEGMENTS_PER_CYCLE):
            count = self.phase1_count if index % PHASES_PER_STEP == 0 else self.swing_count
            layout += [(index, k / count) for k in range(count)]
        return layout + [(SEGMENTS_PER_CYCLE - 1, 1.0)]

    # --- formulation -----------------------------------------------------------------------
    def _build(self, keypoints: ca.Function) -> None:
        w = ca.SX.sym("w", len(VARIABLES))
        p = ca.SX.sym("p", self._parameter_count())
        per, yh, step_duration, s = w[0], w[1], w[2], w[3]
        command, state, offset = self._unpack(p)
        segments = cycle_segments(command, state, self.sequence, per, yh, step_duration)
        columns, planes = [], []
        layout = self.sample_layout()
        for index, u in layout:
            keys = segments[index].keypoints(u)
            columns.append(ca.vertcat(*keys[0], *keys[1], *keys[2], *[c for f in keys[3] for c in f],
                                      *[c for f in keys[4] for c in f], *[c for f in keys[5] for c in f]))
            start = offset + index * EDGES * 3
            planes.append(ca.reshape(p[start:start + EDGES * 3], 3, EDGES).T)
        inputs = ca.Function("inputs", [w, p], [ca.horzcat(*columns)])
        count = len(layout)
        self.sample_count = count

        wm, pm = ca.MX.sym("w", len(VARIABLES)), ca.MX.sym("p", self._parameter_count())
        stacked = inputs(wm, pm)
        mapped = keypoints.map(count, "serial")
        zmp, joints, reach, knee = mapped(stacked[0:3, :], stacked[3:6, :], stacked[6:9, :],
                                          stacked[9:21, :], stacked[21:33, :], stacked[33:45, :])
        plane_matrix = ca.Function("planes", [p], [ca.vertcat(*planes)])(pm)  # (count*EDGES) x 3
        # For sample j and edge e: n_x zmp_x + n_y zmp_y - o - s.
        zx = ca.reshape(ca.repmat(zmp[0, :], EDGES, 1), EDGES * count, 1)
        zy = ca.reshape(ca.repmat(zmp[1, :], EDGES, 1), EDGES * count, 1)
        zmp_rows = plane_matrix[:, 0] * zx + plane_matrix[:, 1] * zy - plane_matrix[:, 2] - wm[3]
        self._families = {
            "zmp": zmp_rows,
            "joint_limits": ca.reshape(joints, -1, 1),
            "reach": ca.reshape(reach, -1, 1),
            "knee_clearance": ca.reshape(knee, -1, 1),
        }
        g = ca.vertcat(*self._families.values())
        if self.mode == "plan":
            objective = -wm[3] + self.options.yh_regularisation * wm[1] ** 2
        else:
            objective = wm[2]
        ipopt = {"print_level": 0, "max_iter": self.options.max_iterations, "tol": 1e-8,
                 "acceptable_tol": 1e-6, "sb": "yes", "mu_strategy": "adaptive",
                 "hessian_approximation": "limited-memory"}
        solver_options = {"ipopt": ipopt, "print_time": False}
        if self.options.jit:
            solver_options.update({"jit": True, "compiler": "shell",
                                   "jit_options": {"flags": ["-O2"], "verbose": False}})
        self.solver = ca.nlpsol("gait", "ipopt", {"x": wm, "p": pm, "f": objective, "g": g}, solver_options)
        self._family_sizes = {name: expr.shape[0] for name, expr in self._families.items()}
        self._evaluate = ca.Function("families", [wm, pm], list(self._families.values()))
        self._zmp = ca.Function("zmp", [wm, pm], [zmp])
        self._bounds()

    def _bounds(self) -> None:
        count, robot, options = self.sample_count, self.robot, self.options
        lower = {"zmp": np.zeros(EDGES * count),
                 "joint_limits": np.tile(robot.lower_limit, count),
                 "reach": np.full(12 * count, options.reach_margin),
                 "knee_clearance": np.full(4 * count, options.knee_clearance)}
        upper = {"zmp": np.full(EDGES * count, np.inf),
                 "joint_limits": np.tile(robot.upper_limit, count),
                 "reach": np.full(12 * count, np.inf),
                 "knee_clearance": np.full(4 * count, np.inf)}
        # The reach residual of the lateral term is in m^2; keep its bound at a plain zero.
        lateral = np.zeros((count, 4, 3), dtype=bool)
        lateral[:, :, 0] = True
        lower["reach"][lateral.ravel()] = 0.0
        self.lbg = np.concatenate([lower[name] for name in CONSTRAINT_FAMILIES])
        self.ubg = np.concatenate([upper[name] for name in CONSTRAINT_FAMILIES])
        self._family_bounds = (lower, upper)

    # --- solve -----------------------------------------------------------------------------
    def solve(self, command: StepCommand, state: GaitState, margin: float,
              warm_start: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
              step_duration_bounds: tuple[float, float] | None = None) -> NlpResult:
        """Solve for (per, yh[, T]) from ``state``; margin [m] is the required smallest margin."""
        per_low, per_high = self.options.per_bounds
        T = command.step_duration
        t_low, t_high = step_duration_bounds if step_duration_bounds else (T, T)
        if t_high > self.max_step_duration * (1 + 1e-12):
            raise ValueError(f"step_duration: {t_high:.3f} s exceeds this NLP's sampling bound "
                             f"{self.max_step_duration:.3f} s")
        lbx = np.array([per_low, 0.0, t_low, margin])
        ubx = np.array([per_high, self.options.yh_max, t_high, 1.0])
        p = self.parameters(command, state)
        if warm_start is None:
            x0 = np.array([0.6, 0.4 * self.options.yh_max, t_high, margin])
            arguments = {"x0": x0}
        else:
            x0 = np.clip(warm_start[0], lbx, ubx)
            arguments = {"x0": x0, "lam_x0": warm_start[1], "lam_g0": warm_start[2]}
        started = time.perf_counter()
        solution = self.solver(p=p, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg, **arguments)
        elapsed = time.perf_counter() - started
        stats = self.solver.stats()
        x = np.array(solution["x"]).ravel()
        values = [np.array(v).ravel() for v in self._evaluate(x, p)]
        families = dict(zip(CONSTRAINT_FAMILIES, values))
        zmp_rows = families["zmp"] + x[3]  # distances without the epigraph variable
        return NlpResult(
            success=bool(stats["success"]), status=str(stats["return_status"]),
            per=float(x[0]), yh=float(x[1]), step_duration=float(x[2]),
            min_margin=float(zmp_rows.reshape(-1, EDGES).min(axis=1).min()),
            iterations=int(stats["iter_count"]), solve_time=elapsed,
            warm_start=(x, np.array(solution["lam_x"]).ravel(), np.array(solution["lam_g"]).ravel()),
            constraints=families)

    def planned_zmp(self, result: NlpResult, command: StepCommand, state: GaitState) -> np.ndarray:
        """The symbolic ZMP at the constraint samples (count x 2) [m] for a solution."""
        return np.array(self._zmp(result.warm_start[0], self.parameters(command, state))).T

    def worst_violation(self, result: NlpResult, margin: float) -> tuple[str, int, float] | None:
        """(family, sample index, amount) of the most violated constraint at a result, or None.

        For the ZMP the amount is how far [m] the sampled ZMP falls short of ``margin``.
        """
        lower, upper = self._family_bounds
        worst = None
        for name in CONSTRAINT_FAMILIES:
            values = result.constraints[name]
            if name == "zmp":
                distance = (values + result.warm_start[0][3]).reshape(-1, EDGES).min(axis=1)
                deficit, per_sample = margin - distance, 1
            else:
                deficit = np.maximum(lower[name] - values, values - upper[name])
                per_sample = {"joint_limits": 12, "reach": 12, "knee_clearance": 4}[name]
            index = int(np.argmax(deficit))
            if deficit[index] > 1e-6 and (worst is None or deficit[index] > worst[2]):
                worst = (name, index // per_sample, float(deficit[index]))
        return worst
