"""`harness plan`: the shortest Dubins coverage path of a scenario, as a table, plan.json and a PNG."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os

from rich.console import Console
from rich.table import Table

from harness.console import progress_bar
from harness.plan.cache import PlanSettings, plan_cached
from planner.errors import InputError
from planner.gtsp import AUTO_EXACT_MAX_CLUSTERS, FORMULATIONS
from planner.plan import SEARCHES, CoveragePlan
from planner.scenario import Scenario, load_scenario
from planner.search import SOLVERS, SolverOptions


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a scenario's shortest Dubins coverage path",
        description="Plan the shortest Dubins coverage path over a scenario's regions (the thesis's method: "
        "segments per region and heading, GTSP solved with LKH, best heading combination).",
    )
    add_scenario_argument(p)
    add_planning_arguments(p)
    p.add_argument("--out", metavar="PLAN.json", help="write the plan (with the path sampled at 1 m) here")
    p.add_argument("--plot", metavar="PLAN.png", help="write a PNG of regions, segments and path here")
    p.set_defaults(run=run)


def add_scenario_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="a scenario name in missions/ (e.g. scenario3) or a path to a scenario JSON")


def add_planning_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by every command that plans (plan, export, fly)."""
    g = p.add_argument_group("planning")
    g.add_argument("--turn-radius", type=float, metavar="M", help="Dubins turning radius (default: scenario's, 85 m)")
    g.add_argument("--footprint", type=float, metavar="M", help="camera footprint width (default: from the camera)")
    g.add_argument("--heading-step", type=float, default=5.0, metavar="DEG",
                   help="coverage-heading grid step in (0, 90] degrees (default 5)")
    g.add_argument("--search", choices=SEARCHES, default="bounded",
                   help="bounded: bound-pruned grid + 1° refinement (default); exhaustive: every grid combination")
    g.add_argument("--no-reentry", action="store_true", help="cover each region in one go (no re-entries)")
    g.add_argument("--optimize-strips", action="store_true",
                   help="beyond the thesis: slide each region's strips within their slack and trim segment ends "
                        "to where the camera's images still reach the region (coverage kept ≥ 99.9 %%)")
    g.add_argument("--convex-hull", action="store_true", help="plan non-convex regions as their convex hulls")
    g.add_argument("--solver", choices=SOLVERS, default="auto",
                   help="GTSP solver per combination: auto (default: Held-Karp up to "
                        f"{AUTO_EXACT_MAX_CLUSTERS} segments, LKH above), LKH (the thesis's), Held-Karp "
                        "(exact, ≤ 18 segments) or the thesis's DFJ ILP with HiGHS (exact within --ilp-time-limit)")
    g.add_argument("--ilp-time-limit", type=float, default=60.0, metavar="S",
                   help="wall-time limit per ILP solve (default 60 s); the result says if optimality was proven")
    g.add_argument("--formulation", choices=FORMULATIONS, default="symmetric",
                   help="how LKH sees the GTSP: symmetric endpoint TSP (default) or the thesis's Noon-Bean ATSP")
    g.add_argument("--lkh-runs", type=int, default=3, metavar="N", help="LKH runs per combination (default 3)")
    g.add_argument("--no-plan-cache", action="store_true",
                   help="plan again even if this scenario was planned with the same settings before "
                        "(cache: $HARNESS_PLAN_CACHE or ~/.cache/coverage-harness/plans)")
    g.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="worker processes (default: 2)")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    scenario = load_scenario(args.scenario, convex_hull=args.convex_hull)
    changes = {}
    for name, field in (("turn_radius", "turn_radius_m"), ("footprint", "footprint_m")):
        value = getattr(args, name)
        if value is not None:
            if not math.isfinite(value) or value <= 0:
                raise InputError(f"--{name.replace('_', '-')} must be a positive number of metres, got {value:g}")
            changes[field] = value
    return dataclasses.replace(scenario, **changes)


def plan_from_args(args: argparse.Namespace, console: Console) -> tuple[Scenario, CoveragePlan]:
    scenario = scenario_from_args(args)
    if args.lkh_runs < 1:
        raise InputError(f"--lkh-runs must be ≥ 1, got {args.lkh_runs}")
    if args.workers < 1:
        raise InputError(f"--workers must be ≥ 1, got {args.workers}")
    if not args.ilp_time_limit > 0:
        raise InputError(f"--ilp-time-limit must be > 0 s, got {args.ilp_time_limit:g}")
    options = SolverOptions(solver=args.solver, formulation=args.formulation, runs=args.lkh_runs,
                            ilp_time_limit_s=args.ilp_time_limit, optimize_strips=args.optimize_strips)
    settings = PlanSettings(args.no_reentry, args.search, args.heading_step, options=options)
    with progress_bar(console, f"planning {scenario.name}", "combinations") as update:
        plan, cached = plan_cached(scenario, settings, args.workers, update, use_cache=not args.no_plan_cache)
    if cached is not None:
        console.print(f"plan read from the plan cache: {cached} (--no-plan-cache re-plans)")
    return scenario, plan


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    scenario, plan = plan_from_args(args, console)
    print_plan(Console(), scenario, plan)
    try:
        if args.out:
            plan.save(args.out)
            console.print(f"plan written to {args.out}")
        if args.plot:
            from harness.plan.plot import plot_plan

            plot_plan(plan, args.plot)
            console.print(f"plot written to {args.plot}")
    except OSError as exc:
        raise InputError(f"cannot write {exc.filename or args.out}: {exc.strerror or exc}") from None
    return 0


def print_plan(console: Console, scenario: Scenario, plan: CoveragePlan) -> None:
    table = Table(title=f"{scenario.name}: coverage plan", show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    heads = ", ".join(f"{name} {h:.0f}°" for (name, _), h in zip(plan.regions, plan.to_dict(ds=1e9)["headings_deg"],
                                                                      strict=True))
    table.add_row("coverage headings (compass)", heads)
    table.add_row("segments", f"{len(plan.segments)}  (re-entries: {plan.reentries})")
    table.add_row("coverage length", f"{plan.coverage_length_m:.1f} m")
    table.add_row("turning length", f"{plan.turning_length_m:.1f} m")
    table.add_row("total length", f"{plan.total_length_m:.1f} m")
    table.add_row("flight time", f"{plan.flight_time_s / 60:.1f} min at {plan.cruise_speed_m_s:g} m/s")
    table.add_row("turn radius / footprint", f"{plan.turn_radius_m:g} m / {plan.footprint_m:.1f} m")
    strips = plan.strips
    if strips:
        how = (f"optimised: offsets chosen, ends trimmed (images reach {strips['reach_m']:.1f} m beyond)"
               if strips["optimized"] else "the thesis's: centred, prolonged to the region's edge")
        table.add_row("strips", how)
        table.add_row("footprint coverage", ", ".join(f"{name} {c:.2%}" for name, c in strips["coverage"].items()))
    s = plan.search
    if "step_deg" in s:
        table.add_row("search", f"{s['method']}, {s['step_deg']:g}° grid, {s['solved']} of {s['combinations']} "
                                f"combinations solved, {s['elapsed_s']:.1f} s")
    elif "method" in s:
        table.add_row("made by", s["method"])
    if "proven_optimal" in s:
        table.add_row("tour optimality", "proven for these headings" if s["proven_optimal"]
                      else f"not proven, gap {s['gap']:.2%}")
    key = "length_no_reentry_m" if plan.no_reentry else "length_m"
    reference = scenario.reference.get(key)
    if reference and scenario.turn_radius_m == 85.0 and abs(scenario.footprint_m - 75.0) < 1e-6:
        diff = 100.0 * (plan.total_length_m - reference) / reference
        table.add_row("thesis", f"{reference:g} m ({diff:+.1f} %)")
    console.print(table)
