"""The gait NLP (nlp.GaitNlp): sampling density, what the objective really optimises, the
exchange method meeting the ZMP constraint at every sample, exactness of its ZMP, warm starts.

The NLPs come from the shared planners (``planning_fixtures``): one build per duration class.
"""

from __future__ import annotations

import numpy as np
import pytest

from planning_fixtures import COMMANDS, DEFAULT_COMMAND, planner_for, reference_plan, standing
from quad_gait_planner.gait.crawl import StepCommand, cycle_segments, sample_cycle
from quad_gait_planner.gait.motion import whole_body_motion
from quad_gait_planner.planning.nlp import EDGES, SEGMENTS_PER_CYCLE, GaitNlp, NlpOptions
from quad_gait_planner.planning.planner import DURATION_CLASS_RATIO
from quad_gait_planner.planning.symbolic_model import keypoint_function
from quad_gait_planner.gait.zmp import zmp_trajectory

ROBOTS = ("default", "solo12")


@pytest.fixture(scope="module", params=ROBOTS)
def name(request) -> str:
    return request.param


@pytest.fixture(scope="module")
def nlp(name) -> GaitNlp:
    return planner_for(name).nlp(COMMANDS[name].step_duration)


@pytest.fixture(scope="module")
def solved(name, nlp):
    """A cold solve of the robot's reference command from standing."""
    result = nlp.solve(COMMANDS[name], standing(name), planner_for(name).config.nlp.zmp_margin)
    assert result.success, result.status
    return result


# --- sampling ------------------------------------------------------------------------------------
def _phase_rates(nlp: GaitNlp, layout, per: float, T: float) -> np.ndarray:
    """Samples per second [Hz] in each of the 12 phases for a given per and step duration [s]."""
    counts = np.bincount([index for index, u in layout if u < 1.0], minlength=SEGMENTS_PER_CYCLE)
    durations = np.tile([per * T, (1 - per) * T / 2, (1 - per) * T / 2], 4)
    return counts / durations


@pytest.mark.parametrize("duration", (0.25, 1.0))
def test_constraint_samples_are_at_least_100_hz_in_every_phase(duration) -> None:
    """For per at both bounds and every step duration the NLP's class covers (its longest one
    is the worst case), every phase gets >= sample_rate ZMP samples per second."""
    planner = planner_for("default")
    nlp = planner.nlp(duration)
    options = nlp.options
    assert options.sample_rate >= 100.0
    assert duration <= nlp.max_step_duration < duration * DURATION_CLASS_RATIO
    per_low, per_high = options.per_bounds
    for per in (per_low, per_high, 0.5):
        for T in (duration, nlp.max_step_duration):
            rates = _phase_rates(nlp, nlp.zmp_layout, per, T)
            assert rates.min() >= options.sample_rate - 1e-9, (per, T, rates)
            kinematic = _phase_rates(nlp, nlp.kinematic_layout, per, T)
            assert kinematic.min() >= options.kinematic_rate - 1e-9, (per, T, kinematic)
    # Every segment is sampled from u = 0 on a uniform grid; the cycle's end is the last sample.
    assert nlp.zmp_layout[-1] == (SEGMENTS_PER_CYCLE - 1, 1.0)
    for index in range(SEGMENTS_PER_CYCLE):
        fractions = np.array([u for i, u in nlp.zmp_layout[:-1] if i == index])
        assert fractions[0] == 0.0
        np.testing.assert_allclose(np.diff(fractions), 1.0 / len(fractions))


# --- the solution --------------------------------------------------------------------------------
def test_solution_is_within_bounds_and_margins(name, nlp, solved) -> None:
    options = nlp.options
    assert options.per_bounds[0] <= solved.per <= options.per_bounds[1]
    assert 0.0 <= solved.yh <= options.yh_max
    assert solved.step_duration == pytest.approx(COMMANDS[name].step_duration)
    s = solved.warm_start[0][3]
    # The smallest margin over every check sample meets the configured one, and the exchange
    # stopped with it within its tolerance of the slots' margin s (and not above: the slots are
    # check samples too).
    assert solved.min_margin >= options.zmp_margin - 1e-9
    assert s - options.exchange_tolerance <= solved.min_margin <= s + 1e-7
    assert nlp.worst_violation(solved, options.zmp_margin) is None
    for family, slack in solved.constraints.items():
        if family != "zmp":
            assert slack.min() >= -1e-6, family


def test_nlp_zmp_is_the_exact_multibody_zmp_at_its_samples(name, nlp, solved) -> None:
    """The ZMP inside the NLP at its constraint samples equals pinocchio's on the same motion."""
    planner, command, state = planner_for(name), COMMANDS[name], standing(name)
    planned = nlp.planned_zmp(solved, command, state)
    segments = cycle_segments(command, state, nlp.sequence, solved.per, solved.yh)
    keys = [segments[index].keypoints(u) for index, u in nlp.zmp_layout]
    columns = [np.array([np.array(k[j], dtype=float) for k in keys]) for j in range(6)]
    time = np.array(
        [float(segments[i].start) + u * float(segments[i].duration) for i, u in nlp.zmp_layout]
    )
    motion = whole_body_motion(planner.robot, planner.geometries, time, *columns)
    np.testing.assert_allclose(
        planned, zmp_trajectory(planner.robot, motion.q, motion.v, motion.a), rtol=0, atol=1e-9
    )


def test_the_required_margin_does_not_move_the_optimum(name, nlp, solved) -> None:
    """Plan mode maximises the margin, so a lower requirement (not binding) gives the same gait."""
    relaxed = nlp.solve(COMMANDS[name], standing(name), 0.0)
    assert relaxed.success
    assert relaxed.per == pytest.approx(solved.per, abs=1e-5)
    assert relaxed.yh == pytest.approx(solved.yh, abs=1e-6)


def test_extra_margin_tightens_the_zmp_family(name, nlp, solved) -> None:
    """extra_margins (used by the re-check) raises every ZMP sample above s + amount."""
    amount = 0.004
    margin = planner_for(name).config.nlp.zmp_margin
    tightened = nlp.solve(COMMANDS[name], standing(name), margin, extra_margins={"zmp": amount})
    assert tightened.success
    s = tightened.warm_start[0][3]
    assert tightened.min_margin >= s + amount - nlp.options.exchange_tolerance
    assert s == pytest.approx(solved.warm_start[0][3] - amount, abs=2e-3)


def test_the_checks_rows_are_the_nlps_rows(name, nlp, solved) -> None:
    """The numeric rows the solve derives from its check (ZMP slots, the rows held at them
    besides the ZMP's (friction), and the kinematic soft minima over the kinematic slots, used
    to tell which carried multipliers are still active and whether the kinematic slots hold)
    equal the NLP's g."""
    command, state = COMMANDS[name], standing(name)
    x, base = solved.warm_start[0], nlp.parameters(command, state)
    values = nlp._check(x, command, state, base)
    slots = nlp.exchange.select_zmp_slots(values["zmp"], None)
    kinematic_slots = nlp.exchange.select_kinematic_slots(values, {}, None)
    _, g = nlp.solvers.sqp.get_function("nlp_fg")(
        x, nlp._round_parameters(base, slots, kinematic_slots)
    )
    g = np.array(g).ravel()
    count = len(slots)
    np.testing.assert_allclose(
        g[:count], values["zmp"][slots[:, 0] * EDGES + slots[:, 1]] - x[3], atol=1e-12
    )
    at_slots = np.concatenate(nlp._at_slots(values, slots))
    # The foot loads' row (for a robot with min_foot_load) and the friction's at each slot.
    held = count * len(nlp._slot_names)
    assert len(at_slots) == held and len(nlp._slot_names) == 1 + nlp._loads
    np.testing.assert_allclose(g[count : count + held], at_slots, atol=1e-12)
    np.testing.assert_allclose(
        g[count + held :], nlp.exchange.kinematic_rows(values, kinematic_slots), atol=1e-10
    )


def test_kinematic_slots_hold_each_familys_lowest_sample_of_every_phase(name, nlp, solved) -> None:
    """At a solution the kinematic slots hold every family's lowest sample of every phase (or a
    sample as low), so the NLP's rows are the soft minima over every sample's lowest; and slots
    that miss a phase's lowest sample near the bound do not hold."""
    command, state = COMMANDS[name], standing(name)
    x, base = solved.warm_start[0], nlp.parameters(command, state)
    values = nlp._check(x, command, state, base)
    kinematic_slots = nlp.exchange.kinematic_slots_at(solved.warm_start[4])
    assert nlp.exchange.kinematic_slots_hold(values, kinematic_slots, {})
    assert len(kinematic_slots) == SEGMENTS_PER_CYCLE * nlp.kinematic_slots
    for family in ("joint_limits", "reach", "knee_clearance"):
        per_sample = values[family].reshape(len(nlp.kinematic_layout), -1).min(axis=1)
        for phase in range(SEGMENTS_PER_CYCLE):
            start, length = (
                nlp.exchange.kinematic_phase_starts[phase],
                nlp.exchange.kinematic_phase_lengths[phase],
            )
            chosen = kinematic_slots[
                phase * nlp.kinematic_slots : (phase + 1) * nlp.kinematic_slots
            ]
            assert np.all((chosen >= start) & (chosen < start + length))
            assert per_sample[chosen].min() <= per_sample[start : start + length].min() + 1e-3
    # Slots moved off the lowest reach sample of the phase nearest its bound: no longer hold.
    reach = values["reach"].reshape(len(nlp.kinematic_layout), -1).min(axis=1)
    rows = nlp.exchange.kinematic_rows(values, kinematic_slots)[
        SEGMENTS_PER_CYCLE : 2 * SEGMENTS_PER_CYCLE
    ]
    phase = int(np.argmin(rows))
    start, length = (
        nlp.exchange.kinematic_phase_starts[phase],
        nlp.exchange.kinematic_phase_lengths[phase],
    )
    samples = np.arange(start, start + length)
    farthest = samples[np.argsort(reach[samples])[-nlp.kinematic_slots :]]
    assert (
        reach[samples].min() < reach[farthest].min() - 1e-3 and rows[phase] < 0.05
    )  # the case exists
    moved = kinematic_slots.copy()
    moved[phase * nlp.kinematic_slots : (phase + 1) * nlp.kinematic_slots] = farthest
    assert not nlp.exchange.kinematic_slots_hold(values, moved, {})


def _slots_phase_by_phase(nlp: GaitNlp, zmp_rows: np.ndarray, previous) -> np.ndarray:
    """The reference for ``ExchangeSets.select_zmp_slots``: its rule written out phase by phase."""
    margins, count, slots = zmp_rows.reshape(-1, EDGES), nlp.options.zmp_slots, []
    for segment, samples in enumerate(nlp.exchange.zmp_phase_samples):
        values = margins[samples]
        ones = np.ones((1, EDGES), bool)
        inner = np.vstack([ones, values[1:] <= values[:-1]]) & np.vstack(
            [values[:-1] <= values[1:], ones]
        )
        lowest_minima = np.argsort(np.where(inner, values, np.inf), axis=None, kind="stable")[
            :count
        ]
        offsets = [0] + [d for r in range(1, nlp.options.slot_neighbours + 1) for d in (-r, r)]
        wanted = [
            (k + d, e)
            for k, e in zip(*np.unravel_index(lowest_minima, values.shape))
            if inner[k, e]
            for d in offsets
        ]
        if previous is not None:
            wanted += [
                (int(np.searchsorted(samples, k)), e)
                for k, e in previous[segment * count : (segment + 1) * count]
            ]
        wanted += zip(
            *np.unravel_index(
                np.argsort(values, axis=None, kind="stable")[: 3 * count], values.shape
            )
        )
        chosen = list(dict.fromkeys((int(k), int(e)) for k, e in wanted if 0 <= k < len(samples)))[
            :count
        ]
        slots += [(samples[k], e) for k, e in chosen]
    return np.array(slots, dtype=int)


def test_slot_selection_follows_its_rule_in_every_phase(name, nlp, solved) -> None:
    """The slots picked for all phases at once equal the rule applied phase by phase: at the
    solution, at a cold start, and at margins with many ties and local minima, with and
    without previous slots."""
    command, state = COMMANDS[name], standing(name)
    base = nlp.parameters(command, state)
    rng = np.random.default_rng(0)
    rows = [
        nlp._check(x, command, state, base)["zmp"]
        for x in (solved.warm_start[0], np.array([0.6, 0.06, command.step_duration, 0.0]))
    ]
    rows += [np.round(rows[0] + rng.normal(0.0, 0.01, rows[0].shape), 2) for _ in range(5)]
    previous = nlp.exchange.zmp_slots_at(solved.warm_start[3])
    for zmp_rows in rows:
        for earlier in (None, previous):
            np.testing.assert_array_equal(
                nlp.exchange.select_zmp_slots(zmp_rows, earlier),
                _slots_phase_by_phase(nlp, zmp_rows, earlier),
            )


def test_warm_start_gives_the_same_answer_in_fewer_iterations(name, nlp, solved) -> None:
    warm = nlp.solve(
        COMMANDS[name], standing(name), nlp.options.zmp_margin, warm_start=solved.warm_start
    )
    assert warm.success
    assert warm.per == pytest.approx(solved.per, abs=1e-6)
    assert warm.yh == pytest.approx(solved.yh, abs=1e-6)
    assert warm.min_margin == pytest.approx(solved.min_margin, abs=1e-7)
    assert warm.iterations < solved.iterations


def test_a_cold_solve_whose_kinematic_slots_miss_starts_the_round_again() -> None:
    """From the cold guess the 0.2 m strides' lowest joint-limit and reach samples move far: the
    first round's slots miss them and its answer breaks a joint limit at a sample between them.
    The next round starts again from the cold guess with the slots moved (from the answer SQP
    diverged first: 18-120 iterations); a warm solve from the answer stays there."""
    planner = planner_for("default")
    state = standing("default")
    for command in (StepCommand(0.2, 0.04, 0.04), StepCommand(0.2, 0.04, 0.05)):
        nlp = planner.nlp(command.step_duration)
        cold = nlp.solve(command, state, nlp.options.zmp_margin)
        assert cold.success and cold.iterations <= 14, (command, cold.iterations)
        assert nlp.worst_violation(cold, 0.0) is None
        again = nlp.solve(command, state, nlp.options.zmp_margin, warm_start=cold.warm_start)
        assert again.iterations <= 1
        assert again.min_margin == pytest.approx(cold.min_margin, abs=1e-5)


def test_sqp_and_ipopt_find_the_same_optimum_of_the_same_rows(name, nlp, solved) -> None:
    """The SQP solver (DAQP subproblems) that serves first and IPOPT, its fallback, solve the
    same NLP (the solution's ZMP rows fixed) from the same cold start to the same point."""
    command, state = COMMANDS[name], standing(name)
    base = nlp.parameters(command, state)
    p = nlp._round_parameters(
        base,
        nlp.exchange.zmp_slots_at(solved.warm_start[3]),
        nlp.exchange.kinematic_slots_at(solved.warm_start[4]),
    )
    T, margin = command.step_duration, nlp.options.zmp_margin
    (per_low, per_high), yh_max = nlp.options.per_bounds, nlp.options.yh_max
    bounds = {
        "lbx": [per_low, 0.0, T, 0.0],
        "ubx": [per_high, yh_max, T, 1.0],
        "lbg": nlp.lbg,
        "ubg": nlp.ubg,
    }
    start = [0.6, 0.4 * yh_max, T, margin]
    sqp = np.array(nlp.solvers.sqp(x0=start, p=p, **bounds)["x"]).ravel()
    assert nlp.solvers.sqp.stats()["success"]
    ipopt = np.array(nlp.solvers.ipopt(x0=start, p=p, **bounds)["x"]).ravel()
    assert nlp.solvers.ipopt.stats()["success"]
    assert sqp == pytest.approx(ipopt, abs=1e-5)
    assert sqp[3] == pytest.approx(solved.warm_start[0][3], abs=1e-6)


# --- the objective really maximises --------------------------------------------------------------
def _kinematically_feasible(name: str, per: float, yh: float) -> bool:
    """Reach (with the NLP's margins), knee clearance and joint limits at 1 kHz."""
    planner, command, state = planner_for(name), COMMANDS[name], standing(name)
    sampled = sample_cycle(
        cycle_segments(command, state, planner.config.sequence, per, yh), 0.0, 1000.0
    )
    count = len(sampled.time)
    function = _keypoints(name)
    outputs = function.map(count).call(
        [
            sampled.body_position.T,
            sampled.body_velocity.T,
            sampled.body_acceleration.T,
            sampled.foot_position.reshape(count, 12).T,
            sampled.foot_velocity.reshape(count, 12).T,
            sampled.foot_acceleration.reshape(count, 12).T,
        ]
    )
    outputs = {key: np.array(out).T for key, out in zip(function.name_out(), outputs)}
    joints, reach, knee = outputs["joints"], outputs["reach"], outputs["knee_clearance"]
    options, robot = planner.config.nlp, planner.robot
    if not np.all(np.isfinite(joints)):
        return False
    knee_angle = reach[:, [k for k in range(12) if k % 3]]
    return bool(
        reach.min() >= 0.0
        and knee_angle.min() >= options.reach_margin
        and knee.min() >= options.knee_clearance
        and np.all(joints >= robot.lower_limit)
        and np.all(joints <= robot.upper_limit)
    )


def _loads_feasible(name: str, per: float, yh: float) -> bool:
    """Every stance foot can carry the planner's min_foot_load at every 1 kHz sample."""
    planner = planner_for(name)
    share = planner.config.nlp.min_foot_load
    dense = planner.recheck.cycle(COMMANDS[name], standing(name), per, yh, 1000.0)
    return share == 0.0 or bool(dense.load_share.min() >= share)


_KEYPOINTS: dict = {}


def _keypoints(name: str):
    if name not in _KEYPOINTS:
        planner = planner_for(name)
        _KEYPOINTS[name] = keypoint_function(planner.robot, planner.geometries)
    return _KEYPOINTS[name]


def test_the_optimum_is_locally_maximal(name, nlp) -> None:
    """Perturbing (per, yh) by (+-0.02, +-0.005 m) in any direction that stays feasible (joints,
    reach, knees, foot loads) does not raise the dense (1 kHz) smallest ZMP margin by more than
    the exchange tolerance and the 100 Hz sampling allow: the plan is a local maximiser of the
    true margin, not just of its sampled one."""
    plan = reference_plan(name)
    planner, command, state = planner_for(name), COMMANDS[name], standing(name)
    best = planner.evaluate(command, state, plan.per, plan.yh, 1000.0)[3].min()
    assert best == pytest.approx(plan.recheck_margin, abs=1e-9)
    # The NLP maximises the margin at its 100 Hz samples; between them the 1 kHz margin differs
    # by the sampling, well below 0.2 mm on these smooth routes.
    bias = nlp.options.exchange_tolerance + 2e-4
    low, high = nlp.options.per_bounds
    checked, gains = 0, {}
    for d_per in (-0.02, 0.0, 0.02):
        for d_yh in (-0.005, 0.0, 0.005):
            per, yh = plan.per + d_per, plan.yh + d_yh
            if (d_per, d_yh) == (0.0, 0.0) or not (
                low <= per <= high and 0.0 <= yh <= nlp.options.yh_max
            ):
                continue
            if not _kinematically_feasible(name, per, yh) or not _loads_feasible(name, per, yh):
                continue
            gains[(d_per, d_yh)] = (
                planner.evaluate(command, state, per, yh, 1000.0)[3].min() - best
            )
            checked += 1
    assert checked >= 3, "too few feasible neighbours to test optimality"
    assert max(gains.values()) <= bias, gains


# --- errors --------------------------------------------------------------------------------------
def test_bad_nlp_arguments_raise_naming_the_field() -> None:
    planner = planner_for("default")
    with pytest.raises(ValueError, match="sequence"):
        GaitNlp(planner.robot, planner.geometries, "D", 1.0, NlpOptions())
    with pytest.raises(ValueError, match="mode"):
        GaitNlp(planner.robot, planner.geometries, "B", 1.0, NlpOptions(), mode="fast")
    nlp = planner.nlp(DEFAULT_COMMAND.step_duration)
    with pytest.raises(ValueError, match="step_duration"):
        nlp.solve(
            DEFAULT_COMMAND,
            standing("default"),
            0.02,
            step_duration_bounds=(1.0, 2 * nlp.max_step_duration),
        )


def test_an_infeasible_margin_is_reported_with_the_worst_sample() -> None:
    """Asking for 3 cm more margin than the best gait has: the plan-mode NLP still finds that best
    gait (s is checked on the result, not bounded by the margin), and worst_violation names the
    ZMP family, a segment and a phase fraction, and a shortfall of those 3 cm."""
    planner = planner_for("default")
    nlp = planner.nlp(DEFAULT_COMMAND.step_duration)
    best = reference_plan("default").min_margin
    result = nlp.solve(
        DEFAULT_COMMAND,
        standing("default"),
        best + 0.03,
        warm_start=reference_plan("default").warm_start,
    )
    assert result.min_margin == pytest.approx(best, abs=1e-4)
    family, segment, u, amount, edge = nlp.worst_violation(result, best + 0.03)
    assert (
        family == "zmp"
        and 0 <= segment < SEGMENTS_PER_CYCLE
        and 0.0 <= u <= 1.0
        and 0 <= edge < EDGES
    )
    assert amount == pytest.approx(0.03, abs=1e-4)
