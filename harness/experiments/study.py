"""One kind of the chapter-5 study as `harness experiment KIND` runs it: the contours or sweeps on two squares,
their PNGs, and the Markdown report (`KIND.md`) beside them, whose table rows a reader compares with the
thesis's Fig. 5.1-5.5 and Table 5.1."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from rich.console import Console

from harness.console import progress_bar
from harness.experiments import chapter5 as ex
from planner.errors import InputError
from planner.geometry import coverage_heading_to_compass_deg as compass
from planner.scenario import Scenario
from planner.search import SolverOptions

KINDS = ("heading-contour", "distance-sweep", "radius-sweep", "solver-table")
SOLVERS = ("lkh", "ilp", "exact")


@dataclass(frozen=True)
class StudySettings:
    """What one run of the study solves: the layout, the solvers and their effort (checked on construction)."""

    kind: str
    solvers: tuple[str, ...] = ("lkh",)
    no_reentry_only: bool = False
    """Only the variant without re-entries (else both, with re-entries first)."""
    step_deg: float = 2.0
    """The heading-contour grid step."""
    turn_radius_m: float = 85.0
    footprint_m: float = 75.0
    distance_m: float | None = None
    """The distance between the regions; None: 50 m, or 250 m for the radius sweep."""
    contour_distance_m: float = 50.0
    """The sweeps fix each variant's headings at its best pair on the contour at this distance."""
    ilp_time_limit_s: float = 60.0
    lkh_runs: int = 3
    lkh_trials: int = 300
    workers: int = 2

    def __post_init__(self) -> None:
        for option, value in (("turn-radius", self.turn_radius_m), ("footprint", self.footprint_m),
                              ("step", self.step_deg), ("ilp-time-limit", self.ilp_time_limit_s)):
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"--{option} must be > 0, got {value:g}")
        if self.step_deg > 90:
            raise InputError(f"--step must be in (0°, 90°], got {self.step_deg:g}°")
        if self.lkh_runs < 1 or self.lkh_trials < 1:
            raise InputError("--lkh-runs and --lkh-trials must be ≥ 1")

    @property
    def distance(self) -> float:
        if self.distance_m is not None:
            return self.distance_m
        return 250.0 if self.kind == "radius-sweep" else 50.0

    @property
    def variants(self) -> list[bool]:
        """The no_reentry flags flown."""
        return [True] if self.no_reentry_only else [False, True]

    def options(self, solver: str) -> SolverOptions:
        return SolverOptions(solver=solver, runs=self.lkh_runs, max_trials=self.lkh_trials,
                             ilp_time_limit_s=self.ilp_time_limit_s)


def run_study(settings: StudySettings, out: Path, console: Console) -> tuple[Path, list[str]]:
    """Solve, plot into `out` and write `out/KIND.md`; returns that file and its lines. Progress bars go to
    `console`."""
    if settings.kind in ("heading-contour", "solver-table"):
        report = _contour_report(settings, out, console)
    else:
        report = _sweep_report(settings, out, console)
    md = out / f"{settings.kind}.md"
    md.write_text("\n".join(report) + "\n")
    return md, report


def _contour(s: StudySettings, console: Console, solver: str, no_reentry: bool,
             scenario: Scenario | None = None) -> ex.Contour:
    """The heading contour of one solver and variant on `scenario` (default: the squares `s.distance` apart)."""
    if scenario is None:
        scenario = ex.two_squares(s.distance, s.turn_radius_m, s.footprint_m)
    with progress_bar(console, f"{_label(solver, no_reentry)} contour", "combinations") as update:
        return ex.heading_contour(scenario, s.options(solver), no_reentry, s.step_deg, s.workers, update)


def _contour_report(s: StudySettings, out: Path, console: Console) -> list[str]:
    """The heading contour of every solver and variant: a PNG each, one table row each, and LKH's gap to the
    ILP where both ran."""
    report: list[str] = []
    rows = []
    contours: dict[tuple[str, bool], ex.Contour] = {}
    for solver in s.solvers:
        for no_reentry in s.variants:
            c = contours[solver, no_reentry] = _contour(s, console, solver, no_reentry)
            a, b, best = c.best()
            png = out / f"contour-{solver}-{'no-reentry' if no_reentry else 'reentry'}.png"
            title = f"{_label(solver, no_reentry)}: {s.distance:g} m apart, R = {s.turn_radius_m:g} m"
            ex.plot_contour(c, png, title)
            rows.append((_label(solver, no_reentry), best, c.lengths.max(), c.lengths.mean(), c.elapsed_s,
                         compass(a), compass(b), png.name))
    report.append(f"Two 500 m squares {s.distance:g} m apart, R = {s.turn_radius_m:g} m, f = {s.footprint_m:g} m, "
                  f"{s.step_deg:g}° heading grid ({len(c.headings) ** 2} combinations per row).\n")
    report.append("| solver | best [m] | worst [m] | mean [m] | time [s] | best headings (compass) | plot |")
    report.append("|---|---|---|---|---|---|---|")
    for label, best, worst, mean, t, a, b, png in rows:
        report.append(f"| {label} | {best:.0f} | {worst:.0f} | {mean:.0f} | {t:.0f} | ({a:.0f}°, {b:.0f}°) "
                      f"| {png} |")
    for no_reentry in s.variants:
        if ("lkh", no_reentry) in contours and ("ilp", no_reentry) in contours:
            exact = contours["ilp", no_reentry]
            gap = _gaps(contours["lkh", no_reentry].lengths, exact.lengths, exact.proven)
            report.append(f"\nLKH against the ILP{'' if no_reentry else ' with re-entries'}: longer on "
                          f"{int((gap > 1e-6).sum())} of the {gap.size} heading pairs the ILP proved "
                          f"(of {exact.proven.size}), worst {100 * _worst(gap):.3f} %.")
    return report


def _sweep_report(s: StudySettings, out: Path, console: Console) -> list[str]:
    """A distance or radius sweep at each variant's best headings on the contour: one PNG, LKH's gap to the
    ILP per curve, and a table of every point."""
    report: list[str] = []
    pairs = {}
    at = ex.two_squares(s.contour_distance_m, s.turn_radius_m, s.footprint_m)
    for no_reentry in s.variants:
        a, b, _ = _contour(s, console, "lkh", no_reentry, at).best()
        pairs[no_reentry] = (a, b)
    if s.kind == "distance-sweep":
        xs = np.arange(50.0, 400.0 + 1e-9, 5.0)
        scenarios = [ex.two_squares(x, s.turn_radius_m, s.footprint_m) for x in xs]
        xlabel, marker = "distance between the regions [m]", None
    else:
        xs = np.arange(1.0, 150.0 + 1e-9, 1.0)
        base = ex.two_squares(s.distance, s.turn_radius_m, s.footprint_m)
        scenarios = [replace(base, turn_radius_m=x) for x in xs]
        xlabel, marker = "turning radius [m]", s.turn_radius_m
    curves: dict[str, ex.Sweep] = {}
    for solver in s.solvers:
        options = s.options(solver)
        for no_reentry in s.variants:
            for a, b in pairs.values():
                label = f"{_label(solver, no_reentry)} at ({compass(a):.0f}°, {compass(b):.0f}°)"
                with progress_bar(console, label, "cases") as update:
                    curves[label] = ex.sweep(scenarios, (a, b), options, no_reentry, update)
    png = out / f"{s.kind}.png"
    ex.plot_curves(xs, {label: c.lengths for label, c in curves.items()}, png, xlabel,
                   f"{s.kind}: two 500 m squares", marker)
    for label, lkh in curves.items():
        exact = curves.get(label.replace("LKH", "ILP"))
        if label.startswith("LKH") and exact is not None:
            gap = _gaps(lkh.lengths, exact.lengths, exact.proven)
            report.insert(1, f"{label}: LKH above the ILP at {int((gap > 1e-6).sum())} of the {gap.size} "
                             f"points the ILP proved (of {len(xs)}), worst {100 * _worst(gap):.3f} %; "
                             f"LKH {1e3 * np.median(lkh.seconds):.0f} ms per point (median)")
    apart = "" if s.kind == "distance-sweep" else f", regions {s.distance:g} m apart"
    report.append(f"{s.kind}: headings fixed at each variant's best pair on the {s.step_deg:g}° contour "
                  f"at {s.contour_distance_m:g} m, R = {s.turn_radius_m:g} m{apart}. Plot: {png.name}\n")
    report.append("| " + xlabel + " | " + " | ".join(curves) + " |")
    report.append("|---" * (len(curves) + 1) + "|")
    for i, x in enumerate(xs):
        report.append(f"| {x:g} | " + " | ".join(f"{c.lengths[i]:.0f}" for c in curves.values()) + " |")
    return report


def _label(solver: str, no_reentry: bool) -> str:
    return f"{solver.upper()}{'' if no_reentry else ' R'}"


def _gaps(lkh: np.ndarray, exact: np.ndarray, proven: np.ndarray) -> np.ndarray:
    """LKH's relative excess over the exact solver, where the exact solver proved optimality."""
    return lkh[proven] / exact[proven] - 1.0


def _worst(gap: np.ndarray) -> float:
    return float(gap.max()) if gap.size else float("nan")
