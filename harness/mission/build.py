"""CoveragePlan → mission items: the single source of the MissionRaw upload and the QGC `.plan` file.

Layout (item count = 5 + approach and turn samples + 6 per segment; samples ≈ turning angle / Δθ):
  NAV_TAKEOFF · approach samples · start lead-in · start pose ·
  [turn samples · lead-in · entry · CAM ON · exit · CAM OFF · lead-out]×K · turn samples · end pose ·
  NAV_LOITER_UNLIM at home (or NAV_RETURN_TO_LAUNCH).

Choices and why:
- Chord tolerance 2 m: PX4 flies straight lines between waypoints, so each Dubins arc of radius R
  becomes chords with sagitta R(1 − cos(Δθ/2)) ≤ 2 m; Δθ = 2·acos(R/(R + tol)) (24.6° and 36.6 m chords
  at R = 85 m, about 15 waypoints per full turn; see `arc_step_rad` for why this Δθ). 2 m is below the
  5 m p95 tracking goal and a few percent of the 75 m footprint, and keeps the thesis scenarios at about
  100 items, far below PX4's mission size limits.
- Lead-in / lead-out L = √((R + tol)² − R²) (18.6 m at R = 85 m, 2 m): a waypoint on the segment's line
  L before its entry and L after its exit, so that the last and first legs around a segment are
  collinear with it and the aircraft rolls out before the entry (1.2 s at 15 m/s ≥ 3 × PX4's roll time
  constant FW_R_TC = 0.4 s). The lead-in replaces the last L metres of the Dubins arc by its tangent;
  this L is the longest for which that tangent stays within the chord tolerance of the arc, so every
  waypoint lies within `tol` of the planned path and the plan's length is kept. Measured (Hausdorff
  distance between the waypoint polyline and the Dubins path): ≤ 2.0 m on the thesis scenarios.
- Acceptance radius (NAV_WAYPOINT param2) 10 m, clipped to half the shorter adjacent leg so a waypoint
  can never be accepted before the previous one (≈ 9.3 m next to segments; ≥ 4.7 m on the thesis
  scenarios, where an arc→straight boundary falls just after a lead-out): PX4 switches to the next
  waypoint inside this radius, so at a 25° chord corner it cuts in by ≤ 10·sin(12.5°) ≈ 2 m (the chord
  tolerance again); and it is twice the 5 m tracking goal, so a waypoint flown past in wind is not
  missed (which would make PX4 circle back). Around segments the legs are collinear, so the radius
  only shifts when the camera switches: on ≤ r before the entry (harmless), off ≤ r before the exit,
  which the last image still covers (its footprint reaches h/2 ≈ 28 m ahead at 100 m AGL).
- Camera: DO_SET_CAM_TRIGG_DIST after each entry (distance h·(1 − 0.75), h = 0.75·f the along-track
  footprint of a 4:3 sensor with its long side across track, 75 % forward overlap: 14 m at f = 75 m),
  0 after each exit; param3 = 1 on both ("trigger once now"), so each strip has an image at its entry
  and at its exit. PX4 runs DO items when the preceding waypoint is accepted.
- Takeoff towards a point 3·z ahead of home along the home heading, at the plan altitude z: PX4's
  fixed-wing takeoff climbs along the line from home towards the takeoff waypoint until its altitude,
  and 1:3 is its default maximum climb (FW_T_CLMB_MAX 5 m/s) at the Maja's 15 m/s, so the takeoff item
  ends about there. From that pose to the start pose the mission flies the shortest Dubins path
  ("approach" waypoints, sampled like the turns) into the start's lead-in, so the aircraft arrives on
  the start heading instead of reversing over a few metres.
- All positioned items at the plan altitude above home (frame 3, see items.py); yaw params 0 (ignored by
  fixed-wing PX4). Turn waypoints next to a leg under 20 m are dropped where the merged leg still keeps
  the tolerance, and never kept closer than 5 m to their predecessor (an acceptance radius under 2.5 m
  would be missed in wind).
- End: loiter at home with the plan's turning radius (default; the mission then finishes with the
  aircraft circling, the usual end state in SITL), or NAV_RETURN_TO_LAUNCH (PX4's RTL then loiters or
  lands as its RTL_* parameters say).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from harness.autopilot.mission import FENCE, MAX_ITEMS
from harness.mission.fence import (
    Fence,
    default_fence,
    require_inside,
    require_legs_clear,
    scenario_fence,
    with_no_fly,
)
from harness.mission.items import (
    DO_SET_CAM_TRIGG_DIST,
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MISSION_TYPE_FENCE,
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    NAV_LOITER_UNLIM,
    NAV_RETURN_TO_LAUNCH,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
    MissionItem,
    deg_to_e7,
    renumber,
)
from planner.dubins import DubinsPath, shortest_path
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.geometry import Pose, compass_deg_to_enu_rad
from planner.plan import CoveragePlan
from planner.scenario import Scenario
from planner.strips import ALONG_TRACK_RATIO

CHORD_TOLERANCE_M = 2.0
ACCEPTANCE_RADIUS_M = 10.0
MIN_LEG_M = 5.0
TAKEOFF_RUN_PER_ALTITUDE = 3.0
FORWARD_OVERLAP = 0.75
FINISHES = ("loiter", "rtl")


@dataclass(frozen=True)
class Home:
    """Where the aircraft takes off and returns to: ENU metres about the scenario origin, on the ground;
    `heading` (ENU rad) is the takeoff direction."""

    x: float
    y: float
    heading: float


def home_from_scenario(scenario: Scenario) -> Home:
    """The scenario's optional "home" (missions/README.md); default: the end pose's position and heading
    on the ground — the planned path ends over home, flying the direction the aircraft took off in."""
    d = scenario.raw.get("home")
    if d is None:
        return Home(scenario.end.x, scenario.end.y, scenario.end.heading)
    where = f"{scenario.name}: home"
    if not isinstance(d, dict):
        raise InputError(f"{where} must be an object")
    try:
        if "enu_m" in d:
            x, y = (float(v) for v in d["enu_m"][:2])
        else:
            x, y = scenario.origin.to_enu(float(d["lat_deg"]), float(d["lon_deg"]))[:2]
        heading = compass_deg_to_enu_rad(float(d["heading_deg"])) if "heading_deg" in d else scenario.end.heading
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{where}: needs 'enu_m' [x, y] or 'lat_deg'/'lon_deg' numbers "
                         "(and optionally 'heading_deg')") from None
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(heading)):
        raise InputError(f"{where}: position and heading must be finite")
    return Home(float(x), float(y), float(heading))


@dataclass(frozen=True)
class MissionOptions:
    chord_tolerance_m: float = CHORD_TOLERANCE_M
    acceptance_radius_m: float = ACCEPTANCE_RADIUS_M
    finish: str = "loiter"
    forward_overlap: float = FORWARD_OVERLAP

    def __post_init__(self) -> None:
        if not self.chord_tolerance_m > 0:
            raise InputError(f"chord tolerance must be > 0 m, got {self.chord_tolerance_m:g}")
        if not self.acceptance_radius_m > 0:
            raise InputError(f"acceptance radius must be > 0 m, got {self.acceptance_radius_m:g}")
        if self.finish not in FINISHES:
            raise InputError(f"unknown mission finish {self.finish!r}; known: {', '.join(FINISHES)}")
        if not 0.0 <= self.forward_overlap < 1.0:
            raise InputError(f"forward overlap must be in [0, 1), got {self.forward_overlap:g}")


@dataclass(frozen=True)
class Mission:
    """Mission, fence and rally items as uploaded, plus what the .plan file needs around them.

    `roles` (one per mission item: takeoff, approach, start_lead_in, start, turn, lead_in, entry, camera_on, exit,
    camera_off, lead_out, end, loiter, rtl) and `segment` (the coverage segment index an item belongs
    to, −1 otherwise) are known only to missions built here, not to ones read back from files.
    """

    items: tuple[MissionItem, ...]
    home_deg: tuple[float, float, float]
    """lat, lon, alt AMSL of home."""
    cruise_speed_m_s: float
    fence_items: tuple[MissionItem, ...] = ()
    rally_items: tuple[MissionItem, ...] = ()
    fence_max_altitude_m: float | None = field(default=None, compare=False)
    """PX4 keeps the ceiling in parameter GF_MAX_VER_DIST, not in the fence items (nor in .plan files)."""
    roles: tuple[str, ...] = field(default=(), compare=False)
    segment: tuple[int, ...] = field(default=(), compare=False)

    @property
    def path_start_seq(self) -> int | None:
        """The item at the path's start pose (None for missions read back from files, which have no roles)."""
        return self.roles.index("start") if "start" in self.roles else None

    @property
    def path_end_seq(self) -> int:
        """The item that ends the coverage path: the mission is flown once it is reached. The final hold after
        it (NAV_LOITER_UNLIM at home) never completes in PX4, which never reports that item reached."""
        return self.roles.index("end") if "end" in self.roles else self.items[-1].seq

    def mavsdk_items(self) -> list:
        """Mission items for `MissionRawAsync.upload_mission`."""
        return [it.to_mavsdk() for it in self.items]

    def mavsdk_fence_items(self) -> list:
        """Fence items for `MissionRawAsync.upload_geofence` (the ceiling is PX4's GF_MAX_VER_DIST)."""
        return [it.to_mavsdk() for it in self.fence_items]

    def positions_deg(self) -> np.ndarray:
        """(n, 3) lat, lon, relative alt of the mission items that have a position, in order."""
        return np.array([(it.lat_deg, it.lon_deg, it.z) for it in self.items if it.frame != FRAME_MISSION])

    def positions_enu(self, origin: GeodeticOrigin) -> np.ndarray:
        """(n, 3) ENU positions (z = altitude above home) of the positioned items."""
        p = self.positions_deg()
        enu = origin.to_enu(p[:, 0], p[:, 1])
        enu[:, 2] = p[:, 2]
        return enu


def lead_length_m(turn_radius_m: float, tol_m: float) -> float:
    """Longest tangent from an arc's end that stays within `tol_m` of the arc: √((R + tol)² − R²)."""
    return math.sqrt((turn_radius_m + tol_m) ** 2 - turn_radius_m ** 2)


def trigger_distance_m(footprint_m: float, forward_overlap: float = FORWARD_OVERLAP) -> float:
    """Camera trigger spacing for the along-track footprint ALONG_TRACK_RATIO·f and the forward overlap."""
    return ALONG_TRACK_RATIO * footprint_m * (1.0 - forward_overlap)


def arc_step_rad(turn_radius_m: float, tol_m: float) -> float:
    """Turning angle per chord: 2·acos(R / (R + tol)). Its sagitta R·tol/(R + tol) is just under `tol`, and
    it is exactly the angle at which the second tangent from a lead-in/out point touches the arc, so the
    leg between that point and the first arc waypoint stays within `tol` of the arc as well."""
    return 2.0 * math.acos(turn_radius_m / (turn_radius_m + tol_m))


def arc_samples(m: DubinsPath, a: float, b: float, tol_m: float) -> np.ndarray:
    """Arc lengths in the open interval (a, b) where the maneuver gets a waypoint: its part boundaries and
    equal subdivisions of each whole arc part (counted from the part's own start, not from `a`, so that
    the first waypoint after a lead-out lies within one chord of the arc's start)."""
    step = m.radius * arc_step_rad(m.radius, tol_m)
    out: list[float] = []
    s0 = 0.0
    for kind, length in zip(m.word, m.lengths, strict=True):
        n = 1 if kind == "S" else max(1, math.ceil(length / step - 1e-9))
        out.extend(np.linspace(s0, s0 + length, n + 1)[1:])
        s0 += length
    s = np.array(out)
    return s[(s > a + 1e-9) & (s < b - 1e-9)]


def _chord_error(m: DubinsPath, s0: float, s1: float, p0: np.ndarray, p1: np.ndarray) -> float:
    """Largest distance from the path between arc lengths s0 and s1 to the straight leg p0 → p1."""
    q = m.poses_at(np.linspace(s0, s1, 64))[:, :2]
    d = p1 - p0
    t = np.clip(((q - p0) @ d) / max(float(d @ d), 1e-12), 0.0, 1.0)
    return float(np.hypot(*(q - p0 - t[:, None] * d).T).max())


def turn_waypoints(m: DubinsPath, a: float, b: float, start_xy: np.ndarray, end_xy: np.ndarray,
                   tol_m: float, short_leg_m: float = ACCEPTANCE_RADIUS_M) -> list[np.ndarray]:
    """Waypoints of the maneuver between a lead-out point (standing for arc length `a`) and a lead-in point
    (for `b`): `arc_samples`, then legs still farther than `tol` from the path (an S-bend right after a
    lead-out, where the tangent argument of `arc_step_rad` does not hold) are halved in arc length, and
    waypoints next to a leg shorter than 2·`short_leg_m` are dropped if the merged leg stays within `tol`."""
    s = [a, *arc_samples(m, a, b, tol_m), b]
    pts = [np.asarray(start_xy, dtype=float), *m.poses_at(np.array(s[1:-1]))[:, :2], np.asarray(end_xy, dtype=float)]
    i = 0
    while i < len(s) - 1:
        if _chord_error(m, s[i], s[i + 1], pts[i], pts[i + 1]) > tol_m and s[i + 1] - s[i] > 2 * MIN_LEG_M:
            mid = 0.5 * (s[i] + s[i + 1])
            s.insert(i + 1, mid)
            pts.insert(i + 1, m.poses_at(np.array([mid]))[0, :2])
        else:
            i += 1
    # legs shorter than two acceptance radii force a small radius; drop their waypoints where the merged
    # leg still stays within tol (typically an arc→straight boundary just after a lead-out)
    j = 1
    while j < len(s) - 1:
        short = min(np.hypot(*(pts[j] - pts[j - 1])), np.hypot(*(pts[j + 1] - pts[j]))) < 2 * short_leg_m
        if short and _chord_error(m, s[j - 1], s[j + 1], pts[j - 1], pts[j + 1]) <= tol_m:
            del s[j], pts[j]
        else:
            j += 1
    return pts[1:-1]


def build_mission(plan: CoveragePlan, home: Home, fence: Fence | None = None,
                  options: MissionOptions | None = None) -> Mission:
    """The mission items of a plan (module docstring: layout and the reasons for each number)."""
    opt = options or MissionOptions()
    tol = opt.chord_tolerance_m
    lead = lead_length_m(plan.turn_radius_m, tol)
    alt = plan.altitude_agl_m
    # (kind, role, segment, payload): kind "wp" has an ENU xy, "do" a trigger distance
    rows: list[tuple[str, str, int, np.ndarray | float]] = []

    def wp(xy, role: str, seg: int = -1) -> None:
        rows.append(("wp", role, seg, np.asarray(xy, dtype=float)))

    def along(p: Pose, d: float) -> np.ndarray:
        return np.array([p.x + d * math.cos(p.heading), p.y + d * math.sin(p.heading)])

    home_pose = Pose(home.x, home.y, home.heading)
    takeoff_xy = along(home_pose, TAKEOFF_RUN_PER_ALTITUDE * alt)
    approach = shortest_path(Pose(*takeoff_xy, home.heading), plan.start, plan.turn_radius_m)
    start_lead_in = along(plan.start, -lead)
    last = takeoff_xy
    for xy in turn_waypoints(approach, 0.0, approach.length - lead, takeoff_xy, start_lead_in, tol,
                             opt.acceptance_radius_m):
        if np.hypot(*(xy - last)) >= MIN_LEG_M and np.hypot(*(xy - start_lead_in)) >= MIN_LEG_M:
            wp(xy, "approach")
            last = xy
    wp(start_lead_in, "start_lead_in")
    wp((plan.start.x, plan.start.y), "start")
    k = len(plan.segments)
    for i, m in enumerate(plan.maneuvers):
        a = lead if i > 0 else 0.0
        b = m.length - (lead if i < k else 0.0)
        if i < k:
            s = plan.segments[i]
            u = (s.exit - s.entry) / s.length
            end_xy = s.entry - lead * u
        else:
            end_xy = np.array([plan.end.x, plan.end.y])
        last = rows[-1][3]
        for xy in turn_waypoints(m, a, b, last, end_xy, tol, opt.acceptance_radius_m):
            if np.hypot(*(xy - last)) >= MIN_LEG_M:
                wp(xy, "turn")
                last = xy
        if rows[-1][1] == "turn" and np.hypot(*(rows[-1][3] - end_xy)) < MIN_LEG_M:
            rows.pop()
        if i < k:
            wp(end_xy, "lead_in", i)
            wp(s.entry, "entry", i)
            rows.append(("do", "camera_on", i, trigger_distance_m(plan.footprint_m, opt.forward_overlap)))
            wp(s.exit, "exit", i)
            rows.append(("do", "camera_off", i, 0.0))
            wp(s.exit + lead * u, "lead_out", i)
    wp((plan.end.x, plan.end.y), "end")

    origin = plan.origin
    wps = np.array([takeoff_xy] + [r[3] for r in rows if r[0] == "wp"])
    legs = np.hypot(*np.diff(wps, axis=0).T)
    radii = np.minimum(opt.acceptance_radius_m,
                       0.5 * np.minimum(np.r_[np.inf, legs], np.r_[legs, np.inf]))[1:]
    geo = origin.to_geodetic(wps[:, 0], wps[:, 1])

    def nav(command: int, j: int, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0) -> MissionItem:
        return MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT, command, 0, 1, p1, p2, p3, 0.0,
                           deg_to_e7(geo[j, 0]), deg_to_e7(geo[j, 1]), alt)

    items = [nav(NAV_TAKEOFF, 0)]
    roles, segs = ["takeoff"], [-1]
    j = 0
    for kind, role, seg, payload in rows:
        if kind == "wp":
            j += 1
            items.append(nav(NAV_WAYPOINT, j, p2=float(radii[j - 1])))
        else:
            items.append(MissionItem(0, FRAME_MISSION, DO_SET_CAM_TRIGG_DIST, 0, 1, float(payload), 0.0, 1.0))
        roles.append(role)
        segs.append(seg)
    home_geo = origin.to_geodetic(home.x, home.y)
    if opt.finish == "loiter":
        items.append(MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT, NAV_LOITER_UNLIM, 0, 1, 0.0, 0.0,
                                 plan.turn_radius_m, 0.0, deg_to_e7(home_geo[0]), deg_to_e7(home_geo[1]), alt))
    else:
        items.append(MissionItem(0, FRAME_MISSION, NAV_RETURN_TO_LAUNCH, 0, 1))
    roles.append(opt.finish)
    segs.append(-1)
    return Mission(
        items=renumber(items),
        home_deg=(float(home_geo[0]), float(home_geo[1]), float(home_geo[2])),
        cruise_speed_m_s=plan.cruise_speed_m_s,
        fence_items=fence_items(fence, origin) if fence is not None else (),
        fence_max_altitude_m=fence.max_altitude_m if fence is not None else None,
        roles=tuple(roles),
        segment=tuple(segs),
    )


def fence_items(fence: Fence, origin: GeodeticOrigin) -> tuple[MissionItem, ...]:
    """The inclusion polygon as MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION items, then each no-fly zone as
    MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION items (param1 = the polygon's vertex count), exactly as MAVSDK's
    `.plan` importer produces them."""
    polygons = [(NAV_FENCE_POLYGON_VERTEX_INCLUSION, fence.polygon_enu)]
    polygons += [(NAV_FENCE_POLYGON_VERTEX_EXCLUSION, zone.vertices) for zone in fence.exclusions]
    items = []
    for command, enu in polygons:
        geo = origin.to_geodetic(enu[:, 0], enu[:, 1])
        items += [MissionItem(0, FRAME_GLOBAL, command, 0, 0, float(len(enu)), 0.0, 0.0, 0.0, deg_to_e7(lat),
                              deg_to_e7(lon), 0.0, MISSION_TYPE_FENCE) for lat, lon, _ in geo]
    if len(items) > MAX_ITEMS[FENCE]:
        raise InputError(f"the fence has {len(items)} vertices ({len(fence.polygon_enu)} inclusion, "
                         f"{len(items) - len(fence.polygon_enu)} in {len(fence.exclusions)} no-fly zones); PX4 holds "
                         f"{MAX_ITEMS[FENCE]} and answers more with NO_SPACE: give the no-fly zones fewer vertices")
    return renumber(items)


def mission_for_scenario(scenario: Scenario, plan: CoveragePlan, options: MissionOptions | None = None,
                         refuse_outside: bool = True) -> tuple[Mission, Fence]:
    """Home, fence (the scenario's, else the default around everything planned, with the scenario's no-fly
    zones as exclusion polygons) and mission of a plan; refuses (InputError naming the point) a fence that does
    not contain the path and every waypoint, or has one of them in a no-fly zone (PX4's mission feasibility
    check refuses such a waypoint too), unless `refuse_outside` is False (preflight, which reports that as a
    no-go item instead)."""
    home = home_from_scenario(scenario)
    bare = build_mission(plan, home, None, options)
    waypoints = bare.positions_enu(plan.origin)
    fence = scenario_fence(scenario) or default_fence(plan, np.vstack([waypoints[:, :2], [[home.x, home.y]]]))
    fence = with_no_fly(fence, scenario.no_fly)
    if not refuse_outside:
        return build_mission(plan, home, fence, options), fence
    path = plan.points(1.0)
    require_inside(fence, np.column_stack([path[:, :2], np.full(len(path), plan.altitude_agl_m)]), plan.origin,
                   "planned path")
    require_inside(fence, waypoints, plan.origin, "mission waypoints")
    require_legs_clear(fence, np.vstack([[[home.x, home.y, 0.0]], waypoints]))
    require_inside(fence, np.array([[home.x, home.y, 0.0]]), plan.origin, "home position")
    return build_mission(plan, home, fence, options), fence
