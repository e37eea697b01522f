"""Warm starts remembered by command: each solve starts from the best answer planned so far.

The gait NLP's solution (per, yh) depends mostly on the command (length, height, step duration)
and little on the start state, which changes from cycle to cycle.  Starting SQP from the last
plan's answer costs 4-7 iterations when the command changed and 0-2 when it did not, so:

- a command planned before starts from its own answer from the remembered start state nearest
  to this one (the answer can move between local optima with the start state: 0.2 m, 0.06 m,
  0.045 m/s gives per 0.59 after a 0.18 m stride and 0.55 after its own), with its duals and
  ZMP rows;
- a new command starts from the nearest remembered command's answer, nearest in stride length
  and step duration (relative differences), the swing height only breaking ties: the answer
  follows the body's motion, which length and duration set, and hardly the swing foot's height.

Data only: the caller keeps one memory per robot and sequence and passes the warm start to
``Planner.plan``.  The most recently planned ``capacity`` commands are kept, each with its
answers from up to ``starts_per_command`` start states (``planner.relative_start``).
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any, Optional

import numpy as np

from ..gait.crawl import StepCommand

FEATURE_WEIGHTS = np.array([1.0, 0.01, 1.0])
"""Weights of the relative differences in (length, height, step duration) for the nearest
remembered command."""


def _features(command: StepCommand) -> np.ndarray:
    return np.array([command.length, command.height, command.step_duration])


class WarmStartMemory:
    """The warm starts of the last ``capacity`` distinct commands planned."""

    def __init__(self, capacity: int = 64, starts_per_command: int = 8):
        if capacity < 1:
            raise ValueError(f"capacity: must be at least 1, got {capacity}")
        if starts_per_command < 1:
            raise ValueError(f"starts_per_command: must be at least 1, got {starts_per_command}")
        self.capacity, self.starts_per_command = capacity, starts_per_command
        # Per command (the most recent last), its answers by start state (the most recent last).
        self._by_start: OrderedDict[tuple[float, float, float], OrderedDict[tuple, Any]] = (
            OrderedDict()
        )

    def __len__(self) -> int:
        return len(self._by_start)

    def remember(self, command: StepCommand, warm_start: Any, start: tuple = ()) -> None:
        """Keep a successful plan's warm start for its command and start state (a tuple of
        numbers, ``planner.relative_start``), replacing an older one for the same pair."""
        key = tuple(_features(command))
        starts = self._by_start.setdefault(key, OrderedDict())
        starts[start] = warm_start
        starts.move_to_end(start)
        if len(starts) > self.starts_per_command:
            starts.popitem(last=False)
        self._by_start.move_to_end(key)
        if len(self._by_start) > self.capacity:
            self._by_start.popitem(last=False)

    def for_command(self, command: StepCommand, start: tuple = ()) -> Optional[Any]:
        """The warm start for a command from a start state (None while nothing is remembered,
        and for a command that the planner will reject anyway: a field not a positive finite
        number)."""
        try:
            fields = np.array([command.length, command.height, command.speed], dtype=float)
        except (TypeError, ValueError):
            return None
        if not self._by_start or not np.all(np.isfinite(fields) & (fields > 0.0)):
            return None
        wanted = _features(command)
        keys = np.array(list(self._by_start))
        # Relative differences: the fields' scales differ by 10-100x.
        distance = np.sum(FEATURE_WEIGHTS * ((keys - wanted) / wanted) ** 2, axis=1)
        starts = self._by_start[tuple(keys[int(np.argmin(distance))])]
        if distance.min() == 0.0:
            return self._nearest_start(starts, start)
        return next(reversed(starts.values()))  # the nearest command's latest answer

    @staticmethod
    def _nearest_start(starts: OrderedDict, start: tuple) -> Any:
        """The answer from the remembered start state nearest to ``start`` (Euclidean, in SI
        units), the most recent one among equals or when the starts cannot be compared."""
        comparable = [(k, v) for k, v in starts.items() if len(k) == len(start)]
        if not comparable:
            return next(reversed(starts.values()))
        distances = [float(np.sum((np.asarray(k) - start) ** 2)) for k, _ in comparable]
        best = min(distances)
        return [v for (_, v), d in zip(comparable, distances) if d == best][-1]
