"""A ``RobotAnalysis`` as plain data for JSON and CSV: flat dicts of floats, ints, strings
and lists, NaN written as None.

Units as in the analysis: metres (yh, margins, limits, ZMP), seconds, Hz; per and the fit's a
and b dimensionless; world frame (REP 103, y to the left).
"""

from __future__ import annotations

import math

import numpy as np

from .lateral_peak import PAPER_A, PAPER_B, PAPER_LIMIT, PeakFit
from .robot_analysis import RobotAnalysis
from .yh_windows import FeasibleWindow


def _number(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def window_record(window: FeasibleWindow) -> dict:
    """A window as a flat dict (NaN -> None), with its derived fields."""
    return {
        "per": window.per,
        "margin": window.margin,
        "limit": window.limit,
        "min_yh": _number(window.min_yh),
        "max_yh": _number(window.max_yh),
        "max_yh_fit": _number(window.max_yh_fit),
        "swing_upper_yh": _number(window.swing_upper_yh),
        "kinematic_yh": _number(window.kinematic_yh),
        "upper": _number(window.upper),
        "feasible": window.feasible,
        "feasible_all": window.feasible_all,
    }


def analysis_record(analysis: RobotAnalysis) -> dict:
    """Every number of a RobotAnalysis as JSON-ready plain data (units: m, s, Hz; NaN -> None)."""

    def fit_record(fit: PeakFit) -> dict:
        return {
            "a": fit.a,
            "b": fit.b,
            "r2": _number(fit.r2),
            "max_relative_error": _number(fit.max_relative_error),
            "points": fit.points,
            "source": fit.source,
        }

    nlp = None
    if analysis.nlp is not None:
        n = analysis.nlp
        nlp = {
            "success": n.success,
            "reason": n.reason,
            "per": _number(n.per),
            "yh": _number(n.yh),
            "recheck_margin": _number(n.recheck_margin),
            "solve_time": n.solve_time,
            "windows": [window_record(w) for w in n.windows],
            "inside": list(n.inside),
        }
    return {
        "robot": analysis.robot,
        "command": {
            "length": analysis.command.length,
            "height": analysis.command.height,
            "speed": analysis.command.speed,
            "step_duration": analysis.command.step_duration,
        },
        "rate": analysis.rate,
        "lateral_limit": analysis.limit,
        "margins": list(analysis.margins),
        "fit": fit_record(analysis.fit),
        "fit_cart_table": fit_record(analysis.fit_cart),
        "paper_fit": {"a": PAPER_A, "b": PAPER_B, "limit": PAPER_LIMIT},
        "lines": [
            {
                "per": p.line.per,
                "yh": list(p.line.yh),
                "peak": [_number(v) for v in p.line.peak],
                "peak_cart_table": [_number(v) for v in p.line.peak_cart],
                "slope": p.line.slope,
                "r2": _number(p.line.r2),
                "slope_cart_table": p.line.slope_cart,
                "r2_cart_table": _number(p.line.r2_cart),
            }
            for p in analysis.pers
        ],
        "swing": [
            {
                "per": s.per,
                "margin": s.margin,
                "min_yh": _number(s.min_yh),
                "upper_yh": _number(s.upper_yh),
                "best_margin": _number(s.best_margin),
                "best_yh": s.best_yh,
            }
            for p in analysis.pers
            for s in p.swing
        ],
        "windows": [window_record(w) for p in analysis.pers for w in p.windows],
        "nlp": nlp,
        "routes": [
            {
                "per": r.per,
                "yh": r.yh,
                "min_margin": float(np.min(r.margin)),
                "min_swing_margin": float(np.min(r.margin[r.phase >= 2])),
                "peak_lateral": float(np.max(np.abs(r.zmp[:, 1] - r.mid_line))),
            }
            for r in analysis.routes
        ],
        "evaluations": analysis.evaluations,
        "runtime": analysis.runtime,
    }
