"""The dense re-check of a planned cycle: the cycle at the re-check rate (1 kHz by default)
through the compiled symbolic model the NLP uses, and the first constraint family whose rows fall
below zero between the NLP's samples.

``Planner.plan`` re-checks every solution with it (and tightens the NLP by what it finds) and
takes the plan's samples, motion and trajectory points from its cycle; ``Planner.evaluate`` gives
the cycle of any (per, yh).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import pinocchio as pin

from ..gait.crawl import (
    GaitState,
    SampledCycle,
    StepCommand,
    cycle_segments,
    keypoint_columns,
    sample_cycle,
    steers,
)
from ..gait.foot_loads import required_distances
from ..gait.motion import WholeBodyMotion, yawed_base
from ..model.kinematics import LegGeometry, UnreachableError
from ..model.robot_file import LEG_NAMES
from ..model.robot_model import RobotModel
from .batch_eval import BatchFunction
from .codegen import compiled
from .constraints import ConstraintFamily, RowContext
from .nlp import NlpOptions
from .symbolic_model import keypoint_function

KEPT_BUFFER_SAMPLES = 3_000
"""The re-check keeps its evaluation buffers for chunks of at most this many samples (a 4 s
cycle's 4,001 samples at 1 kHz make two chunks); a longer cycle's, tens of MB for steps of
several seconds, are freed after its evaluation (``BatchFunction(max_kept_samples=...)``)."""
KNEE_REACH_COLUMNS = [k for k in range(12) if k % 3]
"""Columns of the 12 reach residuals (3 per leg) that bound the knee: outer and inner reach."""


@dataclass(frozen=True)
class DenseCycle:
    """A cycle evaluated densely: samples, the 12 joints' angles, rates and accelerations
    (N x 12 each) [rad, rad/s, rad/s^2], exact ZMP (N x 2) [m], its margin (N) [m], reach
    residuals (N x 12), every constraint family's quantity by name (N x its rows), the largest
    share of the vertical force every stance foot can carry (N) [-] and how far [m] the ZMP is
    inside where every foot carries ``min_foot_load`` (N; negative: short of it)."""

    samples: SampledCycle
    joints: np.ndarray
    rates: np.ndarray
    accelerations: np.ndarray
    zmp: np.ndarray
    margin: np.ndarray
    reach: np.ndarray
    quantities: dict[str, np.ndarray]
    load_share: np.ndarray
    load_slack: np.ndarray

    def motion(self, robot: RobotModel, rows: Any = slice(None)) -> WholeBodyMotion:
        """The whole-body motion (floating base at the body key point, level, turned by the
        body's yaw) at samples ``rows``."""
        samples, model = self.samples, robot.model
        count = len(samples.time[rows])
        q = np.tile(pin.neutral(model), (count, 1))
        v, a = np.zeros((count, model.nv)), np.zeros((count, model.nv))
        if samples.body_yaw is not None and np.any(samples.body_yaw != 0.0):
            q[:, :7], v[:, :6], a[:, :6] = yawed_base(
                samples.body_position[rows],
                samples.body_velocity[rows],
                samples.body_acceleration[rows],
                samples.body_yaw[rows],
            )
        else:
            q[:, :3], v[:, :3] = samples.body_position[rows], samples.body_velocity[rows]
            a[:, :3] = samples.body_acceleration[rows]
        joint_q, joint_v = robot.joint_q_indices(), robot.joint_v_indices()
        q[:, joint_q], v[:, joint_v] = self.joints[rows], self.rates[rows]
        a[:, joint_v] = self.accelerations[rows]
        return WholeBodyMotion(samples.time[rows], q, v, a)


class DenseRecheck:
    """The dense re-check of one robot's cycles in one sequence, for the constraint families of
    ``options.families`` (the ZMP's first)."""

    def __init__(
        self,
        robot: RobotModel,
        geometries: tuple[LegGeometry, ...],
        sequence: str,
        options: NlpOptions,
    ):
        options = options.for_robot(robot)
        self.robot, self.sequence, self.families = robot, sequence, options.families
        self.min_foot_load = options.min_foot_load
        self._zmp_family = options.families[0]
        self._context = RowContext(robot, options)
        self._geometries = geometries
        # The dense re-check evaluates the same symbolic model as the NLP, compiled; the steering
        # cycles' (with the body's yaw) is built at the first of them.
        self._models: dict[bool, tuple[BatchFunction, dict[str, int]]] = {}
        self._model(False)

    def _model(self, yawed: bool) -> tuple[BatchFunction, dict[str, int]]:
        if yawed not in self._models:
            distinct, outputs = _distinct_outputs(
                keypoint_function(self.robot, self._geometries, self.families, yawed)
            )
            self._models[yawed] = (
                BatchFunction(
                    compiled(distinct, directions=()), max_kept_samples=KEPT_BUFFER_SAMPLES
                ),
                outputs,
            )
        return self._models[yawed]

    def unkept_buffers(self) -> int:
        """How many evaluations so far used buffers that were freed afterwards (long cycles)."""
        return sum(function.unkept for function, _ in self._models.values())

    def cycle(
        self, command: StepCommand, state: GaitState, per: float, yh: float, rate: float
    ) -> DenseCycle:
        """The numeric cycle at ``rate`` [Hz] through the compiled symbolic model."""
        sampled = sample_cycle(
            cycle_segments(command, state, self.sequence, per, yh), state.time, rate
        )
        count = len(sampled.time)
        yawed = steers(command, state)
        inputs = keypoint_columns(*sampled.keypoints(), sampled.body_yaw if yawed else None)
        function, names = self._model(yawed)
        distinct = [out.T for out in function(*inputs)]
        outputs = {name: distinct[k] for name, k in names.items()}
        zmp, joints, reach = (
            outputs[self._zmp_family.name],
            outputs["joints"],
            outputs["reach_residuals"],
        )
        unreachable = ~np.all(reach[:, KNEE_REACH_COLUMNS] >= -1e-9, axis=1) | ~np.isfinite(
            zmp
        ).all(axis=1)
        if unreachable.any():
            sample = int(np.argmax(unreachable))
            legs = [
                LEG_NAMES[leg]
                for leg in range(4)
                if not np.all(reach[sample, 3 * leg + 1 : 3 * leg + 3] >= -1e-9)
            ]
            raise UnreachableError(
                f"t = {sampled.time[sample]:.3f} s: foot of leg {', '.join(legs) or '?'} "
                f"out of reach (per {per:.3f}, yh {yh:.4f} m)"
            )
        margin, share, slack = np.empty(count), np.empty(count), np.empty(count)
        # One polygon per phase and stance set (the cycle's last sample has its foot down again):
        # the samples are in time order, so each is one run of consecutive samples.
        keys = np.column_stack(
            [sampled.step, sampled.phase, sampled.stance @ (1 << np.arange(len(LEG_NAMES)))]
        )
        starts = np.append(0, np.flatnonzero(np.any(keys[1:] != keys[:-1], axis=1)) + 1)
        for start, stop in zip(starts, np.append(starts[1:], count)):
            margin[start:stop] = sampled.support_polygon(int(start)).signed_distance(
                zmp[start:stop]
            )
            feet = sampled.foot_position[start][sampled.stance[start]][:, :2]
            normals, offsets, per_share = required_distances(feet, 1.0)
            inside = zmp[start:stop] @ normals.T - offsets
            share[start:stop] = np.min(inside / per_share, axis=1)
            slack[start:stop] = np.min(inside - self.min_foot_load * per_share, axis=1)
        return DenseCycle(
            sampled,
            joints,
            outputs["joint_velocities"],
            outputs["joint_accelerations"],
            zmp,
            margin,
            reach,
            {family.name: outputs[family.name] for family in self.families},
            share,
            slack,
        )

    def violation(self, dense: DenseCycle) -> tuple[ConstraintFamily, float, str] | None:
        """The first family after the ZMP (whose re-check is the margin) with a slack row below
        -1e-6 at a dense sample, in the families' order, as (family, its worst violation [the
        family's unit], description), or None."""
        for family in self.families[1:]:
            slack = family.rows(dense.quantities[family.name].T, self._context).T  # samples x rows
            sample, row = divmod(int(np.argmin(slack)), slack.shape[1])
            amount = float(-slack[sample, row])
            if amount > 1e-6:
                return (
                    family,
                    amount,
                    (
                        f"{family.describe(self.robot, row, amount)} at "
                        f"t = {dense.samples.time[sample]:.3f} s"
                    ),
                )
        return None


def _distinct_outputs(function: ca.Function) -> tuple[ca.Function, dict[str, int]]:
    """``function`` without the outputs that repeat an earlier one (a family's quantity that is
    one of the model's outputs, as the joint limits' joints are), and which of its outputs holds
    each name's.  At 1 kHz the copies of repeated outputs out of the batch cost ~0.9 ms a plan
    (28 rows x 4,001 samples, measured paired against the plan without them)."""
    symbols = function.sx_in()
    kept: list[ca.SX] = []
    where: dict[str, int] = {}
    for name, expression in zip(function.name_out(), function.call(symbols)):
        same = [
            k
            for k, other in enumerate(kept)
            if other.shape == expression.shape and ca.is_equal(other, expression, 0)
        ]
        if not same:
            kept.append(expression)
        where[name] = same[0] if same else len(kept) - 1
    return (
        ca.Function(
            function.name(), symbols, kept, function.name_in(), [f"o{k}" for k in range(len(kept))]
        ),
        where,
    )
