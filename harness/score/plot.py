"""PNG of planned vs flown over the regions (the thesis's Fig. 6.3b), on top of harness.plot.draw_plan."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from harness.log.reader import Track
from harness.plot import draw_plan
from harness.score.score import Score
from planner.plan import CoveragePlan


def plot_flight(plan: CoveragePlan, track: Track, score: Score, path: str | Path) -> None:
    fig, ax = plt.subplots(figsize=(8, 8), dpi=120)
    draw_plan(ax, plan)
    if len(track):
        ax.plot(track.enu_m[:, 0], track.enu_m[:, 1], color="#de2d26", lw=0.9, label="flown (truth)")
    xte = score.xte_segments_rms_m
    ax.set_title(f"{plan.scenario}: planned vs flown — XTE on segments RMS "
                 f"{'n/a' if xte is None or xte != xte else f'{xte:.1f} m'}, coverage "
                 f"{100 * score.coverage_ratio['overall']:.1f} %{'' if score.completed else ' (incomplete)'}",
                 fontsize=9)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
