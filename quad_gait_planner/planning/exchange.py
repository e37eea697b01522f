"""The exchange method's working sets: at which check samples the gait NLP's rows sit.

The NLP (``nlp.GaitNlp``) holds its ZMP rows at ``zmp_slots`` (sample, edge) pairs per phase and
aggregates each kinematic family over ``kinematic_slots`` samples per phase; every solve checks
all samples and moves the slots to where the check finds a sample below what they promise.
``ExchangeSets`` chooses those slots from a check's slack rows, tells whether the kinematic
slots hold (the numeric twin of the NLP's soft-minimum rows), and carries slots between duration
classes as phase fractions (another class has another layout of the same phases).

A layout is the list of (segment index, phase fraction u) of an NLP's samples, phase by phase,
the cycle's end last; a phase's samples are consecutive.
"""

from __future__ import annotations

import numpy as np

from ..gait.crawl import PHASES_PER_STEP
from ..model.robot_file import LEG_NAMES
from .constraints import EDGES, ConstraintFamily

SEGMENTS_PER_CYCLE = PHASES_PER_STEP * len(LEG_NAMES)
KINEMATIC_EXCHANGE_TOLERANCE = 1e-6
"""[the family's unit] How far a kinematic sample may fall below its phase's row before the
kinematic slots move."""
ACTIVE_TOLERANCE = 1e-5
"""[m, -] How close to its bound a constraint counts as active for a carried multiplier."""


def sample_count(duration_bound: float, rate: float) -> int:
    """Samples of a phase that lasts at most duration_bound [s] at rate [Hz] (at least 2)."""
    return max(2, int(np.ceil(duration_bound * rate)))


def layout(counts: list[int]) -> list[tuple[int, float]]:
    """(segment index, phase fraction u) of every sample, with counts[0] samples in each step's
    four-feet phase and counts[1] in each swing phase, the cycle's end included."""
    samples = []
    for index in range(SEGMENTS_PER_CYCLE):
        count = counts[0] if index % PHASES_PER_STEP == 0 else counts[1]
        samples += [(index, k / count) for k in range(count)]
    return samples + [(SEGMENTS_PER_CYCLE - 1, 1.0)]


def phase_samples(layout: list[tuple[int, float]]) -> list[np.ndarray]:
    """Per phase, the indices of a layout's samples in it, in order of u (the cycle's end
    sample is the last phase's)."""
    segment = np.array([index for index, _ in layout])
    return [np.flatnonzero(segment == index) for index in range(SEGMENTS_PER_CYCLE)]


def phase_grid(layout: list[tuple[int, float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(each phase's first sample, its sample count, the phases x samples grid of sample
    indices) of a layout: the shorter phases are padded with the index one past the last sample."""
    phases = phase_samples(layout)
    starts = np.array([samples[0] for samples in phases])
    lengths = np.array([len(samples) for samples in phases])
    columns = np.arange(lengths.max())
    return (
        starts,
        lengths,
        np.where(columns[None, :] < lengths[:, None], starts[:, None] + columns, len(layout)),
    )


def _first_distinct(
    codes: np.ndarray, lengths: np.ndarray, count: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per row of candidate codes in order of preference, the first ``count`` distinct ones in
    [0, lengths[row]): (row, code) of each, row-major (a candidate outside is skipped)."""
    codes = np.where((codes >= 0) & (codes < lengths[:, None]), codes, -1)
    order = np.argsort(codes, axis=1, kind="stable")
    ordered = np.take_along_axis(codes, order, axis=1)
    first = np.ones(ordered.shape, bool)
    first[:, 1:] = ordered[:, 1:] != ordered[:, :-1]
    keep = np.zeros(codes.shape, bool)
    np.put_along_axis(keep, order, first & (ordered >= 0), axis=1)
    keep &= np.cumsum(keep, axis=1) <= count
    rows, columns = np.nonzero(keep)
    return rows, codes[rows, columns]


class ExchangeSets:
    """The ZMP and kinematic slots of one NLP's layouts.

    zmp_name: the ZMP family's name; zmp_slots: (sample, edge) pairs per phase; slot_neighbours:
    samples on each side of a phase's lowest margin minimum that get a slot too; kinematic_slots:
    samples per phase (at most the shortest phase's); kinematic_families: the ``SoftMinimum``
    families, in the NLP's order of their rows.  Slack rows come as the NLP's check gives them: per
    family, sample by sample, the family's rows_per_sample rows each.
    """

    def __init__(
        self,
        zmp_layout: list[tuple[int, float]],
        kinematic_layout: list[tuple[int, float]],
        zmp_name: str,
        zmp_slots: int,
        slot_neighbours: int,
        kinematic_slots: int,
        kinematic_families: tuple[ConstraintFamily, ...],
    ):
        self.zmp_name, self.zmp_slots, self.slot_neighbours = zmp_name, zmp_slots, slot_neighbours
        self.kinematic_families = kinematic_families
        self.zmp_phase_samples = phase_samples(zmp_layout)
        self.zmp_phase_starts, self.zmp_phase_lengths, self._zmp_grid = phase_grid(zmp_layout)
        self._zmp_valid = self._zmp_grid < len(zmp_layout)
        self.zmp_fractions = np.array([u for _, u in zmp_layout])
        self.kinematic_phase_starts, self.kinematic_phase_lengths, self._kinematic_grid = (
            phase_grid(kinematic_layout)
        )
        self.kinematic_slots = min(kinematic_slots, int(self.kinematic_phase_lengths.min()))
        self.kinematic_fractions = np.array([u for _, u in kinematic_layout])

    # --- the ZMP slots ------------------------------------------------------------------------
    def select_zmp_slots(self, zmp_rows: np.ndarray, previous: np.ndarray | None) -> np.ndarray:
        """The ZMP slots as (check sample, edge) pairs, zmp_slots per phase: the lowest local
        minima over the phase of each edge's margin, each with slot_neighbours samples on either
        side (so the NLP sees where a minimum moves), then the previous slots (so a binding one
        stays), then the lowest remaining pairs."""
        # Every phase at once: phases x samples x edges, the shorter phases padded with +inf
        # (a 12-phase Python loop of small numpy calls cost ~1.5 ms a call).
        count, grid, valid = self.zmp_slots, self._zmp_grid, self._zmp_valid
        values = np.vstack([zmp_rows.reshape(-1, EDGES), np.full((1, EDGES), np.inf)])[grid]
        phases = grid.shape[0]
        inner = valid[:, :, None].repeat(EDGES, axis=2)
        inner[:, 1:] &= values[:, 1:] <= values[:, :-1]
        inner[:, :-1] &= values[:, :-1] <= values[:, 1:]
        # Candidates as codes sample * EDGES + edge within the phase, in order of preference.
        lowest_minima = np.argsort(
            np.where(inner, values, np.inf).reshape(phases, -1), axis=1, kind="stable"
        )[:, :count]
        is_minimum = np.take_along_axis(inner.reshape(phases, -1), lowest_minima, axis=1)
        sample, edge = np.divmod(lowest_minima, EDGES)
        reach = self.slot_neighbours
        offsets = [0] + [d for r in range(1, reach + 1) for d in (-r, r)]
        neighbours = np.stack([sample + d for d in offsets], axis=2)  # 0, -1, +1, -2, ...
        around = np.where(is_minimum[:, :, None], neighbours * EDGES + edge[:, :, None], -1)
        candidates = [around.reshape(phases, -1)]
        if previous is not None:
            local = previous[:, 0].reshape(phases, count) - self.zmp_phase_starts[:, None]
            candidates.append(local * EDGES + previous[:, 1].reshape(phases, count))
        candidates.append(
            np.argsort(values.reshape(phases, -1), axis=1, kind="stable")[:, : 3 * count]
        )
        rows, codes = _first_distinct(
            np.concatenate(candidates, axis=1), self.zmp_phase_lengths * EDGES, count
        )
        sample, edge = np.divmod(codes, EDGES)
        return np.column_stack([self.zmp_phase_starts[rows] + sample, edge])

    def zmp_slot_fractions(self, slots: np.ndarray) -> np.ndarray:
        """Slots as (u, edge) rows, zmp_slots per phase in phase order: independent of the layout,
        so that a warm start carries over to the NLP of another duration class."""
        return np.column_stack([self.zmp_fractions[slots[:, 0]], slots[:, 1]])

    def zmp_slots_at(self, fractions: np.ndarray) -> np.ndarray:
        """``zmp_slot_fractions`` back to (check sample, edge) pairs: each u's nearest sample."""
        count, slots = self.zmp_slots, []
        for phase, samples in enumerate(self.zmp_phase_samples):
            wanted = fractions[phase * count : (phase + 1) * count]
            nearest = np.argmin(
                np.abs(self.zmp_fractions[samples][None, :] - wanted[:, :1]), axis=1
            )
            slots += zip(samples[nearest], wanted[:, 1].astype(int))
        return np.array(slots, dtype=int)

    @staticmethod
    def moved_duals(
        lam_g: np.ndarray, old: np.ndarray, new: np.ndarray, blocks: int = 1
    ) -> np.ndarray:
        """The constraint duals for ZMP rows moved from slots ``old`` to ``new``: a (sample, edge)
        pair kept keeps its multiplier, a new one starts at 0.  Without this a multiplier stays
        with its row index while the row itself moves, and SQP spends iterations undoing that.
        blocks: rows per slot, one block of len(slots) rows each (the ZMP's, the foot loads')."""
        count, moved = len(new), []
        for block in range(blocks):
            duals = lam_g[block * count : (block + 1) * count]
            kept = {(int(k), int(e)): duals[i] for i, (k, e) in enumerate(old)}
            moved.append(np.array([kept.get((int(k), int(e)), 0.0) for k, e in new]))
        return np.concatenate([*moved, lam_g[blocks * count :]])

    # --- the kinematic slots ------------------------------------------------------------------
    def sample_minima(self, values: dict[str, np.ndarray], extra: dict[str, float]) -> np.ndarray:
        """Per kinematic family, every kinematic sample's smallest slack past the family's bound,
        in the family's violation units (families x samples)."""
        return np.array(
            [
                (
                    values[f.name].reshape(-1, f.rows_per_sample).min(axis=1)
                    - extra.get(f.name, 0.0)
                )
                / f.violation_unit
                for f in self.kinematic_families
            ]
        )

    def select_kinematic_slots(
        self, values: dict[str, np.ndarray], extra: dict[str, float], previous: np.ndarray | None
    ) -> np.ndarray:
        """The kinematic slots (kinematic_slots sample indices per phase, in phase order): each
        family's lowest sample in the phase with its two neighbours, the family nearest its
        bound first, then the previous slots, then the lowest remaining samples."""
        count, grid = self.kinematic_slots, self._kinematic_grid
        minima = self.sample_minima(values, extra)
        padded = np.concatenate([minima, np.full((len(minima), 1), np.inf)], axis=1)[
            :, grid
        ]  # f x phases x n
        lowest = padded.argmin(axis=2).T  # phases x f
        urgency = np.argsort(padded.min(axis=2).T, axis=1, kind="stable")
        lowest = np.take_along_axis(lowest, urgency, axis=1)
        candidates = [np.stack([lowest, lowest - 1, lowest + 1], axis=2).reshape(len(grid), -1)]
        if previous is not None:
            candidates.append(
                previous.reshape(len(grid), -1) - self.kinematic_phase_starts[:, None]
            )
        candidates.append(np.argsort(padded.min(axis=0), axis=1, kind="stable"))
        rows, local = _first_distinct(
            np.concatenate(candidates, axis=1), self.kinematic_phase_lengths, count
        )
        return self.kinematic_phase_starts[rows] + local

    def kinematic_slots_at(self, fractions: np.ndarray) -> np.ndarray:
        """Kinematic slot fractions u (the same count per phase, of this NLP or of another duration
        class's) back to sample indices: each u's nearest sample of its phase."""
        count, slots = len(fractions) // SEGMENTS_PER_CYCLE, []
        for phase, (start, length) in enumerate(
            zip(self.kinematic_phase_starts, self.kinematic_phase_lengths)
        ):
            samples = np.arange(start, start + length)
            wanted = fractions[phase * count : (phase + 1) * count]
            slots.append(
                samples[
                    np.argmin(
                        np.abs(self.kinematic_fractions[samples][None, :] - wanted[:, None]),
                        axis=1,
                    )
                ]
            )
        return np.concatenate(slots)

    def kinematic_rows(
        self, values: dict[str, np.ndarray], kinematic_slots: np.ndarray
    ) -> np.ndarray:
        """The NLP's kinematic rows (per family and phase, its soft minimum over the phase's
        slots, in g's order) from the check's slack rows: the numeric twin of the symbolic rows
        in ``GaitNlp._build``."""
        rows = []
        for family in self.kinematic_families:
            slack = values[family.name].reshape(-1, family.rows_per_sample)[kinematic_slots]
            rows.append(
                family.aggregation.numeric(slack.reshape(SEGMENTS_PER_CYCLE, -1))
            )  # phases x (slots x rows)
        return np.concatenate(rows)

    def kinematic_slots_hold(
        self, values: dict[str, np.ndarray], kinematic_slots: np.ndarray, extra: dict[str, float]
    ) -> bool:
        """Whether no kinematic sample of a phase falls below that phase's soft minimum over its
        slots (the NLP's row), where the row is within a unit (the family's violation_unit) of
        its bound: then every sample meets what the slots promise (farther from the bound, the
        row only has to stay inside that unit)."""
        rows = self.kinematic_rows(values, kinematic_slots)
        for k, family in enumerate(self.kinematic_families):
            bound = extra.get(family.name, 0.0)
            lowest = np.minimum.reduceat(
                values[family.name].reshape(-1, family.rows_per_sample).min(axis=1),
                self.kinematic_phase_starts,
            )
            promised = np.minimum(
                rows[k * SEGMENTS_PER_CYCLE : (k + 1) * SEGMENTS_PER_CYCLE],
                bound + family.violation_unit,
            )
            if np.any(lowest < promised - KINEMATIC_EXCHANGE_TOLERANCE):
                return False
        return True

    def active_duals(
        self,
        duals: tuple[np.ndarray, np.ndarray],
        x: np.ndarray,
        lbx: np.ndarray,
        ubx: np.ndarray,
        lbg: np.ndarray,
        values: dict[str, np.ndarray],
        slots: np.ndarray,
        kinematic_slots: np.ndarray,
        slot_rows: list | tuple = (),
    ) -> tuple[np.ndarray, np.ndarray]:
        """Carried multipliers, with those of the constraints not active at the start x set to 0
        (x, its bounds lbx, ubx and the rows' bounds lbg of the round about to be solved;
        slot_rows: the values at the slots of the NLP's other rows per slot, after the ZMP's).

        CasADi's SQP tests convergence by primal feasibility and stationarity alone, without
        complementarity: started with another solve's multipliers on rows that are no longer
        active here, it can stop at its very start (0 iterations) at a point that is not optimal
        (measured: 17 mm of margin short of the optimum).  A multiplier is kept only where its
        bound or row is within ``ACTIVE_TOLERANCE`` of active at the start point.
        """
        lam_x, lam_g = duals
        at_bound = (x - lbx <= ACTIVE_TOLERANCE) | (ubx - x <= ACTIVE_TOLERANCE)
        zmp = values[self.zmp_name][slots[:, 0] * EDGES + slots[:, 1]] - x[3]
        rows = [zmp, *slot_rows, self.kinematic_rows(values, kinematic_slots)]
        slack = np.concatenate(rows) - lbg
        return np.where(at_bound, lam_x, 0.0), np.where(slack <= ACTIVE_TOLERANCE, lam_g, 0.0)

    def kinematic_violation(self, values: dict[str, np.ndarray]) -> float:
        """The largest violation of a kinematic family's rows, in the family's violation units
        (0 when none is violated)."""
        return max(
            0.0, *(-values[f.name].min() / f.violation_unit for f in self.kinematic_families)
        )
