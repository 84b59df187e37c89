"""The planner's output: a `CoveragePlan` (JSON-serialisable) and how it is assembled from a tour.

The path alternates maneuvers and segments: start → maneuver 0 → segment 0 → maneuver 1 → … →
segment K−1 → maneuver K → end. A maneuver is one Dubins path, or a chain of them where it detours
around a no-fly zone (planner/avoid.py): a word of 3·n letters. Everything needed to check the plan
independently is in its JSON: regions (with holes), no-fly zones, segments with their flown direction
and order, each maneuver's Dubins word and part lengths, and the whole path sampled at ≤ 1 m.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon

from planner.avoid import KeepOuts
from planner.dubins import DubinsPath, shortest_path
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.geometry import Pose, coverage_heading_to_compass_deg, enu_rad_to_compass_deg
from planner.gtsp import Tour
from planner.scenario import Scenario
from planner.search import (
    Problem,
    Progress,
    SolverOptions,
    bounded,
    check_limits,
    choose_search,
    descent,
    descent_options,
    exhaustive,
)
from planner.segments import RegionSegments
from planner.strips import StripSettings, coverage, polish_offsets

SAMPLE_SPACING_M = 1.0
MAX_SAMPLES = 250_000
"""plan.json samples the path at most this many times (about 15 MB of JSON): a path longer than that many
spacings (250 km at 1 m) is sampled coarser, so that saving a plan of thousands of kilometres (hundreds of
segments over large fields) stays small in memory and on disk."""


@dataclass(frozen=True)
class PlannedSegment:
    """A coverage segment as flown: from `entry` to `exit` (p1 → p2 when direction is +1)."""

    region: int
    strip: int
    p1: tuple[float, float]
    p2: tuple[float, float]
    direction: int
    order: int

    @property
    def entry(self) -> np.ndarray:
        return np.array(self.p1 if self.direction > 0 else self.p2)

    @property
    def exit(self) -> np.ndarray:
        return np.array(self.p2 if self.direction > 0 else self.p1)

    @property
    def heading(self) -> float:
        d = self.exit - self.entry
        return math.atan2(d[1], d[0])

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.exit - self.entry)))


@dataclass(frozen=True)
class CoveragePlan:
    scenario: str
    origin: GeodeticOrigin
    regions: tuple[tuple[str, np.ndarray], ...]
    headings: tuple[float, ...]
    turn_radius_m: float
    footprint_m: float
    altitude_agl_m: float
    cruise_speed_m_s: float
    start: Pose
    end: Pose
    segments: tuple[PlannedSegment, ...]
    maneuvers: tuple[DubinsPath, ...]
    no_reentry: bool
    search: dict[str, Any] = field(default_factory=dict)
    strips: dict[str, Any] = field(default_factory=dict)
    """How the strips were laid (planner/strips.py): optimised or the thesis's, the images' reach beyond a
    segment's ends, the offsets, and the footprint coverage of every region."""
    holes: tuple[tuple[np.ndarray, ...], ...] = ()
    """Each region's holes (empty: none has any)."""
    no_fly: tuple[tuple[str, np.ndarray, float], ...] = ()
    """No-fly zones: name, vertices, margin (m); the path stays out of each grown by its margin."""

    def image_areas(self) -> list[tuple[str, shapely.Geometry]]:
        """What each region asks to image: the region less its holes and the no-fly zones."""
        zones = shapely.union_all([Polygon(v) for _, v, _ in self.no_fly]) if self.no_fly else None
        out = []
        for i, (name, vertices) in enumerate(self.regions):
            area = Polygon(vertices, list(self.holes[i]) if self.holes else None)
            out.append((name, area.difference(zones) if zones is not None else area))
        return out

    def keep_outs(self) -> shapely.Geometry | None:
        """The union of the no-fly zones grown by their margins (None without zones)."""
        if not self.no_fly:
            return None
        return shapely.union_all([Polygon(v).buffer(m) if m > 0 else Polygon(v) for _, v, m in self.no_fly])

    @property
    def coverage_length_m(self) -> float:
        return float(sum(s.length for s in self.segments))

    @property
    def turning_length_m(self) -> float:
        return float(sum(m.length for m in self.maneuvers))

    @property
    def total_length_m(self) -> float:
        return self.coverage_length_m + self.turning_length_m

    @property
    def flight_time_s(self) -> float:
        return self.total_length_m / self.cruise_speed_m_s

    @property
    def reentries(self) -> int:
        """How often the path enters a region it has already left."""
        seen: set[int] = set()
        count, last = 0, None
        for s in self.segments:
            if s.region != last and s.region in seen:
                count += 1
            seen.add(s.region)
            last = s.region
        return count

    def points(self, ds: float = SAMPLE_SPACING_M) -> np.ndarray:
        """The continuous path as [x, y, heading] (ENU, rad), consecutive samples at most `ds` apart."""
        parts = []
        for i, maneuver in enumerate(self.maneuvers):
            parts.append(maneuver.sample(ds))
            if i < len(self.segments):
                s = self.segments[i]
                n = max(1, math.ceil(s.length / ds))
                t = np.linspace(0.0, 1.0, n + 1)[:, None]
                xy = s.entry + t * (s.exit - s.entry)
                parts.append(np.column_stack([xy, np.full(len(xy), s.heading)]))
        # each part starts where the previous ended: drop the duplicated joint
        return np.concatenate([parts[0], *(p[1:] for p in parts[1:])])

    def to_dict(self, ds: float = SAMPLE_SPACING_M) -> dict[str, Any]:
        ds = max(ds, self.total_length_m / MAX_SAMPLES)
        samples = self.points(ds)
        regions = [{"name": n, "vertices_enu": v.tolist()} for n, v in self.regions]
        for r, holes in zip(regions, self.holes, strict=False):
            if holes:
                r["holes_enu"] = [h.tolist() for h in holes]
        extra = {"no_fly": [{"name": n, "vertices_enu": v.tolist(), "margin_m": m} for n, v, m in self.no_fly]
                 } if self.no_fly else {}
        return {
            "schema": "coverage-harness/plan/1",
            "scenario": self.scenario,
            "origin": {"lat_deg": self.origin.lat_deg, "lon_deg": self.origin.lon_deg,
                       "alt_amsl_m": self.origin.alt_amsl_m},
            "frame": "ENU metres about origin; headings_deg are compass bearings of the coverage lines "
                     "(0 = north, clockwise, in [0, 180)); heading_rad in samples is ENU (0 = east, CCW)",
            "total_length_m": self.total_length_m,
            "coverage_length_m": self.coverage_length_m,
            "turning_length_m": self.turning_length_m,
            "flight_time_s": self.flight_time_s,
            "cruise_speed_m_s": self.cruise_speed_m_s,
            "turn_radius_m": self.turn_radius_m,
            "footprint_m": self.footprint_m,
            "altitude_agl_m": self.altitude_agl_m,
            "no_reentry": self.no_reentry,
            "reentries": self.reentries,
            "headings_deg": [coverage_heading_to_compass_deg(h) for h in self.headings],
            "headings_enu_rad": list(self.headings),
            "start": _pose_dict(self.start),
            "end": _pose_dict(self.end),
            "regions": regions,
            **extra,
            "segments": [
                {"region": s.region, "strip": s.strip, "p1_enu": list(s.p1), "p2_enu": list(s.p2),
                 "direction": s.direction, "order": s.order, "length_m": s.length}
                for s in self.segments
            ],
            "maneuvers": [
                {"word": m.word, "lengths_m": list(m.lengths), "length_m": m.length,
                 "start": _pose_dict(m.start), "end": _pose_dict(m.end)}
                for m in self.maneuvers
            ],
            "search": self.search,
            "strips": self.strips,
            "samples_spacing_m": ds,
            "samples_enu": samples.round(6).tolist(),
        }

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> CoveragePlan:
        radius = float(d["turn_radius_m"])
        return cls(
            scenario=d["scenario"],
            origin=GeodeticOrigin(**d["origin"]),
            regions=tuple((r["name"], np.asarray(r["vertices_enu"], dtype=float)) for r in d["regions"]),
            headings=tuple(float(h) for h in d["headings_enu_rad"]),
            turn_radius_m=radius,
            footprint_m=float(d["footprint_m"]),
            altitude_agl_m=float(d["altitude_agl_m"]),
            cruise_speed_m_s=float(d["cruise_speed_m_s"]),
            start=_pose(d["start"]),
            end=_pose(d["end"]),
            segments=tuple(
                PlannedSegment(s["region"], s["strip"], tuple(s["p1_enu"]), tuple(s["p2_enu"]), s["direction"],
                               s["order"])
                for s in d["segments"]
            ),
            maneuvers=tuple(
                DubinsPath(_pose(m["start"]), m["word"], tuple(m["lengths_m"]), radius) for m in d["maneuvers"]
            ),
            no_reentry=bool(d["no_reentry"]),
            search=dict(d.get("search", {})),
            strips=dict(d.get("strips", {})),
            holes=(tuple(tuple(np.asarray(h, dtype=float) for h in r.get("holes_enu", [])) for r in d["regions"])
                   if any(r.get("holes_enu") for r in d["regions"]) else ()),
            no_fly=tuple((z["name"], np.asarray(z["vertices_enu"], dtype=float), float(z["margin_m"]))
                         for z in d.get("no_fly", [])),
        )

    @classmethod
    def load(cls, path: str | Path) -> CoveragePlan:
        return cls.from_dict(json.loads(Path(path).read_text()))


def _pose_dict(p: Pose) -> dict[str, float]:
    return {"x_m": p.x, "y_m": p.y, "heading_rad": p.heading, "heading_deg": enu_rad_to_compass_deg(p.heading)}


def _pose(d: dict[str, float]) -> Pose:
    return Pose(float(d["x_m"]), float(d["y_m"]), float(d["heading_rad"]))


def assemble(
    scenario: Scenario,
    region_segments: list[RegionSegments],
    tour: Tour,
    no_reentry: bool,
    search: dict[str, Any] | None = None,
    keep_outs: KeepOuts | None = None,
) -> CoveragePlan:
    """Turn a GTSP tour over the given segments into the explicit path (connections avoiding `keep_outs`
    as the solver's cost matrix did)."""
    flat = [(s.region, strip, s.p1[strip], s.p2[strip]) for s in region_segments for strip in range(s.count)]
    segments = []
    for order, (k, rev) in enumerate(zip(tour.order, tour.reverse, strict=True)):
        region, strip, p1, p2 = flat[k]
        segments.append(PlannedSegment(region, strip, tuple(map(float, p1)), tuple(map(float, p2)),
                                       -1 if rev else 1, order))
    poses = [scenario.start]
    for s in segments:
        poses.append(Pose(*s.entry, s.heading))
        poses.append(Pose(*s.exit, s.heading))
    poses.append(scenario.end)
    radius = scenario.turn_radius_m
    if keep_outs is None:
        maneuvers = tuple(shortest_path(a, b, radius) for a, b in zip(poses[0::2], poses[1::2], strict=True))
    else:
        maneuvers = tuple(_connection(keep_outs, a, b) for a, b in zip(poses[0::2], poses[1::2], strict=True))
    return CoveragePlan(
        scenario=scenario.name,
        origin=scenario.origin,
        regions=tuple((r.name, r.vertices) for r in scenario.regions),
        headings=tuple(s.heading for s in region_segments),
        turn_radius_m=radius,
        footprint_m=scenario.footprint_m,
        altitude_agl_m=scenario.altitude_agl_m,
        cruise_speed_m_s=scenario.cruise_speed_m_s,
        start=scenario.start,
        end=scenario.end,
        segments=tuple(segments),
        maneuvers=maneuvers,
        no_reentry=no_reentry,
        search=dict(search or {}),
        holes=tuple(r.holes for r in scenario.regions) if any(r.holes for r in scenario.regions) else (),
        no_fly=tuple((z.name, z.vertices, z.margin_m) for z in scenario.no_fly),
    )


def _connection(keep_outs: KeepOuts, a: Pose, b: Pose) -> DubinsPath:
    path = keep_outs.connect(a, b, clear=keep_outs.clear(a, b))
    if path is None:
        raise RuntimeError(f"no connection from ({a.x:.0f}, {a.y:.0f}) to ({b.x:.0f}, {b.y:.0f}) m avoids the "
                           "no-fly zones, yet the tour took it")
    return path


SEARCHES = ("auto", "bounded", "descent", "exhaustive")
"""auto (the default) runs bounded or, on instances too large for it, descent (`choose_search`)."""


def strip_report(problem: Problem, segments: list[RegionSegments], plan: CoveragePlan) -> dict[str, Any]:
    """What `CoveragePlan.strips` records: the layout of every region's strips and its measured coverage."""
    settings = StripSettings.for_footprint(problem.footprint_m)
    optimized = problem.options.optimize_strips
    reach = settings.reach_m if optimized else 0.0
    p1 = np.array([s.p1 for s in plan.segments])
    p2 = np.array([s.p2 for s in plan.segments])
    areas = [t if t is not None else v for v, t in zip(problem.regions, problem.targets or [None] * len(segments),
                                                      strict=True)]
    fractions = coverage(areas, p1, p2, problem.footprint_m, reach)
    offsets = []
    for v, s in zip(problem.regions, segments, strict=True):
        normal = np.array([-math.sin(s.heading), math.cos(s.heading)])
        offsets.append(float((v @ normal).min() - (s.p1 @ normal).min() + 0.5 * problem.footprint_m))
    out: dict[str, Any] = {"optimized": optimized, "reach_m": reach}
    if optimized:
        out |= {"along_track_m": settings.along_track_m, "end_margin_m": settings.end_margin_m,
                "min_segment_m": settings.min_segment_m}
    out |= {"offset_below_m": offsets,
            "coverage": {name: c for (name, _), c in zip(plan.regions, fractions, strict=True)}}
    return out


def plan_scenario(
    scenario: Scenario,
    no_reentry: bool = False,
    search: str = "auto",
    step_deg: float = 5.0,
    refine_step_deg: float = 1.0,
    options: SolverOptions | None = None,
    workers: int = 2,
    progress: Progress | None = None,
) -> CoveragePlan:
    """The shortest coverage path of a scenario over its regions' coverage headings (thesis Algorithm 1)."""
    if not scenario.turn_radius_m > 0:
        raise InputError(f"turn radius must be > 0 m, got {scenario.turn_radius_m:g}")
    if not scenario.footprint_m > 0:
        raise InputError(f"footprint must be > 0 m, got {scenario.footprint_m:g}")
    if not (0.0 < step_deg <= 90.0):
        raise InputError(f"heading step must be in (0°, 90°], got {step_deg:g}°")
    if search not in SEARCHES:
        raise InputError(f"unknown search {search!r}; known: {', '.join(SEARCHES)}")
    problem = Problem.from_scenario(scenario, no_reentry, options or SolverOptions(solver="auto"))
    chosen = None
    if search == "auto":
        search, chosen = choose_search(problem, step_deg)
    check_limits(problem, search, step_deg)
    if search == "exhaustive":
        result = exhaustive(problem, step_deg, workers, progress)
    elif search == "descent":
        problem = dataclasses.replace(problem, options=descent_options(problem.options))
        result = descent(problem, step_deg, refine_step_deg, workers, progress)
    else:
        result = bounded(problem, step_deg, refine_step_deg, workers, progress)
    if not math.isfinite(result.length_m):
        raise InputError(f"{scenario.name}: no heading combination can be flown without entering a no-fly "
                         "keep-out (every tour needs a connection that no Dubins path or detour makes)")
    search_info = result.as_dict() | ({"chosen": chosen} if chosen else {})
    if problem.options.optimize_strips:
        problem, length, tour, solved = polish_offsets(problem, result.headings, result.length_m, result.tour)
        result = dataclasses.replace(result, length_m=length, tour=tour)
        search_info["offset_polish_solved"] = solved
    segments = problem.segments(result.headings)
    plan = assemble(scenario, segments, result.tour, no_reentry, search_info, problem.keep_outs)
    plan = dataclasses.replace(plan, strips=strip_report(problem, segments, plan))
    if abs(plan.total_length_m - result.length_m) > 1e-6 * result.length_m:
        raise RuntimeError(f"assembled path {plan.total_length_m} m differs from the solver's {result.length_m} m")
    return plan
