"""Strips placed and trimmed beyond the thesis (`--optimize-strips`): shorter segments, same coverage.

The thesis fixes two free choices (planner/segments.py keeps them as the reference): the ⌈w/f⌉ strips
sit centred in the width w, so the slack ⌈w/f⌉·f − w overhangs evenly on both sides, and every segment
is prolonged to the region's edge. Here both are optimised, per region and heading:

- **Trimming.** The camera images a rectangle f across and `along_track_m` along the track (4:3 sensor,
  long side across: 0.75·f), and the mission takes an image at every segment's entry and exit
  (harness/mission/build.py). So the segment's images reach `along_track_m`/2 beyond each of its ends, and
  a segment end can be pulled in until that half-rectangle just reaches the farthest point of
  region ∩ strip — less `end_margin_m`, because PX4 accepts the exit waypoint (and the mission takes its
  last image) up to the acceptance radius before the exit. A strip too short for that keeps a centred
  segment of `min_segment_m` (never longer than the thesis's), so entry and exit stay distinct waypoints.
- **Offsets.** The strips slide together across the heading by b ∈ [0, slack] (b is the overhang below
  the region). During the heading search b minimises the trimmed coverage length, which is piecewise
  linear in b with breaks where a strip boundary passes a vertex: it is evaluated at every break, both
  ends and a uniform grid (a 1-D search per region that needs no tour, so the search, its bounds and its
  refinement run unchanged). Moving strips also moves the turns, so `polish_offsets` then moves each
  region's offset jointly with the tour at the winning headings (coordinate descent over fractions of
  the slack, one GTSP each). It includes the thesis's centred offset, and the thesis's tour over trimmed
  segments is never longer than over prolonged ones (a Dubins path from a point δ further along the
  same line is at most δ longer), so for the same headings the result can only gain (exactly so with an
  exact GTSP solver).

`coverage` measures the result with shapely: each segment's images sweep the rectangle f wide from
reach before p1 to reach after p2 (reach 0 for the thesis's prolonged segments).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from shapely.geometry import Polygon
from shapely.geometry.base import BaseGeometry

from planner.geometry import union_area
from planner.segments import RegionSegments, extent_in_band, strip_count

if TYPE_CHECKING:
    from planner.gtsp import Tour
    from planner.search import Problem

ALONG_TRACK_RATIO = 0.75
"""Along-track / across-track footprint of a 4:3 sensor mounted with its long side across track."""
OFFSET_GRID = 21
POLISH_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
POLISH_PASSES = 3


@dataclass(frozen=True)
class StripSettings:
    """How far segment ends may be pulled in: the camera's along-track footprint, the distance before a
    segment's exit where the last image may be taken, and the shortest segment flown."""

    along_track_m: float
    end_margin_m: float = 10.0
    min_segment_m: float = 10.0

    @classmethod
    def for_footprint(cls, footprint_m: float, end_margin_m: float = 10.0) -> StripSettings:
        return cls(ALONG_TRACK_RATIO * footprint_m, end_margin_m)

    @property
    def reach_m(self) -> float:
        """How far beyond a segment's end its images are sure to reach."""
        return max(0.0, 0.5 * self.along_track_m - self.end_margin_m)


@dataclass(frozen=True)
class StripLayout:
    """Where one region's strips sit for one heading: the strip count, the slack, and the overhang below
    the region (`offset_m` ∈ [0, slack_m]; the thesis takes slack_m / 2)."""

    count: int
    slack_m: float
    offset_m: float

    @property
    def fraction(self) -> float:
        """The overhang below as a fraction of the slack (0.5: the thesis's centred strips)."""
        return self.offset_m / self.slack_m if self.slack_m > 0 else 0.5


def layout(vertices: np.ndarray, heading: float, footprint: float, settings: StripSettings,
           fraction: float | None = None) -> StripLayout:
    """The strips' layout: at `fraction` of the slack, or by default the offset with the shortest trimmed
    coverage length (a 1-D search over the slack) among those leaving no strip shorter than
    `min_segment_m` (PX4 would miss an entry or exit waypoint that close) unless the thesis's does."""
    w = vertices @ _normal(heading)
    k = strip_count(vertices, heading, footprint)
    slack = max(0.0, k * footprint - float(w.max() - w.min()))
    if fraction is not None:
        return StripLayout(k, slack, fraction * slack)
    # strip boundary j sits at w.min() − b + j·f: it passes vertex v where b = w.min() + j·f − w_v
    breaks = (w.min() + footprint * np.arange(k + 1)[:, None] - w[None, :]).ravel()
    offsets = np.unique(np.concatenate([[0.5 * slack], np.linspace(0.0, slack, OFFSET_GRID),
                                        breaks[(breaks > 0.0) & (breaks < slack)]]))
    extent = _extents(vertices, heading, footprint, k, offsets)[1]  # (candidates, k)
    lengths = trimmed_lengths(extent, settings).sum(axis=1)
    centred = int(np.argmin(np.abs(offsets - 0.5 * slack)))
    allowed = extent.min(axis=1) >= min(extent[centred].min(), settings.min_segment_m)
    lengths[~allowed] = np.inf
    best = int(np.argmin(lengths)) if lengths.min() < lengths[centred] - 1e-9 else centred
    return StripLayout(k, slack, float(offsets[best]))


def trimmed_lengths(extent: np.ndarray, settings: StripSettings) -> np.ndarray:
    """Segment length per strip: the extent of region ∩ strip less the images' reach at both ends, never
    under `min_segment_m` nor over the extent itself (never longer than the thesis's segment)."""
    return np.maximum(np.minimum(extent, settings.min_segment_m), extent - 2.0 * settings.reach_m)


def placed_segments(region: int, vertices: np.ndarray, heading: float, footprint: float, strips: StripLayout,
                    settings: StripSettings) -> RegionSegments:
    """The trimmed segments of the strips as `strips` places them, each centred on its strip's extent."""
    along, normal = _along(heading), _normal(heading)
    centres, extent, middle = (a[0] for a in _extents(vertices, heading, footprint, strips.count,
                                                       np.array([strips.offset_m])))
    half = 0.5 * trimmed_lengths(extent, settings)
    p1 = centres[:, None] * normal + (middle - half)[:, None] * along
    p2 = centres[:, None] * normal + (middle + half)[:, None] * along
    return RegionSegments(region, heading, p1, p2)


def _extents(vertices: np.ndarray, heading: float, footprint: float, count: int, offsets: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each overhang in `offsets` and each of the `count` strips: the strip's centreline (across ρ),
    and the length and middle of region ∩ strip along ρ; shapes (len(offsets), count)."""
    s, w = vertices @ _along(heading), vertices @ _normal(heading)
    centres = w.min() - offsets[:, None] + (np.arange(count) + 0.5) * footprint
    lo, hi = extent_in_band(s, w, (centres - 0.5 * footprint).ravel(), (centres + 0.5 * footprint).ravel())
    return centres, (hi - lo).reshape(centres.shape), (0.5 * (lo + hi)).reshape(centres.shape)


def optimized_segments(region: int, vertices: np.ndarray, heading: float, footprint: float,
                       settings: StripSettings | None = None, fraction: float | None = None) -> RegionSegments:
    """A region's trimmed segments for heading ρ, at `fraction` of the slack or at the best offset (default
    settings: the camera of `StripSettings.for_footprint`). Layouts are cached: a heading search asks for
    the same region and heading in every combination."""
    settings = settings or StripSettings.for_footprint(footprint)
    key = (np.ascontiguousarray(vertices, dtype=float).tobytes(), heading, footprint, settings, fraction)
    return placed_segments(region, vertices, heading, footprint, _cached_layout(*key), settings)


@functools.lru_cache(maxsize=65_536)
def _cached_layout(vertex_bytes: bytes, heading: float, footprint: float, settings: StripSettings,
                   fraction: float | None) -> StripLayout:
    return layout(np.frombuffer(vertex_bytes).reshape(-1, 2), heading, footprint, settings, fraction)


def polish_offsets(problem: Problem, headings: tuple[float, ...], length: float, tour: Tour
                   ) -> tuple[Problem, float, Tour, int]:
    """The offsets chosen jointly with the tour for the winning headings: coordinate descent over each
    region's fraction of the slack among the coverage-optimal one, the thesis's 0.5 and 0, ¼, ¾, 1, one
    GTSP per candidate, from the search's result (`length`, `tour`). Returns the problem with the fractions
    fixed, the length, the tour and the number of GTSPs solved."""
    settings = StripSettings.for_footprint(problem.footprint_m)
    best = [layout(v, h, problem.footprint_m, settings).fraction for v, h in zip(problem.regions, headings,
                                                                                  strict=True)]
    best_problem = dataclasses.replace(problem, strip_fractions=tuple(best))
    solved = 0
    changed = False
    for _ in range(POLISH_PASSES):
        improved = False
        for region in range(len(best)):
            for fraction in POLISH_FRACTIONS:
                if abs(fraction - best[region]) < 1e-9:
                    continue
                trial = dataclasses.replace(problem, strip_fractions=(*best[:region], fraction, *best[region + 1:]))
                trial_length, trial_tour = trial.solve(headings)
                solved += 1
                if trial_length < length - 1e-6:
                    best, best_problem, length, tour = list(trial.strip_fractions), trial, trial_length, trial_tour
                    improved = changed = True
        if not improved:
            break
    if changed:
        from planner.search import Incumbent  # search imports this module

        winner = best_problem.final(Incumbent(length, tour, headings))
        length, tour = winner.length_m, winner.tour
    return best_problem, length, tour, solved


def coverage(regions: list[np.ndarray | BaseGeometry], p1: np.ndarray, p2: np.ndarray, footprint: float,
             reach_m: float) -> list[float]:
    """Fraction of each region (vertices (n, 2), or a polygon: region − holes − no-fly zones) inside the
    union of all segments' image rectangles: f wide, from `reach_m` before p1 to `reach_m` after p2."""
    rects = []
    for a, b in zip(np.atleast_2d(p1), np.atleast_2d(p2), strict=True):
        u = (b - a) / math.hypot(*(b - a))
        n = np.array([-u[1], u[0]]) * 0.5 * footprint
        a, b = a - reach_m * u, b + reach_m * u
        rects.append(Polygon([a + n, b + n, b - n, a - n]))
    imaged = union_area(rects)
    areas = [v if isinstance(v, BaseGeometry) else Polygon(v) for v in regions]
    return [float(a.intersection(imaged).area / a.area) for a in areas]


def _along(heading: float) -> np.ndarray:
    return np.array([math.cos(heading), math.sin(heading)])


def _normal(heading: float) -> np.ndarray:
    return np.array([-math.sin(heading), math.cos(heading)])
