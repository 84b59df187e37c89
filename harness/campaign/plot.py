"""A campaign's plots: per scenario a polar plot of segment XTE p95 and coverage over wind direction (angle,
compass: where the wind comes from) and speed (radius); and flight time and energy against wind speed."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from harness.campaign.row import Row

POLAR = (("xte_segments_p95_m", "segment XTE p95 [m]", "viridis"),
         ("coverage_ratio.overall", "coverage [%]", "viridis_r"))
AGAINST_WIND = (("flight_time_s", "flight time [s]"), ("energy_wh", "energy [Wh]"))


def _mean_by_wind(rows: Sequence[Row], column: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(direction rad, speed, mean over seeds/turbulence/gusts) per wind setting of the completed flights."""
    cells: dict[tuple[float, float], list[float]] = defaultdict(list)
    for r in rows:
        v = r.metrics.get(column)
        if r.completed and isinstance(v, int | float):
            cells[(r.spec.wind_dir_deg, r.spec.wind_m_s)].append(float(v))
    keys = sorted(cells)
    return (np.radians([k[0] for k in keys]), np.array([k[1] for k in keys]),
            np.array([np.mean(cells[k]) for k in keys]))


def plot_polar(rows: Sequence[Row], scenario: str, path: Path) -> Path:
    from matplotlib.figure import Figure

    rows = [r for r in rows if r.spec.scenario == scenario]
    fig = Figure(figsize=(11, 5.2))
    axes = fig.subplots(1, len(POLAR), subplot_kw={"projection": "polar"})
    top = max(r.spec.wind_m_s for r in rows) or 1.0
    for ax, (column, label, cmap) in zip(axes, POLAR, strict=True):
        ax.set_theta_zero_location("N")
        ax.set_theta_direction(-1)
        theta, speed, value = _mean_by_wind(rows, column)
        if column.startswith("coverage"):
            value = 100.0 * value
        if value.size:
            sc = ax.scatter(theta, speed, c=value, cmap=cmap, s=160, edgecolors="k", linewidths=0.5, zorder=3)
            fig.colorbar(sc, ax=ax, pad=0.1, shrink=0.8, label=label)
        failed = [r for r in rows if r.failed]
        if failed:
            ax.scatter(np.radians([r.spec.wind_dir_deg for r in failed]), [r.spec.wind_m_s for r in failed],
                       marker="x", c="red", s=80, zorder=4, label="failed")
            ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.12))
        ax.set_rmax(top * 1.15)
        ax.set_rlabel_position(135)
        ax.set_title(f"{label}\n(angle: wind from; radius: wind m/s)", fontsize=10)
    n = len({(r.spec.seed, r.spec.turbulence, r.spec.gust) for r in rows})
    fig.suptitle(f"{scenario}: {len(rows)} flights, mean over {n} seed/turbulence/gust settings per wind")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_against_wind(rows: Sequence[Row], path: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.2))
    axes = fig.subplots(1, len(AGAINST_WIND))
    for ax, (column, label) in zip(axes, AGAINST_WIND, strict=True):
        for scenario in dict.fromkeys(r.spec.scenario for r in rows):
            pts = [(r.spec.wind_m_s, float(r.metrics[column])) for r in rows
                   if r.spec.scenario == scenario and r.completed and isinstance(r.metrics.get(column), int | float)]
            if not pts:
                continue
            x, y = np.array(pts).T
            line = ax.plot(x, y, "o", alpha=0.5, label=scenario)[0]
            speeds = np.unique(x)
            ax.plot(speeds, [np.median(y[x == s]) for s in speeds], "-", color=line.get_color())
        ax.set_xlabel("wind speed [m/s] (dots: flights over every direction and seed; line: median)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_campaign(rows: Sequence[Row], out_dir: Path) -> list[Path]:
    paths = [plot_polar(rows, s, out_dir / f"polar-{s}.png") for s in dict.fromkeys(r.spec.scenario for r in rows)]
    return [*paths, plot_against_wind(rows, out_dir / "wind.png")]
