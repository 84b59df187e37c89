"""The score as a table on the console (`harness score`, `fly`), and the one way a score's value is written
(`format_value`, also in `harness compare`'s side-by-side table)."""

from __future__ import annotations

import math

from rich.console import Console
from rich.table import Table

from harness.score.nofly import describe
from harness.score.score import Score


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
