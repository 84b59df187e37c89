"""The three kinds of mission file that `harness fly` and `harness preflight` take, as one flyable mission.

- a scenario (missions/NAME or a scenario JSON): planned here (the caller plans; see harness/commands);
- a `plan.json` written by `harness plan`: its own CoveragePlan; home, fence and no-fly zones from the
  scenario of its name in missions/ (`read_plan_json`), else from a scenario made from the plan itself
  (home under the end pose, the default fence);
- a QGroundControl `.plan` made elsewhere: its items are flown as they are (survey complex items as the
  items QGC generated); its survey polygons are the regions whose coverage is scored, its transects the
  coverage segments, joined by Dubins turns of the radius the survey asks (below) to make the reference
  path that tracking errors are measured against.

The reference turn radius of a `.plan`: between two anti-parallel transects the aircraft flies a U-turn
whose radius is half their lateral separation (QGC's `flyAlternateTransects` doubles it); the smallest
such radius is the radius the survey asks of the aircraft. Without U-turns it is NAV_LOITER_RAD.
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import shapely
from shapely.geometry import Polygon

from harness.mission.build import Mission, MissionOptions, mission_for_scenario
from harness.mission.fence import Fence, default_fence
from harness.mission.items import (
    FRAME_MISSION,
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    NAV_TAKEOFF,
    MissionItem,
    fence_runs,
)
from harness.mission.qgc import read_qgc_plan_surveys
from planner.dubins import shortest_path
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.geometry import Pose, enu_rad_to_compass_deg, wrap_pi
from planner.plan import CoveragePlan, PlannedSegment
from planner.scenario import NoFlyZone, Region, Scenario, known_scenarios, load_scenario

PLAN_SCHEMA = "coverage-harness/plan/1"
ANTIPARALLEL_RAD = math.radians(20.0)
"""Consecutive transects within this of opposite headings are joined by a U-turn."""


@dataclass(frozen=True)
class FlyableMission:
    """What a flight needs, whatever the file was: the mission as uploaded, its reference plan and fence."""

    kind: str
    """"scenario", "plan.json" or ".plan"."""
    scenario: Scenario
    plan: CoveragePlan
    mission: Mission
    fence: Fence

    @classmethod
    def of_scenario(cls, scenario: Scenario, plan: CoveragePlan, options: MissionOptions | None = None,
                    refuse_outside: bool = True) -> FlyableMission:
        """A scenario and its plan, with the mission and fence `mission_for_scenario` makes for them."""
        return cls("scenario", scenario, plan, *mission_for_scenario(scenario, plan, options, refuse_outside))


def mission_kind(ref: str | Path) -> str:
    """Which of the three kinds a MISSION argument names (by suffix and, for .json, by its schema)."""
    path = Path(ref)
    if path.suffix == ".plan":
        return ".plan"
    if path.suffix == ".json" and path.is_file():
        try:
            schema = json.loads(path.read_text()).get("schema")
        except (OSError, json.JSONDecodeError, AttributeError):
            schema = None
        if schema == PLAN_SCHEMA:
            return "plan.json"
    return "scenario"


STALE_ORIGIN_M = 0.01
"""A plan.json whose scenario's origin has moved further since planning is stale: its metres and the scenario's
(home, fence, no-fly zones) would be read in two frames."""


def read_plan_json(path: str | Path) -> tuple[CoveragePlan, Scenario | None]:
    """A `harness plan` result and the scenario it names: the one of that name in missions/ (its home, fence and
    no-fly zones), None when missions/ has none. The one rule for both readers of a plan.json: a flight
    (`load_plan_json`) then flies a scenario made from the plan itself, a PX4 log's reference
    (`harness.log.reference`) goes without mission and fence, as it cannot know which were flown."""
    try:
        plan = CoveragePlan.load(path)
    except (OSError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: not a readable plan.json ({exc.__class__.__name__}: {exc})") from None
    if plan.scenario not in known_scenarios():
        return plan, None
    scenario = load_scenario(plan.scenario)
    moved_m = float(np.linalg.norm(plan.origin.to_enu(scenario.origin.lat_deg, scenario.origin.lon_deg,
                                                      scenario.origin.alt_amsl_m)))
    if moved_m > STALE_ORIGIN_M:
        raise InputError(f"{path}: planned for {plan.scenario} with its origin {moved_m:.0f} m from where "
                         f"missions/{plan.scenario}.json has it now; re-plan it (harness plan {plan.scenario})")
    return plan, scenario


def load_plan_json(path: str | Path, options: MissionOptions | None = None,
                   refuse_outside: bool = True) -> FlyableMission:
    """A `harness plan` result: the plan as written, mission and fence as for its scenario (`read_plan_json`)."""
    plan, scenario = read_plan_json(path)
    if scenario is None:
        scenario = Scenario(plan.scenario, plan.origin, tuple(Region(n, v) for n, v in plan.regions), plan.start,
                            plan.end, plan.altitude_agl_m, plan.footprint_m, plan.turn_radius_m,
                            plan.cruise_speed_m_s)
    mission, fence = mission_for_scenario(scenario, plan, options, refuse_outside)
    return FlyableMission("plan.json", scenario, plan, mission, fence)


def load_qgc_mission(path: str | Path, params: dict[str, float]) -> FlyableMission:
    """A `.plan` from QGroundControl: flown item for item; surveys give the regions and the reference path.
    The fence is the plan's inclusion polygon (ceiling GF_MAX_VER_DIST, where PX4 keeps it), else the
    default fence around the path and waypoints; the plan's exclusion polygons stay its no-fly zones (margin 0:
    a .plan states none)."""
    mission, surveys = read_qgc_plan_surveys(path)
    if not surveys:
        raise InputError(f"{path}: the plan has no survey complex item, so there are no regions to check coverage "
                         "on; give the scenario or the plan.json it was made from")
    lat0, lon0, alt0 = mission.home_deg
    origin = GeodeticOrigin(lat0, lon0, alt0)
    positioned = [it for it in mission.items if it.frame != FRAME_MISSION]
    if not positioned:
        raise InputError(f"{path}: no mission item has a position")
    survey_items = [it for s in surveys for it in mission.items[s.first_item:s.last_item + 1] if it.has_position]
    altitude = float(np.median([it.z for it in survey_items or positioned]))
    regions, segments = [], []
    for r, survey in enumerate(surveys):
        regions.append((f"survey {r + 1}", _enu(origin, survey.polygon_deg)))
        pts = _enu(origin, survey.transects_deg)
        for k in range(0, len(pts), 2):
            segments.append(PlannedSegment(r, k // 2, tuple(pts[k]), tuple(pts[k + 1]), 1, len(segments)))
    radius = _u_turn_radius(segments) or float(params.get("NAV_LOITER_RAD", 85.0))
    footprint = surveys[0].footprint_m or _spacing(segments) or 2.0 * altitude * math.tan(math.radians(37.0))
    start = Pose(*segments[0].entry, segments[0].heading)
    end = Pose(*segments[-1].exit, segments[-1].heading)
    poses = [start] + [p for s in segments for p in (Pose(*s.entry, s.heading), Pose(*s.exit, s.heading))] + [end]
    maneuvers = tuple(shortest_path(a, b, radius) for a, b in zip(poses[0::2], poses[1::2], strict=True))
    name = Path(path).stem
    headings = tuple(next(s.heading for s in segments if s.region == r) % math.pi for r in range(len(surveys)))
    plan = CoveragePlan(name, origin, tuple(regions), headings, radius,
                        footprint, altitude, mission.cruise_speed_m_s, start, end, tuple(segments), maneuvers, False,
                        {"method": "QGroundControl survey", "source": str(path)})
    takeoff = next((it for it in positioned if it.command == NAV_TAKEOFF), positioned[0])
    tx, ty = origin.to_enu(takeoff.lat_deg, takeoff.lon_deg)[:2]
    heading = math.atan2(ty, tx) if math.hypot(tx, ty) > 1.0 else start.heading
    scenario = Scenario(name, origin, tuple(Region(n, v) for n, v in regions), start, end, altitude, footprint,
                        radius, mission.cruise_speed_m_s, title=f"QGroundControl plan {path}",
                        raw={"home": {"enu_m": [0.0, 0.0], "heading_deg": enu_rad_to_compass_deg(heading)}})
    fence = _plan_fence(mission, origin, plan, params)
    return FlyableMission(".plan", scenario, plan, mission, fence)


def _enu(origin: GeodeticOrigin, latlon_deg: np.ndarray) -> np.ndarray:
    return origin.to_enu(latlon_deg[:, 0], latlon_deg[:, 1])[:, :2]


def _u_turn_radius(segments: list[PlannedSegment]) -> float | None:
    radii = []
    for a, b in itertools.pairwise(segments):
        if abs(abs(wrap_pi(b.heading - a.heading)) - math.pi) < ANTIPARALLEL_RAD:
            normal = np.array([-math.sin(a.heading), math.cos(a.heading)])
            radii.append(abs(float((b.entry - a.exit) @ normal)) / 2.0)
    return round(min(radii), 1) if radii else None  # 1e-7° coordinates carry centimetres of noise


def _spacing(segments: list[PlannedSegment]) -> float | None:
    gaps = [2.0 * r for r in [_u_turn_radius([a, b]) for a, b in itertools.pairwise(segments)] if r]
    return min(gaps) if gaps else None


def _plan_fence(mission: Mission, origin: GeodeticOrigin, plan: CoveragePlan, params: dict[str, float]) -> Fence:
    runs = fence_runs(mission.fence_items)
    inclusion = [r for r in runs if r[0].command == NAV_FENCE_POLYGON_VERTEX_INCLUSION]
    exclusions = tuple(NoFlyZone(f"exclusion polygon {k + 1}", _polygon_enu(origin, r), 0.0)
                       for k, r in enumerate(r for r in runs if r[0].command == NAV_FENCE_POLYGON_VERTEX_EXCLUSION))
    ceiling = float(params.get("GF_MAX_VER_DIST", 0.0)) or plan.altitude_agl_m + 50.0
    if not inclusion:
        waypoints = mission.positions_enu(origin)
        return replace(default_fence(plan, np.vstack([waypoints[:, :2], [[0.0, 0.0]]])), exclusions=exclusions)
    return Fence(_polygon_enu(origin, inclusion[0]), ceiling, "the plan's geofence, ceiling GF_MAX_VER_DIST",
                 exclusions)


def _polygon_enu(origin: GeodeticOrigin, vertices: tuple[MissionItem, ...]) -> np.ndarray:
    """A fence polygon's vertices in ENU, counter-clockwise; refused when degenerate or self-crossing."""
    xy = _enu(origin, np.array([(v.lat_deg, v.lon_deg) for v in vertices]))
    poly = shapely.geometry.polygon.orient(Polygon(xy), sign=1.0)
    if not poly.is_valid or poly.area <= 0:
        raise InputError("the plan's geofence polygon is degenerate or crosses itself")
    return np.asarray(poly.exterior.coords)[:-1]
