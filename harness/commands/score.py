"""`harness score LOG.mcap` re-scores a flight log against the plan stored in it; `harness score
FLIGHT.ulg --plan PLAN` scores a PX4 ULog (SITL or a real flight) against a plan: table, JSON, PNG."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.log import Track, read_log
from harness.log.reference import load_reference
from harness.score import Score, score_log
from harness.score.nofly import describe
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


def format_value(v: float | None, unit: str = "m") -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.2f} {unit}"


def print_score(console: Console, name: str, score: Score) -> None:
    f = format_value
    table = Table(title=f"{name}: score", show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    table.add_row("completed", f"{'yes' if score.completed else 'no'} ({100 * score.progress_ratio:.1f} % of the path)")
    table.add_row("XTE segments RMS / p95 / max",
                  f"{f(score.xte_segments_rms_m)} / {f(score.xte_segments_p95_m)} / {f(score.xte_segments_max_m)}")
    table.add_row("XTE turns RMS / p95 / max",
                  f"{f(score.xte_turns_rms_m)} / {f(score.xte_turns_p95_m)} / {f(score.xte_turns_max_m)}")
    table.add_row("altitude error RMS / max", f"{f(score.altitude_error_rms_m)} / {f(score.altitude_error_max_m)}")
    table.add_row("course error on segments RMS", f(score.heading_error_segments_rms_deg, "°"))
    table.add_row("airspeed mean / min", f"{f(score.airspeed_mean_m_s, 'm/s')} / {f(score.airspeed_min_m_s, 'm/s')}")
    table.add_row("bank max", f(score.bank_max_deg, "°"))
    regions = ", ".join(f"{n} {100 * c:.2f} %" for n, c in score.coverage_ratio["regions"].items())
    table.add_row("coverage", f"{100 * score.coverage_ratio['overall']:.2f} % ({regions})")
    table.add_row("flight time / path time", f"{score.flight_time_s:.1f} s / {score.path_time_s:.1f} s")
    table.add_row("distance on the path", f"{score.distance_m:.0f} m")
    table.add_row("energy", f(score.energy_wh, "Wh"))
    table.add_row("fence breaches", str(score.fence_breaches))
    for name, zone in score.no_fly.items():
        table.add_row(f"no-fly zone {name}", describe(zone))
    if score.wall_time_s:
        table.add_row("wall time / real-time factor", f"{score.wall_time_s:.1f} s / {score.real_time_factor:.1f}×")
    for note in score.notes:
        table.add_row("note", note)
    console.print(table)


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
