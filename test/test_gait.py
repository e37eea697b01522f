"""The crawl gait (paper sections 3 and 4-3): C2 key-point curves, step timing, swing order,
lateral shifts, the table-2 parameters, sampling and the symbolic (CasADi) construction.

Numeric checks only; no NLP is built here.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from quad_gait_planner.gait.crawl import (
    PHASES_PER_STEP,
    SEQUENCES,
    GaitState,
    StepCommand,
    cycle_segments,
    end_state,
    gait_parameters,
    leg_side,
    sample_cycle,
    cycle_keypoints_batch,
)
from quad_gait_planner.model.robot_file import LEG_NAMES
from quad_gait_planner.gait.support_polygon import SupportPolygon

TOL = 1e-9
KEY_NAMES = (
    "body position",
    "body velocity",
    "body acceleration",
    "foot positions",
    "foot velocities",
    "foot accelerations",
)
COMMANDS = (
    StepCommand(0.2, 0.05, 0.05),
    StepCommand(0.12, 0.03, 0.08),
    StepCommand(0.22, 0.06, 0.02),
)
PARAMETERS = ((0.1, 0.0), (0.6, 0.05), (0.9, 0.11))  # (per, yh [m])


def _array(value) -> np.ndarray:
    return np.array(value, dtype=float)


def assert_keys_equal(left, right, tol: float = TOL, where: str = "") -> None:
    """Two keypoints() tuples equal entry by entry to ``tol``."""
    for name, a, b in zip(KEY_NAMES, left, right):
        np.testing.assert_allclose(
            _array(a), _array(b), rtol=0.0, atol=tol, err_msg=f"{where}: {name}"
        )


@pytest.fixture(scope="module", params=("default", "solo12"))
def start(request) -> GaitState:
    """Each robot's standing state."""
    return GaitState.standing(request.getfixturevalue(f"{request.param}_robot"))


@pytest.fixture(scope="module")
def moving(default_robot) -> GaitState:
    """A state mid-walk: after one cycle of sequence B, so the body moves and sits off-centre."""
    return end_state(COMMANDS[0], GaitState.standing(default_robot), "B", 0.55, 0.07)


# --- structure and timing --------------------------------------------------------------------
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: f"L{c.length}-V{c.speed}")
def test_step_timing(start, sequence, command) -> None:
    per, yh = 0.35, 0.04
    T = command.step_duration
    assert T == pytest.approx(command.length / (4.0 * command.speed), rel=1e-15)
    segments = cycle_segments(command, start, sequence, per, yh)
    assert len(segments) == 4 * PHASES_PER_STEP
    durations = np.array([float(s.duration) for s in segments])
    starts = np.array([float(s.start) for s in segments])
    np.testing.assert_allclose(
        starts, np.concatenate([[0.0], np.cumsum(durations)[:-1]]), atol=1e-12
    )
    np.testing.assert_allclose(durations.reshape(4, 3).sum(axis=1), T, atol=1e-12)
    np.testing.assert_allclose(durations[0::3], per * T, atol=1e-12)
    np.testing.assert_allclose(durations[1::3], (1 - per) * T / 2, atol=1e-12)
    np.testing.assert_allclose(durations[2::3], (1 - per) * T / 2, atol=1e-12)
    assert [(s.step, s.phase) for s in segments] == [(k, p) for k in range(4) for p in (1, 2, 3)]
    assert end_state(command, start, sequence, per, yh).time == pytest.approx(start.time + 4 * T)


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
def test_swing_order_follows_the_sequence(start, sequence) -> None:
    """One swing per step, in phases 2 and 3, in the documented order; phase 1 has four feet
    down."""
    segments = cycle_segments(COMMANDS[0], start, sequence, 0.5, 0.05)
    order = []
    for step in range(4):
        phase1, phase2, phase3 = segments[3 * step : 3 * step + 3]
        assert phase1.swing_leg is None and phase1.stance_legs() == (0, 1, 2, 3)
        assert phase2.swing_leg == phase3.swing_leg is not None
        assert len(phase2.stance_legs()) == 3
        order.append(LEG_NAMES[phase2.swing_leg])
    assert tuple(order) == SEQUENCES[sequence]
    assert sorted(order) == sorted(LEG_NAMES)  # every leg exactly once per cycle


def test_documented_sequences() -> None:
    assert SEQUENCES["B"] == ("lh", "lf", "rh", "rf")  # the paper's choice: same-side pairs
    assert SEQUENCES["A"] == ("lf", "rf", "lh", "rh")
    assert SEQUENCES["C"] == ("lh", "rf", "rh", "lf")
    with pytest.raises(ValueError, match="sequence"):
        cycle_segments(
            COMMANDS[0],
            GaitState(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros((4, 3))),
            "D",
            0.5,
            0.05,
        )


# --- C2 continuity -----------------------------------------------------------------------------
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("per, yh", PARAMETERS)
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: f"L{c.length}-V{c.speed}")
def test_c2_at_every_phase_boundary(start, moving, sequence, per, yh, command) -> None:
    for state in (start, moving):
        segments = cycle_segments(command, state, sequence, per, yh)
        for left, right in zip(segments[:-1], segments[1:]):
            assert_keys_equal(
                left.keypoints(1.0),
                right.keypoints(0.0),
                where=f"step {left.step} phase {left.phase} -> {right.phase}",
            )


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("per, yh", PARAMETERS)
def test_c2_across_the_seam_of_two_cycles(start, sequence, per, yh) -> None:
    """end_state of cycle 1 starts cycle 2: same command, and a different length and speed."""
    first = COMMANDS[0]
    for second, (per2, yh2) in (
        (first, (per, yh)),
        (COMMANDS[1], (0.45, 0.08)),
        (COMMANDS[2], (per, yh)),
    ):
        segments1 = cycle_segments(first, start, sequence, per, yh)
        state = end_state(first, start, sequence, per, yh)
        segments2 = cycle_segments(second, state, sequence, per2, yh2)
        end, begin = segments1[-1].keypoints(1.0), segments2[0].keypoints(0.0)
        assert_keys_equal(end, begin, where=f"seam to {second}")
        # The state itself is the end of cycle 1: feet on the ground, advanced by the stride.
        np.testing.assert_allclose(state.body_position, end[0], atol=TOL)
        np.testing.assert_allclose(state.body_velocity, end[1], atol=TOL)
        np.testing.assert_allclose(state.body_acceleration, end[2], atol=TOL)
        np.testing.assert_allclose(state.feet, end[3], atol=TOL)
        np.testing.assert_allclose(state.feet, start.feet + [first.length, 0.0, 0.0], atol=TOL)
        # The body moves on at the first command's speed, level, with no lateral motion.
        np.testing.assert_allclose(state.body_velocity, [first.speed, 0.0, 0.0], atol=TOL)
        np.testing.assert_allclose(state.body_acceleration, 0.0, atol=TOL)


def test_c2_holds_for_a_start_state_with_velocity_and_acceleration(start) -> None:
    """A state that is not a phase boundary of this gait (arbitrary rates) still joins C2."""
    state = GaitState(
        start.body_position + [0.3, 0.01, 0.0],
        np.array([0.04, -0.01, 0.0]),
        np.array([0.2, 0.1, 0.0]),
        start.feet + [0.3, 0.0, 0.0],
        time=7.0,
    )
    segments = cycle_segments(COMMANDS[0], state, "B", 0.5, 0.05)
    body_p, body_v, body_a, feet_p, _, _ = segments[0].keypoints(0.0)
    np.testing.assert_allclose(_array(body_p), state.body_position, atol=TOL)
    np.testing.assert_allclose(_array(body_v), state.body_velocity, atol=TOL)
    np.testing.assert_allclose(_array(body_a), state.body_acceleration, atol=TOL)
    np.testing.assert_allclose(_array(feet_p), state.feet, atol=TOL)


# --- swing and stance feet ----------------------------------------------------------------------
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("per, yh", PARAMETERS)
def test_swing_foot_lifts_off_and_lands_without_impact(start, sequence, per, yh) -> None:
    command = COMMANDS[0]
    segments = cycle_segments(command, start, sequence, per, yh)
    for step in range(4):
        lift, land = segments[3 * step + 1], segments[3 * step + 2]
        leg = lift.swing_leg
        lifted = _array(lift.keypoints(0.0)[3][leg])
        _, _, _, feet_p, feet_v, feet_a = land.keypoints(1.0)
        np.testing.assert_allclose(_array(feet_v[leg]), 0.0, atol=TOL)
        np.testing.assert_allclose(_array(feet_a[leg]), 0.0, atol=TOL)
        np.testing.assert_allclose(
            _array(feet_p[leg]), lifted + [command.length, 0.0, 0.0], atol=TOL
        )
        _, _, _, _, lift_v, lift_a = lift.keypoints(0.0)
        np.testing.assert_allclose(_array(lift_v[leg]), 0.0, atol=TOL)
        np.testing.assert_allclose(_array(lift_a[leg]), 0.0, atol=TOL)
        assert lifted[2] == pytest.approx(0.0, abs=TOL)


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
def test_stance_feet_do_not_move_and_every_foot_advances_one_stride(start, sequence) -> None:
    command, per, yh = COMMANDS[0], 0.6, 0.05
    sampled = sample_cycle(cycle_segments(command, start, sequence, per, yh), 0.0, 1000.0)
    for leg, name in enumerate(LEG_NAMES):
        down = sampled.stance[:, leg]
        # Exactly zero on the ground; the landing sample (the cycle's end) to rounding.
        np.testing.assert_allclose(sampled.foot_velocity[down, leg], 0.0, atol=1e-12)
        np.testing.assert_allclose(sampled.foot_acceleration[down, leg], 0.0, atol=1e-9)
        swing_step = SEQUENCES[sequence].index(name)
        before = down & (sampled.step < swing_step)
        after = down & (sampled.step > swing_step)
        np.testing.assert_allclose(
            sampled.foot_position[before, leg],
            np.tile(start.feet[leg], (before.sum(), 1)),
            atol=TOL,
        )
        np.testing.assert_allclose(
            sampled.foot_position[after, leg],
            np.tile(start.feet[leg] + [command.length, 0, 0], (after.sum(), 1)),
            atol=TOL,
        )
        # In the leg's own step, it is down exactly in phase 1.
        own = sampled.step == swing_step
        landed = sampled.time == sampled.time[-1]  # the cycle's end: the last swing foot is down
        np.testing.assert_array_equal(down[own], (sampled.phase[own] == 1) | landed[own])
        # A swing foot stays in its vertical plane and above the ground.
        swinging = ~down
        np.testing.assert_allclose(
            sampled.foot_position[swinging, leg, 1], start.feet[leg, 1], atol=TOL
        )
        assert np.all(sampled.foot_position[swinging, leg, 2] >= -TOL)
    # Every foot advances by the stride per cycle.
    np.testing.assert_allclose(
        sampled.foot_position[-1] - sampled.foot_position[0],
        np.tile([command.length, 0.0, 0.0], (4, 1)),
        atol=TOL,
    )
    assert np.all(sampled.stance[0])
    # The cycle's end sample belongs to the last swing phase, whose foot has just landed: it
    # counts as in stance again, at rest on the ground.
    last = LEG_NAMES.index(SEQUENCES[sequence][-1])
    assert np.all(sampled.stance[-1])
    assert sampled.foot_position[-1, last, 2] == pytest.approx(0.0, abs=TOL)
    np.testing.assert_allclose(sampled.foot_velocity[-1, last], 0.0, atol=TOL)


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: f"L{c.length}-V{c.speed}")
def test_swing_apex_is_the_commanded_height(default_robot, sequence, command) -> None:
    start = GaitState.standing(default_robot)
    segments = cycle_segments(command, start, sequence, 0.5, 0.05)
    for step in range(4):
        lift = segments[3 * step + 1]
        apex = _array(lift.keypoints(1.0)[3][lift.swing_leg])
        lifted = _array(lift.keypoints(0.0)[3][lift.swing_leg])
        assert apex[2] == pytest.approx(command.height, abs=TOL)
        assert apex[0] - lifted[0] == pytest.approx(command.length / 2, abs=TOL)
    sampled = sample_cycle(segments, 0.0, 20000.0)
    assert sampled.foot_position[:, :, 2].max() == pytest.approx(command.height, abs=1e-9)


# --- body ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("per, yh", PARAMETERS)
def test_body_advances_a_quarter_stride_per_step(start, moving, sequence, per, yh) -> None:
    command = COMMANDS[0]
    xh = command.length / 4
    for state in (start, moving):
        segments = cycle_segments(command, state, sequence, per, yh)
        x0 = state.body_position[0]
        for step in range(4):
            phase1 = segments[3 * step]
            assert float(phase1.keypoints(0.0)[0][0]) == pytest.approx(x0 + step * xh, abs=TOL)
            assert float(phase1.keypoints(1.0)[0][0]) == pytest.approx(
                x0 + step * xh + per * xh, abs=TOL
            )
            body_p, body_v, body_a, *_ = segments[3 * step + 2].keypoints(1.0)
            assert float(body_p[0]) == pytest.approx(x0 + (step + 1) * xh, abs=TOL)
            # Mean speed at every step boundary, no acceleration, level body at constant height.
            np.testing.assert_allclose(_array(body_v), [command.speed, 0.0, 0.0], atol=TOL)
            np.testing.assert_allclose(_array(body_a), 0.0, atol=TOL)
            assert float(body_p[2]) == pytest.approx(state.body_position[2], abs=TOL)
        end = end_state(command, state, sequence, per, yh)
        assert end.body_position[0] - x0 == pytest.approx(command.length, abs=TOL)


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
@pytest.mark.parametrize("per, yh", PARAMETERS)
def test_no_lateral_body_motion_while_a_leg_swings(start, sequence, per, yh) -> None:
    command = COMMANDS[0]
    sampled = sample_cycle(cycle_segments(command, start, sequence, per, yh), 0.0, 1000.0)
    swinging = sampled.phase != 1
    np.testing.assert_array_equal(sampled.body_velocity[swinging, 1], 0.0)
    np.testing.assert_array_equal(sampled.body_acceleration[swinging, 1], 0.0)
    np.testing.assert_array_equal(sampled.body_velocity[:, 2], 0.0)
    np.testing.assert_array_equal(sampled.body_acceleration[:, 2], 0.0)
    y_mid = start.feet[:, 1].mean()
    for step, name in enumerate(SEQUENCES[sequence]):
        during = swinging & (sampled.step == step)
        # Away from the swing leg's side by yh, constant during the swing.
        np.testing.assert_allclose(
            sampled.body_position[during, 1], y_mid - leg_side(name) * yh, atol=TOL
        )


def _lateral_shifts(segments) -> tuple[int, float]:
    """(number of phase-1 lateral body moves, total lateral travel [m]) in a cycle."""
    shifts, travel = 0, 0.0
    for segment in segments[0::3]:
        moved = abs(float(segment.keypoints(1.0)[0][1]) - float(segment.keypoints(0.0)[0][1]))
        shifts += moved > 1e-9
        travel += moved
    return shifts, travel


@pytest.mark.parametrize("sequence, from_rest, steady", [("A", 4, 4), ("B", 2, 2), ("C", 3, 2)])
def test_lateral_shifts_per_cycle(start, sequence, from_rest, steady) -> None:
    """A alternates sides every step (4 shifts); B swings same-side pairs (2, the paper's choice);
    C shifts 3 times in the first cycle from rest.  In steady walking (the second cycle) the
    sequence C defined in gait.py has the side pattern L R R L, i.e. only 2 shifts, as many as B.
    Each shift moves the body by 2 yh (yh for the first one from rest)."""
    command, per, yh = COMMANDS[0], 0.6, 0.05
    first = cycle_segments(command, start, sequence, per, yh)
    shifts, travel = _lateral_shifts(first)
    assert shifts == from_rest
    assert travel == pytest.approx(yh + 2 * yh * (from_rest - 1), abs=TOL)
    second = cycle_segments(
        command, end_state(command, start, sequence, per, yh), sequence, per, yh
    )
    shifts, travel = _lateral_shifts(second)
    assert shifts == steady
    assert travel == pytest.approx(2 * yh * steady, abs=TOL)


def test_lateral_travel_ranks_the_sequences(start) -> None:
    """The paper chose B "to avoid excessive lateral movements": B travels least from rest."""
    travel = {
        s: _lateral_shifts(cycle_segments(COMMANDS[0], start, s, 0.6, 0.05))[1] for s in SEQUENCES
    }
    assert travel["B"] < travel["C"] < travel["A"]


def _mean_triangle_area(segments) -> float:
    return float(
        np.mean(
            [
                SupportPolygon.from_points(
                    np.array(s.feet, dtype=float)[list(s.stance_legs()), :2]
                ).area
                for s in segments
                if s.swing_leg is not None
            ]
        )
    )


def test_support_triangles_of_the_sequences(start) -> None:
    """The support triangles each sequence gives (paper fig. 7), with our foot placement (each
    foot lands one stride ahead at its own step).  The paper says B and C have larger triangles
    than A; with the leg orders as specified (A = lf rf lh rh, B = lh lf rh rf, C = lh rf rh lf)
    A's are the largest and C's the smallest, as the README's sequence table reports."""
    command, per, yh = COMMANDS[0], 0.6, 0.05
    area = {s: _mean_triangle_area(cycle_segments(command, start, s, per, yh)) for s in SEQUENCES}
    assert area["A"] > area["B"] > area["C"]
    areas_b = [
        SupportPolygon.from_points(np.array(s.feet, dtype=float)[list(s.stance_legs()), :2]).area
        for s in cycle_segments(command, start, "B", per, yh)
        if s.swing_leg is not None
    ]
    assert np.ptp(areas_b) < 1e-12, "B keeps one triangle size all cycle"


# --- table 2 -------------------------------------------------------------------------------------
@pytest.mark.parametrize("per, yh", PARAMETERS)
@pytest.mark.parametrize("command", COMMANDS, ids=lambda c: f"L{c.length}-V{c.speed}")
def test_gait_parameters(start, per, yh, command) -> None:
    T = command.step_duration
    table = gait_parameters(command, per, yh, 0.0)
    assert table.step_duration == pytest.approx(T)
    assert table.per == per
    assert table.xh == pytest.approx(command.length / 4)
    assert table.xh1 == pytest.approx(per * command.length / 4)
    assert table.xdh1 == pytest.approx(command.speed)
    assert table.xdd1 == 0.0
    assert table.yh1 == pytest.approx(yh)
    assert table.yh2 == 0.0 and table.yh3 == 0.0
    assert table.xal == pytest.approx(command.length)
    assert table.zal == pytest.approx(command.height)
    assert gait_parameters(command, per, yh, 0.03).yh1 == pytest.approx(yh + 0.03)
    # ... and they describe the segments of the cycle's first step.
    phase1, phase2, phase3 = cycle_segments(command, start, "B", per, yh)[:3]
    p0, _, _, feet0, _, _ = phase1.keypoints(0.0)
    p1, v1, a1, _, _, _ = phase1.keypoints(1.0)
    p3, _, _, feet3, _, _ = phase3.keypoints(1.0)
    assert float(p1[0]) - float(p0[0]) == pytest.approx(table.xh1, abs=TOL)
    assert float(v1[0]) == pytest.approx(table.xdh1, abs=TOL)
    assert float(a1[0]) == pytest.approx(table.xdd1, abs=TOL)
    assert abs(float(p1[1]) - float(p0[1])) == pytest.approx(table.yh1, abs=TOL)
    assert float(phase2.keypoints(0.0)[0][1]) == pytest.approx(
        float(p3[1]), abs=TOL
    )  # yh2 = yh3 = 0
    assert float(p3[0]) - float(p0[0]) == pytest.approx(table.xh, abs=TOL)
    leg = phase2.swing_leg
    assert float(feet3[leg][0]) - float(feet0[leg][0]) == pytest.approx(table.xal, abs=TOL)
    assert float(phase2.keypoints(1.0)[3][leg][2]) == pytest.approx(table.zal, abs=TOL)


def test_yh1_from_a_previous_offset(start) -> None:
    """In steady walking B's first step moves the body from the other side: yh1 = 2 yh."""
    command, per, yh = COMMANDS[0], 0.6, 0.05
    state = end_state(command, start, "B", per, yh)
    previous = abs(state.body_position[1] - state.feet[:, 1].mean())
    assert previous == pytest.approx(yh, abs=TOL)
    phase1 = cycle_segments(command, state, "B", per, yh)[0]
    moved = abs(float(phase1.keypoints(1.0)[0][1]) - float(phase1.keypoints(0.0)[0][1]))
    assert moved == pytest.approx(gait_parameters(command, per, yh, previous).yh1, abs=TOL)


# --- sampling ------------------------------------------------------------------------------------
def _owner(segments, t: float) -> int:
    """Index of the segment a sample at cycle time t belongs to: a boundary sample belongs to the
    later phase, the cycle's end to the last."""
    owner = 0
    for index, segment in enumerate(segments):
        if float(segment.start) <= t + 1e-12:
            owner = index
    return owner


@pytest.mark.parametrize("rate", (100.0, 1000.0))
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
def test_sample_cycle_matches_keypoints(default_robot, rate, sequence) -> None:
    start = GaitState.standing(default_robot)
    command, per, yh = COMMANDS[0], 0.45, 0.06
    segments = cycle_segments(command, start, sequence, per, yh)
    sampled = sample_cycle(segments, 2.5, rate)
    total = 4 * command.step_duration
    assert len(sampled.time) == int(round(total * rate)) + 1
    np.testing.assert_allclose(sampled.time, 2.5 + np.arange(len(sampled.time)) / rate, atol=1e-12)
    expected = [[] for _ in KEY_NAMES]
    for k, t in enumerate(sampled.time - 2.5):
        segment = segments[_owner(segments, t)]
        u = min(max((t - float(segment.start)) / float(segment.duration), 0.0), 1.0)
        for column, value in zip(expected, segment.keypoints(u)):
            column.append(_array(value))
        assert (sampled.step[k], sampled.phase[k]) == (segment.step, segment.phase)
        # The landing sample at the cycle's end has all four feet down again.
        expected_stance = (0, 1, 2, 3) if k == len(sampled.time) - 1 else segment.stance_legs()
        assert tuple(np.flatnonzero(sampled.stance[k])) == expected_stance
    columns = sampled.keypoints()
    for name, column, value in zip(KEY_NAMES, columns, expected):
        np.testing.assert_allclose(column, np.array(value), rtol=0, atol=TOL, err_msg=name)


def test_cycle_keypoints_batch_matches_keypoints(start) -> None:
    """The vectorised evaluation (every segment's samples in one call, in any order) against the
    validated per-sample Bernstein evaluation of each segment."""
    rng = np.random.default_rng(3)
    for sequence in sorted(SEQUENCES):
        segments = cycle_segments(COMMANDS[1], start, sequence, 0.3, 0.08)
        index = np.concatenate(
            [np.repeat(np.arange(len(segments)), 2), rng.integers(0, len(segments), 60)]
        )
        u = np.concatenate([np.tile([0.0, 1.0], len(segments)), rng.uniform(0.0, 1.0, 60)])
        batch = cycle_keypoints_batch(segments, index, u)
        assert batch[0].shape == (len(u), 3) and batch[3].shape == (len(u), 4, 3)
        for k, (i, uk) in enumerate(zip(index, u)):
            segment = segments[i]
            assert_keys_equal(
                segment.keypoints(float(uk)),
                [column[k] for column in batch],
                where=f"segment {segment.step}/{segment.phase} u = {uk:.3f}",
            )


def test_sample_cycle_on_an_off_grid_cycle(start) -> None:
    """4 T = 2.857... s is not a multiple of 10 ms: a uniform grid, then the cycle's end itself."""
    command = StepCommand(0.2, 0.05, 0.07)
    segments = cycle_segments(command, start, "B", 0.5, 0.05)
    sampled = sample_cycle(segments, 0.0, 100.0)
    total = 4 * command.step_duration
    assert sampled.time[-1] == pytest.approx(total, abs=1e-12)
    assert 0.0 < total - sampled.time[-2] < 0.01
    np.testing.assert_allclose(np.diff(sampled.time[:-1]), 0.01, atol=1e-12)
    assert sampled.stance[-1].all(), "the last swing foot has landed at the cycle's end"


@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
def test_rates_are_derivatives_of_positions(start, sequence) -> None:
    """Velocities and accelerations equal finite differences of the sampled positions: within a
    phase to O(h^4) (Richardson), and everywhere, boundaries included, to O(h) (no jumps: C2)."""
    command, per, yh = COMMANDS[0], 0.5, 0.08
    rate = 1000.0
    h = 1.0 / rate
    sampled = sample_cycle(cycle_segments(command, start, sequence, per, yh), 0.0, rate)
    for name, position, velocity, acceleration in (
        ("body", sampled.body_position, sampled.body_velocity, sampled.body_acceleration),
        ("feet", sampled.foot_position, sampled.foot_velocity, sampled.foot_acceleration),
    ):
        p = position
        # Central differences with steps h and 2h at samples 2 .. N-3.
        v_h = (p[3:-1] - p[1:-3]) / (2 * h)
        v_2h = (p[4:] - p[:-4]) / (4 * h)
        a_h = (p[3:-1] - 2 * p[2:-2] + p[1:-3]) / h**2
        a_2h = (p[4:] - 2 * p[2:-2] + p[:-4]) / (4 * h**2)
        v_rich, a_rich = (4 * v_h - v_2h) / 3, (4 * a_h - a_2h) / 3
        v, a = velocity[2:-2], acceleration[2:-2]
        # Samples whose 5-point stencil lies inside one phase.
        key = sampled.step * 10 + sampled.phase
        inside = key[:-4] == key[4:]
        scale_v, scale_a = np.abs(velocity).max(), np.abs(acceleration).max()
        assert np.abs(v_rich - v)[inside].max() <= 1e-8 * scale_v, name
        assert np.abs(a_rich - a)[inside].max() <= 1e-8 * scale_a, name
        # Everywhere: a jump in position or velocity would show as an O(1) error here.
        assert np.abs(v_h - v).max() <= 1e-4 * scale_v, name
        assert np.abs(a_h - a).max() <= 2e-2 * scale_a, name


# --- symbolic construction ----------------------------------------------------------------------
@pytest.mark.parametrize("sequence", sorted(SEQUENCES))
def test_cycle_segments_with_casadi_symbols(start, moving, sequence) -> None:
    """per, yh and T as SX symbols: the same code gives expressions whose values at numbers equal
    the numeric construction."""
    per, yh, T = ca.SX.sym("per"), ca.SX.sym("yh"), ca.SX.sym("T")
    command = COMMANDS[0]
    for state in (start, moving):
        symbolic = cycle_segments(command, state, sequence, per, yh)
        symbolic_T = cycle_segments(command, state, sequence, per, yh, T)
        fractions = (0.0, 0.37, 1.0)
        rows, rows_T = [], []
        for a, b in zip(symbolic, symbolic_T):
            for u in fractions:
                rows += [ca.vertcat(*_flatten(a.keypoints(u)))]
                rows_T += [ca.vertcat(*_flatten(b.keypoints(u)))]
        function = ca.Function("keys", [per, yh], [ca.vertcat(*rows)])
        function_T = ca.Function("keys_T", [per, yh, T], [ca.vertcat(*rows_T)])
        for per_value, yh_value in ((0.6, 0.05), (0.15, 0.1)):
            numeric = cycle_segments(command, state, sequence, per_value, yh_value)
            expected = np.concatenate(
                [_flatten_numeric(s.keypoints(u)) for s in numeric for u in fractions]
            )
            np.testing.assert_allclose(
                np.array(function(per_value, yh_value)).ravel(), expected, rtol=0, atol=1e-10
            )
            np.testing.assert_allclose(
                np.array(function_T(per_value, yh_value, command.step_duration)).ravel(),
                expected,
                rtol=0,
                atol=1e-10,
            )
            # Starts and durations are symbolic too.
            starts = ca.Function("starts", [per, yh], [ca.vertcat(*[s.start for s in symbolic])])
            np.testing.assert_allclose(
                np.array(starts(per_value, yh_value)).ravel(),
                [float(s.start) for s in numeric],
                atol=1e-12,
            )


def _flatten(keys) -> list:
    body_p, body_v, body_a, feet_p, feet_v, feet_a = keys
    return [
        *body_p,
        *body_v,
        *body_a,
        *[c for f in feet_p for c in f],
        *[c for f in feet_v for c in f],
        *[c for f in feet_a for c in f],
    ]


def _flatten_numeric(keys) -> np.ndarray:
    return np.array([float(c) for c in _flatten(keys)])
