"""``quad-gait analyze``: the paper's fig. 8-16 analyses for our robots, as tables, CSV, JSON
and PNG.

    quad-gait analyze [--robot NAME|both] [--out DIR] [--rate HZ] [--no-plan]

For each robot: the peak lateral ZMP against yh per per with the eq. 20 fit (fig. 8), the
largest yh against per (eq. 21, fig. 9), the smallest yh from the swinging leg with the
feasible window (fig. 13), the NLP's (per, yh) checked against the window, and ZMP routes over
the support polygons (fig. 14-16).  Files written to DIR (default ``out/analysis``):
``analysis.json`` (every number), ``<robot>_sweep.csv``, ``<robot>_windows.csv``,
``<robot>_fit.csv``, ``<robot>_fig8_peak_zmp.png``, ``<robot>_fig9_max_yh.png``,
``<robot>_fig13_window.png`` and ``<robot>_route_per<per>_yh<mm>.png``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from .analysis_records import analysis_record, window_record
from .lateral_peak import PAPER_A, PAPER_B, PeakFit
from .periodic_cycles import ZmpRoute
from ..model.robot_model import ROBOT_NAMES
from .robot_analysis import DEFAULT_COMMANDS, RobotAnalysis, analyze_robot
from .yh_windows import PAPER_WINDOWS

ANALYSED = tuple(DEFAULT_COMMANDS)
"""The robots ``--robot both`` analyses: the paper's robot and Solo-12 (any shipped robot can be
named)."""


def _cm(value: float) -> str:
    return "   -  " if not math.isfinite(value) else f"{100 * value:6.2f}"


def print_tables(analysis: RobotAnalysis, out=None) -> None:
    """The fit, the per lines and the window table, in cm for yh (as the paper quotes them),
    to ``out`` (default: the current sys.stdout)."""
    out = sys.stdout if out is None else out
    c = analysis.command
    print(
        f"\n=== {analysis.robot}: length {c.length} m, height {c.height} m, speed {c.speed} m/s, "
        f"T = {c.step_duration:.3f} s, lateral limit {analysis.limit:.4f} m, "
        f"{analysis.rate:.0f} Hz",
        file=out,
    )
    print("eq. 20 fit  ZMP_max = (a + b / per^2) yh", file=out)
    print(
        f"  {'source':<12} {'a':>8} {'b':>8} {'R^2':>10} {'max rel err':>12} {'points':>7}",
        file=out,
    )
    for name, fit in (("exact", analysis.fit), ("cart-table", analysis.fit_cart)):
        print(
            f"  {name:<12} {fit.a:8.4f} {fit.b:8.4f} {fit.r2:10.6f} "
            f"{fit.max_relative_error:12.4f} {fit.points:7d}",
            file=out,
        )
    print(f"  {'paper':<12} {PAPER_A:8.4f} {PAPER_B:8.4f}", file=out)
    print("fig. 8 lines  peak = f(per) yh (through the origin)", file=out)
    print(
        f"  {'per':>5} {'f exact':>9} {'R^2':>10} {'f cart':>9} {'R^2 cart':>10} {'f fit':>8} "
        f"{'f paper':>8}",
        file=out,
    )
    for per in analysis.figure_pers:
        line = analysis.at(per).line
        print(
            f"  {per:5.2f} {line.slope:9.4f} {line.r2:10.6f} {line.slope_cart:9.4f} "
            f"{line.r2_cart:10.6f} {float(analysis.fit.factor(per)):8.4f} "
            f"{PAPER_A + PAPER_B / per ** 2:8.4f}",
            file=out,
        )
    print(
        "feasible windows [cm]: min yh (swing phases) .. max yh (eq. 21: lateral limit - margin "
        "over this per's line; 'fit' with the fitted f); kin = reach/joint-limit bound; "
        "upper = min(max, swing upper end, kin)",
        file=out,
    )
    print(
        f"  {'per':>5} {'margin':>6} {'min':>6} {'max':>6} {'fit':>6} {'upper':>6} {'kin':>6} "
        f"{'window':>8} {'all':>5}   paper [min, max]",
        file=out,
    )
    for per in analysis.figure_pers:
        paper = PAPER_WINDOWS.get(round(per, 2))
        for window in analysis.at(per).windows:
            quoted = (
                f"[{_cm(paper[0]).strip()}, {_cm(paper[1]).strip()}]"
                if paper and window.margin == 0.0
                else ""
            )
            print(
                f"  {per:5.2f} {100 * window.margin:6.1f} {_cm(window.min_yh)} "
                f"{_cm(window.max_yh)} {_cm(window.max_yh_fit)} {_cm(window.upper)} "
                f"{_cm(window.kinematic_yh)} {'yes' if window.feasible else 'empty':>8} "
                f"{'yes' if window.feasible_all else 'no':>5}   {quoted}",
                file=out,
            )
    nlp = analysis.nlp
    if nlp is not None:
        if nlp.success:
            inside = ", ".join(
                f"margin {100 * w.margin:.0f} cm [{_cm(w.min_yh).strip()}, "
                f"{_cm(w.upper).strip()}]: {'inside' if ok else 'OUTSIDE'}"
                for w, ok in zip(nlp.windows, nlp.inside)
            )
            print(
                f"NLP (from standing): per {nlp.per:.4f}, yh {100 * nlp.yh:.2f} cm, "
                f"re-check margin {100 * nlp.recheck_margin:.2f} cm; window at its per: {inside}",
                file=out,
            )
        else:
            print(f"NLP (from standing): failed: {nlp.reason}", file=out)
    print(f"{analysis.evaluations} cycles evaluated in {analysis.runtime:.1f} s", file=out)


# --- files --------------------------------------------------------------------------------------
def write_csv(analysis: RobotAnalysis, folder: Path) -> list[Path]:
    """The sweep, the windows and the fit as CSV (metres)."""
    paths = []
    path = folder / f"{analysis.robot}_sweep.csv"
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["per", "yh_m", "peak_lateral_zmp_m", "peak_lateral_zmp_cart_table_m"])
        for item in analysis.pers:
            for yh, peak, cart in zip(item.line.yh, item.line.peak, item.line.peak_cart):
                writer.writerow([item.line.per, yh, peak, cart])
    paths.append(path)
    path = folder / f"{analysis.robot}_windows.csv"
    with path.open("w", newline="") as handle:
        rows = [window_record(w) for item in analysis.pers for w in item.windows]
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in row.items()} for row in rows)
    paths.append(path)
    path = folder / f"{analysis.robot}_fit.csv"
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["source", "a", "b", "r2", "max_relative_error", "points"])
        for fit in (analysis.fit, analysis.fit_cart):
            writer.writerow([fit.source, fit.a, fit.b, fit.r2, fit.max_relative_error, fit.points])
        writer.writerow(["paper", PAPER_A, PAPER_B, "", "", ""])
        for item in analysis.pers:
            writer.writerow(
                [f"line per={item.line.per}", item.line.slope, "", item.line.r2, "", ""]
            )
    paths.append(path)
    return paths


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_fig8(analysis: RobotAnalysis, path: Path) -> None:
    """Peak lateral ZMP against yh for the figure pers: exact (dots), cart-table (crosses), fit."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    top = 0.0
    for colour, per in zip(colours, analysis.figure_pers):
        line = analysis.at(per).line
        yh = np.array(line.yh)
        axes.plot(
            yh, line.peak, "o", color=colour, label=f"per {per:.1f} exact (f = {line.slope:.2f})"
        )
        axes.plot(yh, line.peak_cart, "x", color=colour, alpha=0.7)
        grid = np.linspace(0.0, yh.max(), 50)
        axes.plot(grid, analysis.fit.factor(per) * grid, "-", color=colour, lw=1)
        top = max(top, np.nanmax(line.peak))
    axes.axhline(
        analysis.limit, color="k", ls="--", lw=1, label=f"lateral edge {analysis.limit:.3f} m"
    )
    axes.plot(
        [], [], "k-", lw=1, label=f"fit ({analysis.fit.a:.3f} + {analysis.fit.b:.3f}/per²) yh"
    )
    axes.plot([], [], "kx", label="cart-table")
    axes.set_xlabel("yh [m]")
    axes.set_ylabel("peak |ZMP_y - mid-line| in the lateral shift [m]")
    axes.set_title(f"{analysis.robot}: peak lateral ZMP vs yh (cf. paper fig. 8)")
    axes.set_ylim(0.0, min(top * 1.05, 3.0 * analysis.limit))
    axes.legend(fontsize="small")
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def _curves(analysis: RobotAnalysis, margin: float) -> dict[str, np.ndarray]:
    rows = [analysis.window(item.line.per, margin) for item in analysis.pers]
    return {
        key: np.array([getattr(w, key) if key != "upper" else w.upper for w in rows])
        for key in (
            "per",
            "max_yh",
            "max_yh_fit",
            "min_yh",
            "upper",
            "kinematic_yh",
            "swing_upper_yh",
        )
    }


def plot_fig9(analysis: RobotAnalysis, path: Path) -> None:
    """Largest yh against per from the lateral limit (eq. 21), per margin, with the fit and the
    paper's eq. 20-21 (its a, b over this robot's limit)."""
    plt = _pyplot()
    figure, axes = plt.subplots(figsize=(7, 5))
    grid = np.linspace(
        min(i.line.per for i in analysis.pers), max(i.line.per for i in analysis.pers), 100
    )
    for margin, style in zip(analysis.margins, ("o-", "s-")):
        curve = _curves(analysis, margin)
        axes.plot(
            curve["per"],
            curve["max_yh"],
            style,
            ms=4,
            label=f"exact, margin {margin:.2f} m: (limit - margin) / f(per)",
        )
        axes.plot(
            grid,
            analysis.fit.max_yh(analysis.limit - margin, grid),
            "--",
            lw=1,
            label=f"fit eq. 21, margin {margin:.2f} m",
        )
    axes.plot(
        grid,
        PeakFit(PAPER_A, PAPER_B, math.nan, math.nan, 0).max_yh(analysis.limit, grid),
        "k:",
        label=f"paper's a, b with limit {analysis.limit:.3f} m",
    )
    if analysis.robot == "default":
        quoted = [(per, mx) for per, (_, mx) in PAPER_WINDOWS.items() if math.isfinite(mx)]
        axes.plot(*zip(*quoted), "k*", ms=10, label="paper's quoted max yh (cm read as 0.01 m)")
    axes.set_xlabel("per [-]")
    axes.set_ylabel("max yh [m]")
    axes.set_title(f"{analysis.robot}: largest yh from the lateral limit (cf. paper fig. 9)")
    axes.legend(fontsize="small")
    axes.grid(alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def plot_fig13(analysis: RobotAnalysis, path: Path) -> None:
    """Smallest yh (swing phases) and largest yh (lateral) against per: the feasible window."""
    plt = _pyplot()
    figure, panels = plt.subplots(
        1,
        len(analysis.margins),
        figsize=(6 * len(analysis.margins), 5),
        sharey=True,
        squeeze=False,
    )
    for axes, margin in zip(panels[0], analysis.margins):
        curve = _curves(analysis, margin)
        per = curve["per"]
        axes.plot(
            per, curve["min_yh"], "o-", color="tab:blue", ms=4, label="min yh (swinging leg)"
        )
        axes.plot(
            per, curve["max_yh"], "s-", color="tab:red", ms=4, label="max yh (lateral limit)"
        )
        axes.plot(per, curve["kinematic_yh"], "-", color="0.5", label="reach / joint limits")
        swing_upper = np.where(
            curve["swing_upper_yh"] < curve["kinematic_yh"] - 1e-6, curve["swing_upper_yh"], np.nan
        )
        axes.plot(
            per, swing_upper, "^-", color="tab:purple", ms=4, label="swing phases' upper end"
        )
        low = curve["min_yh"]
        high = curve["upper"]
        ok = np.isfinite(low) & (low <= high)
        axes.fill_between(
            per,
            np.where(ok, low, np.nan),
            np.where(ok, high, np.nan),
            color="tab:green",
            alpha=0.25,
            label="feasible window",
        )
        if analysis.robot == "default" and margin == 0.0:
            for p, (mn, mx) in PAPER_WINDOWS.items():
                axes.plot([p], [mn], "b*", ms=10)
                if math.isfinite(mx):
                    axes.plot([p], [mx], "r*", ms=10)
            axes.plot([], [], "k*", label="paper's quoted min (blue) / max (red)")
        axes.set_xlabel("per [-]")
        axes.set_title(f"{analysis.robot}, ZMP margin {margin:.2f} m (cf. paper fig. 13)")
        axes.grid(alpha=0.3)
        axes.legend(fontsize="small")
    panels[0][0].set_ylabel("yh [m]")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    plt.close(figure)


def plot_route(robot: str, route: ZmpRoute, path: Path) -> None:
    """The ZMP route over the support triangles of the swing phases (fig. 14-16), and the lateral
    ZMP against time with the lateral edges."""
    plt = _pyplot()
    figure, (left, right) = plt.subplots(
        1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1, 1.3]}
    )
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for step, phase, vertices in route.polygons:
        if phase == 1:
            continue
        closed = np.vstack([vertices, vertices[:1]])
        left.plot(closed[:, 0], closed[:, 1], color=colours[step], lw=1, alpha=0.8)
    for step in sorted(set(route.step.tolist())):
        swing = (route.step == step) & (route.phase >= 2)
        left.plot(
            route.zmp[swing, 0],
            route.zmp[swing, 1],
            "-",
            lw=1.5,
            color=colours[step],
            label=f"step {step + 1} swing (its triangle)",
        )
        shift = (route.step == step) & (route.phase == 1)
        left.plot(
            route.zmp[shift, 0],
            route.zmp[shift, 1],
            "-",
            lw=1,
            color="k",
            label="phase 1 (four feet)" if step == 0 else None,
        )
    left.plot(route.body[:, 0], route.body[:, 1], ":", color="0.5", label="body")
    for side in (1, -1):
        left.axhline(route.mid_line + side * route.limit, color="k", lw=0.8, ls="--")
    left.set_aspect("equal")
    left.set_xlabel("x [m]")
    left.set_ylabel("y [m]")
    left.set_ylim(route.mid_line - 1.6 * route.limit, route.mid_line + 1.6 * route.limit)
    left.legend(fontsize="x-small", loc="upper right")
    right.plot(route.time, route.zmp[:, 1] - route.mid_line, color="tab:red", label="ZMP_y exact")
    right.plot(
        route.time,
        route.zmp_cart[:, 1] - route.mid_line,
        "--",
        color="tab:orange",
        label="ZMP_y cart-table",
    )
    right.plot(route.time, route.body[:, 1] - route.mid_line, ":", color="0.4", label="body y")
    right.plot(route.time, route.margin, color="tab:green", label="margin (exact)")
    for side in (1, -1):
        right.axhline(side * route.limit, color="k", lw=0.8, ls="--")
    right.axhline(0.0, color="k", lw=0.5)
    right.set_xlabel("t [s]")
    right.set_ylabel("[m] (from the mid-line)")
    right.set_ylim(-1.6 * route.limit, 1.6 * route.limit)
    right.legend(fontsize="x-small")
    right.grid(alpha=0.3)
    figure.suptitle(
        f"{robot}: ZMP route, per {route.per:.2f}, yh {route.yh:.4f} m; smallest margin "
        f"{float(np.min(route.margin)):+.4f} m (cf. paper fig. 14-16)"
    )
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_outputs(analysis: RobotAnalysis, folder: Path) -> list[Path]:
    """Every CSV and PNG of one robot."""
    paths = write_csv(analysis, folder)
    for name, plot in (
        ("fig8_peak_zmp", plot_fig8),
        ("fig9_max_yh", plot_fig9),
        ("fig13_window", plot_fig13),
    ):
        paths.append(folder / f"{analysis.robot}_{name}.png")
        plot(analysis, paths[-1])
    for route in analysis.routes:
        paths.append(
            folder / f"{analysis.robot}_route_per{route.per:.1f}_yh{1000 * route.yh:.1f}mm.png"
        )
        plot_route(analysis.robot, route, paths[-1])
    return paths


RATE = (20.0, 1000.0)
"""--rate bounds [Hz]."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quad-gait analyze",
        description="The paper's ZMP analyses (fig. 8-16) for our robots.",
    )
    parser.add_argument(
        "--robot",
        choices=(*ROBOT_NAMES, "both"),
        default="both",
        help="robot to analyse (default both: the paper's robot and Solo-12)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/analysis"),
        help="output folder (default out/analysis)",
    )
    parser.add_argument(
        "--rate",
        type=float,
        default=200.0,
        help="sample rate [Hz] of the evaluated cycles, 20 .. 1000 (default 200)",
    )
    parser.add_argument(
        "--no-plan", action="store_true", help="skip the NLP solve and its window check"
    )
    return parser


def analyze_main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``quad-gait analyze``; returns the exit status: 0, 2 for a bad argument
    (one line on stderr, checked before any work: --rate in RATE, --out a folder that can be
    written or created), 1 for a write that failed later (one line)."""
    from ..cli import UsageError, check_output_folder, fail

    prog = "quad-gait analyze"
    args = build_parser().parse_args(argv)
    low, high = RATE
    if not (math.isfinite(args.rate) and low <= args.rate <= high):
        return fail(prog, f"--rate: must be in [{low:g}, {high:g}] Hz, got {args.rate}")
    try:
        check_output_folder("--out", args.out)
    except UsageError as error:
        return fail(prog, error)
    try:
        return _analyze(args)
    except OSError as error:
        where = f" {error.filename}" if error.filename else ""
        return fail(prog, f"cannot write{where}: {error.strerror or error}", status=1)


def _analyze(args: argparse.Namespace) -> int:
    robots = ANALYSED if args.robot == "both" else (args.robot,)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    records, written = [], []
    for robot in robots:
        analysis = analyze_robot(
            robot,
            rate=args.rate,
            plan=not args.no_plan,
            progress=lambda message: print(message, flush=True),
        )
        print_tables(analysis)
        written += write_outputs(analysis, args.out)
        records.append(analysis_record(analysis))
    path = args.out / "analysis.json"
    path.write_text(json.dumps({"robots": records}, indent=1, allow_nan=False))
    written.append(path)
    print(f"\nwrote {len(written)} files to {args.out} in {time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(analyze_main())
