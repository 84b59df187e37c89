"""`harness experiment`: the thesis's chapter-5 study on two square regions, with PNGs and Markdown."""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
from rich.console import Console

from harness.console import progress_bar
from harness.experiments import chapter5 as ex
from harness.flight.orchestrator import output_folder
from planner.errors import InputError
from planner.geometry import coverage_heading_to_compass_deg as compass
from planner.scenario import Scenario
from planner.search import SolverOptions

KINDS = ("heading-contour", "distance-sweep", "radius-sweep", "solver-table")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("experiment", help="rerun the thesis's chapter-5 experiments (two 500 m squares)",
                       description=ex.__doc__.splitlines()[0] + " " + " ".join(ex.__doc__.splitlines()[1:]))
    p.add_argument("kind", choices=KINDS)
    p.add_argument("--solver", nargs="+", choices=("lkh", "ilp", "exact"), default=["lkh"],
                   help="solvers to compare (default lkh; ilp is the thesis's CPLEX baseline, with HiGHS)")
    p.add_argument("--no-reentry", action="store_true", help="only the variant without re-entries")
    p.add_argument("--step", type=float, default=2.0, metavar="DEG", help="heading-contour grid step (default 2°)")
    p.add_argument("--turn-radius", type=float, default=85.0, metavar="M")
    p.add_argument("--footprint", type=float, default=75.0, metavar="M")
    p.add_argument("--distance", type=float, default=None, metavar="M",
                   help="distance between the regions (default 50 m; 250 m for the radius sweep)")
    p.add_argument("--contour-distance", type=float, default=50.0, metavar="M",
                   help="sweeps fix each variant's headings at its best pair on the contour at this distance "
                        "(default 50 m, the thesis's initial setup)")
    p.add_argument("--ilp-time-limit", type=float, default=60.0, metavar="S")
    p.add_argument("--lkh-runs", type=int, default=3, metavar="N", help="LKH runs per combination (default 3)")
    p.add_argument("--lkh-trials", type=int, default=300, metavar="N", help="LKH max trials per run (default 300)")
    p.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    p.add_argument("--out", type=Path, default=Path("out/experiments"), help="folder for PNGs and Markdown")
    p.set_defaults(run=run)


def _modes(args: argparse.Namespace) -> list[bool]:
    return [True] if args.no_reentry else [False, True]


def _options(args: argparse.Namespace, solver: str) -> SolverOptions:
    if args.lkh_runs < 1 or args.lkh_trials < 1:
        raise InputError("--lkh-runs and --lkh-trials must be ≥ 1")
    return SolverOptions(solver=solver, runs=args.lkh_runs, max_trials=args.lkh_trials,
                         ilp_time_limit_s=args.ilp_time_limit)


def _label(solver: str, no_reentry: bool) -> str:
    return f"{solver.upper()}{'' if no_reentry else ' R'}"


def _gaps(lkh: np.ndarray, exact: np.ndarray, proven: np.ndarray) -> np.ndarray:
    """LKH's relative excess over the exact solver, where the exact solver proved optimality."""
    return lkh[proven] / exact[proven] - 1.0


def _worst(gap: np.ndarray) -> float:
    return float(gap.max()) if gap.size else float("nan")


def run(args: argparse.Namespace) -> int:
    for name in ("turn_radius", "footprint", "step", "ilp_time_limit"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"--{name.replace('_', '-')} must be > 0, got {value:g}")
    if args.step > 90:
        raise InputError(f"--step must be in (0°, 90°], got {args.step:g}°")
    output_folder(args.out)
    console = Console(stderr=True)
    report: list[str] = []
    distance = args.distance if args.distance is not None else (250.0 if args.kind == "radius-sweep" else 50.0)
    base = ex.two_squares(distance, args.turn_radius, args.footprint)

    def contour(solver: str, no_reentry: bool, scenario: Scenario = base) -> ex.Contour:
        options = _options(args, solver)
        with progress_bar(console, f"{_label(solver, no_reentry)} contour", "combinations") as update:
            return ex.heading_contour(scenario, options, no_reentry, args.step, args.workers, update)

    if args.kind in ("heading-contour", "solver-table"):
        rows = []
        contours: dict[tuple[str, bool], ex.Contour] = {}
        for solver in args.solver:
            for no_reentry in _modes(args):
                c = contours[solver, no_reentry] = contour(solver, no_reentry)
                a, b, best = c.best()
                png = args.out / f"contour-{solver}-{'no-reentry' if no_reentry else 'reentry'}.png"
                title = f"{_label(solver, no_reentry)}: {distance:g} m apart, R = {args.turn_radius:g} m"
                ex.plot_contour(c, png, title)
                rows.append((_label(solver, no_reentry), best, c.lengths.max(), c.lengths.mean(), c.elapsed_s,
                             compass(a), compass(b), png.name))
        report.append(f"Two 500 m squares {distance:g} m apart, R = {args.turn_radius:g} m, f = {args.footprint:g} m, "
                      f"{args.step:g}° heading grid ({len(c.headings) ** 2} combinations per row).\n")
        report.append("| solver | best [m] | worst [m] | mean [m] | time [s] | best headings (compass) | plot |")
        report.append("|---|---|---|---|---|---|---|")
        for label, best, worst, mean, t, a, b, png in rows:
            report.append(f"| {label} | {best:.0f} | {worst:.0f} | {mean:.0f} | {t:.0f} | ({a:.0f}°, {b:.0f}°) "
                          f"| {png} |")
        for no_reentry in _modes(args):
            if ("lkh", no_reentry) in contours and ("ilp", no_reentry) in contours:
                exact = contours["ilp", no_reentry]
                gap = _gaps(contours["lkh", no_reentry].lengths, exact.lengths, exact.proven)
                report.append(f"\nLKH against the ILP{'' if no_reentry else ' with re-entries'}: longer on "
                              f"{int((gap > 1e-6).sum())} of the {gap.size} heading pairs the ILP proved "
                              f"(of {exact.proven.size}), worst {100 * _worst(gap):.3f} %.")
    else:
        pairs = {}
        at = ex.two_squares(args.contour_distance, args.turn_radius, args.footprint)
        for no_reentry in _modes(args):
            a, b, _ = contour("lkh", no_reentry, at).best()
            pairs[no_reentry] = (a, b)
        if args.kind == "distance-sweep":
            xs = np.arange(50.0, 400.0 + 1e-9, 5.0)
            scenarios = [ex.two_squares(x, args.turn_radius, args.footprint) for x in xs]
            xlabel, marker = "distance between the regions [m]", None
        else:
            xs = np.arange(1.0, 150.0 + 1e-9, 1.0)
            scenarios = [replace(base, turn_radius_m=x) for x in xs]
            xlabel, marker = "turning radius [m]", args.turn_radius
        curves: dict[str, ex.Sweep] = {}
        for solver in args.solver:
            options = _options(args, solver)
            for no_reentry in _modes(args):
                for a, b in pairs.values():
                    label = f"{_label(solver, no_reentry)} at ({compass(a):.0f}°, {compass(b):.0f}°)"
                    with progress_bar(console, label, "cases") as update:
                        curves[label] = ex.sweep(scenarios, (a, b), options, no_reentry, update)
        png = args.out / f"{args.kind}.png"
        ex.plot_curves(xs, {label: c.lengths for label, c in curves.items()}, png, xlabel,
                       f"{args.kind}: two 500 m squares", marker)
        for label, lkh in curves.items():
            exact = curves.get(label.replace("LKH", "ILP"))
            if label.startswith("LKH") and exact is not None:
                gap = _gaps(lkh.lengths, exact.lengths, exact.proven)
                report.insert(1, f"{label}: LKH above the ILP at {int((gap > 1e-6).sum())} of the {gap.size} "
                                 f"points the ILP proved (of {len(xs)}), worst {100 * _worst(gap):.3f} %; "
                                 f"LKH {1e3 * np.median(lkh.seconds):.0f} ms per point (median)")
        apart = "" if args.kind == "distance-sweep" else f", regions {distance:g} m apart"
        report.append(f"{args.kind}: headings fixed at each variant's best pair on the {args.step:g}° contour "
                      f"at {args.contour_distance:g} m, R = {args.turn_radius:g} m{apart}. Plot: {png.name}\n")
        report.append("| " + xlabel + " | " + " | ".join(curves) + " |")
        report.append("|---" * (len(curves) + 1) + "|")
        for i, x in enumerate(xs):
            report.append(f"| {x:g} | " + " | ".join(f"{c.lengths[i]:.0f}" for c in curves.values()) + " |")
    md = args.out / f"{args.kind}.md"
    md.write_text("\n".join(report) + "\n")
    Console().print("\n".join(report[:12]))
    console.print(f"written: {md} and the PNGs beside it")
    return 0
