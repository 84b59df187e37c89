"""PX4 SITL's battery in the embedded autopilot, against numbers worked by hand from PX4's own formulas:
src/modules/simulation/battery_simulator/BatterySimulator.cpp (the simulated charge and its voltage, every 10 ms)
and src/lib/battery/battery.cpp (Battery::calculateStateOfChargeVoltageBased, estimateStateOfCharge,
determineWarning, computeRemainingTime), with maja.params' pack: 4S, 3.5–4.2 V a cell, 3300 mAh,
BAT1_V_LOAD_DROP 0.1 V (PX4's default), BAT_LOW_THR 0.25, BAT_CRIT_THR 0.15, BAT_EMERGEN_THR 0.07."""

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot.battery import SitlBattery, settling_floor
from harness.autopilot.params import ParamStore
from harness.flight.sitl import MAJA_PARAMS

THROTTLE = 0.2


def fly(battery: SitlBattery, t0: float, t1: float, armed: bool = True, throttle: float = THROTTLE) -> None:
    """Steps of the embedded autopilot's 4 ms loop from t0 to t1."""
    for i in range(round((t1 - t0) / 0.004) + 1):
        battery.update(t0 + 0.004 * i, armed, throttle)


def first_time(battery: SitlBattery, t0: float, t1: float, warning: int) -> float:
    """The first 10 ms tick from t0 on at which the battery's warning reaches `warning`."""
    t = t0
    while battery.warning < warning and t < t1:
        t += 0.01
        battery.update(t, True, THROTTLE)
    return t


@pytest.fixture
def params() -> ParamStore:
    return ParamStore(MAJA_PARAMS)


def test_card_a_full_pack_on_the_ground_reads_full_and_sends_what_px4_sends(params):
    battery = SitlBattery(params)
    fly(battery, 0.0, 3.0, armed=False, throttle=0.0)
    # disarmed: charge 1, 4 × 4.2 V = 16.8 V; reading (4.2 - 3.5) / 0.7 = 1; initialized after 2 s
    assert battery.state_of_charge_sim == 1.0 and battery.voltage_v == pytest.approx(16.8)
    assert battery.initialized and battery.remaining == pytest.approx(1.0) and battery.warning == 0
    status = battery.battery_status()
    assert status.voltages[0] == pytest.approx(16800, abs=1) and status.voltages[1:] == [65535] * 9
    assert status.current_battery == -100 and status.current_consumed == 0  # PX4 SITL measures no current
    assert status.battery_remaining == 100 and status.charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_OK
    # time remaining: 1 × 3300 mAh / 15 A (BAT_AVRG_CURRENT, not updated while disarmed) = 792 s
    assert status.time_remaining == 792


def test_card_the_simulator_drains_to_sim_bat_min_pct_over_sim_bat_drain_once_armed(params):
    """PX4 SITL's defaults (default.params, not set in maja.params): 100 % per 60 s, floor 50 %."""
    assert (params["SIM_BAT_DRAIN"], params["SIM_BAT_MIN_PCT"]) == (60.0, 50.0)
    battery = SitlBattery(params)
    fly(battery, 0.0, 15.0)
    assert battery.state_of_charge_sim == pytest.approx(1.0 - 15.0 / 60.0, abs=1e-6)
    fly(battery, 15.0, 45.0)
    assert battery.state_of_charge_sim == pytest.approx(0.5)
    assert battery.voltage_v == pytest.approx(4 * (3.5 + 0.7 * 0.5))  # 15.4 V


def test_card_the_estimate_reads_the_voltage_raised_by_the_load_and_lags_it(params):
    """Floor 30 %, drained in 0.7 s (SIM_BAT_DRAIN 1 s): during Battery's first 2 s the estimate is the
    voltage reading itself, (3.71 V + 0.2 · 0.1 V - 3.5 V) / 0.7 V = 0.328571. Then the floor drops to 10 %:
    the reading becomes (3.57 + 0.02 - 3.5) / 0.7 = 0.128571, and the capacity-fused estimate moves toward it by
    3e-4 · (1 - 0.128571) = 2.6143e-4 of the gap per 10 ms: a time constant of 38.25 s. From 0.328571 to
    BAT_LOW_THR 0.25: 38.25 · ln(0.2 / 0.121429) = 19.09 s; to BAT_CRIT_THR 0.15: 38.25 · ln(0.2 / 0.021429)
    = 85.43 s; each plus about 1.1 s (the 1 s voltage filter, the 0.2 s drain to the new floor). It never reaches
    BAT_EMERGEN_THR 0.07."""
    params.set("SIM_BAT_DRAIN", 1.0)
    params.set("SIM_BAT_MIN_PCT", 30.0)
    battery = SitlBattery(params)
    fly(battery, 0.0, 1.9)
    assert not battery.initialized and battery.remaining == pytest.approx(0.328571, abs=1e-6)
    fly(battery, 1.9, 10.0)
    assert battery.initialized and battery.remaining == pytest.approx(0.328571, abs=1e-6)
    assert battery.warning == 0
    params.set("SIM_BAT_MIN_PCT", 10.0)
    low_t = first_time(battery, 10.0, 200.0, 1)
    assert low_t - 10.0 == pytest.approx(19.09 + 1.1, abs=0.3)
    critical_t = first_time(battery, low_t, 300.0, 2)
    assert critical_t - 10.0 == pytest.approx(85.43 + 1.1, abs=0.5)
    fly(battery, critical_t, critical_t + 400.0)
    assert battery.warning == 2 and battery.remaining == pytest.approx(0.128571, abs=1e-3)
    assert battery.battery_status().charge_state == mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL


def test_card_the_fault_floor_keeps_the_estimate_between_the_thresholds_at_trim_throttle(params):
    """settling_floor: the charge that reads as `charge` at FW_THR_TRIM 0.2: 0.2 · 0.1 V / 0.7 V = 0.028571 less;
    the battery-critical fault's middle between BAT_CRIT_THR and BAT_EMERGEN_THR, 0.11, needs 8.14 %."""
    assert settling_floor(0.11, params) == pytest.approx(0.081429, abs=1e-6)
    params.set("SIM_BAT_DRAIN", 1.0)
    params.set("SIM_BAT_MIN_PCT", 100.0 * settling_floor(0.11, params))
    battery = SitlBattery(params)
    fly(battery, 0.0, 3.0)
    assert battery.remaining == pytest.approx(0.11, abs=1e-6)


def test_card_a_disarmed_pack_is_full_again_but_the_estimate_does_not_climb(params):
    """BatterySimulator resets the charge to 1 on disarm; the fused estimate's weight 3e-4 · (1 - reading) is 0
    once the 1 s voltage filter has caught up, so it climbs only by the few seconds of readings below 1."""
    params.set("SIM_BAT_DRAIN", 1.0)
    battery = SitlBattery(params)
    fly(battery, 0.0, 60.0)
    before = battery.remaining
    fly(battery, 60.0, 70.0, armed=False, throttle=0.0)
    assert battery.state_of_charge_sim == 1.0 and before < battery.remaining < before + 0.01
    assert math.isfinite(battery.time_remaining_s)


def test_card_after_13_minutes_armed_the_time_remaining_still_packs_as_px4_sends_it(params):
    """PX4 SITL measures no current, so the average current decays from BAT_AVRG_CURRENT towards 0 A while armed and
    the time remaining grows as its inverse: past int32's 2^31 s after about 740 s. PX4's stream casts it to int on
    x86 (INT32_MIN beyond the range) and sends max(that, 1) = 1 s; the message must still pack (an embedded flight
    armed longer than that once stopped the autopilot process with struct.error)."""
    battery = SitlBattery(params)
    fly(battery, 0.0, 800.0, throttle=0.0)
    assert battery.time_remaining_s > 2**31
    status = battery.battery_status()
    assert status.time_remaining == 1
    assert len(status.pack(mavlink.MAVLink(None, 1, 1))) > 0
