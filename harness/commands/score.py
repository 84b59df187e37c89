"""`harness score LOG.mcap`: re-score a flight log against the plan stored in it; table, JSON, PNG."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from rich.console import Console
from rich.table import Table

from harness.log import read_log
from harness.score import Score, score_log


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "score",
        help="re-score a flight log (.mcap) against its planned path",
        description="Score the flown track of a log against the plan in its /plan channels: cross-track error "
        "on segments and turns, coverage by the attitude-aware camera footprint, time, energy, fence breaches. "
        "Writes LOG.score.json and LOG.png beside the log.",
    )
    p.add_argument("log", help="a flight log written by harness fly (.mcap)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.set_defaults(run=run)


def _m(v: float | None, unit: str = "m") -> str:
    return "n/a" if v is None or not math.isfinite(v) else f"{v:.2f} {unit}"


def print_score(console: Console, name: str, score: Score) -> None:
    table = Table(title=f"{name}: score", show_header=False)
    table.add_column("", style="bold")
    table.add_column("")
    table.add_row("completed", f"{'yes' if score.completed else 'no'} ({100 * score.progress_ratio:.1f} % of the path)")
    table.add_row("XTE segments RMS / p95 / max",
                  f"{_m(score.xte_segments_rms_m)} / {_m(score.xte_segments_p95_m)} / {_m(score.xte_segments_max_m)}")
    table.add_row("XTE turns RMS / p95 / max",
                  f"{_m(score.xte_turns_rms_m)} / {_m(score.xte_turns_p95_m)} / {_m(score.xte_turns_max_m)}")
    table.add_row("altitude error RMS / max", f"{_m(score.altitude_error_rms_m)} / {_m(score.altitude_error_max_m)}")
    table.add_row("course error on segments RMS", _m(score.heading_error_segments_rms_deg, "°"))
    table.add_row("airspeed mean / min", f"{_m(score.airspeed_mean_m_s, 'm/s')} / {_m(score.airspeed_min_m_s, 'm/s')}")
    table.add_row("bank max", _m(score.bank_max_deg, "°"))
    regions = ", ".join(f"{n} {100 * c:.2f} %" for n, c in score.coverage_ratio["regions"].items())
    table.add_row("coverage", f"{100 * score.coverage_ratio['overall']:.2f} % ({regions})")
    table.add_row("flight time / path time", f"{score.flight_time_s:.1f} s / {score.path_time_s:.1f} s")
    table.add_row("distance on the path", f"{score.distance_m:.0f} m")
    table.add_row("energy", f"{score.energy_wh:.2f} Wh")
    table.add_row("fence breaches", str(score.fence_breaches))
    if score.wall_time_s:
        table.add_row("wall time / real-time factor", f"{score.wall_time_s:.1f} s / {score.real_time_factor:.1f}×")
    for note in score.notes:
        table.add_row("note", note)
    console.print(table)


def run(args: argparse.Namespace) -> int:
    console = Console(stderr=True)
    path = Path(args.log)
    log = read_log(path)
    if log.truncated:
        console.print(f"[yellow]{path}: the log was cut off (writer killed?); scoring what it holds[/yellow]")
    score = score_log(log)
    print_score(Console(), path.stem, score)
    out = path.with_suffix(".score.json")
    score.save(out)
    console.print(f"score written to {out}")
    if not args.no_plot:
        from harness.score.plot import plot_flight

        png = path.with_suffix(".png")
        plot_flight(log.plan, log.truth, score, png)
        console.print(f"plot written to {png}")
    return 0
