"""Navigator cards with a hand-set state (no simulator): every GF_ACTION, a no-fly zone (exclusion polygon)
entered, arming checks, mode refusals and mission bookkeeping, all hand-checkable."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as m

from harness.autopilot.mission import FENCE, MISSION, Item, check_upload
from harness.autopilot.modes import NavMode
from harness.autopilot.navigator import Navigator
from harness.autopilot.params import ParamStore

LAT, LON, ALT = 50.432, 13.807, 300.0


def make_nav(tmp_path, gf_action: int) -> tuple[Navigator, list, list]:
    f = tmp_path / "p.params"
    f.write_text(f"1\t1\tGF_ACTION\t{gf_action}\t6\n")
    texts, reached = [], []
    nav = Navigator(ParamStore(f), lambda sev, t: texts.append(t), reached.append, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.airspeed, s.airspeed_cas, s.ve = True, 15.0, 15.0, 15.0
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT
    nav.step(s)  # ground level = here
    return nav, texts, reached


def square_fence(nav: Navigator, half_m: float) -> list[Item]:
    corners = [(-half_m, -half_m), (half_m, -half_m), (half_m, half_m), (-half_m, half_m)]
    items = []
    for k, (e, n) in enumerate(corners):
        lat, lon, _ = nav.origin.point_to_geodetic(e, n, 0.0)
        items.append(
            Item(
                k,
                m.MAV_FRAME_GLOBAL,
                m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                0,
                1,
                4.0,
                0,
                0,
                0,
                round(lat * 1e7),
                round(lon * 1e7),
                0.0,
                FENCE,
            )
        )
    return items


def fly_to(nav: Navigator, x: float, y: float, z: float, t: float) -> None:
    s = nav.state
    s.x, s.y, s.z, s.t = x, y, z, t
    nav.step(s)


@pytest.mark.parametrize(
    ("action", "asked", "terminated", "warned"),
    [
        (0, None, False, False),
        (1, None, False, True),
        (2, NavMode.HOLD, False, True),
        (3, NavMode.RTL, False, True),
        (4, None, True, True),
        (5, NavMode.LAND, False, True),
    ],
)
def test_card_each_gf_action_on_a_breach(tmp_path, action, asked, terminated, warned):
    """The navigator detects the breach and terminates at once; a mode it asks of the commander's failsafe
    (test_failsafe_cards: entered after COM_FAIL_ACT_T in Hold, as PX4)."""
    nav, texts, _ = make_nav(tmp_path, action)
    nav.set_plan(FENCE, square_fence(nav, 200.0))
    assert nav.arm(gcs_ok=True) is None
    fly_to(nav, 0.0, 0.0, 50.0, 1.0)  # airborne inside the fence
    assert not nav.landed and nav.mode == NavMode.HOLD
    fly_to(nav, 250.0, 0.0, 50.0, 2.0)  # outside
    assert nav.fence_action == asked and nav.terminated == terminated
    assert ("Preflight Fail: Geofence violation" in texts) == warned  # PX4's health-check text, reason in events
    assert nav.events[-1][1] == "geofence breach: outside inclusion zone"
    if terminated:
        out = nav.step(nav.state)
        assert (out.roll, out.pitch, out.yaw, out.throttle) == (0.0, 0.0, 0.0, 0.0)


def test_card_arming_is_refused_outside_the_fence_and_without_a_gcs(tmp_path):
    nav, _, _ = make_nav(tmp_path, 3)
    assert nav.arm(gcs_ok=False) == "no ground station connection"
    nav.set_plan(FENCE, square_fence(nav, 200.0))
    fly_to(nav, 300.0, 0.0, 0.0, 1.0)
    assert nav.arm(gcs_ok=True) == "vehicle outside geofence"
    fly_to(nav, 0.0, 0.0, 0.0, 2.0)
    assert nav.arm(gcs_ok=True) is None and nav.armed
    assert nav.home == pytest.approx((0.0, 0.0, 0.0))


def test_card_disarming_in_the_air_is_refused_as_px4_refuses_it_unless_forced(tmp_path):
    """Commander::disarm: not landed → "Disarming denied: not landed"; forced (21196) or landed → "Disarmed by …"."""
    nav, texts, _ = make_nav(tmp_path, 3)
    assert nav.arm(gcs_ok=True) is None
    nav.landed = False
    assert nav.disarm() == "not landed" and nav.armed and texts[-1] == "Disarming denied: not landed"
    assert nav.disarm(force=True) is None and not nav.armed and texts[-1] == "Disarmed by external command"
    assert nav.arm(gcs_ok=True) is None
    nav.landed = True
    assert nav.disarm() is None and not nav.armed and texts[-1] == "Disarmed by external command"


def test_card_mission_do_items_run_at_once_and_are_reported_reached(tmp_path):
    nav, texts, reached = make_nav(tmp_path, 0)
    lat, lon, _ = nav.origin.point_to_geodetic(500.0, 0.0, 0.0)
    wp = Item(
        2,
        m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        m.MAV_CMD_NAV_WAYPOINT,
        0,
        1,
        0,
        0,
        0,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        100.0,
        MISSION,
    )
    speed = Item(0, m.MAV_FRAME_MISSION, m.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 0, 18.0, 0, 0, 0, 0, 0.0, MISSION)
    cam = Item(
        1, m.MAV_FRAME_MISSION, m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 0, 1, 75.0, 0, 0, 0, 0, 0, 0.0, MISSION
    )
    nav.set_plan(MISSION, [speed, cam, wp])
    assert nav.mission[2].x == pytest.approx(500.0, abs=0.01) and nav.mission[2].z == pytest.approx(100.0)
    assert nav.set_mode(NavMode.MISSION) is None
    assert reached == [0, 1] and nav.mission_mode.progress.cur == 2 and nav.airspeed_sp == 18.0
    assert not [t for t in texts if "amera" in t]  # PX4 without a camera_trigger module (TRIG_MODE 0) says nothing
    assert nav.events[-1][1] == "camera trigger distance 75.0 m"


def test_card_waypoint_switches_at_px4s_npfg_switch_distance(tmp_path):
    nav, _, reached = make_nav(tmp_path, 0)
    items = []
    for k, (e, n) in enumerate([(500.0, 0.0), (500.0, 500.0)]):
        lat, lon, _ = nav.origin.point_to_geodetic(e, n, 0.0)
        items.append(
            Item(
                k,
                m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                m.MAV_CMD_NAV_WAYPOINT,
                0,
                1,
                0,
                0,
                0,
                math.nan,
                round(lat * 1e7),
                round(lon * 1e7),
                100.0,
                MISSION,
            )
        )
    nav.set_plan(MISSION, items)
    assert nav.arm(gcs_ok=True) is None
    fly_to(nav, 0.0, 0.0, 100.0, 1.0)
    nav.set_mode(NavMode.MISSION)
    # PX4 fixed-wing: max(NAV_ACC_RAD, NPFG_SW_DST_MLT x ground speed x NPFG_PERIOD x NPFG_DAMPING),
    # with PX4's defaults at 15 m/s: 0.32 x 15 x 10 x 0.7 = 33.6 m before the waypoint, whatever the turn
    assert (nav.p["NPFG_SW_DST_MLT"], nav.p["NPFG_PERIOD"], nav.p["NPFG_DAMPING"]) == (0.32, 10.0, 0.7)
    nav.state.ve = 15.0
    switch = 33.6
    fly_to(nav, 500.0 - switch - 2.0, 0.0, 100.0, 2.0)
    assert reached == []
    fly_to(nav, 500.0 - switch + 2.0, 0.0, 100.0, 3.0)
    assert reached == [0] and nav.mission_mode.progress.cur == 1
    fly_to(nav, 500.0 - switch + 2.0, 0.0, 70.0, 4.0)  # 30 m low: outside NAV_FW_ALT_RAD
    fly_to(nav, 500.0, 495.0, 70.0, 5.0)
    assert reached == [0]
    fly_to(nav, 500.0, 495.0, 95.0, 6.0)
    assert reached == [0, 1]


def test_card_same_inputs_give_the_same_outputs(tmp_path):
    """Determinism: no wall clock, randomness or hash order in the control path."""
    runs = []
    for _ in range(2):
        nav, _, _ = make_nav(tmp_path, 3)
        assert nav.arm(gcs_ok=True) is None
        outs = []
        for k in range(1, 400):
            s = nav.state
            s.t = k * 0.02
            s.x, s.y, s.z = 15.0 * s.t, 3.0 * math.sin(s.t), 50.0 + math.cos(s.t)
            s.roll, s.pitch, s.p, s.q = 0.1 * math.sin(s.t), 0.05, 0.01, -0.02
            out = nav.step(s)
            outs.append((out.roll, out.pitch, out.yaw, out.throttle))
        runs.append(outs)
    assert runs[0] == runs[1]
    assert len(set(runs[0])) > 100  # and it did control something


def test_card_rtl_goes_to_the_closest_of_home_and_the_rally_points(tmp_path):
    from harness.autopilot.mission import RALLY

    nav, _, _ = make_nav(tmp_path, 0)
    assert nav.arm(gcs_ok=True) is None
    lat, lon, _ = nav.origin.point_to_geodetic(900.0, 0.0, 0.0)
    rally = Item(
        0,
        m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        m.MAV_CMD_NAV_RALLY_POINT,
        0,
        1,
        0,
        0,
        0,
        0,
        round(lat * 1e7),
        round(lon * 1e7),
        50.0,
        RALLY,
    )
    nav.set_plan(RALLY, [rally])
    fly_to(nav, 300.0, 0.0, 80.0, 1.0)
    rtl = nav.modes[NavMode.RTL]
    assert nav.set_mode(NavMode.RTL) is None
    assert rtl.route.destination == pytest.approx((0.0, 0.0))  # home is closer
    fly_to(nav, 700.0, 0.0, 80.0, 2.0)
    assert nav.set_mode(NavMode.RTL) is None
    assert rtl.route.destination == pytest.approx((900.0, 0.0), abs=0.01)  # the rally point is closer


def test_card_a_home_given_from_outside_is_kept_at_arming(tmp_path):
    nav, _, _ = make_nav(tmp_path, 0)
    lat, lon, _ = nav.origin.point_to_geodetic(100.0, 50.0, 0.0)
    nav.set_home_geodetic(lat, lon, ALT + 10.0)  # --home / DO_SET_HOME
    fly_to(nav, 0.0, 0.0, 0.0, 1.0)
    assert nav.arm(gcs_ok=True) is None
    assert nav.home == pytest.approx((100.0, 50.0, 10.0), abs=0.01)


def test_card_armed_on_the_runway_with_gps_altitude_wander_stays_landed_and_still_launches(tmp_path):
    """#14: the GPS's altitude wanders ±2.5 m while the aircraft sits still on the runway, armed in Hold (a
    script that arms, then starts the mission). PX4's fixed-wing land detector does not use height, only
    speeds (LNDFW_VEL_XY_MAX): the aircraft stays landed, is not "disarmed by landing", and still launches
    when the mission starts."""
    f = tmp_path / "p.params"
    f.write_text("")
    texts: list[str] = []
    nav = Navigator(ParamStore(f), lambda sev, t: texts.append(t), lambda seq: None, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.airspeed, s.ve, s.vn, s.vu = True, 0.0, 0.0, 0.0, 0.0
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT
    nav.step(s)  # ground level = here, on the gear
    assert nav.landed and nav.arm(gcs_ok=True) is None
    for k in range(1, 301):  # 30 s of sim time at 10 Hz, height error ±2.5 m
        s.t, s.z = 0.1 * k, 2.5 * math.sin(0.7 * k)
        nav.step(s)
    assert nav.armed and nav.landed
    assert "Landing detected" not in texts and "Disarmed by landing" not in texts
    lat, lon, _ = nav.origin.point_to_geodetic(800.0, 0.0, 0.0)
    wp = Item(0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, math.nan,
              round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)
    nav.set_plan(MISSION, [wp])
    assert nav.set_mode(NavMode.MISSION) is None
    s.t += 0.1
    nav.step(s)
    assert "Takeoff: launch" in texts


def waypoint(nav: Navigator, seq: int, east_m: float, north_m: float) -> Item:
    lat, lon, _ = nav.origin.point_to_geodetic(east_m, north_m, 0.0)
    return Item(seq, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, math.nan,
                round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)


def test_card_do_jump_repeats_the_legs_as_often_as_param2_says_then_goes_on(tmp_path):
    """PX4's DO_JUMP: back to item param1 while fewer than param2 jumps were made from this item."""
    nav, _, reached = make_nav(tmp_path, 0)
    jump = Item(2, m.MAV_FRAME_MISSION, m.MAV_CMD_DO_JUMP, 0, 1, 0.0, 2.0, 0, 0, 0, 0, 0.0, MISSION)
    nav.set_plan(MISSION, [waypoint(nav, 0, 500.0, 0.0), waypoint(nav, 1, 500.0, 500.0), jump,
                           waypoint(nav, 3, 0.0, 500.0)])
    assert nav.arm(gcs_ok=True) is None
    fly_to(nav, 0.0, 0.0, 100.0, 1.0)
    nav.set_mode(NavMode.MISSION)
    t = 2.0
    for _ in range(3):
        fly_to(nav, 500.0, 0.0, 100.0, t)
        fly_to(nav, 500.0, 500.0, 100.0, t + 1.0)
        t += 2.0
    assert [seq for seq in reached if seq != 2] == [0, 1, 0, 1, 0, 1] and nav.mission_mode.progress.cur == 3


def test_card_a_command_px4_stores_but_this_autopilot_does_not_fly_is_skipped_with_a_warning(tmp_path):
    nav, texts, reached = make_nav(tmp_path, 0)
    digicam = Item(0, m.MAV_FRAME_MISSION, m.MAV_CMD_DO_DIGICAM_CONTROL, 0, 1, 0, 0, 0, 0, 0, 0, 0.0, MISSION)
    nav.set_plan(MISSION, [digicam, waypoint(nav, 1, 500.0, 0.0)])
    assert nav.set_mode(NavMode.MISSION) is None
    assert reached == [0] and nav.mission_mode.progress.cur == 1
    assert f"Mission item 0: command {m.MAV_CMD_DO_DIGICAM_CONTROL} not flown here, skipped" in texts


def harness_fence_with_a_zone(nav: Navigator) -> list[Item]:
    """The harness's own fence upload (`harness.mission.fence_items`): a 400 m square inclusion polygon around
    home and a 100 m square no-fly zone whose near edge is 100 m east of home, as MAVSDK sends them."""
    from dataclasses import astuple

    from harness.mission import Fence, fence_items
    from planner.geodesy import GeodeticOrigin
    from planner.scenario import NoFlyZone

    square = np.array([(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)])
    zone = NoFlyZone("farmstead", np.array([150.0, 0.0]) + 50.0 * square, 30.0)
    fence = Fence(400.0 * square, 150.0, "card", (zone,))
    return [Item(*astuple(it)) for it in fence_items(fence, GeodeticOrigin(LAT, LON, ALT))]


def test_card_an_exclusion_polygon_is_accepted_as_px4_accepts_it(tmp_path):
    nav, _, _ = make_nav(tmp_path, 3)
    items = harness_fence_with_a_zone(nav)
    assert [it.command for it in items] == ([m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION] * 4
                                            + [m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION] * 4)
    assert check_upload(items, FENCE) == (m.MAV_MISSION_ACCEPTED, None)
    nav.set_plan(FENCE, items)
    assert (len(nav.fence.inclusion_polygons), len(nav.fence.exclusion_polygons)) == (1, 1)
    # PX4's "Fence: too few vertices": an exclusion polygon of two vertices is refused at its first vertex (seq 4)
    two = [replace(it, param1=2.0) for it in items[4:6]]
    assert check_upload(items[:4] + two, FENCE) == (m.MAV_MISSION_ERROR, 4)


@pytest.mark.parametrize(("action", "asked", "terminated"),
                         [(1, None, False), (3, NavMode.RTL, False), (4, None, True)])
def test_card_flying_into_a_no_fly_zone_is_a_breach_and_gf_action_reacts(tmp_path, action, asked, terminated):
    nav, texts, _ = make_nav(tmp_path, action)
    nav.set_plan(FENCE, harness_fence_with_a_zone(nav))
    assert nav.arm(gcs_ok=True) is None
    t = 1.0
    for x in np.arange(0.0, 99.0, 7.5):  # east at 15 m/s, 50 m up, up to 1 m short of the zone's edge
        fly_to(nav, float(x), 0.0, 50.0, t)
        t += 0.5
    assert nav.mode == NavMode.HOLD and not nav.events, "a breach before the zone"
    fly_to(nav, 105.0, 0.0, 50.0, t)  # 5 m into it
    assert nav.fence_action == asked and nav.terminated == terminated
    assert nav.events[-1][1] == "geofence breach: inside exclusion zone"
    assert "Preflight Fail: Geofence violation" in texts


def test_card_land_mode_circles_down_round_where_it_was_entered_towards_0_m_amsl(tmp_path):
    """PX4's Land mode drops the previous setpoint, so its fixed-wing position controller lands in a circle: round
    the point where Land was entered at NAV_LOITER_RAD (80 m), down at the landing airspeed (FW_LND_AIRSPD unset:
    FW_AIRSPD_MIN, 10 m/s) x sin(atan FW_LND_ANG) = 0.87 m/s, TECS's height-rate set-point, reached at FW_T_VERT_ACC
    (7 m/s^2) within 0.2 s, towards set_land_item's 0 m AMSL: on this field (300 m AMSL) that is 300 m below the
    ground, so there is no flare and the motor stays under TECS."""
    nav, texts, _ = make_nav(tmp_path, 0)
    assert nav.arm(gcs_ok=True) is None
    fly_to(nav, 200.0, 100.0, 60.0, 1.0)
    assert nav.set_mode(NavMode.LAND) is None
    land = nav.modes[NavMode.LAND]
    orbit = land.circle.orbit
    assert (orbit.x, orbit.y, orbit.radius, orbit.clockwise) == (200.0, 100.0, 80.0, True)
    slope = math.radians(5.0)
    sink = 10.0 * slope / math.sqrt(slope * slope + 1.0)
    assert land.sink_rate() == pytest.approx(sink) and land.circle.land_z == -ALT  # 0 m AMSL
    nav.state.airspeed = nav.state.airspeed_cas = 10.0  # at the landing airspeed
    fly_to(nav, 280.0, 100.0, 40.0, 2.5)  # on the circle (after more than DT_MAX: TECS starts afresh there)
    for k in range(1, 11):
        fly_to(nav, 280.0, 100.0, 40.0, 2.5 + 0.02 * k)
    assert nav.tecs.reference.rate_direct == pytest.approx(-sink)
    assert nav.tecs.control.alt_rate_sp == pytest.approx(-sink)
    assert nav.landed_state() == m.MAV_LANDED_STATE_LANDING and nav.out.throttle > 0.0
    fly_to(nav, 280.0, 100.0, 0.5, 4.0)  # at the ground, still far above the landing point
    assert "Landing, flaring" not in texts and nav.landed_state() == m.MAV_LANDED_STATE_LANDING


def test_card_land_mode_flares_below_fw_lnd_flalt_on_a_field_at_sea_level(tmp_path):
    """Where the ground is at 0 m AMSL, Land flares below FW_LND_FLALT (3 m) with the motor off, for good."""
    nav, texts, _ = make_nav(tmp_path, 0)
    nav.set_origin(LAT, LON, 0.0)
    assert nav.arm(gcs_ok=True) is None
    fly_to(nav, 200.0, 100.0, 60.0, 1.0)
    assert nav.set_mode(NavMode.LAND) is None
    land = nav.modes[NavMode.LAND]
    assert land.circle.land_z == 0.0
    fly_to(nav, 280.0, 100.0, 40.0, 2.5)  # after more than DT_MAX: TECS starts afresh there
    assert "Landing, flaring" not in texts and nav.out.throttle > 0.0
    fly_to(nav, 280.0, 100.0, 2.5, 4.0)  # below FW_LND_FLALT
    assert "Landing, flaring" in texts and nav.out.throttle == 0.0
    fly_to(nav, 280.0, 100.0, 6.0, 5.5)  # ballooning above it again does not end the flare
    assert nav.out.throttle == 0.0 and texts.count("Landing, flaring") == 1


def test_card_runway_launch_ramps_the_throttle_then_rotates_and_turns_for_the_takeoff_waypoint(tmp_path):
    """PX4's RunwayTakeoff: THROTTLE_RAMP from FW_THR_IDLE to RWTO_MAX_THR over RWTO_RAMP_TIME (2 s) with no rotation
    however fast the aircraft is, then CLIMBOUT once at the rotation airspeed, the pitch limits opening from the taxi
    pitch over RWTO_ROT_TIME; in a mission the climb follows the line from the runway start towards the takeoff
    waypoint (control_auto_takeoff's takeoff bearing), here 90 deg right of the runway heading."""
    f = tmp_path / "p.params"
    f.write_text("")
    nav = Navigator(ParamStore(f), lambda sev, t: None, lambda seq: None, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.heading = True, math.pi / 2  # on the gear, nose north
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT
    nav.step(s)
    assert nav.arm(gcs_ok=True) is None
    lat, lon, _ = nav.origin.point_to_geodetic(400.0, 0.0, 0.0)
    takeoff = Item(0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_TAKEOFF, 1, 1, 0, 0, 0, math.nan,
                   round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)
    nav.set_plan(MISSION, [takeoff, waypoint(nav, 1, 800.0, 0.0)])
    assert nav.set_mode(NavMode.MISSION) is None
    throttle = []
    for k in range(1, 21):  # 2 s at 10 Hz, already at 12 m/s: above the 9 m/s rotation airspeed
        s.t, s.airspeed, s.airspeed_cas, s.vn = 0.1 * k, 12.0, 12.0, 12.0
        nav.step(s)
        throttle.append(nav.out.throttle)
        assert nav.launch.rotated_t is None, "no rotation during the throttle ramp"
    assert throttle[0] == 0.0 and throttle[10] == pytest.approx(0.5), "from idle at the launch (0.1 s), half at 1.1 s"
    s.t += 0.1
    nav.step(s)
    assert nav.launch.rotated_t == pytest.approx(2.1), "rotation at the end of the ramp"
    assert abs(nav.tecs.pitch_setpoint) <= math.radians(0.01), "pitch in the taxi band at rotation"
    s.z, s.vu = 3.0, 1.0
    for _ in range(5):
        s.t += 0.1
        nav.step(s)
    assert nav.npfg.roll_setpoint > 0.0, "turning right, towards the takeoff waypoint east of the runway"
    _, be = nav.npfg.bearing
    assert be > 0.0


def test_card_the_waypoints_a_mission_takeoff_climbed_past_are_passed_when_it_is_reached(tmp_path):
    """PX4's mission: after the takeoff the previous set-point is the takeoff's, at the item's position, so the
    waypoints the climb flew past along their legs are passed at once (PX4 476b5d5594's scenario 1: items 0, 1, 2
    reached on one step at 100 m), not flown back to from where the climb ended."""
    nav, _, reached = make_nav(tmp_path, 0)  # a flying start at (0, 0) heading east
    lat, lon, _ = nav.origin.point_to_geodetic(400.0, 0.0, 0.0)
    takeoff = Item(0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_TAKEOFF, 1, 1, 0, 0, 0, math.nan,
                   round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)
    nav.set_plan(MISSION, [takeoff, waypoint(nav, 1, 420.0, 0.0), waypoint(nav, 2, 440.0, 20.0),
                           waypoint(nav, 3, 800.0, 0.0)])
    assert nav.arm(gcs_ok=True) is None and nav.set_mode(NavMode.MISSION) is None
    fly_to(nav, 600.0, 0.0, 99.0, 1.0)  # climbing, past the takeoff waypoint and items 1 and 2
    assert reached == []
    fly_to(nav, 610.0, 0.0, 100.5, 2.0)  # above the takeoff altitude
    assert reached == [0, 1, 2] and nav.mission_mode.progress.cur == 3
    assert nav.leg_start == pytest.approx((440.0, 20.0), abs=0.01)
