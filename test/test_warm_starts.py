"""WarmStartMemory: which remembered answer a command's solve starts from."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quad_gait_planner.gait.crawl import GaitState, StepCommand
from quad_gait_planner.planning.planner import relative_start
from quad_gait_planner.planning.warm_starts import WarmStartMemory

from planning_fixtures import planner_for


def _answer(per: float, yh: float, tag: str) -> tuple:
    """A warm start shaped like the NLP's: (x, lam_x, lam_g, slots); tag marks its duals."""
    return (np.array([per, yh, 1.0, 0.05]), np.zeros(4), tag, np.zeros((2, 2)))


def _affine(command: StepCommand) -> tuple[float, float]:
    """An answer that differs from command to command."""
    return (
        0.2 + 2.0 * command.length - 1.0 * command.height + 0.1 * command.step_duration,
        0.05 + 0.3 * command.length + 0.2 * command.height - 0.01 * command.step_duration,
    )


GRID = [
    StepCommand(length, height, speed)
    for length in (0.18, 0.2)
    for height in (0.04, 0.06)
    for speed in (0.045, 0.05)
]


def _nearest(command: StepCommand) -> StepCommand:
    """The grid command of the smallest relative distance in (length, step duration), the height
    weighted 1 / 100."""

    def distance(other: StepCommand) -> float:
        return sum(
            w * ((a - b) / b) ** 2
            for w, a, b in zip(
                (1.0, 0.01, 1.0),
                (other.length, other.height, other.step_duration),
                (command.length, command.height, command.step_duration),
            )
        )

    return min(GRID, key=distance)


def _filled() -> WarmStartMemory:
    memory = WarmStartMemory()
    for command in GRID:
        memory.remember(command, _answer(*_affine(command), tag=f"{command}"))
    return memory


def test_nothing_remembered_or_a_bad_command_gives_no_warm_start() -> None:
    assert WarmStartMemory().for_command(StepCommand(0.2, 0.05, 0.05)) is None
    memory = _filled()
    for bad in (
        StepCommand(math.nan, 0.05, 0.05),
        StepCommand(0.2, -0.05, 0.05),
        StepCommand(0.2, 0.05, 0.0),
        StepCommand(0.2, math.inf, 0.05),
    ):
        assert memory.for_command(bad) is None


def test_a_command_planned_before_starts_from_its_own_answer() -> None:
    memory = _filled()
    for command in GRID:
        assert memory.for_command(command)[2] == f"{command}"
    newer = _answer(0.5, 0.1, "newer")
    memory.remember(GRID[0], newer)
    assert memory.for_command(GRID[0]) is newer
    assert len(memory) == len(GRID)


def test_a_new_command_starts_from_the_nearest_answer_in_length_and_duration() -> None:
    memory = _filled()
    for command in (
        StepCommand(0.19, 0.05, 0.047),
        StepCommand(0.25, 0.05, 0.05),
        StepCommand(0.18, 0.09, 0.04),
    ):
        start = memory.for_command(command)
        assert start[2] == f"{_nearest(command)}"
        np.testing.assert_array_equal(start[0][:2], _affine(_nearest(command)))  # as remembered


def test_the_swing_height_only_breaks_ties() -> None:
    """A command nearer one remembered command in height and another in stride length starts
    from the one of the nearer stride: the answer follows the length."""
    memory = WarmStartMemory()
    memory.remember(StepCommand(0.2, 0.05, 0.05), _answer(0.58, 0.11, "same height"))
    memory.remember(
        StepCommand(0.18, 0.03, 0.045), _answer(0.70, 0.13, "same length and duration")
    )
    assert memory.for_command(StepCommand(0.18, 0.05, 0.045))[2] == "same length and duration"
    memory.remember(StepCommand(0.18, 0.06, 0.045), _answer(0.70, 0.13, "nearer height"))
    assert memory.for_command(StepCommand(0.18, 0.05, 0.045))[2] == "nearer height"


def test_capacity_keeps_the_most_recent_commands() -> None:
    memory = WarmStartMemory(capacity=2)
    for k, command in enumerate(GRID[:3]):
        memory.remember(command, _answer(0.5, 0.1, f"{k}"))
    assert len(memory) == 2
    assert memory.for_command(GRID[0])[2] != "0"  # the oldest was dropped
    with pytest.raises(ValueError, match="capacity"):
        WarmStartMemory(capacity=0)


def test_a_command_starts_from_its_answer_from_the_nearest_start_state() -> None:
    memory = WarmStartMemory(starts_per_command=2)
    command = GRID[0]
    memory.remember(command, _answer(0.5, 0.1, "a"), start=(0.0, 0.0))
    memory.remember(command, _answer(0.6, 0.1, "b"), start=(1.0, 1.0))
    assert memory.for_command(command, (0.1, 0.0))[2] == "a"
    assert memory.for_command(command, (0.9, 1.0))[2] == "b"
    assert memory.for_command(command)[2] == "b"  # no start given: the latest answer
    assert len(memory) == 1  # commands, not answers, are counted
    memory.remember(command, _answer(0.7, 0.1, "c"), start=(5.0, 5.0))
    assert memory.for_command(command, (0.0, 0.0))[2] == "b"  # "a", the oldest start, was dropped
    with pytest.raises(ValueError, match="starts_per_command"):
        WarmStartMemory(starts_per_command=0)


def test_a_command_again_from_a_start_state_it_was_planned_from_needs_no_iteration() -> None:
    """Against the planner: after the same command from another start state, the memory gives
    the answer from this start state, which the solve confirms without an SQP iteration."""
    planner = planner_for("default")
    command, other = StepCommand(0.2, 0.06, 0.045), StepCommand(0.18, 0.05, 0.05)
    memory, state = WarmStartMemory(), GaitState.standing(planner.robot)
    plans = {}
    for planned in (command, other, command):
        plan = planner.plan(planned, state, memory.for_command(planned, relative_start(state)))
        assert plan.success, plan.reason
        memory.remember(planned, plan.warm_start, relative_start(state))
        plans.setdefault(planned, []).append((state, plan))
        state = plan.end_state
    (first_start, first), (second_start, second) = plans[command]
    assert relative_start(first_start) != relative_start(second_start)
    again = planner.plan(
        command, first_start, memory.for_command(command, relative_start(first_start))
    )
    assert again.iterations == 0
    assert (again.per, again.yh, again.recheck_margin) == pytest.approx(
        (first.per, first.yh, first.recheck_margin), abs=1e-9
    )


def test_planning_from_the_memory_reaches_the_cold_solution() -> None:
    """Against the planner: a command revisited after another one starts from its own answer,
    takes no more SQP iterations than from the other command's answer, and reaches the cold
    solve's gait.  (Before multipliers were checked for complementarity, this start stopped at
    0 iterations, 11 mm of margin short of the optimum.)"""
    planner = planner_for("default")
    first, other = StepCommand(0.2, 0.05, 0.05), StepCommand(0.18, 0.05, 0.05)
    memory = WarmStartMemory()
    state = GaitState.standing(planner.robot)
    for command in (first, other):
        plan = planner.plan(command, state, memory.for_command(command))
        assert plan.success, plan.reason
        memory.remember(plan.command, plan.warm_start)
        state = plan.end_state
    again = planner.plan(first, state, memory.for_command(first))
    from_other = planner.plan(first, state, plan.warm_start)
    cold = planner.plan(first, state)
    assert again.success and from_other.success and cold.success
    assert again.iterations <= from_other.iterations
    for warm in (again, from_other):
        assert warm.per == pytest.approx(cold.per, abs=1e-5)
        assert warm.yh == pytest.approx(cold.yh, abs=1e-6)
        assert warm.recheck_margin == pytest.approx(cold.recheck_margin, abs=1e-7)
