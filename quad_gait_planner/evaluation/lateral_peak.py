"""The body's lateral shift and the peak lateral ZMP it causes (paper fig. 8-9, eq. 20-21).

In phase 1 of the shifting steps (all feet down, the body moving from +yh to -yh) the lateral
ZMP peaks at max |ZMP_y - mid-line|, which grows linearly in yh (``peak_line``: a line through
the origin at one per, fig. 8) with a slope f(per) = a + b / per^2 (``fit_peak_model``, eq. 20).
Keeping the peak inside the lateral support edge gives the largest yh, limit / f(per) (eq. 21,
fig. 9).  Exact multibody and cart-table peaks are fitted side by side.

Units: yh, peaks and limits in metres, per and the fit's a and b dimensionless; world frame
(REP 103, y to the left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .periodic_cycles import CycleCache

PAPER_A = 0.701005
"""The paper's eq. 20 constant term [-] (its robot, its step duration)."""
PAPER_B = 0.319713
"""The paper's eq. 20 coefficient of 1 / per^2 [-]."""
PAPER_LIMIT = 0.25
"""The paper's lateral limit "y = 25" read as centimetres, i.e. 0.25 m [m] (its support edge)."""


# --- (a) peak lateral ZMP against yh ----------------------------------------------------------
def _line_through_origin(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """(slope, R^2) of y = slope x by least squares; R^2 = 1 - SS_res / SS_tot about the mean
    (the stricter, centred form)."""
    slope = float(x @ y / (x @ x))
    residual = y - slope * x
    total = float(np.sum((y - np.mean(y)) ** 2))
    r2 = 1.0 - float(residual @ residual) / total if total > 0.0 else math.nan
    return slope, r2


@dataclass(frozen=True)
class PeakLine:
    """Peak lateral ZMP against yh at one per (a line of fig. 8).

    per [-]; yh [m]; peak, peak_cart [m] (exact and cart-table, NaN where unreachable);
    slope, slope_cart [-]: the line through the origin, f(per) of eq. 21; r2, r2_cart: its R^2.
    """

    per: float
    yh: tuple[float, ...]
    peak: tuple[float, ...]
    peak_cart: tuple[float, ...]
    slope: float
    r2: float
    slope_cart: float
    r2_cart: float


def peak_line(cycles: CycleCache, per: float, yhs: Sequence[float]) -> PeakLine:
    """Sweep yh [m] (> 0) at fixed per and fit peak = f(per) yh."""
    evaluations = [cycles.evaluate(per, yh) for yh in yhs]
    peak = np.array([e.peak_lateral for e in evaluations])
    cart = np.array([e.peak_lateral_cart for e in evaluations])
    ok = np.isfinite(peak)
    x = np.asarray(yhs, dtype=float)
    if ok.sum() < 2:
        raise ValueError(f"yhs: fewer than two reachable yh at per {per}")
    slope, r2 = _line_through_origin(x[ok], peak[ok])
    slope_cart, r2_cart = _line_through_origin(x[ok], cart[ok])
    return PeakLine(
        per=float(per),
        yh=tuple(map(float, x)),
        peak=tuple(map(float, peak)),
        peak_cart=tuple(map(float, cart)),
        slope=slope,
        r2=r2,
        slope_cart=slope_cart,
        r2_cart=r2_cart,
    )


# --- (b) the fit of eq. 20 --------------------------------------------------------------------
@dataclass(frozen=True)
class PeakFit:
    """ZMP_max = (a + b / per^2) yh, least squares over every (per, yh) point (eq. 20).

    a [-]: the static part (the COM's offset at the peak, as a fraction of yh); b [-]: the
    inertial part, which scales like z_com / (g T^2); r2: centred R^2 over all points;
    max_relative_error [-]: worst |fit - peak| / peak; points: how many were fitted;
    source: "exact" or "cart_table".
    """

    a: float
    b: float
    r2: float
    max_relative_error: float
    points: int
    source: str = "exact"

    def factor(self, per: float | np.ndarray) -> float | np.ndarray:
        """f(per) = a + b / per^2 [-]."""
        return self.a + self.b / np.asarray(per, dtype=float) ** 2

    def max_yh(self, limit: float, per: float | np.ndarray) -> float | np.ndarray:
        """Eq. 21: Max(yh) = limit / f(per) [m], for a lateral limit [m]."""
        return limit / self.factor(per)


PAPER_FIT = PeakFit(
    a=PAPER_A, b=PAPER_B, r2=math.nan, max_relative_error=math.nan, points=0, source="paper"
)


def fit_peak_model(lines: Sequence[PeakLine], source: str = "exact") -> PeakFit:
    """Fit eq. 20 to the exact (source="exact") or cart-table ("cart_table") peaks of ``lines``."""
    rows, values = [], []
    for line in lines:
        peaks = line.peak if source == "exact" else line.peak_cart
        for yh, peak in zip(line.yh, peaks):
            if math.isfinite(peak):
                rows.append((yh, yh / line.per**2))
                values.append(peak)
    if len(values) < 3:
        raise ValueError("lines: fewer than three reachable points to fit")
    matrix, target = np.array(rows), np.array(values)
    (a, b), *_ = np.linalg.lstsq(matrix, target, rcond=None)
    fitted = matrix @ np.array([a, b])
    r2 = 1.0 - float(np.sum((target - fitted) ** 2)) / float(np.sum((target - target.mean()) ** 2))
    return PeakFit(
        a=float(a),
        b=float(b),
        r2=r2,
        max_relative_error=float(np.max(np.abs(fitted - target) / target)),
        points=len(values),
        source=source,
    )
