"""The paper's section-5 analyses on our default robot (coarse grids, 100 Hz).

Each test states a physical property the analysis must show, so a wrong ZMP, a wrong phase
selection or a wrong window bookkeeping makes one fail.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from quad_gait_planner.evaluation.analysis_records import analysis_record
from quad_gait_planner.evaluation.lateral_peak import fit_peak_model
from quad_gait_planner.evaluation.periodic_cycles import CycleCache, periodic_state
from quad_gait_planner.evaluation.robot_analysis import DEFAULT_COMMANDS, analyze_robot
from quad_gait_planner.evaluation.yh_windows import analyze_per
from quad_gait_planner.evaluation.analysis_cli import analyze_main
from quad_gait_planner.planning.planner import Planner, PlannerConfig

RATE = 100.0
PERS = (0.2, 0.4, 0.8)
YHS = (0.01, 0.03, 0.05)
MARGINS = (0.0, 0.02)


@pytest.fixture(scope="module")
def cycles() -> CycleCache:
    return CycleCache(Planner(PlannerConfig(robot="default")), DEFAULT_COMMANDS["default"], RATE)


@pytest.fixture(scope="module")
def per_analyses(cycles):
    first = {per: analyze_per(cycles, per, YHS, MARGINS, scan_points=11) for per in PERS}
    fit = fit_peak_model([a.line for a in first.values()])
    return fit, first


def test_lateral_limit_is_the_feet_line(cycles):
    # The default robot's feet stand at y = +-0.25 m: the paper's "y = 25".
    assert cycles.limit == pytest.approx(0.25, abs=1e-9)


def test_shifting_steps_move_the_body_by_two_yh(cycles):
    yh = 0.03
    state = periodic_state(cycles.planner.robot, cycles.command, yh)
    sampled, _, _, _ = cycles.planner.evaluate(cycles.command, state, 0.5, yh, RATE)
    for step in (0, 2):
        y = sampled.body_position[(sampled.step == step) & (sampled.phase == 1), 1]
        assert np.ptp(y) == pytest.approx(2 * yh, rel=0.02)
    for step in (1, 3):
        assert np.ptp(sampled.body_position[sampled.step == step, 1]) < 1e-9


def test_peak_lateral_zmp_is_linear_in_yh(per_analyses):
    _, analyses = per_analyses
    for per, analysis in analyses.items():
        assert analysis.line.r2 > 0.99, per
        assert analysis.line.r2_cart > 0.99, per
    # The inertial part makes the peak exceed the body's offset, the more so the shorter the shift.
    slopes = [analyses[per].line.slope for per in PERS]
    assert all(s > 1.0 for s in slopes)
    assert slopes[0] > slopes[1] > slopes[2]


def test_fit_grows_as_per_shrinks(per_analyses):
    fit, analyses = per_analyses
    assert fit.b > 0.0
    assert fit.r2 > 0.99
    assert 0.0 < fit.a < 1.0  # the COM lags the body (the feet stay put), so below 1
    for per, analysis in analyses.items():
        assert float(fit.factor(per)) == pytest.approx(analysis.line.slope, rel=0.03)


def test_cart_table_is_close_but_not_exact(per_analyses):
    _, analyses = per_analyses
    for analysis in analyses.values():
        exact, cart = np.array(analysis.line.peak), np.array(analysis.line.peak_cart)
        assert np.all(np.abs(cart - exact) < 0.1 * exact)
        assert np.any(np.abs(cart - exact) > 1e-4)


def test_max_yh_increases_with_per_and_hits_the_limit(cycles, per_analyses):
    _, analyses = per_analyses
    for margin_index in range(len(MARGINS)):
        max_yh = [analyses[per].windows[margin_index].max_yh for per in PERS]
        assert max_yh[0] < max_yh[1] < max_yh[2]
    # Eq. 21: at max yh the exact peak lateral ZMP reaches the support edge.
    window = analyses[0.4].windows[0]
    assert window.max_yh < window.kinematic_yh
    assert cycles.evaluate(0.4, window.max_yh).peak_lateral == pytest.approx(
        cycles.limit, rel=0.01
    )


def test_windows_are_consistent(per_analyses):
    _, analyses = per_analyses
    for per, analysis in analyses.items():
        zero, planner_margin = analysis.windows
        if zero.feasible:
            assert zero.min_yh <= zero.max_yh
        # A margin shrinks the window from both ends.
        assert planner_margin.max_yh < zero.max_yh
        if math.isfinite(planner_margin.min_yh):
            assert planner_margin.min_yh > zero.min_yh
    # A short swing (large per) swings the leg harder, so the body must lean further.
    assert analyses[0.8].windows[0].min_yh > analyses[0.2].windows[0].min_yh
    # The lateral window narrows as per decreases; with the planner's 2 cm margin it closes at 0.2
    # (the paper's per = 0.2 has no feasible yh either).
    widths = [analyses[per].windows[0].max_yh - analyses[per].windows[0].min_yh for per in PERS]
    assert widths[0] < widths[1] < widths[2]
    assert not analyses[0.2].windows[1].feasible
    assert analyses[0.4].windows[1].feasible_all


def test_margin_inside_the_window_is_nonnegative(cycles, per_analyses):
    _, analyses = per_analyses
    planner, command = cycles.planner, cycles.command
    window = analyses[0.4].windows[1]  # 2 cm margin
    yh = 0.5 * (window.min_yh + window.upper)
    state = periodic_state(planner.robot, command, yh)
    _, _, _, margin = planner.evaluate(command, state, 0.4, yh, 2 * RATE)
    assert margin.min() >= 0.0
    assert margin.min() >= window.margin - 2e-3
    # Just outside either end of the margin-0 window the ZMP leaves the support polygon.
    zero = analyses[0.8].windows[0]
    assert cycles.evaluate(0.8, 0.5 * zero.min_yh).min_swing_margin < 0.0
    wide = analyses[0.2].windows[0]
    assert cycles.evaluate(0.2, 1.1 * wide.max_yh).min_shift_margin < 0.0


def test_analysis_record_is_plain_json():
    analysis = analyze_robot(
        "default",
        rate=50.0,
        figure_pers=(0.3, 0.7),
        curve_pers=(),
        yhs=(0.02, 0.04),
        plan=False,
        routes=False,
        scan_points=6,
        tolerance=1e-3,
    )
    record = json.loads(json.dumps(analysis_record(analysis), allow_nan=False))
    assert record["robot"] == "default"
    assert record["fit"]["b"] > 0.0
    assert {w["per"] for w in record["windows"]} == {0.3, 0.7}
    assert record["nlp"] is None


def test_analyze_main_rejects_a_bad_rate(tmp_path):
    assert analyze_main(["--robot", "default", "--rate", "5", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "analysis.json").exists()


def test_analyze_main_writes_every_output(tmp_path, capsys):
    assert (
        analyze_main(["--robot", "default", "--rate", "50", "--no-plan", "--out", str(tmp_path)])
        == 0
    )
    names = {path.name for path in tmp_path.iterdir()}
    for name in (
        "analysis.json",
        "default_sweep.csv",
        "default_windows.csv",
        "default_fit.csv",
        "default_fig8_peak_zmp.png",
        "default_fig9_max_yh.png",
        "default_fig13_window.png",
    ):
        assert name in names
    assert sum(name.startswith("default_route_") for name in names) == 5
    record = json.loads((tmp_path / "analysis.json").read_text())["robots"][0]
    assert record["fit"]["r2"] > 0.99
    printed = capsys.readouterr().out
    assert "feasible windows" in printed and "eq. 20 fit" in printed
