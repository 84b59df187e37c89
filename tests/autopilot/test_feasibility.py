"""PX4's mission feasibility check as the embedded autopilot runs it after an upload (harness/autopilot/feasibility.py,
read from PX4's navigator MissionFeasibility/FeasibilityChecker.cpp and mission_feasibility_checker.cpp, 476b5d5594):
each case is a mission PX4 keeps or drops, with the texts PX4 gives (its console's and its STATUSTEXTs, in order); the
numbers are worked out by hand below."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as m

from harness.autopilot import mission as mp
from harness.autopilot.feasibility import RangeNotices, Situation, check_mission, distance_m
from harness.autopilot.geofence import Geofence
from harness.autopilot.params import ParamStore
from harness.flight.sitl import MAJA_PARAMS
from planner.geodesy import THESIS_AIRFIELD

HOME = THESIS_AIRFIELD
REL = m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
METRE_DEG = 1.0 / 111_195.0
"""Degrees of latitude per metre on PX4's sphere (R = 6371 km)."""


def item(command: int, north_m: float = 0.0, alt_m: float = 60.0, frame: int = REL, p1: float = 0.0,
         p2: float = 0.0, p3: float = 0.0) -> mp.Item:
    lat = HOME.lat_deg + north_m * METRE_DEG
    if frame == m.MAV_FRAME_MISSION:
        return mp.Item(0, frame, command, 0, 1, p1, p2, p3, math.nan, 0, 0, 0.0, mp.MISSION)
    z = alt_m + (HOME.alt_amsl_m if frame == m.MAV_FRAME_GLOBAL_INT else 0.0)
    return mp.Item(0, frame, command, 0, 1, p1, p2, p3, math.nan, round(lat * 1e7), round(HOME.lon_deg * 1e7), z,
                   mp.MISSION)


def check(items: list[mp.Item], **params: float) -> tuple[bool, list[str]]:
    p = ParamStore(MAJA_PARAMS)
    for name, value in params.items():
        p.set(name, value)
    texts: list[str] = []
    at = Situation((HOME.lat_deg, HOME.lon_deg, HOME.alt_amsl_m), (HOME.lat_deg, HOME.lon_deg), True, Geofence(), HOME)
    ok = check_mission(items, at, p, 0.0, RangeNotices(), lambda _severity, text: texts.append(text), texts.append)
    return ok, texts


TAKEOFF = item(m.MAV_CMD_NAV_TAKEOFF, 300.0)
WP = item(m.MAV_CMD_NAV_WAYPOINT, 600.0)


def test_card_the_harness_shape_takeoff_then_waypoints_is_kept_without_a_word():
    assert check([TAKEOFF, WP, item(m.MAV_CMD_NAV_LOITER_UNLIM, 600.0)]) == (True, [])


def test_card_maja_params_want_a_takeoff_so_a_mission_without_one_is_dropped():
    assert check([WP]) == (False, ["Mission rejected: Takeoff waypoint required."])


@pytest.mark.parametrize("req, items, text", [
    (2, [TAKEOFF, WP], "Mission rejected: Landing waypoint/pattern required."),
    (3, [item(m.MAV_CMD_NAV_WAYPOINT, 800.0), item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)],
     "Mission rejected: Takeoff or Landing item missing."),
    (4, [TAKEOFF, WP], "Mission rejected: Add Landing item or remove Takeoff."),
])
def test_card_mis_tko_land_req_asks_for_takeoff_and_landing_as_px4_does(req, items, text):
    assert check(items, MIS_TKO_LAND_REQ=req) == (False, [text])


def test_card_a_landing_from_a_waypoint_at_a_glide_below_fw_lnd_ang_is_a_valid_landing():
    """60 m over 1000 m is a 3.43° glide, below FW_LND_ANG 5° (+0.1°): the landing counts for MIS_TKO_LAND_REQ 2."""
    far = item(m.MAV_CMD_NAV_WAYPOINT, 1000.0)
    assert check([TAKEOFF, far, item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)], MIS_TKO_LAND_REQ=2) == (True, [])


def test_card_a_glide_steeper_than_fw_lnd_ang_is_rejected_with_the_altitude_and_distance_that_would_do():
    """60 m over 300 m (11.3°) against tan(5.1°) = 0.08925: entrance int(0.08925·300) = 26 m, distance ceil(60/0.08925)
    = 673 m."""
    approach = item(m.MAV_CMD_NAV_WAYPOINT, 300.0)
    ok, texts = check([TAKEOFF, approach, item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)], MIS_TKO_LAND_REQ=0)
    d = distance_m(approach.lat_deg, approach.lon_deg, HOME.lat_deg, HOME.lon_deg)
    assert abs(d - 300.0) < 0.01
    assert not ok
    assert texts == ["Mission rejected: the landing glide slope is steeper than the vehicle setting of 5.0 degrees.",
                     "Reduce the glide slope, lower the entrance altitude 26 meters, or increase the landing approach "
                     "distance 673 meters."]


def test_card_a_landing_entered_from_a_loiter_to_alt_uses_the_tangent_from_its_orbit():
    """Orbit of 200 m radius 1000 m from the landing point: tangent sqrt(1000² − 200²) = 979.8 m, 60 m down: 3.5°."""
    orbit = item(m.MAV_CMD_NAV_LOITER_TO_ALT, 1000.0, p2=200.0)
    assert check([TAKEOFF, orbit, item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)]) == (True, [])
    inside = item(m.MAV_CMD_NAV_LOITER_TO_ALT, 150.0, p2=200.0)
    assert check([TAKEOFF, inside, item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)]) == (
        False, ["Mission rejected: the landing point must be outside the orbit radius."])


def test_card_land_start_patterns():
    land_start = item(m.MAV_CMD_DO_LAND_START, frame=m.MAV_FRAME_MISSION)
    far, land = item(m.MAV_CMD_NAV_WAYPOINT, 1000.0), item(m.MAV_CMD_NAV_LAND, 0.0, 0.0)
    assert check([TAKEOFF, land_start, far, land]) == (True, [])
    assert check([TAKEOFF, land_start, far, land_start, land]) == (
        False, ["Mission rejected: more than one land start."])
    rtl = item(m.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=m.MAV_FRAME_MISSION)
    assert check([TAKEOFF, land_start, far, rtl]) == (  # the failed pattern check is not run again at the last item
        False, ["Mission rejected: land start item before RTL item not possible."])
    assert check([TAKEOFF, far, land, land_start]) == (False, ["Mission rejected: invalid land start."])


def test_card_the_takeoff_must_be_above_home_and_before_every_other_position():
    low = [item(m.MAV_CMD_NAV_TAKEOFF, 300.0, 0.0), WP]
    below = "Mission rejected: Takeoff altitude below home altitude!"
    assert check(low, MIS_TKO_LAND_REQ=0) == (False, [below])
    assert check(low) == (False, [below, "Mission rejected: Takeoff waypoint required."])  # a refused takeoff is none
    assert check([WP, TAKEOFF]) == (False, ["Mission rejected: takeoff not first waypoint item"])
    speed = item(m.MAV_CMD_DO_CHANGE_SPEED, frame=m.MAV_FRAME_MISSION, p2=18.0)
    assert check([speed, TAKEOFF, WP]) == (True, [])


def test_card_a_command_the_navigator_does_not_take_rejects_the_mission_and_a_vtol_item_only_says_so():
    delay = item(m.MAV_CMD_CONDITION_DELAY, frame=m.MAV_FRAME_MISSION, p1=5.0)
    assert check([TAKEOFF, delay]) == (False, [f"Mission rejected: item 2: unsupported cmd: {delay.command}"])
    vtol = item(m.MAV_CMD_NAV_VTOL_TAKEOFF, 300.0)  # said, but left out of someCheckFailed(): PX4 keeps it
    assert check([vtol, WP]) == (True, ["Mission rejected: Mission contains VTOL items but vehicle is not a VTOL"])


def test_card_a_waypoint_below_home_only_warns():
    low = item(m.MAV_CMD_NAV_WAYPOINT, 600.0, -5.0)
    assert check([TAKEOFF, low]) == (True, ["Warning: Waypoint 2 below home"])


def test_card_the_first_waypoint_more_than_mis_dist_1wp_away_drops_the_mission():
    far_takeoff = item(m.MAV_CMD_NAV_TAKEOFF, 1200.5)
    assert check([far_takeoff, WP]) == (False, ["First waypoint too far away: 1200m, 900 max"])


def test_card_a_waypoint_beyond_gf_max_hor_dist_is_a_geofence_violation():
    """GF_MAX_HOR_DIST 1500 m (maja.params): a waypoint 1600 m out breaks the fence; PX4 says so twice."""
    ok, texts = check([TAKEOFF, item(m.MAV_CMD_NAV_WAYPOINT, 1600.0)])
    assert not ok
    assert texts == ["Maximum distance from home reached (1500.00000)", "Geofence violation for waypoint 2"]


def test_card_without_a_position_nothing_is_kept():
    p = ParamStore(MAJA_PARAMS)
    texts: list[str] = []
    at = Situation(None, None, True, Geofence(), None)
    assert not check_mission([TAKEOFF, WP], at, p, 0.0, RangeNotices(), lambda _s, text: texts.append(text),
                             texts.append)
    assert texts == ["Not yet ready for mission, no position lock."]
