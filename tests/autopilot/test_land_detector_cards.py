"""The fixed-wing land detector's in-air test (`land_detector`, PX4's FixedwingLandDetector) and what it starts on a
runway takeoff, with a hand-set state (no simulator)."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as m

from harness.autopilot.control import State
from harness.autopilot.land_detector import KEEP_VEL_XY, SAMPLE_PERIOD_S, FixedwingLandDetector
from harness.autopilot.mission import MISSION, Item
from harness.autopilot.modes import NavMode
from harness.autopilot.navigator import Navigator
from harness.autopilot.params import ParamStore

LAT, LON, ALT = 50.432, 13.807, 300.0
ACCEL = 4.0  # m/s^2 of ground roll, no wind: ground speed = airspeed = ACCEL t


def px4_trip_time(bound: float) -> float:
    """When PX4's per-sample filter (weight 0.03 a local-position update, 125 Hz) of a ground speed ACCEL t first
    reaches `bound`."""
    v, k = 0.0, 0
    while v < bound:
        k += 1
        v = KEEP_VEL_XY * v + (1.0 - KEEP_VEL_XY) * ACCEL * k * SAMPLE_PERIOD_S
    return k * SAMPLE_PERIOD_S


@pytest.mark.parametrize("rate_hz", [50, 250])
def test_card_airborne_on_the_ground_roll_when_the_filtered_ground_speed_passes_lndfw_vel_xy_max(tmp_path, rate_hz):
    """Ground speed and airspeed ramp at 4 m/s^2 on the runway (height 0): the ground speed's filter (0.26 s) trips
    LNDFW_VEL_XY_MAX 5 m/s first, at 1.5 s (6 m/s raw, the airspeed filter still below LNDFW_AIRSPD_MAX 6 m/s), at
    PX4's moment within a step whatever the simulator's rate."""
    f = tmp_path / "p.params"
    f.write_text("")
    p = ParamStore(f)
    det, s, dt = FixedwingLandDetector(), State(), 1.0 / rate_hz
    t = 0.0
    while not det.flying(p):
        t += dt
        s.vn = s.airspeed = ACCEL * t
        det.update(s, dt)
    assert det.vel_xy >= p["LNDFW_VEL_XY_MAX"] > det.airspeed - 1.0 and det.airspeed < p["LNDFW_AIRSPD_MAX"]
    assert t == pytest.approx(px4_trip_time(p["LNDFW_VEL_XY_MAX"]), abs=dt + SAMPLE_PERIOD_S)
    assert 1.4 < t < 1.6


def test_card_tecs_climbs_from_the_in_air_moment_so_its_reference_is_above_the_runway_at_the_rotation(tmp_path):
    """PX4's runway takeoff (476b5d5594's ULog: in air at 6 m/s, rotation at 9 m/s, the altitude reference 0.5 m
    up then, 4.6 m at liftoff): the navigator leaves "landed" during the roll, TECS then runs with its integrators
    reset and its altitude reference climbs at FW_T_CLMB_MAX before the rotation; while landed it stays at the
    runway."""
    f = tmp_path / "p.params"
    f.write_text("1\t1\tRWTO_RAMP_TIME\t0.0\t9\n")
    nav = Navigator(ParamStore(f), lambda sev, t: None, lambda seq: None, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.heading = True, math.pi / 2
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT
    nav.step(s)
    assert nav.arm(gcs_ok=True) is None
    lat, lon, _ = nav.origin.point_to_geodetic(0.0, 400.0, 0.0)
    nav.set_plan(MISSION, [Item(0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_TAKEOFF, 1, 1, 0, 0, 0,
                                math.nan, round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)])
    assert nav.set_mode(NavMode.MISSION) is None
    in_air_t = None
    for k in range(1, 200):
        s.t = 0.02 * k
        s.vn = s.airspeed = s.airspeed_cas = ACCEL * s.t
        nav.step(s)
        if nav.launch.rotated_t is not None:
            break
        if nav.landed:
            assert nav.tecs.reference.alt == 0.0
        elif in_air_t is None:
            in_air_t = s.t
        integrators = nav.tecs.control.throttle_integ, nav.tecs.control.pitch_integ
        reference = nav.tecs.reference.alt
    assert in_air_t is not None and nav.launch.rotated_t > in_air_t + 0.5
    assert s.z == 0.0 and reference > 0.5, "the reference climbs on the runway"
    assert max(map(abs, integrators)) < 1e-3, "reset before each roll step's update: one step's integration only"


def test_card_parked_in_a_wind_above_lndfw_airspd_max_it_is_in_air_yet_still_launches(tmp_path):
    """PX4's test is airspeed too: armed on the runway nose into an 8 m/s wind (> LNDFW_AIRSPD_MAX 6 m/s) the
    aircraft reads "in air" within a second, standing still; the mission's start must still begin the runway
    takeoff (RunwayTakeoff does not look at the land detector), not fly the mission from the ground."""
    texts: list[str] = []
    f = tmp_path / "p.params"
    f.write_text("")
    nav = Navigator(ParamStore(f), lambda sev, t: texts.append(t), lambda seq: None, lambda seq: None)
    nav.set_origin(LAT, LON, ALT)
    s = nav.state
    s.valid, s.heading, s.airspeed, s.airspeed_cas = True, math.pi / 2, 8.0, 8.0
    s.lat_deg, s.lon_deg, s.alt_m = LAT, LON, ALT
    nav.step(s)
    assert nav.landed and nav.arm(gcs_ok=True) is None
    for k in range(1, 51):
        s.t = 0.02 * k
        nav.step(s)
    assert not nav.landed, "in air by PX4's test, standing still (Hold then has TECS's throttle, as control_auto's)"
    lat, lon, _ = nav.origin.point_to_geodetic(0.0, 400.0, 0.0)
    nav.set_plan(MISSION, [Item(0, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_TAKEOFF, 1, 1, 0, 0, 0,
                                math.nan, round(lat * 1e7), round(lon * 1e7), 100.0, MISSION)])
    assert nav.set_mode(NavMode.MISSION) is None
    s.t += 0.02
    nav.step(s)
    assert "Takeoff: launch" in texts and nav.launch.active
