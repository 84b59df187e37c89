"""Sensor-failure cards: MAV_CMD_INJECT_FAILURE through MAVSDK's Failure plugin into short flights on the embedded
autopilot (real JSBSim and MAVSDK), each answer and reaction asserted as PX4 gives it (the PX4 source named in
each card; PX4's own flights of the same faults are in docs/FAILSAFES.md)."""

import itertools
import statistics

import pytest

from harness.autopilot.params import ParamStore
from harness.autopilot.sensorfail import (
    AIRSPEED_FAILED_TEXT,
    AIRSPEED_INVALID_TEXT,
    FAILOVER_REPEAT_S,
    HEALTH_TEXT_S,
    SENSOR_TIMEOUT_S,
    TIMEOUT_TEXTS,
    dead_reckoning_eph_m,
)
from harness.flight.orchestrator import FAILURE_INJECTION_PARAM
from harness.flight.sitl import MAJA_PARAMS
from harness.log import read_log
from tests.fly.test_faults import ONE_STRIP_FIELD, fly_with_faults

FLOWN = ParamStore(MAJA_PARAMS)
LOW_EPH_M = 10.0
"""COM_POS_LOW_EPH for the GPS-loss card: reached 34 s into the loss instead of PX4's fixed-wing 50 m (some 230 s),
so that the whole cycle fits a short mission."""


def texts_after(entry: dict) -> list[str]:
    return [t["text"] for t in entry["status_texts"]]


@pytest.fixture(scope="module")
def gps_lost_for_a_minute(tmp_path_factory):
    """The GPS off at item 2 for 60 s, with COM_POS_LOW_EPH lowered to LOW_EPH_M."""
    return fly_with_faults(tmp_path_factory.mktemp("gps"), "gps-off@item=2+60", params={"COM_POS_LOW_EPH": LOW_EPH_M})


def test_card_gps_off_is_accepted_and_the_position_is_dead_reckoned_until_its_accuracy_is_too_low(
        gps_lost_for_a_minute):
    """PX4: simulator_mavlink.cpp accepts GPS OFF (MAV_RESULT_ACCEPTED) and passes no HIL_GPS on; EKF2 dead-reckons on
    airspeed and sideslip and its eph grows (the growth measured in PX4's flight); above COM_POS_LOW_EPH
    (estimatorCheck.cpp) failsafe.cpp returns from Mission (RTL, first COM_FAIL_ACT_T in Hold: "Failsafe activated,
    entering Hold for 5 seconds"); the GPS back (FAILURE_TYPE_OK), the condition clears and the mission resumes."""
    _, result = gps_lost_for_a_minute
    fs = result.score.failsafe[0]
    assert fs["injection"]["mav_result"] == "MAV_RESULT_ACCEPTED" and fs["injection"]["type"] == "FAILURE_TYPE_OFF"
    assert fs["recovery"]["mav_result"] == "MAV_RESULT_ACCEPTED" and fs["recovery"]["type"] == "FAILURE_TYPE_OK"
    low_at = next(t / 100 for t in range(30000) if dead_reckoning_eph_m(t / 100) > LOW_EPH_M)
    modes = [(m["mode"], m["after_s"]) for m in fs["reaction_modes"]]
    assert [m for m, _ in modes] == ["HOLD", "RETURN_TO_LAUNCH", "MISSION"]
    assert low_at <= modes[0][1] <= low_at + 1.1  # the mode heard in the next HEARTBEAT
    assert modes[1][1] - modes[0][1] == pytest.approx(FLOWN["COM_FAIL_ACT_T"], abs=0.2)
    assert modes[2][1] == pytest.approx(60.0, abs=0.2)  # resumed as the GPS came back
    texts = texts_after(fs)
    assert "Failsafe activated, entering Hold for 5 seconds" in texts
    assert "Estimated position error is approaching the failsafe threshold" not in texts  # 2.5 × COM_POS_FS_EPH away
    assert result.completed and result.score.mission_finished
    assert fs["fence_breaches_after_fault"] == 0


@pytest.fixture(scope="module")
def airspeed_lost(tmp_path_factory):
    return fly_with_faults(tmp_path_factory.mktemp("aspd"), "airspeed-off@item=2", field=ONE_STRIP_FIELD)


def test_card_airspeed_off_warns_after_a_second_and_the_mission_flies_on_without_it(airspeed_lost):
    """PX4: simulator_mavlink.cpp accepts AIRSPEED OFF; airspeed_selector_main.cpp declares the airspeed invalid 1 s
    after its last measurement and says "Airspeed sensor failure detected. Return to launch (RTL) is advised." (a
    warning: no failsafe in failsafe.cpp acts on it) and airspeedCheck.cpp "Preflight Fail: Airspeed invalid";
    TECS flies on without airspeed (TECS.cpp), the mission ends."""
    _, result = airspeed_lost
    fs = result.score.failsafe[0]
    assert fs["injection"]["mav_result"] == "MAV_RESULT_ACCEPTED"
    said = [t for t in fs["status_texts"] if AIRSPEED_FAILED_TEXT.startswith(t["text"])]
    assert len(said) == 1 and 0.9 <= said[0]["t_s"] - fs["fault_t_s"] <= 1.2
    assert AIRSPEED_INVALID_TEXT in texts_after(fs)  # the commander's health check, as PX4 sends it in flight
    assert fs["reaction_modes"] == []
    assert result.completed and result.score.mission_finished
    assert result.score.altitude_error_max_m < 10.0  # height held on pitch alone
    assert result.score.airspeed_min_m_s > FLOWN["FW_AIRSPD_MIN"] - 1.0  # throttle from the energy rate holds speed


@pytest.fixture(scope="module")
def injection_disabled(tmp_path_factory):
    return fly_with_faults(tmp_path_factory.mktemp("denied"), "gps-off@item=2", field=ONE_STRIP_FIELD,
                           params={FAILURE_INJECTION_PARAM: 0})


def test_card_without_sys_failure_en_the_injection_is_denied_reported_and_nothing_fails(injection_disabled):
    """PX4: mavlink_receiver.cpp answers MAV_CMD_INJECT_FAILURE with MAV_RESULT_DENIED unless SYS_FAILURE_EN = 1 (a
    real aircraft's parameters), and MAVSDK DENIED; or MAVSDK's Failure plugin refuses on its own (DISABLED, nothing
    sent) once it has read SYS_FAILURE_EN = 0, which it reads in the background, so which of the two a flight sees
    depends on MAVSDK's timing. Either way the log has it as a warning and the flight goes on unharmed."""
    _, result = injection_disabled
    fs = result.score.failsafe[0]
    answer = (fs["injection"]["mav_result"], fs["injection"]["mavsdk_result"])
    assert answer in {("MAV_RESULT_DENIED", "DENIED"), (None, "DISABLED")}
    log = read_log(result.log_path)
    warned = [e for e in log.events if e["name"] == "failure_injection"]
    assert len(warned) == 1 and f"MAVSDK {answer[1]}" in warned[0]["message"] and warned[0]["level"] == 3
    assert fs["reaction_modes"] == [] and result.completed and result.score.mission_finished


@pytest.fixture(scope="module")
def baro_mag_and_a_stuck_gps(tmp_path_factory):
    return fly_with_faults(tmp_path_factory.mktemp("baro"), "baro-off@item=2", "mag-off@item=3", "gps-stuck@item=4",
                           field=ONE_STRIP_FIELD)


def test_card_baro_and_mag_off_are_reported_failed_and_change_nothing_else(baro_mag_and_a_stuck_gps):
    """PX4: simulator_mavlink.cpp accepts BARO OFF and MAG OFF; the sensor voters (VehicleAirData.cpp,
    VehicleMagnetometer.cpp) fail the silent sensor after 300 ms ("BARO #0 failed:  TIMEOUT!", again at most every
    3 s), the health checks say "No valid data" once (1.1 s after, in PX4's flight); EKF2 flies on on GPS height
    and heading: no mode change."""
    _, result = baro_mag_and_a_stuck_gps
    baro, mag, _ = result.score.failsafe
    for entry, sensor in ((baro, "baro"), (mag, "mag")):
        assert entry["injection"]["mav_result"] == "MAV_RESULT_ACCEPTED"
        failover, health = TIMEOUT_TEXTS[sensor]
        said = [t["t_s"] - entry["fault_t_s"] for t in entry["status_texts"] if t["text"] == failover]
        assert said[0] == pytest.approx(SENSOR_TIMEOUT_S, abs=0.1)
        gaps = [b - a for a, b in itertools.pairwise(said)]
        assert len(gaps) >= 3 and statistics.median(gaps) == pytest.approx(FAILOVER_REPEAT_S, abs=0.1)  # as heard
        told = [t["t_s"] - entry["fault_t_s"] for t in entry["status_texts"] if t["text"] == health]
        assert len(told) == 1 and told[0] == pytest.approx(HEALTH_TEXT_S, abs=0.1)
    assert {m["mode"] for e in result.score.failsafe for m in e["reaction_modes"]} == set()
    assert result.completed and result.score.mission_finished


def test_card_gps_stuck_is_unsupported_as_in_px4_sitl_and_reported(baro_mag_and_a_stuck_gps):
    """PX4: simulator_mavlink.cpp handles the GPS unit but only OFF and OK: STUCK is answered
    MAV_RESULT_UNSUPPORTED; the harness reports it as not injected (a warning in the log)."""
    _, result = baro_mag_and_a_stuck_gps
    stuck = result.score.failsafe[2]
    assert stuck["injection"]["mav_result"] == "MAV_RESULT_UNSUPPORTED"
    assert stuck["injection"]["mavsdk_result"] == "UNSUPPORTED"
    log = read_log(result.log_path)
    assert any(e["name"] == "failure_injection" and "UNSUPPORTED" in e["message"] and e["level"] == 3
               for e in log.events)
