"""Failsafe cards: faults injected into short flights (a small field beside home, embedded autopilot, real
JSBSim and MAVSDK), each reaction asserted as PX4's commander documents it; and bad `--fault` input."""

import itertools

import pytest
from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot.params import ParamStore, param_values
from harness.cli import main
from harness.flight.faults import SENSOR_FAILURES, SENSOR_KINDS, parse_fault
from harness.flight.orchestrator import Flight, FlightOptions, flight_faults
from harness.flight.sitl import MAJA_PARAMS, AutopilotChoice
from harness.log import read_log
from harness.mission import mission_for_scenario
from planner.errors import InputError
from planner.plan import plan_scenario
from planner.scenario import load_scenario
from tests.autopilot.sitl import free_instance
from tests.small_field import SMALL_FIELD, small_field_scenario

MAJA = param_values(MAJA_PARAMS)
FLOWN = ParamStore(MAJA_PARAMS)
"""What the embedded autopilot flies with: its defaults under maja.params."""
ONE_STRIP_FIELD = [[60, 130], [260, 200], [240, 260], [40, 190]]
"""About 200 m × 60 m: one strip, a 1.2 km mission."""


def fly_with_faults(tmp_path, *specs: str, field=SMALL_FIELD, params: dict[str, float] | None = None):
    scenario = load_scenario(small_field_scenario(tmp_path, field))
    plan = plan_scenario(scenario)
    mission, fence = mission_for_scenario(scenario, plan)
    faults = flight_faults([parse_fault(s) for s in specs], mission, plan, MAJA)
    options = FlightOptions(autopilot=AutopilotChoice(instance=free_instance()), faults=tuple(faults),
                            param_overrides=params or {})
    flight = Flight(scenario, plan, mission, fence, tmp_path, options)
    return flight, flight.run()


def stamp_s(event: dict) -> float:
    return event["timestamp"]["sec"] + 1e-9 * event["timestamp"]["nsec"]


@pytest.fixture(scope="module")
def datalink_lost_at_farthest(tmp_path_factory):
    """The simulator hangs for 5 s at item 2, then the ground station falls silent at the farthest item."""
    return fly_with_faults(tmp_path_factory.mktemp("dll"), "sim-stall=5@item=2", "datalink-loss@farthest")


@pytest.fixture(scope="module")
def lossy_link(tmp_path_factory):
    """20 % of the packets lost both ways from the first one, and a 4 s silence (shorter than COM_DL_LOSS_T)."""
    return fly_with_faults(tmp_path_factory.mktemp("loss"), "packet-loss=0.2@0", "datalink-loss@item=4+4",
                           field=ONE_STRIP_FIELD)


def test_card_datalink_loss_at_the_farthest_point_holds_then_returns_home(datalink_lost_at_farthest):
    """PX4: COM_DL_LOSS_T after the last GCS message "Connection to ground station lost"; NAV_DLL_ACT = 2
    (Return, maja.params) is delayed by COM_FAIL_ACT_T in Hold ("Failsafe activated, entering Hold for 5
    seconds"), then Return; Return holds over home (RTL_LAND_DELAY -1)."""
    flight, result = datalink_lost_at_farthest
    fs = result.score.failsafe[1]
    assert fs["kind"] == "datalink-loss" and fs["mode_at_fault"] == "MISSION"
    loss_t, hold_t = FLOWN["COM_DL_LOSS_T"], FLOWN["COM_FAIL_ACT_T"]
    assert FLOWN["NAV_DLL_ACT"] == 2
    modes = [(m["mode"], m["after_s"]) for m in fs["reaction_modes"]]
    assert [m for m, _ in modes] == ["HOLD", "RETURN_TO_LAUNCH"]
    assert modes[0][1] == pytest.approx(loss_t, abs=0.2)
    assert modes[1][1] == pytest.approx(loss_t + hold_t, abs=0.2)
    texts = [t["text"] for t in fs["status_texts"]]
    assert "Connection to ground station lost" in texts
    assert f"Failsafe activated, entering Hold for {hold_t:.0f} seconds" in texts
    assert result.failsafe_outcome == "home" and fs["reached_home"] and not fs["landed"]
    assert fs["fence_breaches_after_fault"] == 0
    assert 0 < fs["battery_left_pct"] <= 100
    assert fs["log_complete"] and fs["log_truth_records"] == len(flight.samples)
    assert not result.completed and not result.score.mission_finished  # the return cut the mission short


def test_card_the_fault_starts_on_the_sim_clock_when_the_farthest_item_is_reached(datalink_lost_at_farthest):
    flight, result = datalink_lost_at_farthest
    log = read_log(result.log_path)
    fault = next(e for e in log.events if e["name"] == "fault")
    farthest = flight.faults[0].at_item
    reached = next(e for e in log.events if e["name"] == "item_reached" and e["data"]["seq"] == farthest)
    assert stamp_s(fault) == pytest.approx(stamp_s(reached), abs=1e-6)
    assert any(e["name"] == "vehicle_mode" and e["data"]["mode"] == "RETURN_TO_LAUNCH" for e in log.events)


def test_card_a_5_s_simulator_stall_is_reported_and_the_flight_goes_on_with_every_record_kept(
        datalink_lost_at_farthest):
    """A lockstep autopilot waits for the next HIL_SENSOR: no reaction, no lost sim time, nothing lost in the log."""
    flight, result = datalink_lost_at_farthest
    stall = result.score.failsafe[0]
    assert stall["kind"] == "sim-stall" and 4.9 < stall["stall_wall_s"] < 6.0
    assert {m["mode"] for m in stall["reaction_modes"] if m["t_s"] < result.score.failsafe[1]["fault_t_s"]} == set()
    log = read_log(result.log_path)
    reported = [e for e in log.events if e["name"] == "sim_stall"]
    assert len(reported) == 1 and "stood still for 5." in reported[0]["message"]
    assert stamp_s(reported[0]) == pytest.approx(stall["fault_t_s"], abs=0.1)
    t = [m["time_s"] for m in log.messages["/sim/truth"]]
    assert stall["log_complete"] and len(t) == len(flight.samples)
    assert max(b - a for a, b in itertools.pairwise(t)) < 0.1  # the sim clock did not jump


def test_card_20_percent_packet_loss_still_flies_the_whole_mission_and_the_upload_retries(lossy_link):
    flight, result = lossy_link
    assert result.completed and result.score.mission_finished
    proxy = flight.proxy
    items = len(flight.mission.items)
    assert proxy.dropped["up"] > 0 and proxy.dropped["down"] > 0
    loss = proxy.dropped["up"] / (proxy.dropped["up"] + proxy.forwarded["up"])
    assert 0.1 < loss < 0.3
    assert proxy.offered["up", "MISSION_ITEM_INT"] > items  # items lost on the way were sent again
    assert proxy.offered["down", "MISSION_REQUEST_INT"] > items  # and asked for again


def test_card_a_silence_shorter_than_com_dl_loss_t_triggers_no_failsafe(lossy_link):
    _, result = lossy_link
    silence = result.score.failsafe[1]
    assert silence["kind"] == "datalink-loss" and silence["fault_end_t_s"] - silence["fault_t_s"] == pytest.approx(4)
    texts = [t["text"] for t in silence["status_texts"]]
    assert "Connection to ground station lost" not in texts
    assert {m["mode"] for m in silence["reaction_modes"]} <= {"MISSION"}


@pytest.fixture(scope="module")
def battery_critical_early(tmp_path_factory):
    return fly_with_faults(tmp_path_factory.mktemp("bat"), "battery-critical@item=1")


def px4_warning_times(log, drained_t: float) -> dict[int, float]:
    """When PX4 SITL's battery would warn on this flight, worked out afresh from PX4's formulas over the flown
    throttle: battery_simulator's charge (1 until armed, then -1 per SIM_BAT_DRAIN s down to SIM_BAT_MIN_PCT;
    from `drained_t`, the harness's fault, 5 s and 0 %), its pack voltage, Battery's 1 s voltage filter, the
    reading raised by throttle · BAT1_V_LOAD_DROP, and the capacity-fused estimate moving toward the reading at
    0.03 · (1 - reading) per second (3e-4 · (1 - reading) per 10 ms). Warning level → first sim time below it."""
    p = FLOWN
    cells, empty, full = p["BAT1_N_CELLS"], p["BAT1_V_EMPTY"], p["BAT1_V_CHARGED"]
    armed_t = stamp_s(next(e for e in log.events if e["name"] == "armed"))
    truth = log.messages["/sim/truth"]
    charge, filtered, estimate = 1.0, cells * full, 1.0
    drain_s, floor = p["SIM_BAT_DRAIN"], p["SIM_BAT_MIN_PCT"] / 100
    warned: dict[int, float] = {}
    for a, b in itertools.pairwise(truth):
        t, dt = b["time_s"], b["time_s"] - a["time_s"]
        if t >= drained_t:
            drain_s, floor = 5.0, 0.0
        if t > armed_t:
            charge = max(charge - dt / drain_s, floor)
        filtered += (cells * (empty + (full - empty) * charge) - filtered) * dt / 1.0
        reading = min(max((filtered / cells + b["throttle"] * p["BAT1_V_LOAD_DROP"] - empty) / (full - empty), 0), 1)
        estimate += 0.03 * (1 - reading) * (reading - estimate) * dt
        for level, name in ((1, "BAT_LOW_THR"), (2, "BAT_CRIT_THR")):
            if estimate < p[name]:
                warned.setdefault(level, t)
    return warned


def test_card_battery_critical_warns_low_then_critical_when_px4s_estimate_does_and_returns_home(
        battery_critical_early):
    """PX4 (COM_LOW_BAT_ACT 3 in maja.params): the simulated pack empties from the fault on; PX4's estimate
    lags it, so "Low battery level, return advised" (no action) and "Critical battery level, land now" come tens
    of seconds later, each when PX4's formulas say; critical: Hold for COM_FAIL_ACT_T, then Return. The harness
    then raises the floor so that the estimate settles between BAT_CRIT_THR and BAT_EMERGEN_THR: no emergency."""
    _, result = battery_critical_early
    (critical,) = result.score.failsafe
    assert FLOWN["COM_LOW_BAT_ACT"] == 3
    log = read_log(result.log_path)
    drained = next(e for e in log.events if e["name"] == "gcs" and "SIM_BAT_MIN_PCT 0 %" in e["message"])
    expected = px4_warning_times(log, stamp_s(drained))
    texts = {t["text"]: t["t_s"] for t in critical["status_texts"]}
    low_t, critical_t = texts["Low battery level, return advised"], texts["Critical battery level, land now"]
    assert low_t - critical["fault_t_s"] > 20 and critical_t - low_t > 10  # the estimate's lag, as PX4's
    assert low_t == pytest.approx(expected[1], abs=1.5)  # PX4 reads new parameters at most once a second
    assert critical_t == pytest.approx(expected[2], abs=1.5)
    assert [m["mode"] for m in critical["reaction_modes"] if m["t_s"] < critical_t] == []
    assert [m["mode"] for m in critical["reaction_modes"]] == ["HOLD", "RETURN_TO_LAUNCH"]
    hold, back = (m["t_s"] for m in critical["reaction_modes"])
    assert hold - critical_t < 1.5 and back - hold == pytest.approx(FLOWN["COM_FAIL_ACT_T"], abs=0.2)
    assert "Emergency battery level, land immediately" not in texts
    assert 100 * FLOWN["BAT_EMERGEN_THR"] < critical["battery_left_pct"] < 100 * FLOWN["BAT_CRIT_THR"]
    assert result.failsafe_outcome == "home" and critical["fence_breaches_after_fault"] == 0


@pytest.fixture(scope="module")
def battery_low_early(tmp_path_factory):
    return fly_with_faults(tmp_path_factory.mktemp("batlow"), "battery-low@item=1")


def test_card_battery_low_only_warns_when_px4s_estimate_does_and_settles_above_critical(battery_low_early):
    """PX4: below BAT_LOW_THR "Low battery level, return advised" and no action; the harness then raises the floor
    so that the estimate settles between BAT_LOW_THR and BAT_CRIT_THR, and the mission flies to its end."""
    _, result = battery_low_early
    (low,) = result.score.failsafe
    log = read_log(result.log_path)
    drained = next(e for e in log.events if e["name"] == "gcs" and "SIM_BAT_MIN_PCT 0 %" in e["message"])
    texts = {t["text"]: t["t_s"] for t in low["status_texts"]}
    assert texts["Low battery level, return advised"] == pytest.approx(
        px4_warning_times(log, stamp_s(drained))[1], abs=1.5)
    assert "Critical battery level, land now" not in texts and low["reaction_modes"] == []
    assert result.completed and result.score.mission_finished
    assert 100 * FLOWN["BAT_CRIT_THR"] < low["battery_left_pct"] < 100 * FLOWN["BAT_LOW_THR"]


@pytest.mark.parametrize(("spec", "fragment"), [
    ("engine-fire@10", "unknown fault kind 'engine-fire'"),
    ("packet-loss=1@0", "P must be in [0, 1)"),
    ("packet-loss=-0.1@0", "P must be in [0, 1)"),
    ("packet-loss@0", "needs a value"),
    ("datalink-loss@99999", "beyond the flight"),
    ("datalink-loss@item=999", "beyond the flight"),
    ("datalink-loss@soon", "T (sim seconds, farthest or item=N) must be a number"),
    ("datalink-loss", "--fault takes KIND@T[+S]"),
    ("gps-off=1@10", "gps-off takes no value"),
    ("mag-off@item=999", "beyond the flight"),
])
def test_bad_fault_input_is_one_line_and_exit_2(capsys, monkeypatch, spec, fragment):
    monkeypatch.setenv("HARNESS_PLAN_CACHE", "off")
    assert main(["fly", "scenario1", "--instance", "5", "--fault", spec]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1 and fragment in err[0]


def test_every_sensor_kind_is_a_failure_unit_and_type_of_mav_cmd_inject_failure():
    assert {k: SENSOR_FAILURES[parse_fault(f"{k}@farthest").kind] for k in SENSOR_KINDS} == {
        "gps-off": (mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OFF),
        "gps-stuck": (mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_STUCK),
        "airspeed-off": (mavlink.FAILURE_UNIT_SENSOR_AIRSPEED, mavlink.FAILURE_TYPE_OFF),
        "baro-off": (mavlink.FAILURE_UNIT_SENSOR_BARO, mavlink.FAILURE_TYPE_OFF),
        "mag-off": (mavlink.FAILURE_UNIT_SENSOR_MAG, mavlink.FAILURE_TYPE_OFF),
    }
    with pytest.raises(InputError, match="sim-stall S must be in"):
        parse_fault("sim-stall=0@10")


def test_card_the_link_proxy_stamps_what_the_vehicle_sent_with_the_vehicles_time_however_late_it_reads_it():
    """A loaded machine lets the proxy thread read a datagram a few exchanges late: a mode change must still carry
    the time the vehicle sent it (its datagram's time_boot_ms, on the sim clock in lockstep), or a failsafe's
    reaction time depends on the load. A boot clock off the sim clock (an autopilot not in lockstep) falls back."""
    import socket
    import time

    from harness.flight.linkproxy import GcsLinkProxy

    port = 14540 + free_instance()
    sim_now = [100.32]
    tx = mavlink.MAVLink(None, 1, 1)

    def datagram(boot_ms: int, custom_mode: int) -> bytes:
        return (tx.attitude_encode(boot_ms, 0, 0, 0, 0, 0, 0).pack(tx)
                + tx.heartbeat_encode(mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_PX4, 0, custom_mode,
                                      mavlink.MAV_STATE_ACTIVE, 3).pack(tx))

    with GcsLinkProxy(port, lambda: sim_now[0]) as proxy, socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as air:
        air.sendto(datagram(100_000, 4 << 16), ("127.0.0.1", port))
        deadline = time.monotonic() + 5.0
        while len(proxy.heard) < 1 and time.monotonic() < deadline:
            time.sleep(0.01)
        air.sendto(datagram(3_000, 3 << 24 | 4 << 16), ("127.0.0.1", port))
        while len(proxy.heard) < 2 and time.monotonic() < deadline:
            time.sleep(0.01)
    assert [(h.t_s, h.kind) for h in proxy.heard] == [(100.0, "mode"), (100.32, "mode")]
