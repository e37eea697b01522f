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
Constraints, at every constraint sample (>= the configured rate, in every phase): the families
    of ``NlpOptions.families`` (``constraints.FAMILIES`` by default), each a ``ConstraintFamily``:
    zmp: n_e . zmp - o_e >= s for every edge e of the current support polygon (exact multibody
        ZMP of ``symbolic_model``), and s >= margin (a bound in speed mode; checked on the result
        in plan mode, so that an infeasible command gets its best margin and the shortfall);
    the kinematic families (joint limits, reach, knee clearance, ...): their slack rows >= 0.
The ZMP constraint is semi-infinite (every instant of the cycle), and it is solved as one: by an
exchange method.  The NLP holds ``zmp_slots`` ZMP rows per phase, each a sample instant and a
polygon edge whose phase fraction and half-plane are parameters; each solve picks them at the
lowest margins of the full sample set, solves, checks every sample (numerically, with the same
compiled ZMP), and moves the rows to where the check finds a sample below the solution's margin,
until none is.  The NLP's Jacobian then costs ~100 ZMP samples instead of ~900; the answer still
meets the constraint at every sample.  The kinematic families (``SoftMinimum``), smooth, are
aggregated per phase (Kreisselmeier-Steinhauser soft minimum) over ``kinematic_slots`` of its
samples, moved by the same exchange until no sample of the phase falls below the aggregate.
Solver: CasADi's SQP method (limited-memory BFGS, DAQP for the dense QPs), with IPOPT solving a
round again where SQP stops short (``solvers``).
Parameters p: the command (length, height), the start state (body x, y, z with rates), the feet,
the support polygons' half-planes, the ZMP rows (phase fraction, half-plane) and the kinematic
slots (phase fraction), so one NLP serves every command with the same sample counts.

Over 500 lines as one concept: the formulation, the exchange rounds of ``solve`` and the numeric
check they run read the same layouts, parameter vector and family rows (the slots' selection is
``exchange``, the solvers ``solvers``); apart, each would carry the others' internals.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ..gait.crawl import (
    SEQUENCES,
    GaitState,
    StepCommand,
    cycle_keypoints_batch,
    cycle_segments,
    keypoint_columns,
)
from .batch_eval import BatchFunction
from .codegen import compiled
from ..model.kinematics import LegGeometry
from ..model.robot_model import RobotModel
from .constraints import (
    EDGES,
    AtZmpSlots,
    FAMILIES,
    FOOT_LOAD,
    ConstraintFamily,
    RowContext,
    SoftMinimum,
    check_families,
    polygon_halfplanes,
)
from .exchange import SEGMENTS_PER_CYCLE, ExchangeSets, layout, sample_count
from .solvers import RoundSolvers
from .symbolic_model import keypoint_function

PLAN_MARGIN_FLOOR = -1.0
"""[m] Lower bound of s in plan mode: far below any margin a gait can have, so never binding."""

KEYPOINT_BLOCKS = ((0, 3), (3, 6), (6, 9), (9, 21), (21, 33), (33, 45), (45, 48))
"""Rows of a key-point column that hold each of the key-point function's inputs (body p, v, a,
then feet p, v, a, and a steering NLP's body yaw with its rate and acceleration)."""
POSITIONS = (0, 3)
"""The inputs that hold positions (body p, feet p; a steering NLP's yaw block too)."""
STEERING_PARAMETERS = 5
"""A steering NLP's parameters after the feet: lateral [m], turn [rad], the start's yaw [rad],
yaw rate [rad/s] and yaw acceleration [rad/s^2]."""

VARIABLES = ("per", "yh", "T", "s")
_NOMINAL_STATE = GaitState(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((4, 3)))
"""A start state for what does not depend on it (which feet are down in each phase)."""


@dataclass(frozen=True)
class NlpOptions:
    """Settings of the gait NLP.

    zmp_margin [m]: required ZMP distance inside the support polygon; min_foot_load [-]: the
    smallest share of the vertical contact force every stance foot must be able to carry (0: no
    such rows; ``constraints.FOOT_LOAD``; None: the robot file's, see ``for_robot``); mu_plan [-]:
    the friction coefficient the planned contact force may use (the ``friction`` family);
    sample_rate [Hz]: constraint samples per second in every phase (>= 100); kinematic_rate [Hz]:
    samples per second for the kinematic (``SoftMinimum``) families, smooth and cheap to re-check
    densely; knee_clearance [m]; reach_margin [-]: on the knee's cos(gamma) residuals (both read by
    the shipped families' rows); per_bounds [-]; yh_max [m]; max_iterations; jit: compile the NLP
    to C (faster solves, slower first build); yh_regularisation [1/m]: weight of yh^2;
    zmp_slots: ZMP rows per phase inside the NLP (the exchange method's working set);
    slot_neighbours: samples on each side of a phase's lowest margin minimum that get a slot too
    (the minimum moves with the solution: with 1, a new command's minimum often moved past its
    slots and took a second exchange round);
    kinematic_slots: samples per phase at which the NLP evaluates the kinematic families (their
    working set: each family's lowest sample in the phase and its two neighbours, see
    ``ExchangeSets.select_kinematic_slots``; at most a phase's samples);
    exchange_rounds: the most solves per call; exchange_tolerance [m]: how far below the NLP's
    margin a checked sample may fall before the slots move;
    families: the constraint families (``constraints.ConstraintFamily``), the ZMP's first; the
    planner's re-check and failure reasons take them from here too.
    """

    zmp_margin: float = 0.03
    min_foot_load: float | None = None
    mu_plan: float = 0.6
    sample_rate: float = 100.0
    kinematic_rate: float = 50.0
    knee_clearance: float = 0.02
    reach_margin: float = 1e-3
    per_bounds: tuple[float, float] = (0.1, 0.9)
    yh_max: float = 0.15
    max_iterations: int = 60
    jit: bool = True
    yh_regularisation: float = 0.01
    zmp_slots: int = 8
    slot_neighbours: int = 3
    kinematic_slots: int = 9
    exchange_rounds: int = 6
    exchange_tolerance: float = 5e-5
    families: tuple[ConstraintFamily, ...] = FAMILIES

    def for_robot(self, robot: RobotModel) -> NlpOptions:
        """These options with a min_foot_load of None replaced by the robot's own."""
        if self.min_foot_load is not None:
            return self
        return replace(self, min_foot_load=robot.min_foot_load)


@dataclass(frozen=True)
class NlpResult:
    """One solve: success (the solver converged to a feasible point), status (its return status),
    per, yh, T [s], s [m] (smallest sampled margin), iterations, solve_time [s], the warm start
    for the next solve (primal and dual values and the ZMP slots) and every family's slack rows
    at every check sample."""

    success: bool
    status: str
    per: float
    yh: float
    step_duration: float
    min_margin: float
    iterations: int
    solve_time: float
    warm_start: tuple[np.ndarray, ...]
    constraints: dict[str, np.ndarray]


class Violation(NamedTuple):
    """The most violated per-sample row of a result: its family's name, the segment index and
    phase fraction u of its sample, the amount [the family's unit] and the slack row."""

    family: str
    segment: int
    u: float
    amount: float
    row: int


class GaitNlp:
    """The NLP for one robot, sequence and constraint-sample count; built once, solved often."""

    def __init__(
        self,
        robot: RobotModel,
        geometries: tuple[LegGeometry, ...],
        sequence: str,
        max_step_duration: float,
        options: NlpOptions,
        mode: str = "plan",
        steering: bool = False,
    ):
        if sequence not in SEQUENCES:
            raise ValueError(
                f"sequence: unknown sequence {sequence!r}; expected one of {list(SEQUENCES)}"
            )
        if mode not in ("plan", "speed"):
            raise ValueError(f"mode: expected 'plan' or 'speed', got {mode!r}")
        check_families(options.families)
        options = options.for_robot(robot)
        self.robot, self.sequence, self.options, self.mode = robot, sequence, options, mode
        self.steering = steering
        self._positions = POSITIONS + ((6,) if steering else ())
        self.families = {family.name: family for family in options.families}
        self._zmp_family = options.families[0]
        self._kinematic_families = tuple(
            f for f in options.families if isinstance(f.aggregation, SoftMinimum)
        )
        self._slot_families = tuple(
            f for f in options.families if isinstance(f.aggregation, AtZmpSlots)
        )
        self._context = RowContext(robot, options)
        self._loads = options.min_foot_load > 0.0
        # The rows held at the ZMP's slots besides the ZMP's own.
        self._slot_names = ([FOOT_LOAD.name] if self._loads else []) + [
            f.name for f in self._slot_families
        ]
        if self._loads:
            self.families[FOOT_LOAD.name] = FOOT_LOAD
        # Stance feet per phase: they do not depend on the state or the gait's variables.
        phases = cycle_segments(StepCommand(0.1, 0.01, 0.1), _NOMINAL_STATE, sequence, 0.5, 0.0)
        self._stance_counts = np.array([len(phase.stance_legs()) for phase in phases])
        self.max_step_duration = max_step_duration
        per_low, per_high = options.per_bounds
        # Sample counts fixed by the longest phase durations any allowed (per, T) can give, so
        # every phase is sampled at least at the configured rate.
        longest = (per_high * max_step_duration, (1 - per_low) * max_step_duration / 2)
        self.zmp_layout = layout([sample_count(d, options.sample_rate) for d in longest])
        self.kinematic_layout = layout([sample_count(d, options.kinematic_rate) for d in longest])
        self.exchange = ExchangeSets(
            self.zmp_layout,
            self.kinematic_layout,
            self._zmp_family.name,
            options.zmp_slots,
            options.slot_neighbours,
            options.kinematic_slots,
            self._kinematic_families,
        )
        # Kinematic slots per phase: at most the shortest phase's samples (short classes).
        self.kinematic_slots = self.exchange.kinematic_slots
        self._build(keypoint_function(robot, geometries, options.families, steering))

    # --- parameters --------------------------------------------------------------------------
    # p = [length, height, x, vx, ax, y, vy, ay, z, T, (spare), 12 feet, (steering: lateral,
    # turn, yaw, yaw rate, yaw acceleration), 12 x EDGES x 3 planes]
    def _parameter_count(self) -> int:
        return 2 + 9 + 12 + self._steering_count() + SEGMENTS_PER_CYCLE * EDGES * 3

    def _steering_count(self) -> int:
        return STEERING_PARAMETERS if self.steering else 0

    def _unpack(self, p):
        command = SimpleNamespace(length=p[0], height=p[1])
        state = SimpleNamespace(
            body_position=[p[2], p[5], p[8]],
            body_velocity=[p[3], p[6], 0.0],
            body_acceleration=[p[4], p[7], 0.0],
            feet=[[p[11 + 3 * leg + k] for k in range(3)] for leg in range(4)],
        )
        if self.steering:
            command.lateral, command.turn = p[23], p[24]
            state.yaw, state.yaw_rate, state.yaw_acceleration = p[25], p[26], p[27]
        return command, state, 23 + self._steering_count()

    def parameters(self, command: StepCommand, state: GaitState) -> np.ndarray:
        """The numeric parameter vector for a command from a state."""
        # The stance feet of every phase do not depend on (per, yh): any values give them.
        numeric = cycle_segments(command, state, self.sequence, 0.5, 0.0)
        halfplanes = [
            polygon_halfplanes(np.array(s.feet, dtype=float), s.stance_legs()) for s in numeric
        ]
        b, v, a = state.body_position, state.body_velocity, state.body_acceleration
        return np.concatenate(
            [
                [
                    command.length,
                    command.height,
                    b[0],
                    v[0],
                    a[0],
                    b[1],
                    v[1],
                    a[1],
                    b[2],
                    command.step_duration,
                    0.0,
                ],
                np.asarray(state.feet, dtype=float).ravel(),
                (
                    [
                        command.lateral,
                        command.turn,
                        state.yaw,
                        state.yaw_rate,
                        state.yaw_acceleration,
                    ]
                    if self.steering
                    else []
                ),
                np.concatenate(halfplanes).ravel(),
            ]
        )

    @staticmethod
    def _stance_centroids(segments) -> Any:
        """2 x phases: the centroid (x, y) [m] of each phase's stance feet (SX or numbers)."""
        columns = []
        for segment in segments:
            legs = segment.stance_legs()
            columns.append(
                [sum(segment.feet[leg][k] for leg in legs) / len(legs) for k in range(2)]
            )
        if all(isinstance(c, (int, float)) for column in columns for c in column):
            return np.array(columns, dtype=float).T
        return ca.horzcat(*[ca.vertcat(*column) for column in columns])

    def _load_rows(self, distance: np.ndarray, planes: np.ndarray, segments: list) -> np.ndarray:
        """The foot-load rows (samples x EDGES, flattened as the ZMP's) from the ZMP's distances
        inside the edges and the edges' half-planes (samples x EDGES x 3) of the check."""
        centre = self._stance_centroids(segments)[:, self._zmp_segments]  # 2 x samples
        inside = planes[:, :, 0] * centre[0][:, None] + planes[:, :, 1] * centre[1][:, None]
        counts = self._stance_counts[self._zmp_segments][:, None]
        required = self.options.min_foot_load * counts * (inside - planes[:, :, 2])
        return distance - required.ravel()

    def _at_slots(self, values: dict[str, np.ndarray], slots: np.ndarray) -> list:
        """The values of the rows held at the ZMP's slots besides the ZMP's, at the slots."""
        at = slots[:, 0] * EDGES + slots[:, 1]
        blocks = [values[FOOT_LOAD.name][at]] if self._loads else []
        return blocks + [values[f.name][slots[:, 0]] for f in self._slot_families]

    def _slot_quantities(self, stacked: Any) -> list:
        """The slot families' quantities (their rows of ``zmp_of``'s output, below the ZMP's)."""
        parts, first = [], 2
        for rows in self._slot_quantity_rows:
            parts.append(stacked[first : first + rows, :])
            first += rows
        return parts

    def _slot_rows(
        self, values: dict[str, np.ndarray], margin: float, extra: dict[str, float]
    ) -> np.ndarray:
        """Per (sample, edge), what the ZMP slots are chosen by: the ZMP's distance, or with the
        foot-load rows the smaller of it and the load row's slack above the margin, and so for
        the families at the slots (their slack past their bound, times their length): so that
        the slots also sit where a load or the friction binds."""
        rows = values[self._zmp_family.name]
        if self._loads:
            slack = values[FOOT_LOAD.name] - extra.get(FOOT_LOAD.name, 0.0)
            rows = np.minimum(rows, slack + margin)
        for family in self._slot_families:  # a sample's row, for every edge
            scaled = family.aggregation.length * (
                values[family.name] - extra.get(family.name, 0.0)
            )
            rows = np.minimum(rows, np.repeat(scaled, EDGES) + margin)
        return rows

    # --- formulation -----------------------------------------------------------------------
    def _keypoint_matrix(self, segments, layout) -> ca.SX:
        """45 x len(layout): body p, v, a then feet p, v, a at every sample, as SX (48 for a
        steering NLP: its body yaw, yaw rate and yaw acceleration below)."""
        # Each segment's key points are built once at a symbolic fraction u and substituted per
        # sample in C++: building them in Python at every sample costs a Python call per
        # SX operation.
        u = ca.SX.sym("u")
        at_u: dict[int, ca.SX] = {}
        columns = []
        for index, fraction in layout:
            if index not in at_u:
                body_p, body_v, body_a, feet_p, feet_v, feet_a = segments[index].keypoints(u)
                at_u[index] = ca.vertcat(
                    *body_p,
                    *body_v,
                    *body_a,
                    *[c for f in feet_p for c in f],
                    *[c for f in feet_v for c in f],
                    *[c for f in feet_a for c in f],
                    *(segments[index].yaw_keypoints(u) if self.steering else []),
                )
            columns.append(ca.substitute(at_u[index], u, fraction))
        if self.steering:
            # One evaluation of the Bernstein weights a sample's x, y and yaw curves share (and
            # of any other repeated term): about half the instructions.
            return ca.cse(ca.horzcat(*columns))
        return ca.horzcat(*columns)

    def _compiled(self, function: ca.Function) -> ca.Function:
        """The function (and its forward derivatives) as cached compiled C when options.jit."""
        return compiled(function) if self.options.jit else function

    def _build(self, keypoints: ca.Function) -> None:
        # Decision variables and parameters: the base parameters, then per ZMP slot its phase
        # fraction u and its edge's half-plane (n_x, n_y, offset).
        w = ca.SX.sym("w", len(VARIABLES))
        slot_count = SEGMENTS_PER_CYCLE * self.options.zmp_slots
        kinematic_count = SEGMENTS_PER_CYCLE * self.kinematic_slots
        p = ca.SX.sym("p", self._parameter_count() + 4 * slot_count + kinematic_count)
        command, state, self._plane_offset = self._unpack(p)
        # In plan mode T is the command's (a parameter), so derivatives need only per and yh.
        step_duration = p[9] if self.mode == "plan" else w[2]
        segments = cycle_segments(command, state, self.sequence, w[0], w[1], step_duration)
        slots = ca.reshape(
            p[self._parameter_count() : self._parameter_count() + 4 * slot_count], 4, slot_count
        )
        slot_segments = np.repeat(np.arange(SEGMENTS_PER_CYCLE), self.options.zmp_slots)
        slot_layout = [(int(i), slots[0, k]) for k, i in enumerate(slot_segments)]
        # Per kinematic slot its phase fraction u (kinematic_slots per phase, in phase order).
        kinematic_fractions = p[self._parameter_count() + 4 * slot_count :]
        kinematic_segments = np.repeat(np.arange(SEGMENTS_PER_CYCLE), self.kinematic_slots)
        kinematic_layout = [
            (int(i), kinematic_fractions[k]) for k, i in enumerate(kinematic_segments)
        ]
        # Separate functions: an MX call evaluates all of a function's outputs.  They take (per,
        # yh, T) without s, so that the Jacobian's s direction is a structural zero for them and
        # CasADi does not push it through the ZMP (it drops zero seeds).
        motion = w[:3]
        slot_inputs_of = ca.Function(
            "slot_inputs", [motion, p], [self._keypoint_matrix(segments, slot_layout)]
        )
        # Split the key-point function: the ZMP needs rates; the kinematic families take the
        # positions alone unless one of them needs more.
        symbols = keypoints.sx_in()
        outputs = dict(zip(keypoints.name_out(), keypoints.call(symbols)))
        kinematic = [outputs[family.name] for family in self._kinematic_families]
        rates = ca.vertcat(*(symbols[k] for k in range(len(symbols)) if k not in self._positions))
        self._kinematic_inputs = (
            self._positions
            if not any(ca.depends_on(e, rates) for e in kinematic)
            else tuple(range(len(symbols)))
        )
        kinematic_rows = [r for k in self._kinematic_inputs for r in range(*KEYPOINT_BLOCKS[k])]
        kinematic_inputs_of = ca.Function(
            "kinematic_inputs",
            [motion, p],
            [self._keypoint_matrix(segments, kinematic_layout)[kinematic_rows, :]],
        )
        slot_planes_of = ca.Function("slot_planes", [p], [slots[1:, :]])
        # The ZMP and, below it, the quantities of the families held at its slots.
        self._slot_quantity_rows = [outputs[f.name].size1() for f in self._slot_families]
        zmp_of = self._compiled(
            ca.Function(
                "zmp_of_keypoints" + ("_yawed" if self.steering else ""),
                symbols,
                [
                    ca.vertcat(
                        outputs[self._zmp_family.name],
                        *(outputs[f.name] for f in self._slot_families),
                    )
                ],
            )
        )
        kinematics_of = self._compiled(
            ca.Function(
                (
                    "kinematics_of_positions"
                    if self._kinematic_inputs == self._positions
                    else "kinematics_of_keypoints"
                )
                + ("_yawed" if self.steering else ""),
                [symbols[k] for k in self._kinematic_inputs],
                kinematic,
                [keypoints.name_in(k) for k in self._kinematic_inputs],
                [f.name for f in self._kinematic_families],
            )
        )
        # The check evaluates them at every sample, on numpy arrays.
        self._zmp_batch, self._kinematics_batch = BatchFunction(zmp_of), BatchFunction(
            kinematics_of
        )

        def split(matrix, inputs):
            """A key-point matrix of these inputs' rows back into one block per input."""
            sizes = np.cumsum(
                [0] + [KEYPOINT_BLOCKS[k][1] - KEYPOINT_BLOCKS[k][0] for k in inputs]
            )
            return [matrix[int(a) : int(b), :] for a, b in zip(sizes[:-1], sizes[1:])]

        wm, pm = ca.MX.sym("w", len(VARIABLES)), ca.MX.sym("p", p.shape[0])
        # The ZMP family: one row per slot, the ZMP's distance inside the slot's edge, >= s.
        slot_zmp = zmp_of.map(slot_count, "serial")(
            *split(slot_inputs_of(wm[:3], pm), range(len(symbols)))
        )
        planes = slot_planes_of(pm)
        halfplanes = RowContext(
            self.robot, self.options, (planes[0, :], planes[1, :], planes[2, :])
        )
        slot_quantities = self._slot_quantities(slot_zmp)
        slot_zmp = slot_zmp[:2, :]
        distance = self._zmp_family.rows(slot_zmp, halfplanes).T
        rows = [distance - wm[3]]
        self._family_rows = {self._zmp_family.name: slice(0, slot_count)}
        if self._loads:
            # The foot-load rows at the same slots: the ZMP at least n rho d_c inside the slot's
            # edge (d_c: the phase's stance centroid's distance inside it), >= 0.
            centroids = ca.Function("stance_centroids", [p], [self._stance_centroids(segments)])
            centre = centroids(pm)[:, slot_segments.tolist()]
            counts = ca.DM(self.options.min_foot_load * self._stance_counts[slot_segments]).T
            required = counts * (
                planes[0, :] * centre[0, :] + planes[1, :] * centre[1, :] - planes[2, :]
            )
            rows.append(distance - required.T)
            self._family_rows[FOOT_LOAD.name] = slice(slot_count, 2 * slot_count)
        for family, quantity in zip(self._slot_families, slot_quantities):
            first = sum(row.shape[0] for row in rows)
            rows.append(family.rows(quantity, self._context).T)
            self._family_rows[family.name] = slice(first, first + slot_count)
        self._slot_blocks = len(rows)  # rows per ZMP slot, one block each
        self._kinematic_first = self._slot_blocks * slot_count
        # The kinematic families at each phase's kinematic slots, each phase's rows aggregated by a
        # Kreisselmeier-Steinhauser soft minimum: a lower bound of the smallest (by at most
        # ln(rows) / sharpness), so softmin >= 0 keeps every row, with 12 rows per family.  The
        # slots are an exchange method's working set, as the ZMP's are: ``solve`` checks every
        # sample of the kinematic layout and moves them until no sample falls below its phase's
        # soft minimum.  (At every layout sample, the families cost 55 % of the Jacobian.)
        mapped = kinematics_of.map(kinematic_count, "serial")
        kinematic_outputs = dict(
            zip(
                kinematics_of.name_out(),
                mapped.call(split(kinematic_inputs_of(wm[:3], pm), self._kinematic_inputs)),
            )
        )
        per_phase = self.kinematic_slots
        for family in self._kinematic_families:
            slack = family.rows(kinematic_outputs[family.name], self._context)  # rows x slots
            if slack.shape[0] != family.rows_per_sample:
                raise ValueError(
                    f"families: {family.name!r} has {slack.shape[0]} rows per sample, "
                    f"not its rows_per_sample {family.rows_per_sample}"
                )
            first = sum(row.shape[0] for row in rows)
            for phase in range(SEGMENTS_PER_CYCLE):
                part = ca.reshape(slack[:, phase * per_phase : (phase + 1) * per_phase], -1, 1)
                rows.append(family.aggregation.symbolic(part))
            self._family_rows[family.name] = slice(first, first + SEGMENTS_PER_CYCLE)
        g = ca.vertcat(*rows)
        # Objective.
        if self.mode == "plan":
            objective = -wm[3] + self.options.yh_regularisation * wm[1] ** 2
        else:
            objective = wm[2]
        problem = {"x": wm, "p": pm, "f": objective, "g": g}
        self.solvers = RoundSolvers(problem, self.options.max_iterations)
        self.lbg, self.ubg = np.zeros(g.shape[0]), np.full(g.shape[0], np.inf)

        self._zmp_segments = np.array([index for index, _ in self.zmp_layout])
        # The check's samples: the ZMP layout's, then the kinematic one's (segment, u).
        self._check_segments = np.array(
            [index for index, _ in self.zmp_layout + self.kinematic_layout]
        )
        self._check_fractions = np.array([u for _, u in self.zmp_layout + self.kinematic_layout])

    def _round_parameters(
        self, base: np.ndarray, slots: np.ndarray, kinematic_slots: np.ndarray
    ) -> np.ndarray:
        """The NLP's parameter vector for a round: the base, the ZMP slots, the kinematic slots."""
        return np.concatenate(
            [
                base,
                self._slot_parameters(base, slots),
                self.exchange.kinematic_fractions[kinematic_slots],
            ]
        )

    def _slot_parameters(self, base: np.ndarray, slots: np.ndarray) -> np.ndarray:
        """Per slot (u, n_x, n_y, offset): its phase fraction and its edge's half-plane."""
        segments, fractions = (
            self._zmp_segments[slots[:, 0]],
            self.exchange.zmp_fractions[slots[:, 0]],
        )
        first = self._plane_offset + segments * EDGES * 3 + slots[:, 1] * 3
        return np.column_stack([fractions, base[first[:, None] + np.arange(3)]]).ravel()

    # --- solve -----------------------------------------------------------------------------
    def solve(
        self,
        command: StepCommand,
        state: GaitState,
        margin: float,
        warm_start: tuple[np.ndarray, ...] | None = None,
        step_duration_bounds: tuple[float, float] | None = None,
        extra_margins: dict[str, float] | None = None,
        initial_guess: np.ndarray | None = None,
    ) -> NlpResult:
        """Solve for (per, yh[, T]) from ``state``; margin [m] is the required smallest ZMP margin.

        extra_margins: per constraint family, an amount every slack must exceed (in the family's
        unit), used to tighten a family when the dense re-check finds a peak between samples.
        initial_guess: (per, yh, T, s) for a cold start (default: per 0.6, yh 40 % of its bound).
        """
        lbg = self.lbg.copy()
        extra = dict(extra_margins or {})
        for name, amount in extra.items():
            lbg[self._family_rows[name]] = amount
        per_low, per_high = self.options.per_bounds
        T = command.step_duration
        t_low, t_high = step_duration_bounds if step_duration_bounds else (T, T)
        if t_high > self.max_step_duration * (1 + 1e-12):
            raise ValueError(
                f"step_duration: {t_high:.3f} s exceeds this NLP's sampling bound "
                f"{self.max_step_duration:.3f} s"
            )
        # In plan mode s is not bounded by the margin: the NLP then finds the best margin even
        # where it is below the required one, and worst_violation says by how much the best gait
        # falls short (instead of wherever the solver stops on an infeasible problem).  Above the
        # margin the optimum is the same, since s is maximised.
        lbx = np.array(
            [per_low, 0.0, t_low, margin if self.mode == "speed" else PLAN_MARGIN_FLOOR]
        )
        ubx = np.array([per_high, self.options.yh_max, t_high, 1.0])
        base = self.parameters(command, state)
        started = time.perf_counter()
        cold = (
            np.array([0.6, 0.4 * self.options.yh_max, t_high, margin])
            if initial_guess is None
            else np.clip(initial_guess, lbx, ubx)
        )
        if warm_start is None:
            x, duals, previous, previous_kinematic = cold, None, None, None
        else:
            # The previous solution and its duals; the slots are picked at this command's lowest
            # margins at that point first (a new command moves the minima), then the previous
            # ones: that saves about one exchange round of a changed command.
            x, duals, previous = (
                np.clip(warm_start[0], lbx, ubx),
                warm_start[1:3],
                self.exchange.zmp_slots_at(warm_start[3]),
            )
            previous_kinematic = (
                self.exchange.kinematic_slots_at(warm_start[4]) if len(warm_start) > 4 else None
            )
        values = self._check(x, command, state, base)
        if warm_start is not None and self.exchange.kinematic_violation(values) > 0.0:
            # The previous answer breaks this command's kinematic limits (a longer stride, say):
            # SQP's first linearisation there can have no feasible step, so start cold unless
            # that is worse.
            cold_values = self._check(cold, command, state, base)
            if self.exchange.kinematic_violation(cold_values) < self.exchange.kinematic_violation(
                values
            ):
                x, duals, values = cold, None, cold_values
        zmp, zmp_rows = self._zmp_family.name, values[self._zmp_family.name]
        blocks = self._slot_blocks  # rows per slot: the ZMP's, the foot loads', the friction's
        slots = self.exchange.select_zmp_slots(self._slot_rows(values, margin, extra), previous)
        kinematic_slots = self.exchange.select_kinematic_slots(values, extra, previous_kinematic)
        if duals is not None:
            duals = (duals[0], self.exchange.moved_duals(duals[1], previous, slots, blocks))
        if self.mode == "plan":
            # s starts at the lowest margin there, so every ZMP row holds at the start: the
            # first linearisation always has a feasible step (from another command's answer the
            # old s is usually above this command's margins).
            x[3] = np.clip(zmp_rows.min() - extra.get(zmp, 0.0), lbx[3], ubx[3])
        if duals is not None:
            duals = self.exchange.active_duals(
                duals,
                x,
                lbx,
                ubx,
                lbg,
                values,
                slots,
                kinematic_slots,
                self._at_slots(values, slots),
            )
        iterations = 0
        for _ in range(self.options.exchange_rounds):
            p = self._round_parameters(base, slots, kinematic_slots)
            start = (x, values, duals, slots)
            solution, stats, count = self.solvers.solve(x, p, lbx, ubx, lbg, self.ubg, duals)
            iterations += count
            solved = np.clip(np.array(solution["x"]).ravel(), lbx, ubx)
            duals = (np.array(solution["lam_x"]).ravel(), np.array(solution["lam_g"]).ravel())
            # The check depends on (per, yh, T) alone: a repeated command's solve stays put.
            if not np.array_equal(solved[:3], x[:3]):
                values = self._check(solved, command, state, base)
            x = solved
            # Done when no checked sample falls below what the slots promised: the ZMP the margin
            # s, a kinematic sample its phase's row.  The slots that broke it move.
            lowest = values[zmp].min() - extra.get(zmp, 0.0)
            zmp_holds = lowest >= x[3] - self.options.exchange_tolerance
            for name in self._slot_names:
                lowest_slack = values[name].min() - extra.get(name, 0.0)
                zmp_holds &= lowest_slack >= -self.options.exchange_tolerance
            kinematics_hold = self.exchange.kinematic_slots_hold(values, kinematic_slots, extra)
            if (zmp_holds and kinematics_hold) or not stats["success"]:
                break
            if not zmp_holds:
                moved = self.exchange.select_zmp_slots(
                    self._slot_rows(values, margin, extra), slots
                )
                duals = (duals[0], self.exchange.moved_duals(duals[1], slots, moved, blocks))
                slots = moved
            if not kinematics_hold:
                kinematic_slots = self.exchange.select_kinematic_slots(
                    values, extra, kinematic_slots
                )
                # Where a kinematic sample the slots missed is out of bounds at the solution, SQP
                # started there can diverge (its first QP step with a fresh Hessian, measured:
                # 18-120 iterations); the round's own start meets the new rows, so start again
                # from there (s at its lowest margin, as at the first round).
                bound = lbg[self._kinematic_first :]  # the kinematic rows' bounds
                if np.any(
                    self.exchange.kinematic_rows(values, kinematic_slots) < bound
                ) and np.all(self.exchange.kinematic_rows(start[1], kinematic_slots) >= bound):
                    x, values, duals = start[0].copy(), start[1], start[2]
                    if duals is not None:
                        duals = (
                            duals[0],
                            self.exchange.moved_duals(duals[1], start[3], slots, blocks),
                        )
                    if self.mode == "plan":
                        x[3] = np.clip(values[zmp].min() - extra.get(zmp, 0.0), lbx[3], ubx[3])
        elapsed = time.perf_counter() - started
        return NlpResult(
            success=bool(stats["success"]),
            status=str(stats["return_status"]),
            per=float(x[0]),
            yh=float(x[1]),
            step_duration=float(x[2]),
            min_margin=float(values[zmp].reshape(-1, EDGES).min(axis=1).min()),
            iterations=iterations,
            solve_time=elapsed,
            warm_start=(
                x,
                duals[0],
                duals[1],
                self.exchange.zmp_slot_fractions(slots),
                self.exchange.kinematic_fractions[kinematic_slots],
            ),
            constraints=values,
        )

    # --- the check (numeric: it needs no derivatives, and symbolic samples would cost memory) --
    def _numeric_segments(self, x: np.ndarray, command: StepCommand, state: GaitState) -> list:
        return cycle_segments(command, state, self.sequence, float(x[0]), float(x[1]), float(x[2]))

    def _check_inputs(self, segments) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """The key points at every sample of the ZMP and the kinematic layouts, each as the
        compiled functions' six inputs (one sample per column)."""
        keys = cycle_keypoints_batch(
            segments, self._check_segments, self._check_fractions, yaw=self.steering
        )
        zmp_count = len(self.zmp_layout)
        return (
            keypoint_columns(*(k[:zmp_count] for k in keys)),
            keypoint_columns(*(k[zmp_count:] for k in keys)),
        )

    def _check(
        self, x: np.ndarray, command: StepCommand, state: GaitState, base: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Every NLP family's slack rows at every sample of its layout for the decision values x,
        sample by sample (the family's rows_per_sample rows each)."""
        segments = self._numeric_segments(x, command, state)
        zmp_inputs, kinematic_inputs = self._check_inputs(segments)
        stacked = self._zmp_batch(*zmp_inputs)[0]
        zmp = stacked[:2]
        first = self._plane_offset
        planes = base[first : first + SEGMENTS_PER_CYCLE * EDGES * 3].reshape(
            SEGMENTS_PER_CYCLE, EDGES, 3
        )
        planes = planes[self._zmp_segments]  # samples x edges x 3
        halfplanes = RowContext(
            self.robot, self.options, (planes[:, :, 0].T, planes[:, :, 1].T, planes[:, :, 2].T)
        )
        values = {self._zmp_family.name: self._zmp_family.rows(zmp, halfplanes).T.ravel()}
        if self._loads:
            distance = values[self._zmp_family.name]
            values[FOOT_LOAD.name] = self._load_rows(distance, planes, segments)
        for family, quantity in zip(self._slot_families, self._slot_quantities(stacked)):
            values[family.name] = family.rows(quantity, self._context).T.ravel()
        outputs = self._kinematics_batch(*(kinematic_inputs[k] for k in self._kinematic_inputs))
        for family, output in zip(self._kinematic_families, outputs):  # kinematics_of's outputs
            values[family.name] = family.rows(output, self._context).T.ravel()
        return values

    def planned_zmp(self, result: NlpResult, command: StepCommand, state: GaitState) -> np.ndarray:
        """The symbolic ZMP at the constraint samples (count x 2) [m] for a solution."""
        zmp_inputs, _ = self._check_inputs(
            self._numeric_segments(result.warm_start[0], command, state)
        )
        return self._zmp_batch(*zmp_inputs)[0][:2].T

    def worst_violation(self, result: NlpResult, margin: float) -> Violation | None:
        """The most violated per-sample row of the NLP's families at a result, or None.  For the
        ZMP the amount is how far [m] the sampled ZMP falls short of ``margin`` (the row: the
        nearest edge), for the foot loads how far it is from where every foot carries its
        share (beyond the exchange tolerance)."""
        worst, worst_units = None, 0.0
        loads = (FOOT_LOAD,) if self._loads else ()
        families = (self._zmp_family, *loads, *self._slot_families, *self._kinematic_families)
        for family in families:
            slack = result.constraints[family.name]
            if family is self._zmp_family or family is FOOT_LOAD:
                edges = slack.reshape(-1, EDGES)
                slack = edges.min(axis=1) - (margin if family is self._zmp_family else 0.0)
                per_sample, layout = 1, self.zmp_layout
            elif family in self._slot_families:
                per_sample, layout = 1, self.zmp_layout
            else:
                per_sample, layout = family.rows_per_sample, self.kinematic_layout
            index = int(np.argmin(slack))
            # The load rows are held at the ZMP's slots, so between them they may fall short by
            # as much as the exchange lets the ZMP fall below its margin.
            tolerance = self.options.exchange_tolerance if family is FOOT_LOAD else 1e-6
            # Families compare by their violation relative to a unit of their own (m, rad, ...).
            if -slack[index] > tolerance and (
                worst is None or -slack[index] / family.violation_unit > worst_units
            ):
                segment, u = layout[index // per_sample]
                row = int(np.argmin(edges[index])) if per_sample == 1 else index % per_sample
                worst = Violation(family.name, segment, u, float(-slack[index]), row)
                worst_units = worst.amount / family.violation_unit
        return worst
