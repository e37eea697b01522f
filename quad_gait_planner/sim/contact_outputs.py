"""The contact outputs of consecutive plant steps, from the contact forces the dynamics solved:
each foot's force, the centre of pressure and the slip events (friction-cone onsets).

Nothing here feeds back into the dynamics, so the simulator computes it once per run of
steps, vectorised, instead of at every step.

Frames and units: forces [N] in world axes, ground on robot; anchors and the centre of
pressure [m] (world x, y); time [s].  Legs in ``LEG_NAMES`` order; a set of legs is a bitmask
(bit i: leg i).
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

import numpy as np

from .events import EventKind, PlantEvent


class ContactOutputs(NamedTuple):
    """contact_force [N] (K x 4 x 3, world): zero for legs not solved with; cop [m] (K x 2):
    nan without normal force; slips: [(step index, slip event)] in step and then leg order;
    slipping (4 bool): the contacts outside the friction cone after the last step."""

    contact_force: np.ndarray
    cop: np.ndarray
    slips: list[tuple[int, PlantEvent]]
    slipping: list[bool]


def contact_outputs(
    times: Sequence[float],
    solved: Sequence[int],
    flat: Sequence[float],
    anchors: np.ndarray,
    slipping: list[bool],
    mu: float,
    slip_force: float,
) -> ContactOutputs:
    """The contact outputs of K consecutive steps.

    times (K) [s]: the steps' ends; solved (K): each step's mask of solved contact legs;
    flat [N]: their forces, step after step (3 per solved leg, legs in ascending order);
    anchors (K x 4 x 2) [m]: the contact anchors (x, y) during each step (a solved leg's
    anchor does not change within its step); slipping (4 bool): the contacts outside the
    friction cone before the first step (a slip is reported at its onset only).  A contact
    slips when |f_t| > mu f_n + slip_force [N].  The centre-of-pressure sums run leg by leg
    from 0.0, as a loop over the contact legs would add them (the absent legs add exact zeros).
    """
    count = len(solved)
    masks = np.asarray(solved, dtype=np.int64).reshape(count)
    inset = ((masks[:, None] >> np.arange(4)) & 1) == 1
    values = np.asarray(flat, dtype=float)
    width = 3 * inset.sum(axis=1)
    first = np.cumsum(width) - width  # where each step's forces start in ``values``
    forces = np.zeros((count, 12))
    for mask in np.unique(masks).tolist():
        if mask:
            rows = np.flatnonzero(masks == mask)
            index = [3 * leg + i for leg in range(4) if mask >> leg & 1 for i in range(3)]
            forces[rows[:, None], index] = values[first[rows][:, None] + np.arange(len(index))]
    forces = forces.reshape(count, 4, 3)
    fx, fy, fz = forces[:, :, 0], forces[:, :, 1], forces[:, :, 2]
    anchors = np.asarray(anchors, dtype=float).reshape(count, 4, 2)
    total, moment_x, moment_y = np.zeros(count), np.zeros(count), np.zeros(count)
    for leg in range(4):
        total = total + fz[:, leg]
        moment_x = moment_x + fz[:, leg] * anchors[:, leg, 0]
        moment_y = moment_y + fz[:, leg] * anchors[:, leg, 1]
    cop = np.full((count, 2), math.nan)
    valid = (masks != 0) & (total > 0.0)
    cop[valid, 0] = moment_x[valid] / total[valid]
    cop[valid, 1] = moment_y[valid] / total[valid]

    # A leg not solved with is free or was released in its step: not slipping after it.
    bound = mu * fz + slip_force
    outside = inset & (fx * fx + fy * fy > bound * bound)
    before = np.vstack([np.array(slipping, dtype=bool)[None], outside[:-1]])
    slips = []
    for k, leg in zip(*(rows.tolist() for rows in np.nonzero(outside & ~before))):
        x, y, z = forces[k, leg].tolist()
        tangential = math.hypot(x, y)
        slips.append(
            (
                k,
                PlantEvent(
                    EventKind.SLIP,
                    times[k],
                    leg,
                    f"|f_t| = {tangential:.4g} N > mu f_n = {mu * z:.4g} N",
                    tangential / z if z > 0.0 else math.inf,
                ),
            )
        )
    return ContactOutputs(forces, cop, slips, outside[-1].tolist() if count else slipping)
