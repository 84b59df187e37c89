"""The thesis's chapter-5 study (Fig. 5.1-5.5, Table 5.1), rerunnable for any aircraft.

Two 500 m × 500 m square regions side by side, `distance` metres apart along east. Start and end keep
the same distance from the regions in every case (the thesis neutralises their influence): both lie
200 m south of the regions, 50 m either side of the gap's centre line, the start heading north into
the regions and the end heading south away from them. That placement is our reading; the thesis
gives no coordinates.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from planner.geodesy import THESIS_AIRFIELD
from planner.geometry import Pose, coverage_heading_to_compass_deg
from planner.scenario import Region, Scenario
from planner.search import Problem, SolverOptions, evaluate, heading_grid

SIDE_M = 500.0
START_OFFSET_M = 200.0
Progress = Callable[[int, int], None]


def two_squares(distance_m: float, turn_radius_m: float = 85.0, footprint_m: float = 75.0) -> Scenario:
    square = np.array([[0, 0], [SIDE_M, 0], [SIDE_M, SIDE_M], [0, SIDE_M]], dtype=float)
    centre = SIDE_M + distance_m / 2.0
    return Scenario(
        name=f"two-squares-{distance_m:g}m",
        origin=THESIS_AIRFIELD,
        regions=(Region("west", square), Region("east", square + np.array([SIDE_M + distance_m, 0.0]))),
        start=Pose(centre - 50.0, -START_OFFSET_M, math.pi / 2),
        end=Pose(centre + 50.0, -START_OFFSET_M, -math.pi / 2),
        altitude_agl_m=100.0,
        footprint_m=footprint_m,
        turn_radius_m=turn_radius_m,
    )


@dataclass(frozen=True)
class Contour:
    headings: np.ndarray
    """ρ grid (ENU radians) for each region."""
    lengths: np.ndarray
    """Path length per heading pair, shape (g, g)."""
    proven: np.ndarray
    """Per heading pair: True where the solver proved its length optimal (the ILP within its time limit)."""
    elapsed_s: float

    def best(self) -> tuple[float, float, float]:
        i, j = np.unravel_index(np.argmin(self.lengths), self.lengths.shape)
        return float(self.headings[i]), float(self.headings[j]), float(self.lengths[i, j])


def heading_contour(
    scenario: Scenario, options: SolverOptions, no_reentry: bool, step_deg: float, workers: int = 2,
    progress: Progress | None = None,
) -> Contour:
    """Every heading pair solved as the planner's exhaustive search solves it (the best one re-solved by
    `Problem.final`), so the contour's best is what `harness plan --search exhaustive` returns."""
    grid = heading_grid(step_deg)
    combos = [(a, b) for a in grid.tolist() for b in grid.tolist()]
    t0 = time.perf_counter()
    results = evaluate(Problem.from_scenario(scenario, no_reentry, options), combos, workers, progress, final=True)
    shape = (len(grid), len(grid))
    lengths = np.array([length for length, _ in results]).reshape(shape)
    proven = np.array([tour.proven_optimal is True for _, tour in results]).reshape(shape)
    return Contour(grid, lengths, proven, time.perf_counter() - t0)


@dataclass(frozen=True)
class Sweep:
    lengths: np.ndarray
    """Path length per point."""
    proven: np.ndarray
    """Per point: True where the solver proved its length optimal."""
    seconds: np.ndarray
    """Solve time per point."""


def sweep(
    scenarios: list[Scenario], headings: tuple[float, float], options: SolverOptions, no_reentry: bool,
    progress: Progress | None = None,
) -> Sweep:
    """Each scenario flown at fixed coverage headings, solved as the planner solves a combination it
    returns (LKH: the search's solve, then `Problem.final`)."""
    lengths, proven, seconds = [], [], []
    for i, scenario in enumerate(scenarios):
        t0 = time.perf_counter()
        length, tour = evaluate(Problem.from_scenario(scenario, no_reentry, options), [headings], 1, final=True)[0]
        seconds.append(time.perf_counter() - t0)
        lengths.append(length)
        proven.append(tour.proven_optimal is True)
        if progress:
            progress(i + 1, len(scenarios))
    return Sweep(np.array(lengths), np.array(proven), np.array(seconds))


def plot_contour(contour: Contour, path: Path, title: str) -> None:
    deg = np.array([coverage_heading_to_compass_deg(h) for h in contour.headings])
    order = np.argsort(deg)
    fig = Figure(figsize=(6.5, 5.5), dpi=120)
    ax = fig.subplots()
    z = contour.lengths[np.ix_(order, order)]
    cs = ax.contourf(deg[order], deg[order], z.T, levels=30, cmap="viridis")
    fig.colorbar(cs, ax=ax, label="path length [m]")
    a, b, best = contour.best()
    ax.plot(coverage_heading_to_compass_deg(a), coverage_heading_to_compass_deg(b), "r*", ms=12,
            label=f"best {best:.0f} m")
    ax.set_xlabel("coverage heading, west region [° compass]")
    ax.set_ylabel("coverage heading, east region [° compass]")
    ax.set_title(title)
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path)


def plot_curves(x: np.ndarray, curves: dict[str, np.ndarray], path: Path, xlabel: str, title: str,
                marker: float | None = None) -> None:
    fig = Figure(figsize=(7, 4.5), dpi=120)
    ax = fig.subplots()
    for label, y in curves.items():
        ax.plot(x, y, label=label, lw=1.5)
    if marker is not None:
        ax.axvline(marker, color="r", lw=1, label=f"{marker:g}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("path length [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
