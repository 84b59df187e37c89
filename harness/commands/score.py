"""`harness score LOG.mcap` re-scores a flight log against the plan stored in it; `harness score
FLIGHT.ulg --plan PLAN` scores a PX4 ULog (SITL or a real flight) against a plan: table, JSON, PNG."""

from __future__ import annotations

import argparse
from pathlib import Path

from rich.console import Console

from harness.log import Track, read_log
from harness.log.reference import load_reference
from harness.score import Score, score_log
from harness.score.console import print_score
from planner.errors import InputError
from planner.plan import CoveragePlan


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "score",
        help="score a flight log (.mcap, or a PX4 .ulg with --plan) against its planned path",
        description="Score the flown track of a log against its plan: cross-track error on segments and turns, "
        "coverage by the attitude-aware camera footprint, time, energy, fence breaches. An .mcap carries its "
        "plan; a PX4 ULog (SITL or a real Maja flight) is scored against --plan. Writes LOG.score.json and "
        "LOG.png beside the log (LOG.ulog.score.json and LOG.ulog.png for a ULog).",
    )
    p.add_argument("log", help="a flight log: .mcap written by harness fly, or a PX4 ULog (.ulg)")
    p.add_argument("--plan", type=Path, metavar="FILE",
                   help="for a .ulg: the plan it flew, as plan.json (harness plan --out; its scenario, if known, "
                        "gives mission and fence) or the .mcap of the harness flight")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    path = Path(args.log)
    if path.suffix.lower() == ".ulg":
        return _run_ulog(args, path, console)
    if args.plan is not None:
        raise InputError("--plan is for PX4 ULogs (.ulg); an .mcap is scored against the plan it carries")
    log = read_log(path)
    if log.truncated:
        console.print(f"[yellow]{path}: the log was cut off (writer killed?); scoring what it holds[/yellow]")
    _report(args, console, path, path.with_suffix(""), score_log(log), log.plan, log.truth, "flown (truth)")
    return 0


def _run_ulog(args: argparse.Namespace, path: Path, console: Console) -> int:
    from harness.log.ulog import read_ulog
    from harness.score import score_ulog

    if args.plan is None:
        raise InputError(f"{path}: a ULog carries no plan; pass --plan plan.json or --plan FLIGHT.mcap")
    plan, mission, fence = load_reference(args.plan)
    flight = read_ulog(path, plan.origin)
    score = score_ulog(flight, plan, mission, fence)
    _report(args, console, path, path.with_suffix(".ulog"), score, plan, flight.track, "flown (PX4 estimate)")
    return 0


def _report(args: argparse.Namespace, console: Console, path: Path, stem: Path, score: Score, plan: CoveragePlan,
            track: Track, label: str) -> None:
    print_score(Console(), path.name, score)
    out = stem.with_name(stem.name + ".score.json")
    score.save(out)
    console.print(f"score written to {out}")
    if not args.no_plot:
        from harness.score.plot import plot_flight

        png = stem.with_name(stem.name + ".png")
        plot_flight(plan, track, score, png, label)
        console.print(f"plot written to {png}")
