"""`harness experiment`: the thesis's chapter-5 study on two square regions, with PNGs and Markdown."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from rich.console import Console

from harness.experiments import chapter5
from harness.experiments.study import KINDS, SOLVERS, StudySettings, run_study
from harness.flight.orchestrator import output_folder


def register(sub: argparse._SubParsersAction) -> None:
    doc = chapter5.__doc__.splitlines()
    p = sub.add_parser("experiment", help="rerun the thesis's chapter-5 experiments (two 500 m squares)",
                       description=doc[0] + " " + " ".join(doc[1:]))
    p.add_argument("kind", choices=KINDS)
    p.add_argument("--solver", nargs="+", choices=SOLVERS, default=["lkh"],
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


def run(args: argparse.Namespace) -> int:
    settings = StudySettings(args.kind, tuple(args.solver), args.no_reentry, args.step, args.turn_radius,
                             args.footprint, args.distance, args.contour_distance, args.ilp_time_limit,
                             args.lkh_runs, args.lkh_trials, args.workers)
    console = Console(stderr=True)
    md, report = run_study(settings, output_folder(args.out), console)
    Console().print("\n".join(report[:12]))
    console.print(f"written: {md} and the PNGs beside it")
    return 0
