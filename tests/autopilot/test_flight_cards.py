"""Flight-test cards: real MAVSDK against the embedded autopilot flying the JSBSim Maja, on one tester
(`harness.tester`, PX4's mavsdk_tests verbs). Each flight is flown once (a module fixture) and read by several
cards; every wait is on the simulator's clock. HARNESS_PX4_BUILD flies the same cards with real PX4 SITL
(tests/autopilot/peer.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from mavsdk.exceptions import MavsdkError

from harness.mission import Fence, MissionItem, fence_items
from harness.mission.items import (
    DO_CHANGE_SPEED,
    DO_SET_CAM_TRIGG_DIST,
    NAV_LAND,
    NAV_LOITER_TIME,
    NAV_LOITER_TO_ALT,
    NAV_LOITER_UNLIM,
    NAV_TAKEOFF,
    NAV_WAYPOINT,
)
from harness.tester import AutopilotTester, Waited, do_item, leg_cross_track_m, nav_item, rms
from tests.autopilot.peer import HOME, fly

ALT_M = 100.0
RUNWAY_DEG = 68.0
"""The simulator starts the aircraft on its gear facing 68° (the thesis's heading): takeoffs run that way."""
BOX_ENU = [(400.0, 300.0), (800.0, 300.0), (800.0, -200.0), (400.0, -200.0)]
"""Inside GF_MAX_HOR_DIST (maja.params)."""


def nav(command: int, east_m: float, north_m: float, alt_m: float = ALT_M, **params: float) -> MissionItem:
    return nav_item(HOME, command, east_m, north_m, alt_m, **params)


def ahead_on_runway(distance_m: float) -> tuple[float, float]:
    rw = math.radians(RUNWAY_DEG)
    return distance_m * math.sin(rw), distance_m * math.cos(rw)


def inclusion_fence(corners: list[tuple[float, float]]) -> tuple[MissionItem, ...]:
    """An inclusion polygon (ENU corners, counter-clockwise) as the harness uploads one."""
    return fence_items(Fence(np.array(corners, dtype=float), math.inf, "card"), HOME)


def command_and_position(item: MissionItem) -> tuple[int, int, int, float]:
    return item.command, item.x, item.y, item.z


@dataclass(frozen=True)
class Sortie:
    tester: AutopilotTester
    autopilot: str
    vehicle: str
    limits: dict[str, float]
    gf_action: int
    mission: tuple[MissionItem, ...]
    mission_back: tuple[MissionItem, ...]
    fence: tuple[MissionItem, ...]
    fence_back: tuple[MissionItem, ...]
    finished: Waited
    home: Waited
    fence_hold: Waited


async def fly_sortie(t: AutopilotTester) -> Sortie:
    """A box mission, RTL, then a fence that excludes the aircraft (GF_ACTION 2, Hold). The fence goes up before
    the mission: PX4 476b5d5594's MISSION_CURRENT carries no item count, so MAVSDK counts the items of its last
    transfer, and a fence transferred after the mission made it report the box finished at seq 4, the fence's size."""
    autopilot, vehicle = (await t.system.autopilot_type()).name, (await t.system.vehicle_type()).name
    limits = {name: await t.param.get_param_float(name) for name in ("FW_R_LIM", "FW_P_LIM_MAX", "FW_P_LIM_MIN")}
    await t.param.set_param_float("FW_AIRSPD_TRIM", 15.0)
    await t.param.set_param_int("GF_ACTION", 3)
    gf_action = await t.param.get_param_int("GF_ACTION")
    fence = inclusion_fence([(-1500, -1500), (2500, -1500), (2500, 1500), (-1500, 1500)])
    await t.upload_geofence(fence)
    fence_back = await t.download_geofence()
    mission = await t.upload_mission([nav(NAV_TAKEOFF, *ahead_on_runway(300.0)),
                                      *(nav(NAV_WAYPOINT, e, n) for e, n in [*BOX_ENU, BOX_ENU[0]]),
                                      nav(NAV_LOITER_UNLIM, *BOX_ENU[0], p3=80.0)])
    mission_back = await t.download_mission()
    await t.wait_until_ready()
    await t.arm()
    await t.start_mission()
    loiter_seq = len(mission) - 1  # never reached (PX4's NAV_LOITER_UNLIM): the box is done when it is current
    finished = await t.wait_until(lambda: bool(t.progress) and t.progress[-1].value >= loiter_seq, 600.0,
                                  wall_guard_s=180.0)
    await t.execute_rtl()
    home = await t.wait_until_near(0.0, 0.0, 80.0 + 30.0, 200.0)
    await t.param.set_param_int("GF_ACTION", 2)
    await t.upload_geofence(inclusion_fence([(3000, 3000), (4000, 3000), (4000, 4000), (3000, 4000)]))
    fence_hold = await t.wait_for_flight_mode("HOLD", 30.0)
    await t.sleep_for(5.0)
    return Sortie(t, autopilot, vehicle, limits, gf_action, mission, mission_back, fence, fence_back, finished, home,
                  fence_hold)


@pytest.fixture(scope="module")
def sortie(tmp_path_factory) -> Sortie:
    return fly(tmp_path_factory, fly_sortie)


def test_card_mavsdk_sees_a_px4_fixed_wing_and_round_trips_mission_and_fence(sortie):
    assert (sortie.autopilot, sortie.vehicle) == ("PX4", "FIXED_WING")
    assert [command_and_position(i) for i in sortie.mission_back] == [command_and_position(i) for i in sortie.mission]
    assert [(i.x, i.y) for i in sortie.fence_back] == [(i.x, i.y) for i in sortie.fence]
    assert sortie.limits["FW_R_LIM"] == 30.0 and sortie.gf_action == 3


def test_card_modes_are_reported_as_px4s(sortie):
    modes = sortie.tester.mode_names()
    assert "MISSION" in modes
    assert modes.index("MISSION") < modes.index("RETURN_TO_LAUNCH")
    assert modes[-1] == "HOLD"


def test_card_box_mission_is_flown_to_its_loiter_which_never_finishes(sortie):
    assert sortie.finished, "the box not flown to its closing loiter within 600 s of sim time"


def test_card_straight_legs_stay_in_the_corridor(sortie):
    legs = list(zip(BOX_ENU, [*BOX_ENU[1:], BOX_ENU[0]], strict=True))
    rms_m = []
    for seq, (a, b) in enumerate(legs, start=2):  # the seq of each leg's end: 0 takeoff, 1..4 box, 5 first corner
        errors = leg_cross_track_m(sortie.tester.rows_between(*sortie.tester.item_window(seq)), a, b)
        assert len(errors) > 100, f"leg {a}->{b} not flown"
        rms_m.append(rms(errors))
    print("straight-leg cross-track RMS [m]:", [round(x, 2) for x in rms_m])
    assert max(rms_m) <= 2.0


def test_card_bank_pitch_and_airspeed_stay_in_limits(sortie):
    """Cruise airspeed is read from the box's second leg on: PX4 climbs out at its takeoff airspeed (FW_TKO_AIRSPD
    unset: FW_AIRSPD_MIN, 10 m/s) and TECS brings it to FW_AIRSPD_TRIM slowly (measured on PX4 476b5d5594: 11.3 m/s
    at 100 m when the takeoff item was reached, 12.9 m/s at the first leg's start, 14.5 m/s at the second's)."""
    air = [r for r in sortie.tester.truth.rows if not r.on_ground and r.up_m > 5.0 and r.t_s >= sortie.finished.start_s]
    max_bank = max(r.bank_deg for r in air)
    pitch = [r.pitch_deg for r in air]
    assert max_bank <= sortie.limits["FW_R_LIM"] + 2.0, f"bank {max_bank:.1f} deg"
    assert sortie.limits["FW_P_LIM_MIN"] <= min(pitch) and max(pitch) <= sortie.limits["FW_P_LIM_MAX"]
    cruise_s = sortie.tester.item_window(3)[0]
    level = [r.tas_m_s for r in air if abs(r.up_m - ALT_M) < 3.0 and r.bank_deg < 5.0 and r.t_s >= cruise_s]
    assert len(level) > 500
    assert all(13.0 <= v <= 17.0 for v in level), f"airspeed {min(level):.1f}..{max(level):.1f} m/s"
    print(f"max bank {max_bank:.1f} deg, pitch {min(pitch):.1f}..{max(pitch):.1f} deg, level airspeed "
          f"{min(level):.2f}..{max(level):.2f} m/s, mission real-time factor {sortie.finished.real_time_factor:.0f}x")


def test_card_rtl_returns_home(sortie):
    assert sortie.home, "RTL did not bring the aircraft within 110 m of home"
    assert sortie.tester.entered("RETURN_TO_LAUNCH")[-1] <= sortie.home.end_s


def test_card_fence_breach_triggers_gf_action(sortie):
    """PX4 reports the breach through its health checks: STATUSTEXT "Preflight Fail: Geofence violation", in flight
    too (the reason goes only into its events); Hold follows at once, GF_ACTION 2 not being delayed."""
    assert sortie.fence_hold, "no Hold after the breach with GF_ACTION=2"
    assert "Preflight Fail: Geofence violation" in [seen.value.rstrip("\t") for seen in sortie.tester.texts]


GOTO_ENU = (-300.0, 200.0)
GOTO_ALT_M = 45.0


@dataclass(frozen=True)
class TakeoffAndLand:
    tester: AutopilotTester
    takeoff_alt_m: float
    held: Waited
    hold_alt_m: list[float]
    goto: Waited
    goto_mode: str | None
    land_s: float
    land_params: dict[str, float]
    disarmed: Waited


async def fly_takeoff_and_land(t: AutopilotTester) -> TakeoffAndLand:
    """Takeoff mode to MIS_TAKEOFF_ALT, Hold, a goto (DO_REPOSITION), then Land mode for 150 s."""
    takeoff_alt = await t.param.get_param_float("MIS_TAKEOFF_ALT")
    land_params = {name: await t.param.get_param_float(name)
                   for name in ("FW_LND_ANG", "FW_LND_AIRSPD", "FW_AIRSPD_MIN", "NAV_LOITER_RAD", "LNDFW_VEL_XY_MAX")}
    await t.wait_until_ready()
    await t.arm()
    await t.takeoff()
    held = await t.wait_until(lambda: t.flight_mode == "HOLD" and t.last.up_m > 10.0, 120.0)
    await t.sleep_for(40.0)
    hold_alt = [r.up_m for r in t.truth.rows if r.t_s >= held.end_s + 20.0]
    await t.goto(*GOTO_ENU, GOTO_ALT_M)
    goto = await t.wait_until_near(*GOTO_ENU, 120.0, 200.0, alt_m=GOTO_ALT_M, alt_tolerance_m=5.0)
    goto_mode = t.flight_mode
    await t.land()
    land_s = t.now_s
    return TakeoffAndLand(t, takeoff_alt, held, hold_alt, goto, goto_mode, land_s, land_params,
                          await t.wait_until_disarmed(150.0, wall_guard_s=240.0))


@pytest.fixture(scope="module")
def takeoff_and_land(tmp_path_factory) -> TakeoffAndLand:
    return fly(tmp_path_factory, fly_takeoff_and_land)


def test_card_takeoff_mode_climbs_to_mis_takeoff_alt_then_holds(takeoff_and_land):
    res = takeoff_and_land
    modes = res.tester.mode_names()
    assert modes[modes.index("TAKEOFF"):] == ["TAKEOFF", "HOLD", "LAND"]
    assert res.held
    alt = res.hold_alt_m
    assert all(abs(z - res.takeoff_alt_m) < 3.0 for z in alt), (
        f"hold altitude {min(alt):.1f}..{max(alt):.1f} m for MIS_TAKEOFF_ALT {res.takeoff_alt_m} m")


def test_card_goto_location_repositions_the_hold(takeoff_and_land):
    assert takeoff_and_land.goto, "not circling the goto point within 200 s of sim time"
    assert takeoff_and_land.goto_mode == "HOLD"


def test_card_land_mode_circles_down_to_0_m_amsl_so_on_this_field_it_taxis_and_never_disarms(takeoff_and_land):
    """PX4's Land mode (land.cpp) lands in a circle round the point where it was entered, at NAV_LOITER_RAD, sinking at
    the glide slope's rate at the landing airspeed (FW_LND_AIRSPD unset: FW_AIRSPD_MIN) x sin(atan FW_LND_ANG); its
    landing point is 0 m AMSL (set_land_item), so on the airfield 300 m AMSL it never flares: it meets the ground still
    sinking under TECS and taxis round the circle faster than LNDFW_VEL_XY_MAX, never detected landed nor disarmed.
    Measured on PX4 476b5d5594: sink 0.92 m/s (0.87 predicted), airborne 77-95 m from the entry point, touchdown
    49 s after Land from 45 m, then 6.7-8.1 m/s over the ground, still armed 150 s after Land."""
    res = takeoff_and_land
    assert not res.disarmed, "disarmed after Land: PX4 does not"
    after = [r for r in res.tester.truth.rows if r.t_s >= res.land_s]
    entry = after[0]
    states = [seen.value for seen in res.tester.landed_states if seen.t_s >= res.land_s]
    assert "LANDING" in states and "ON_GROUND" not in states, states
    p = res.land_params
    glide = math.radians(p["FW_LND_ANG"])
    airspeed = p["FW_LND_AIRSPD"] if p["FW_LND_AIRSPD"] > 0.0 else p["FW_AIRSPD_MIN"]
    sink_m_s = airspeed * glide / math.sqrt(glide * glide + 1.0)
    top = next(r for r in after if r.up_m < entry.up_m - 5.0)
    low = next(r for r in after if r.up_m < 5.0)
    measured = (top.up_m - low.up_m) / (low.t_s - top.t_s)
    assert abs(measured / sink_m_s - 1.0) < 0.15, f"sink {measured:.2f} m/s for {sink_m_s:.2f} m/s"
    circling = [r.distance_m(entry.east_m, entry.north_m) for r in after
                if not r.on_ground and r.t_s > res.land_s + 30.0]
    assert all(abs(d - p["NAV_LOITER_RAD"]) < 25.0 for d in circling), f"{min(circling):.0f}..{max(circling):.0f} m"
    touchdown = next(r for r in after if r.on_ground)
    assert touchdown.t_s - res.land_s < 1.3 * entry.up_m / sink_m_s
    rolling = [r for r in after if r.t_s > touchdown.t_s + 20.0]
    assert all(r.on_ground for r in rolling), "airborne again after the touchdown"
    ground_speed = [math.hypot(b.east_m - a.east_m, b.north_m - a.north_m) / (b.t_s - a.t_s)
                    for a, b in zip(rolling[::10], rolling[10::10], strict=False)]
    assert len(ground_speed) >= 10, "less than 10 s on the ground"
    assert min(ground_speed) > p["LNDFW_VEL_XY_MAX"], f"{min(ground_speed):.1f} m/s over the ground"
    assert max(r.bank_deg for r in after) <= 32.0
    print(f"Land: sink {measured:.2f} m/s (predicted {sink_m_s:.2f}), circle {min(circling):.0f}.."
          f"{max(circling):.0f} m, touchdown {touchdown.t_s - res.land_s:.0f} s after Land, then "
          f"{min(ground_speed):.1f}..{max(ground_speed):.1f} m/s over the ground")


SURVEY_ALT_M = 60.0
CLIMB_M = 30.0
"""The survey card's NAV_LOITER_TO_ALT climbs this far above the mission altitude."""


@dataclass(frozen=True)
class Survey:
    tester: AutopilotTester
    done: Waited
    landed_state: str


async def fly_survey(t: AutopilotTester) -> Survey:
    """Speed changes, camera triggering, loiter to altitude, loiter time, and a landing on the runway at home."""
    alt = SURVEY_ALT_M
    await t.upload_mission([
        nav(NAV_TAKEOFF, *ahead_on_runway(300.0), alt),
        do_item(DO_CHANGE_SPEED, 0.0, 18.0),  # 18 m/s airspeed
        do_item(DO_SET_CAM_TRIGG_DIST, 75.0),
        nav(NAV_WAYPOINT, 400.0, 300.0, alt),
        nav(NAV_WAYPOINT, 800.0, 300.0, alt),
        do_item(DO_SET_CAM_TRIGG_DIST, 0.0),
        do_item(DO_CHANGE_SPEED, 0.0, 15.0),
        nav(NAV_LOITER_TO_ALT, 700.0, 0.0, alt + CLIMB_M, p2=85.0),  # circling (radius in param2) up 30 m
        nav(NAV_LOITER_TIME, 300.0, 0.0, alt, p1=30.0, p3=-85.0),  # 30 s, counter-clockwise
        nav(NAV_WAYPOINT, *ahead_on_runway(-700.0), alt),
        nav(NAV_LAND, 0.0, 0.0, 0.0),
    ])
    await t.wait_until_ready()
    await t.arm()
    await t.start_mission()

    async def finished_and_disarmed() -> bool:
        return await t.mission_raw.is_mission_finished() and not await t.telemetry.armed()

    done = await t.wait_until(finished_and_disarmed, 900.0, wall_guard_s=480.0)
    return Survey(t, done, (await t.telemetry.landed_state()).name)


@pytest.fixture(scope="module")
def survey(tmp_path_factory) -> Survey:
    return fly(tmp_path_factory, fly_survey)


def test_card_survey_mission_runs_every_item_and_lands(survey):
    assert survey.done, "mission not finished and disarmed within 900 s of sim time"
    assert survey.landed_state == "ON_GROUND"
    last = survey.tester.last
    assert last.on_ground and last.distance_m(0.0, 0.0) < 250.0, f"stopped at ({last.east_m:.0f}, {last.north_m:.0f}) m"


def test_card_do_change_speed_sets_the_airspeed(survey):
    t0, t1 = survey.tester.item_window(4)
    tas = [r.tas_m_s for r in survey.tester.rows_between(t0 + 10.0, t1)]
    assert abs(sum(tas) / len(tas) - 18.0) < 1.0


def test_card_camera_trigger_items_pass_at_once_and_unannounced(survey):
    """maja.params leaves TRIG_MODE at PX4's 0, so PX4 starts no camera_trigger module: the mission's
    DO_SET_CAM_TRIGG_DIST items (seq 2 and 5) run at once with their neighbours and nothing is announced (measured
    on PX4 476b5d5594: item 3 current as the takeoff was reached, item 7 as item 4 was; no camera STATUSTEXT)."""
    t = survey.tester
    for before, after in ((0, 3), (4, 7)):
        became_current = next(s.t_s for s in t.progress if s.value == after)
        assert became_current - t.item_window(before)[1] < 0.5, f"item {after} late after item {before}"
    assert not [seen.value for seen in t.texts if "amera" in seen.value or "rigger" in seen.value]


def test_card_loiter_to_alt_climbs_and_loiter_time_lasts_as_long_as_asked(survey):
    climbed = max(r.up_m for r in survey.tester.rows_between(*survey.tester.item_window(7)))
    assert climbed >= SURVEY_ALT_M + CLIMB_M - 10.0  # within NAV_FW_ALT_RAD of the item's altitude before it is left
    t0, t1 = survey.tester.item_window(8)
    assert t1 - t0 >= 30.0


UTURN_R = 85.0
UTURN_C = (700.0, 85.0)
UTURN_ENU = [(200.0, 0.0), (700.0, 0.0),
             *((UTURN_C[0] + UTURN_R * math.sin(math.radians(a)), UTURN_C[1] - UTURN_R * math.cos(math.radians(a)))
               for a in range(15, 180, 15)),
             (700.0, 170.0), (200.0, 170.0)]
"""A U-turn as waypoints every 15° on an 85 m arc (how a Dubins turn becomes a mission), between two legs."""


@dataclass(frozen=True)
class UTurn:
    tester: AutopilotTester
    npfg_period_s: float
    finished: Waited


async def fly_uturn(t: AutopilotTester) -> UTurn:
    period = await t.param.get_param_float("NPFG_PERIOD")
    await t.upload_mission([nav(NAV_TAKEOFF, 100.0, 0.0), *(nav(NAV_WAYPOINT, e, n) for e, n in UTURN_ENU)])
    await t.wait_until_ready()
    await t.arm()
    return UTurn(t, period, await t.execute_mission(600.0))


@pytest.fixture(scope="module")
def uturn(tmp_path_factory) -> UTurn:
    return fly(tmp_path_factory, fly_uturn)


def test_card_uturn_on_a_sampled_arc_lags_no_more_than_the_guidance_predicts(uturn):
    """Each chord is followed as a line (as PX4 does), so a sampled arc is flown outside it by up
    to the steady-state lag V^2 / (R w^2), w = 2 pi / NPFG_PERIOD; the leg after it is tracked again."""
    assert uturn.finished
    rows = [r for r in uturn.tester.truth.rows if r.up_m > ALT_M - 10.0]
    arc = [r.distance_m(*UTURN_C) - UTURN_R for r in rows if r.east_m > UTURN_C[0]]
    bound = 15.0**2 / (UTURN_R * (2 * math.pi / uturn.npfg_period_s) ** 2)
    back = [r.north_m - 170.0 for r in rows if 250.0 < r.east_m < 600.0 and r.north_m > 100.0]
    print(f"U-turn: radial RMS {rms(arc):.1f} m (bound {bound:.1f} m), return leg RMS {rms(back):.2f} m")
    assert len(arc) > 100 and rms(arc) <= bound
    assert rms(back) <= 2.0


GALE = (9.0, 270.0, "none")
"""9 m/s from 270°, behind the parked Maja's left quarter (it faces RUNWAY_DEG): at its stall speed FW_AIRSPD_STALL,
it lifts the light aircraft over onto its back within the simulator's first second."""


@dataclass(frozen=True)
class Gale:
    tester: AutopilotTester
    armable: bool
    arm_refused: bool
    banks_deg: list[float]
    console: str


async def stand_in_a_gale(t: AutopilotTester) -> Gale:
    await t.sleep_for(10.0)
    armable = (await t.telemetry.health()).is_armable
    try:
        await t.arm()
        refused = False
    except MavsdkError:
        refused = True
    await t.sleep_for(2.0)
    return Gale(t, armable, refused, [r.bank_deg for r in t.truth.rows], t.console_log.read_text())


@pytest.fixture(scope="module")
def gale(tmp_path_factory) -> Gale:
    return fly(tmp_path_factory, stand_in_a_gale, wind=GALE)


def test_card_a_maja_the_wind_turned_over_on_its_gear_cannot_be_armed(gale):
    """PX4's failure detector: a roll beyond FD_FAIL_R (60°) fails the health check while disarmed; the vehicle is
    not armable and arming is refused. The health check says "Preflight Fail: Attitude failure (roll)" once, when
    it fails (PX4 reports a changed result, not a refused arming): on the console, whether or not a ground station
    was listening then."""
    assert min(gale.banks_deg[-20:]) > 150.0, "the precondition: the gale left the Maja on its back"
    assert not gale.armable and gale.arm_refused
    assert "Preflight Fail: Attitude failure (roll)" in gale.console
