"""Progress-aware matching of a flown track to the planned path.

Re-entry paths cross themselves, so the nearest planned point is ambiguous where they do: a sample on
one pass would be matched to the other pass and score ~0 m. Instead each sample is matched to the
nearest planned point within a window of arc length around the last matched progress, from a little
behind it (corner cutting, noise) to WINDOW_FACTOR·π·R ahead. A path with turning radius ≥ R can come
back to a point only after a closed loop, which is at least 2πR long (total curvature ≥ 2π at
curvature ≤ 1/R), so a window shorter than that never reaches the other pass.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.plan import CoveragePlan

REFERENCE_SPACING_M = 0.5
WINDOW_FACTOR = 1.0
"""Window ahead = π·R: half the shortest possible loop."""
BACK_M = 10.0
CAPTURE_M = 25.0
"""Matching starts at the first sample this close to the beginning of the plan (≥ the 10 m acceptance
radius plus tracking error in wind) and at CAPTURE_ALTITUDE_RATIO of the plan altitude or above (a
climb-out crossing the path's beginning low is not the path). Before that the aircraft takes off and
climbs, which the plan omits."""
CAPTURE_ALONG_M = 50.0
"""Capture looks only at the path's first CAPTURE_ALONG_M: the mission flies through the start pose (a
waypoint), whereas an approach that runs beside the first maneuver would otherwise be captured ahead of
the aircraft, and the matcher, unable to go back, would be stranded there."""
CAPTURE_ALTITUDE_RATIO = 0.75
CAPTURE_COURSE_RAD = math.radians(45.0)
"""At capture the ground course must also agree with the path's heading: a climb-out or approach loop
that crosses the beginning of the path at altitude flies across it, not along it."""
END_M = 60.0
"""The track has reached the end of the plan once matched this close to it: the autopilot switches to the
next item within its acceptance radius, so it never flies the last metres to the end pose. A fixed-wing
PX4 switches at max(NAV_ACC_RAD, NPFG_SW_DST_MLT x ground speed x NPFG_PERIOD x NPFG_DAMPING): 34 m at
15 m/s with PX4's defaults, 45 m with 5 m/s of tailwind (seen 33 m short on PX4 SITL, scenario 1)."""


@dataclass(frozen=True)
class PlanReference:
    """The planned path sampled every REFERENCE_SPACING_M: arc length, position, ENU heading, and the
    coverage segment index of each sample (−1 on turns)."""

    s_m: np.ndarray
    xy_m: np.ndarray
    heading_rad: np.ndarray
    segment: np.ndarray

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    @classmethod
    def from_plan(cls, plan: CoveragePlan, ds: float = REFERENCE_SPACING_M) -> PlanReference:
        s_parts, pts, segs = [], [], []
        offset = 0.0
        for i, m in enumerate(plan.maneuvers):
            n = max(1, math.ceil(m.length / ds))
            s = np.linspace(0.0, m.length, n + 1)
            p = m.poses_at(s)
            s_parts.append(offset + s[:-1])
            pts.append(p[:-1])
            segs.append(np.full(n, -1))
            offset += m.length
            if i < len(plan.segments):
                seg = plan.segments[i]
                n = max(1, math.ceil(seg.length / ds))
                t = np.linspace(0.0, 1.0, n + 1)[:-1, None]
                xy = seg.entry + t * (seg.exit - seg.entry)
                s_parts.append(offset + t[:, 0] * seg.length)
                pts.append(np.column_stack([xy, np.full(n, seg.heading)]))
                segs.append(np.full(n, i))
                offset += seg.length
        end = plan.end
        s_parts.append([offset])
        pts.append([[end.x, end.y, end.heading]])
        segs.append([-1])
        p = np.vstack(pts)
        return cls(np.concatenate(s_parts), p[:, :2], p[:, 2], np.concatenate(segs).astype(int))

    @classmethod
    def along(cls, xy_m: np.ndarray, ds: float = REFERENCE_SPACING_M) -> PlanReference:
        """A polyline (another flight's track, say) as the reference, resampled every `ds` of its arc length and
        all of it a turn (segment −1): repeated points (a standstill) vanish, and a `ProgressMatcher` on it
        keeps a track's samples from matching another pass where the polyline crosses itself."""
        xy_m = np.asarray(xy_m, dtype=float)[:, :2]
        step = np.hypot(*np.diff(xy_m, axis=0).T)
        keep = np.concatenate([[True], step > 1e-9])
        xy_m, s_vertex = xy_m[keep], np.concatenate([[0.0], np.cumsum(step[step > 1e-9])])
        if len(xy_m) < 2:
            raise ValueError("a reference polyline needs two distinct points")
        s = np.arange(0.0, s_vertex[-1], ds)
        xy = np.column_stack([np.interp(s, s_vertex, xy_m[:, 0]), np.interp(s, s_vertex, xy_m[:, 1])])
        leg = np.clip(np.searchsorted(s_vertex, s, side="right") - 1, 0, len(xy_m) - 2)
        d = xy_m[leg + 1] - xy_m[leg]
        return cls(s, xy, np.arctan2(d[:, 1], d[:, 0]), np.full(len(s), -1))


@dataclass(frozen=True)
class Match:
    """One flown sample matched to the plan: progress (m), signed cross-track error (m, + = left of the
    path), planned index, and the segment (−1 = turn)."""

    s_m: float
    xte_m: float
    index: int
    segment: int


class ProgressMatcher:
    """Incremental matcher (usable live, for a progress bar's cross-track error, and by the scorer)."""

    def __init__(self, ref: PlanReference, window_m: float, back_m: float = BACK_M,
                 capture_m: float = CAPTURE_M) -> None:
        self.ref = ref
        self._x, self._y = np.ascontiguousarray(ref.xy_m[:, 0]), np.ascontiguousarray(ref.xy_m[:, 1])
        """The reference's coordinates apart: a window's squared distances in four array operations, not an
        einsum over (x, y) pairs (a third of the cost; the scorer matches every 50 Hz sample)."""
        self._ahead = max(1, round(window_m / REFERENCE_SPACING_M))
        self._back = max(0, round(back_m / REFERENCE_SPACING_M))
        self._capture2 = capture_m ** 2
        self._capture_along = max(1, round(CAPTURE_ALONG_M / REFERENCE_SPACING_M))
        self.index: int | None = None
        self.finished = False

    @classmethod
    def for_plan(cls, plan: CoveragePlan) -> ProgressMatcher:
        return cls(PlanReference.from_plan(plan), WINDOW_FACTOR * math.pi * plan.turn_radius_m)

    def update(self, x: float, y: float, height_ratio: float = 1.0, course: float | None = None) -> Match | None:
        """The match of a new sample (`height_ratio`: its height over the plan altitude; `course`: its ENU
        ground course, checked at capture when given); None before capture and after the end of the plan."""
        if self.finished:
            return None
        ref = self.ref
        lo = 0 if self.index is None else max(0, self.index - self._back)
        ahead = self._capture_along if self.index is None else self._ahead
        hi = min(len(ref.s_m), (self.index or 0) + ahead + 1)
        dx, dy = self._x[lo:hi] - x, self._y[lo:hi] - y
        d2 = dx * dx + dy * dy
        j = lo + int(d2.argmin())
        if self.index is None:
            if d2[j - lo] > self._capture2 or height_ratio < CAPTURE_ALTITUDE_RATIO:
                return None
            if course is not None and abs(math.remainder(course - ref.heading_rad[j], 2 * math.pi)) \
                    > CAPTURE_COURSE_RAD:
                return None
            self.index = j
        self.index = max(self.index, j)  # progress never goes back, only the search window does
        th = ref.heading_rad[j]
        xte = -(x - ref.xy_m[j, 0]) * math.sin(th) + (y - ref.xy_m[j, 1]) * math.cos(th)
        if ref.s_m[j] >= ref.length_m - END_M:
            self.finished = True
        return Match(float(ref.s_m[j]), float(xte), j, int(ref.segment[j]))
