"""PX4's mission feasibility check, for a fixed-wing vehicle (navigator: mission_feasibility_checker.cpp and
MissionFeasibility/FeasibilityChecker.cpp, 476b5d5594).

PX4 runs it in the navigator once a new mission is stored (after the upload's MISSION_ACK ACCEPTED): every item in
order, then every positional item against the geofence. A mission that fails is dropped (MissionBase::resetMission:
a download then has no items, and Mission mode cannot start). Only the geofence pass and the missing position lock
are told as STATUSTEXT; FeasibilityChecker's reasons reach PX4's console alone (its mavlink log handle is never set
in this PX4, and its events are not MAVLink STATUSTEXT), so here they go to the autopilot's console. A ground
station learns of a dropped mission from the download. What is checked, in PX4's order, each check stopping at its
first failure:
- before home is known: nothing but "Not yet ready for mission, no position lock." (and the mission is dropped);
- the item itself: the command must be one the navigator flies or stores; a mission may not start with a landing
  while landed (a failure here ends the item loop);
- distance between waypoints (only a gate on top of a waypoint fails), distance from the vehicle to the first
  positional item (MIS_DIST_1WP), items below home (a warning only), the takeoff (above home, before any
  positional item), VTOL items on a fixed-wing (said, but someCheckFailed() leaves the flag out: kept);
- the landing pattern (one DO_LAND_START, followed by a landing; no RTL after it) and the fixed-wing approach
  (the item before NAV_LAND a waypoint or loiter-to-altitude above it, the glide no steeper than FW_LND_ANG);
- MIS_TKO_LAND_REQ (0 none, 1 takeoff, 2 landing, 3 both, 4 both or neither), after the last item;
- the geofence: home required when GF_MAX_HOR_DIST, GF_MAX_VER_DIST or GF_ACTION 3 ask for it; each positional item
  inside the fence ("Geofence violation for waypoint N").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mav

from harness.autopilot import mission as mp
from harness.autopilot.geofence import Geofence
from harness.autopilot.params import ParamStore
from planner.geodesy import GeodeticOrigin

C = mav
NAV_ROI_AS_DO_SET_ROI = {C.MAV_CMD_NAV_ROI: C.MAV_CMD_DO_SET_ROI}
"""PX4's parser stores NAV_ROI as NAV_CMD_DO_SET_ROI."""
CHECKED_COMMANDS = frozenset({
    0, C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LOITER_TIME, C.MAV_CMD_NAV_RETURN_TO_LAUNCH,
    C.MAV_CMD_NAV_LAND, C.MAV_CMD_NAV_TAKEOFF, C.MAV_CMD_NAV_LOITER_TO_ALT, C.MAV_CMD_NAV_VTOL_TAKEOFF,
    C.MAV_CMD_NAV_VTOL_LAND, C.MAV_CMD_NAV_DELAY, C.MAV_CMD_CONDITION_GATE, C.MAV_CMD_DO_WINCH, C.MAV_CMD_DO_GRIPPER,
    C.MAV_CMD_DO_JUMP, C.MAV_CMD_DO_CHANGE_SPEED, C.MAV_CMD_DO_SET_HOME, C.MAV_CMD_DO_LAND_START,
    C.MAV_CMD_DO_TRIGGER_CONTROL, C.MAV_CMD_DO_DIGICAM_CONTROL, C.MAV_CMD_IMAGE_START_CAPTURE,
    C.MAV_CMD_IMAGE_STOP_CAPTURE, C.MAV_CMD_VIDEO_START_CAPTURE, C.MAV_CMD_VIDEO_STOP_CAPTURE,
    C.MAV_CMD_DO_CONTROL_VIDEO, C.MAV_CMD_DO_MOUNT_CONFIGURE, C.MAV_CMD_DO_MOUNT_CONTROL,
    C.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, C.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, C.MAV_CMD_DO_SET_ACTUATOR,
    C.MAV_CMD_DO_SET_ROI, C.MAV_CMD_DO_SET_ROI_LOCATION, C.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET, C.MAV_CMD_DO_SET_ROI_NONE,
    C.MAV_CMD_DO_SET_CAM_TRIGG_DIST, C.MAV_CMD_OBLIQUE_SURVEY, C.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
    C.MAV_CMD_SET_CAMERA_MODE, C.MAV_CMD_SET_CAMERA_ZOOM, C.MAV_CMD_SET_CAMERA_FOCUS, C.MAV_CMD_DO_VTOL_TRANSITION,
})
"""checkMissionItemValidity's list: anything else the parser stores (CONDITION_DELAY, CONDITION_DISTANCE, a fence
vertex or rally point sent in a mission) rejects the mission."""
POSITION_COMMANDS = frozenset({
    C.MAV_CMD_NAV_WAYPOINT, C.MAV_CMD_NAV_LOITER_UNLIM, C.MAV_CMD_NAV_LOITER_TIME, C.MAV_CMD_NAV_LAND,
    C.MAV_CMD_NAV_TAKEOFF, C.MAV_CMD_NAV_LOITER_TO_ALT, C.MAV_CMD_NAV_VTOL_TAKEOFF, C.MAV_CMD_NAV_VTOL_LAND,
})
"""MissionBlock::item_contains_position."""
NOT_A_POSITION = frozenset({
    0, C.MAV_CMD_NAV_DELAY, C.MAV_CMD_DO_JUMP, C.MAV_CMD_DO_CHANGE_SPEED, C.MAV_CMD_DO_SET_HOME,
    C.MAV_CMD_DO_LAND_START, C.MAV_CMD_DO_TRIGGER_CONTROL, C.MAV_CMD_DO_DIGICAM_CONTROL, C.MAV_CMD_IMAGE_START_CAPTURE,
    C.MAV_CMD_IMAGE_STOP_CAPTURE, C.MAV_CMD_VIDEO_START_CAPTURE, C.MAV_CMD_VIDEO_STOP_CAPTURE,
    C.MAV_CMD_DO_CONTROL_VIDEO, C.MAV_CMD_DO_MOUNT_CONFIGURE, C.MAV_CMD_DO_MOUNT_CONTROL,
    C.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, C.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, C.MAV_CMD_DO_SET_ROI,
    C.MAV_CMD_DO_SET_ROI_LOCATION, C.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET, C.MAV_CMD_DO_SET_ROI_NONE,
    C.MAV_CMD_DO_SET_CAM_TRIGG_DIST, C.MAV_CMD_OBLIQUE_SURVEY, C.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL,
    C.MAV_CMD_SET_CAMERA_MODE, C.MAV_CMD_SET_CAMERA_ZOOM, C.MAV_CMD_SET_CAMERA_FOCUS, C.MAV_CMD_DO_VTOL_TRANSITION,
})
"""checkTakeoff's list of commands that are not "an item with a position" (a takeoff must come before any other)."""
VTOL_COMMANDS = frozenset({C.MAV_CMD_NAV_VTOL_TAKEOFF, C.MAV_CMD_NAV_VTOL_LAND, C.MAV_CMD_DO_VTOL_TRANSITION})
RANGE_WARNING_S = 3.0
"""GEOFENCE_RANGE_WARNING_LIMIT (geofence.h): the distance and altitude notices repeat at most this often."""
FLT_EPSILON = 1.2e-7
"""PX4 compares float parameters and altitudes against FLT_EPSILON."""
INFO, CRITICAL = mav.MAV_SEVERITY_INFO, mav.MAV_SEVERITY_CRITICAL
EARTH_RADIUS_M = 6371000.0
"""CONSTANTS_RADIUS_OF_EARTH, PX4's get_distance_to_next_waypoint."""


@dataclass(frozen=True)
class PxItem:
    """An uploaded item as PX4's mission_item_s holds it (mavlink_mission.cpp parse_mavlink_mission_item)."""

    nav_cmd: int
    lat: float
    lon: float
    altitude: float
    altitude_is_relative: bool
    loiter_radius: float

    @classmethod
    def of(cls, it: mp.Item) -> PxItem:
        if it.frame not in mp.GLOBAL_FRAMES:  # MAV_FRAME_MISSION: no position; PX4 leaves lat, lon, altitude at 0
            return cls(it.command, 0.0, 0.0, 0.0, False, 0.0)
        radius = it.param2 if it.command == C.MAV_CMD_NAV_LOITER_TO_ALT else it.param3
        return cls(NAV_ROI_AS_DO_SET_ROI.get(it.command, it.command), it.lat_deg, it.lon_deg, it.z,
                   it.frame in mp.RELATIVE_FRAMES, radius)

    @property
    def has_position(self) -> bool:
        return self.nav_cmd in POSITION_COMMANDS


def distance_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """get_distance_to_next_waypoint (lib/geo): the haversine distance on PX4's sphere."""
    p1, p2 = math.radians(lat1), math.radians(lat2)
    dlat, dlon = p2 - p1, math.radians(lon2 - lon1)
    a = math.sin(dlat / 2) ** 2 + math.sin(dlon / 2) ** 2 * math.cos(p1) * math.cos(p2)
    return EARTH_RADIUS_M * 2.0 * math.atan2(math.sqrt(a), math.sqrt(1.0 - a))


@dataclass(frozen=True)
class Situation:
    """What the check reads besides the mission: home (lat, lon, alt AMSL; None before a position), the vehicle's
    position (lat, lon) and whether it is landed, the fence and the local origin it is held in."""

    home: tuple[float, float, float] | None
    position: tuple[float, float] | None
    landed: bool
    fence: Geofence
    origin: GeodeticOrigin | None


class RangeNotices:
    """The geofence's "Maximum distance/altitude" notices, at most one per RANGE_WARNING_S of vehicle time each
    (the Geofence object lives as long as the navigator, so does its rate limit)."""

    def __init__(self) -> None:
        self.last_s = {"horizontal": -math.inf, "vertical": -math.inf}

    def due(self, kind: str, t: float) -> bool:
        if t - self.last_s[kind] > RANGE_WARNING_S:
            self.last_s[kind] = t
            return True
        return False


def check_mission(items: list[mp.Item], at: Situation, p: ParamStore, t: float, notices: RangeNotices,
                  notify: Callable[[int, str], None], console: Callable[[str], None]) -> bool:
    """True if PX4 would keep this mission. What PX4 sends as STATUSTEXT goes to `notify(severity, text)`: the
    position-lock notice and the geofence pass's. FeasibilityChecker's own texts reach only PX4's console (its
    mavlink log handle is never set in this PX4, so they go out as events alone): they go to `console(text)`."""
    if not items:
        return False
    if at.home is None:
        notify(INFO, "Not yet ready for mission, no position lock.")
        return False
    px_items = [PxItem.of(it) for it in items]
    feasible = _Checker(at, p, console).run(px_items)
    fenced = _geofence_ok(px_items, at, p, t, notices, notify)  # run whatever the checker said, as in PX4
    return feasible and fenced


class _Checker:
    """FeasibilityChecker for VehicleType::FixedWing: one flag per check, each check run until it first fails."""

    def __init__(self, at: Situation, p: ParamStore, console: Callable[[str], None]) -> None:
        self.at, self.p = at, p
        self.say = console
        self.home_alt = at.home[2]
        self.failed: set[Callable] = set()
        """The checks that have failed: each is not run again (PX4's _…_failed flags)."""
        self.found_item_with_position = self.has_takeoff = self.landing_valid = self.first_waypoint_found = False
        self.do_land_start_index = self.landing_approach_index = -1
        self.previous: PxItem | None = None
        self.last_latlon: tuple[float, float] | None = None
        self.last_cmd = -1

    def run(self, items: list[PxItem]) -> bool:
        last = len(items) - 1
        for i, item in enumerate(items):
            if not self._item_valid(item, i):
                return False
            for check in (self._distances, self._first_waypoint, self._below_home, self._takeoff, self._fits_vehicle,
                          self._land_pattern, self._fw_land_approach):
                if check not in self.failed and not check(item, i, last):
                    self.failed.add(check)
            if i == last and not self._takeoff_land_available():
                self.failed.add(self._takeoff_land_available)
            self.previous = item
        return not self.failed - {self._fits_vehicle}  # someCheckFailed() leaves that flag out: PX4 keeps the mission

    def _alt_amsl(self, item: PxItem) -> float:
        return item.altitude + self.home_alt if item.altitude_is_relative else item.altitude

    def _item_valid(self, item: PxItem, i: int) -> bool:
        if item.nav_cmd not in CHECKED_COMMANDS:
            self.say(f"Mission rejected: item {i + 1}: unsupported cmd: {item.nav_cmd}")
            return False
        if i == 0 and item.nav_cmd == C.MAV_CMD_NAV_LAND and self.at.landed:
            self.say("Mission rejected: starts with landing")
            return False
        return True

    def _distances(self, item: PxItem, i: int, last: int) -> bool:
        if not item.has_position:
            return True
        if self.last_latlon is not None:
            d = distance_m(item.lat, item.lon, *self.last_latlon)
            if d < 0.05 and C.MAV_CMD_CONDITION_GATE in (item.nav_cmd, self.last_cmd):
                self.say(f"Distance between waypoint and gate too close: {int(d)} meters")
                return False
        self.last_latlon = (item.lat, item.lon)
        self.last_cmd = item.nav_cmd
        return True

    def _first_waypoint(self, item: PxItem, i: int, last: int) -> bool:
        limit = self.p["MIS_DIST_1WP"]
        if limit <= 0 or self.at.position is None or self.first_waypoint_found or not item.has_position:
            return True
        self.first_waypoint_found = True
        d = distance_m(item.lat, item.lon, *self.at.position)
        if d < limit:
            return True
        self.say(f"First waypoint too far away: {int(d)}m, {int(limit)} max")
        return False

    def _below_home(self, item: PxItem, i: int, last: int) -> bool:
        if item.has_position and self.home_alt > self._alt_amsl(item):
            self.say(f"Warning: Waypoint {i + 1} below home")
        return True

    def _takeoff(self, item: PxItem, i: int, last: int) -> bool:
        if item.nav_cmd in (C.MAV_CMD_NAV_TAKEOFF, C.MAV_CMD_NAV_VTOL_TAKEOFF):
            above_home = item.altitude if item.altitude_is_relative else item.altitude - self.home_alt
            if above_home < FLT_EPSILON:
                self.say("Mission rejected: Takeoff altitude below home altitude!")
                return False
            self.has_takeoff = True
            if self.found_item_with_position:
                self.say("Mission rejected: takeoff not first waypoint item")
                return False
        if not self.found_item_with_position:
            self.found_item_with_position = item.nav_cmd not in NOT_A_POSITION
        return True

    def _fits_vehicle(self, item: PxItem, i: int, last: int) -> bool:
        if item.nav_cmd in VTOL_COMMANDS:
            self.say("Mission rejected: Mission contains VTOL items but vehicle is not a VTOL")
            return False
        return True

    def _land_pattern(self, item: PxItem, i: int, last: int) -> bool:
        if item.nav_cmd == C.MAV_CMD_DO_LAND_START:
            if self.do_land_start_index >= 0:
                self.say("Mission rejected: more than one land start.")
                return False
            self.do_land_start_index = i
        land_start = self.do_land_start_index >= 0
        if item.nav_cmd in (C.MAV_CMD_NAV_LAND, C.MAV_CMD_NAV_VTOL_LAND):
            if i == 0:
                self.say("Mission rejected: starts with land waypoint.")
                return False
            self.landing_approach_index = i - 1
        elif item.nav_cmd == C.MAV_CMD_NAV_RETURN_TO_LAUNCH and land_start and self.do_land_start_index < i:
            self.say("Mission rejected: land start item before RTL item not possible.")
            return False
        if i == last and land_start and self.do_land_start_index > self.landing_approach_index:
            self.say("Mission rejected: invalid land start.")
            return False
        self.landing_valid = self.landing_approach_index >= 0
        return True

    def _fw_land_approach(self, item: PxItem, i: int, last: int) -> bool:
        prev = self.previous
        if item.nav_cmd != C.MAV_CMD_NAV_LAND or i == 0 or prev is None or not prev.has_position:
            return True
        approach_m = self._alt_amsl(prev) - self._alt_amsl(item)
        if approach_m < FLT_EPSILON:
            self.say("Mission rejected: the approach waypoint must be above the landing point.")
            return False
        if prev.nav_cmd == C.MAV_CMD_NAV_LOITER_TO_ALT:
            to_land = distance_m(prev.lat, prev.lon, item.lat, item.lon)
            radius = abs(prev.loiter_radius)
            if to_land <= radius:
                self.say("Mission rejected: the landing point must be outside the orbit radius.")
                return False
            distance = math.sqrt(to_land * to_land - radius * radius)
        elif prev.nav_cmd == C.MAV_CMD_NAV_WAYPOINT:
            distance = distance_m(prev.lat, prev.lon, item.lat, item.lon)
        else:
            self.say("Mission rejected: unsupported landing approach entrance waypoint type. Only "
                                  "ORBIT_TO_ALT or WAYPOINT allowed.")
            return False
        angle_deg = self.p["FW_LND_ANG"]
        max_slope = math.tan(math.radians(angle_deg + 0.1))
        if (approach_m / distance if distance > 0 else math.inf) > max_slope:
            tenths = int((angle_deg - math.floor(angle_deg)) * 10.0)
            self.say(f"Mission rejected: the landing glide slope is steeper than the vehicle setting "
                                  f"of {int(angle_deg)}.{tenths} degrees.")
            entrance, needed = int(max_slope * distance), math.ceil(approach_m / max_slope)
            self.say(f"Reduce the glide slope, lower the entrance altitude {entrance} meters, or "
                                  f"increase the landing approach distance {needed} meters.")
            return False
        self.landing_valid = True
        return True

    def _takeoff_land_available(self) -> bool:
        req = round(self.p["MIS_TKO_LAND_REQ"])
        takeoff, landing = self.has_takeoff, self.landing_valid
        if req == 1 and not takeoff:
            self.say("Mission rejected: Takeoff waypoint required.")
            return False
        if req == 2 and not landing:
            self.say("Mission rejected: Landing waypoint/pattern required.")
            return False
        if req == 3 and not (takeoff and landing):
            self.say("Mission rejected: Takeoff or Landing item missing.")
            return False
        if req == 4 and takeoff != landing:
            self.say("Mission rejected: Add Landing item or remove Takeoff." if takeoff
                        else "Mission rejected: Add Takeoff item or remove Landing.")
            return False
        return True


def _geofence_ok(items: list[PxItem], at: Situation, p: ParamStore, t: float, notices: RangeNotices,
                 notify: Callable[[int, str], None]) -> bool:
    """MissionFeasibilityChecker::checkGeofence: every positional item inside the fence. Geofence::check counts
    points outside against GF_COUNT; at PX4's default (−1, not a parameter here) the first one is a violation. Home
    is known here (`check_mission` stops before without it), so PX4's "Geofence requires valid home" cannot come."""
    max_hor, max_ver = p["GF_MAX_HOR_DIST"], p["GF_MAX_VER_DIST"]
    hlat, hlon, halt = at.home
    origin = at.origin
    if origin is None:
        return True
    home_xy = origin.point_to_enu(hlat, hlon, origin.alt_amsl_m)[:2]
    for i, item in enumerate(items):
        if not item.has_position:
            continue
        alt = item.altitude + halt if item.altitude_is_relative else item.altitude
        inside = True
        if max_hor > FLT_EPSILON and distance_m(item.lat, item.lon, hlat, hlon) > max_hor:
            if notices.due("horizontal", t):
                notify(CRITICAL, f"Maximum distance from home reached ({max_hor:.5f})")
            inside = False
        if inside and max_ver > FLT_EPSILON and alt - halt > max_ver:
            if notices.due("vertical", t):
                notify(CRITICAL, f"Maximum altitude above home reached ({max_ver:.5f})")
            inside = False
        if inside:
            x, y, _ = origin.point_to_enu(item.lat, item.lon, origin.alt_amsl_m)
            inside = at.fence.violation(x, y, 0.0, home_xy, 0.0, 0.0) is None
        if not inside:
            notify(CRITICAL, f"Geofence violation for waypoint {i + 1}")
            return False
    return True
