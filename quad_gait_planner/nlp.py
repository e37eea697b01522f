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
from dataclasses import dataclass, field
from types import SimpleNamespace

import casadi as ca
import numpy as np

from .gait import PHASES_PER_STEP, SEQUENCES, GaitState, StepCommand, cycle_segments
from .codegen import compiled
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
VIOLATION_UNITS = {"zmp": 0.01, "joint_limits": 0.05, "reach": 0.05, "knee_clearance": 0.01}
"""A comparable amount of violation per family [m, rad, -, m] for naming the worst one."""


@dataclass(frozen=True)
class NlpOptions:
    """Settings of the gait NLP.

    zmp_margin [m]: required ZMP distance inside the support polygon; sample_rate [Hz]: constraint
    samples per second in every phase (>= 100); kinematic_rate [Hz]: samples per second for the
    joint-limit, reach and knee constraints (smooth, cheap to re-check densely); knee_clearance [m]; reach_margin [-]: on the
    knee's cos(gamma) residuals; per_bounds [-]; yh_max [m]; max_iterations; jit: compile the NLP
    to C (faster solves, slower first build); yh_regularisation [1/m]: weight of yh^2;
    aggregate: constrain each phase's soft minimum of each family instead of every sample row
    (conservative, see ``GaitNlp._build``); sharpness: the soft minimum's sharpness per family
    [1 / the family's unit].
    """

    zmp_margin: float = 0.02
    sample_rate: float = 100.0
    kinematic_rate: float = 50.0
    knee_clearance: float = 0.02
    reach_margin: float = 1e-3
    per_bounds: tuple[float, float] = (0.1, 0.9)
    yh_max: float = 0.15
    max_iterations: int = 60
    jit: bool = True
    yh_regularisation: float = 0.01
    aggregate: bool = True
    sharpness: dict = field(default_factory=lambda: {
        "zmp": 4000.0, "joint_limits": 300.0, "reach": 1000.0, "knee_clearance": 4000.0})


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


def _counts(duration_bound: float, rate: float) -> int:
    return max(2, int(np.ceil(duration_bound * rate)))


class GaitNlp:
    """The NLP for one robot, sequence and constraint-sample count; built once, solved often."""

    def __init__(self, robot: RobotModel, geometries: tuple[LegGeometry, ...], sequence: str,
                 max_step_duration: float, options: NlpOptions, mode: str = "plan"):
        if sequence not in SEQUENCES:
            raise ValueError(f"sequence: unknown sequence {sequence!r}; expected one of {list(SEQUENCES)}")
        if mode not in ("plan", "speed"):
            raise ValueError(f"mode: expected 'plan' or 'speed', got {mode!r}")
        self.robot, self.sequence, self.options, self.mode = robot, sequence, options, mode
        self.max_step_duration = max_step_duration
        per_low, per_high = options.per_bounds
        # Sample counts fixed by the longest phase durations any allowed (per, T) can give, so
        # every phase is sampled at least at the configured rate.
        longest = (per_high * max_step_duration, (1 - per_low) * max_step_duration / 2)
        self.zmp_layout = self._layout([_counts(d, options.sample_rate) for d in longest])
        self.kinematic_layout = self._layout([_counts(d, options.kinematic_rate) for d in longest])
        self._build(keypoint_function(robot, geometries))

    @staticmethod
    def _layout(counts: list[int]) -> list[tuple[int, float]]:
        """(segment index, phase fraction u) of every sample, the cycle's end included."""
        layout = []
        for index in range(SEGMENTS_PER_CYCLE):
            count = counts[0] if index % PHASES_PER_STEP == 0 else counts[1]
            layout += [(index, k / count) for k in range(count)]
        return layout + [(SEGMENTS_PER_CYCLE - 1, 1.0)]

    # --- parameters --------------------------------------------------------------------------
    # p = [length, height, x, vx, ax, y, vy, ay, z, T, (spare), 12 feet, 12 x EDGES x 3 planes]
    @staticmethod
    def _parameter_count() -> int:
        return 2 + 9 + 12 + SEGMENTS_PER_CYCLE * EDGES * 3

    @staticmethod
    def _unpack(p):
        command = SimpleNamespace(length=p[0], height=p[1])
        state = SimpleNamespace(body_position=[p[2], p[5], p[8]], body_velocity=[p[3], p[6], 0.0],
                                body_acceleration=[p[4], p[7], 0.0],
                                feet=[[p[11 + 3 * leg + k] for k in range(3)] for leg in range(4)])
        return command, state, 23

    def parameters(self, command: StepCommand, state: GaitState) -> np.ndarray:
        """The numeric parameter vector for a command from a state."""
        # The stance feet of every phase do not depend on (per, yh): any values give them.
        numeric = cycle_segments(command, state, self.sequence, 0.5, 0.0)
        halfplanes = [polygon_halfplanes(np.array(s.feet, dtype=float), s.stance_legs()) for s in numeric]
        b, v, a = state.body_position, state.body_velocity, state.body_acceleration
        return np.concatenate([[command.length, command.height, b[0], v[0], a[0], b[1], v[1], a[1],
                                b[2], command.step_duration, 0.0], np.asarray(state.feet, dtype=float).ravel(),
                               np.concatenate(halfplanes).ravel()])

    # --- formulation -----------------------------------------------------------------------
    @staticmethod
    def _keypoint_matrix(segments, layout) -> ca.SX:
        """39 x len(layout): body p, v, a then feet p, v, a at every sample, as SX."""
        columns = []
        for index, u in layout:
            body_p, body_v, body_a, feet_p, feet_v, feet_a = segments[index].keypoints(u)
            columns.append(ca.vertcat(*body_p, *body_v, *body_a, *[c for f in feet_p for c in f],
                                      *[c for f in feet_v for c in f], *[c for f in feet_a for c in f]))
        return ca.horzcat(*columns)

    def _compiled(self, function: ca.Function) -> ca.Function:
        """The function (and its forward derivatives) as cached compiled C when options.jit."""
        return compiled(function) if self.options.jit else function

    def _build(self, keypoints: ca.Function) -> None:
        # Decision variables and parameters.
        w = ca.SX.sym("w", len(VARIABLES))
        p = ca.SX.sym("p", self._parameter_count())
        command, state, offset = self._unpack(p)
        # In plan mode T is the command's (a parameter), so derivatives need only per and yh.
        step_duration = p[9] if self.mode == "plan" else w[2]
        segments = cycle_segments(command, state, self.sequence, w[0], w[1], step_duration)
        inputs = ca.Function("inputs", [w, p], [self._keypoint_matrix(segments, self.zmp_layout),
                                                self._keypoint_matrix(segments, self.kinematic_layout)])
        planes = ca.vertcat(*[ca.reshape(p[offset + i * EDGES * 3:offset + (i + 1) * EDGES * 3], 3, EDGES).T
                              for i, _ in self.zmp_layout])
        plane_function = ca.Function("planes", [p], [planes])
        # Split the key-point function: the ZMP needs rates, the kinematic constraints do not.
        symbols = keypoints.sx_in()
        outputs = keypoints.call(symbols)
        zmp_of = self._compiled(ca.Function("zmp_of_keypoints", symbols, [outputs[0]]))
        kinematics_of = self._compiled(ca.Function("kinematics_of_keypoints", symbols, outputs[1:4]))

        wm, pm = ca.MX.sym("w", len(VARIABLES)), ca.MX.sym("p", self._parameter_count())
        zmp_inputs, kinematic_inputs = inputs(wm, pm)

        def split(matrix):
            return (matrix[0:3, :], matrix[3:6, :], matrix[6:9, :], matrix[9:21, :],
                    matrix[21:33, :], matrix[33:45, :])

        zmp = zmp_of.map(len(self.zmp_layout), "thread", 2)(*split(zmp_inputs))
        joints, reach, knee = kinematics_of.map(len(self.kinematic_layout), "serial")(*split(kinematic_inputs))
        plane_matrix = plane_function(pm)                       # (samples * EDGES) x 3
        zx = ca.reshape(ca.repmat(zmp[0, :], EDGES, 1), -1, 1)
        zy = ca.reshape(ca.repmat(zmp[1, :], EDGES, 1), -1, 1)
        # Constraints, by family (TOWR-style), as slacks that are >= 0 when satisfied.
        rows_per_sample = {"zmp": EDGES, "joint_limits": 24, "reach": 12, "knee_clearance": 4}
        self._slacks = {
            "zmp": plane_matrix[:, 0] * zx + plane_matrix[:, 1] * zy - plane_matrix[:, 2],
            "joint_limits": ca.vertcat(*[ca.vertcat(joints[:, k] - self.robot.lower_limit,
                                                    self.robot.upper_limit - joints[:, k])
                                         for k in range(len(self.kinematic_layout))]),
            "reach": ca.reshape(reach, -1, 1) - np.tile([0.0, self.options.reach_margin,
                                                         self.options.reach_margin],
                                                        4 * len(self.kinematic_layout)),
            "knee_clearance": ca.reshape(knee, -1, 1) - self.options.knee_clearance,
        }
        self._rows_per_sample = rows_per_sample
        rows, self._family_rows = [], {}
        for name in CONSTRAINT_FAMILIES:
            first = sum(row.shape[0] for row in rows)
            slack = self._slacks[name] - (wm[3] if name == "zmp" else 0.0)
            layout = self.zmp_layout if name == "zmp" else self.kinematic_layout
            segment_of_row = np.repeat([index for index, _ in layout], rows_per_sample[name])
            if self.options.aggregate:
                # Kreisselmeier-Steinhauser soft minimum per phase: a lower bound of the smallest
                # slack (by at most ln(rows) / sharpness), so softmin >= 0 keeps every sample's
                # constraint, with 12 rows per family instead of thousands.
                sharpness = self.options.sharpness[name]
                for segment in range(SEGMENTS_PER_CYCLE):
                    part = slack[np.flatnonzero(segment_of_row == segment).tolist()]
                    low = ca.mmin(part)
                    rows.append(low - ca.log(ca.sum1(ca.exp(-sharpness * (part - low)))) / sharpness)
            else:
                rows.append(slack)
            self._family_rows[name] = slice(first, sum(row.shape[0] for row in rows))
        g = ca.vertcat(*rows)
        # Objective.
        if self.mode == "plan":
            objective = -wm[3] + self.options.yh_regularisation * wm[1] ** 2
        else:
            objective = wm[2]
        ipopt = {"max_iter": self.options.max_iterations, "tol": 1e-8, "acceptable_tol": 1e-6,
                 "sb": "yes", "print_level": 0, "mu_strategy": "adaptive",
                 "hessian_approximation": "limited-memory"}
        problem = {"x": wm, "p": pm, "f": objective, "g": g}
        self.solver = ca.nlpsol("gait", "ipopt", problem, {"ipopt": ipopt, "print_time": False, "calc_lam_p": False})
        # A warm start (previous primal and dual values) wants a small initial barrier parameter.
        warm = {**ipopt, "warm_start_init_point": "yes", "mu_init": 1e-5,
                "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6}
        self.warm_solver = ca.nlpsol("gait_warm", "ipopt", problem, {"ipopt": warm, "print_time": False, "calc_lam_p": False})
        self.lbg, self.ubg = np.zeros(g.shape[0]), np.full(g.shape[0], np.inf)
        self._evaluate = ca.Function("slacks", [wm, pm], [self._slacks[n] for n in CONSTRAINT_FAMILIES])
        self._zmp = ca.Function("zmp", [wm, pm], [zmp])

    # --- solve -----------------------------------------------------------------------------
    def solve(self, command: StepCommand, state: GaitState, margin: float,
              warm_start: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
              step_duration_bounds: tuple[float, float] | None = None,
              extra_margins: dict[str, float] | None = None,
              initial_guess: np.ndarray | None = None) -> NlpResult:
        """Solve for (per, yh[, T]) from ``state``; margin [m] is the required smallest ZMP margin.

        extra_margins: per constraint family, an amount every slack must exceed (in the family's
        unit), used to tighten a family when the dense re-check finds a peak between samples.
        initial_guess: (per, yh, T, s) for a cold start (default: per 0.6, yh 40 % of its bound).
        """
        lbg = self.lbg.copy()
        for name, amount in (extra_margins or {}).items():
            lbg[self._family_rows[name]] = amount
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
            x0 = (np.array([0.6, 0.4 * self.options.yh_max, t_high, margin]) if initial_guess is None
                  else np.clip(initial_guess, lbx, ubx))
            arguments = {"x0": x0}
        else:
            x0 = np.clip(warm_start[0], lbx, ubx)
            arguments = {"x0": x0, "lam_x0": warm_start[1], "lam_g0": warm_start[2]}
        solver = self.solver if warm_start is None else self.warm_solver
        started = time.perf_counter()
        solution = solver(p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=self.ubg, **arguments)
        elapsed = time.perf_counter() - started
        stats = solver.stats()
        x = np.array(solution["x"]).ravel()
        values = [np.array(v).ravel() for v in self._evaluate(x, p)]
        families = dict(zip(CONSTRAINT_FAMILIES, values))
        zmp_rows = families["zmp"]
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

    def worst_violation(self, result: NlpResult, margin: float) -> tuple[str, int, float, float] | None:
        """(family, segment index, phase fraction u, amount) of the most violated per-sample
        constraint at a result, or None.  For the ZMP the amount is how far [m] the sampled ZMP
        falls short of ``margin``."""
        worst = None
        for name in CONSTRAINT_FAMILIES:
            slack = result.constraints[name]
            if name == "zmp":
                slack = slack.reshape(-1, EDGES).min(axis=1) - margin
                per_sample, layout = 1, self.zmp_layout
            else:
                per_sample, layout = self._rows_per_sample[name], self.kinematic_layout
            index = int(np.argmin(slack))
            # Families compare by their violation relative to a unit of their own (m, rad, ...).
            if -slack[index] > 1e-6 and (worst is None or -slack[index] / VIOLATION_UNITS[name]
                                         > worst[3] / VIOLATION_UNITS[worst[0]]):
                segment, u = layout[index // per_sample]
                worst = (name, segment, u, float(-slack[index]))
        return worst
