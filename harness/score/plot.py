"""PNG of planned vs flown over the regions (the thesis's Fig. 6.3b), on top of harness.plan.plot.draw_plan."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from harness.log.reader import Track
from harness.plan.plot import draw_plan
from harness.score.score import Score
from planner.plan import CoveragePlan

TRACK_COLORS = ("#de2d26", "#756bb1", "#31a354")


def _summary(score: Score) -> str:
    xte = score.xte_segments_rms_m
    return (f"XTE on segments RMS {'n/a' if xte is None or xte != xte else f'{xte:.2f} m'}, coverage "
            f"{100 * score.coverage_ratio['overall']:.1f} %{'' if score.completed else ' (incomplete)'}")


def plot_flight(plan: CoveragePlan, track: Track, score: Score, path: str | Path, label: str = "flown (truth)") -> None:
    plot_flights(plan, [(label, track, score)], path, f"{plan.scenario}: planned vs flown — {_summary(score)}")


def plot_flights(plan: CoveragePlan, flights: list[tuple[str, Track, Score]], path: str | Path, title: str) -> None:
    """One or more flown tracks of the same plan on one figure (`harness compare`: both autopilots)."""
    fig = Figure(figsize=(8, 8), dpi=120)
    ax = fig.subplots()
    draw_plan(ax, plan)
    for (label, track, score), color in zip(flights, TRACK_COLORS, strict=False):
        if len(track):
            text = label if len(flights) == 1 else f"{label}: {_summary(score)}"
            ax.plot(track.enu_m[:, 0], track.enu_m[:, 1], color=color, lw=0.9, label=text)
    ax.set_title(title, fontsize=9)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
