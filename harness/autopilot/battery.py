"""PX4 SITL's battery, so that the remaining charge and its warnings follow PX4's in sim time.

PX4 SITL has no battery model beyond its battery_simulator module (src/modules/simulation/battery_simulator/
BatterySimulator.cpp), which every 10 ms
- drains a state of charge by dt / SIM_BAT_DRAIN while armed (1 again while disarmed), never below
  SIM_BAT_MIN_PCT,
- turns it into a pack voltage, linear from BAT1_V_EMPTY to BAT1_V_CHARGED per cell, times BAT1_N_CELLS,
- measures no current (-1 A),
and feeds that to PX4's Battery library (src/lib/battery/battery.cpp), which estimates the remaining charge:
- the voltage through a first-order filter (1 s); the charge it reads, the cell voltage raised by throttle ·
  BAT1_V_LOAD_DROP (BAT1_R_INTERNAL is used only with a measured current), linear between empty and charged;
- with BAT1_CAPACITY set: a fused estimate that moves toward that voltage reading by 3e-4 · (1 - reading) of the
  gap each 10 ms (and by the measured charge drawn: none here), so it lags the voltage by tens of seconds;
- nothing for the first 2 s after the pack is connected (the filters follow the raw voltage, no warning);
- the warning from BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR against that estimate.
This module does the same arithmetic in its own code with PX4's parameter names.
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot.params import ParamStore

TICK_S = 0.01
"""battery_simulator's period (BATTERY_SIMLATOR_SAMPLE_FREQUENCY_HZ 100): one estimate update per tick."""
VOLTAGE_TAU_S = 1.0
AVERAGE_CURRENT_TAU_S = 50.0
"""Time constants of Battery's voltage filter and of its in-flight average current (time remaining)."""
FUSION_GAIN = 3e-4
"""Battery::estimateStateOfCharge: weight of the voltage reading per update, times (1 - reading)."""
INITIALIZE_S = 2.0
"""Battery waits this long after the pack is connected before it filters, fuses and warns."""
RECOGNITION_V = 2.1
"""LITHIUM_BATTERY_RECOGNITION_VOLTAGE: a filtered pack voltage below it counts as not connected."""
PARAM_REFRESH_S = 1.0
"""battery_simulator reads changed parameters at most once a second (its parameter_update interval)."""
NO_CURRENT_A = -1.0
"""The simulator's current: none measured."""
CHARGE_STATES = (mavlink.MAV_BATTERY_CHARGE_STATE_OK, mavlink.MAV_BATTERY_CHARGE_STATE_LOW,
                 mavlink.MAV_BATTERY_CHARGE_STATE_CRITICAL, mavlink.MAV_BATTERY_CHARGE_STATE_EMERGENCY)
"""battery_status warning (none, low, critical, emergency) → BATTERY_STATUS charge_state, as PX4's stream."""
PARAM_NAMES = ("SIM_BAT_DRAIN", "SIM_BAT_MIN_PCT", "BAT1_V_EMPTY", "BAT1_V_CHARGED", "BAT1_N_CELLS",
               "BAT1_CAPACITY", "BAT1_V_LOAD_DROP", "BAT_LOW_THR", "BAT_CRIT_THR", "BAT_EMERGEN_THR",
               "BAT_AVRG_CURRENT")


def interpolate(value: float, x_low: float, x_high: float, y_low: float, y_high: float) -> float:
    """PX4's math::interpolate: linear between the two points, held at the ends."""
    if value <= x_low:
        return y_low
    if value >= x_high:
        return y_high
    return y_low + (value - x_low) * (y_high - y_low) / (x_high - x_low)


def alpha(tau_s: float) -> float:
    """AlphaFilter::setParameters(TICK_S, tau): the weight of each new sample."""
    return TICK_S / (tau_s + TICK_S)


def settling_floor(charge: float, params: ParamStore) -> float:
    """The simulated charge (SIM_BAT_MIN_PCT / 100) at which PX4's estimate settles at `charge` in level flight:
    its voltage reading adds FW_THR_TRIM · BAT1_V_LOAD_DROP per cell to what the simulator's charge gives."""
    load = params["FW_THR_TRIM"] * params["BAT1_V_LOAD_DROP"] / (params["BAT1_V_CHARGED"] - params["BAT1_V_EMPTY"])
    return max(charge - load, 0.0)


class SitlBattery:
    """battery_simulator + Battery, stepped on sim time: `update` runs every 10 ms tick up to t."""

    def __init__(self, params: ParamStore) -> None:
        self._store = params
        self.p = {name: params[name] for name in PARAM_NAMES}
        self._params_version = params.version
        self._params_t = -math.inf
        self.state_of_charge_sim = 1.0
        """battery_simulator's charge, 0..1: what the voltage is made from."""
        self._integrated_t: float | None = None
        self._first_tick_t: float | None = None
        self._ticks = 0
        self.voltage_v = 0.0
        self.voltage_filtered_v = 0.0
        self.current_filtered_a = NO_CURRENT_A
        self.volt_based = -1.0
        """The charge read from the filtered, load-compensated voltage."""
        self.remaining = -1.0
        """PX4's estimate of the remaining charge, 0..1 (battery_status.remaining); -1 before the first tick."""
        self.warning = 0
        """battery_status warning: 0 none, 1 low, 2 critical, 3 emergency."""
        self.initialized = False
        self.connected = False
        self._unconnected_t: float | None = None
        self.current_average_a = 0.0
        self.time_remaining_s = math.nan

    def update(self, t: float, armed: bool, throttle: float) -> None:
        """Every tick of battery_simulator's 10 ms schedule up to sim time t, with the vehicle's arming state
        and throttle (PX4: |vehicle_thrust_setpoint|) as they are now."""
        if self._first_tick_t is None:
            self._first_tick_t = t
        while (tick_t := self._first_tick_t + self._ticks * TICK_S) <= t + 1e-9:
            self._tick(tick_t, armed, throttle)
            self._ticks += 1

    @property
    def warning_charge(self) -> float:
        """The charge the failsafe's warnings are taken from: PX4's estimate once initialized, full before
        (Battery warns only 2 s after the pack is connected)."""
        return self.remaining if self.initialized else 1.0

    def _refresh_params(self, t: float) -> None:
        if self._store.version != self._params_version and t - self._params_t >= PARAM_REFRESH_S:
            self.p = {name: self._store[name] for name in PARAM_NAMES}
            self._params_version = self._store.version
            self._params_t = t

    def _tick(self, t: float, armed: bool, throttle: float) -> None:
        self._refresh_params(t)
        p = self.p
        floor = p["SIM_BAT_MIN_PCT"] / 100.0
        if armed:  # BatterySimulator::Run
            if self._integrated_t is not None:
                drain_s = p["SIM_BAT_DRAIN"]
                self.state_of_charge_sim = (self.state_of_charge_sim - (t - self._integrated_t) / drain_s
                                            if drain_s > 0 else floor)
            self._integrated_t = t
        else:
            self.state_of_charge_sim = 1.0
            self._integrated_t = None
        self.state_of_charge_sim = max(self.state_of_charge_sim, floor)
        cells = round(p["BAT1_N_CELLS"])
        self.voltage_v = interpolate(self.state_of_charge_sim, 0.0, 1.0, p["BAT1_V_EMPTY"],
                                     p["BAT1_V_CHARGED"]) * cells
        self._estimate(t, cells, armed, throttle)

    def _estimate(self, t: float, cells: int, armed: bool, throttle: float) -> None:
        """Battery::updateBatteryStatus and getBatteryStatus for one sample (the current is never measured)."""
        p = self.p
        self.voltage_filtered_v += alpha(VOLTAGE_TAU_S) * (self.voltage_v - self.voltage_filtered_v)
        if not self.initialized:
            self.voltage_filtered_v = self.voltage_v
        self.connected = self.voltage_filtered_v >= RECOGNITION_V
        if not self.connected or self._unconnected_t is None:
            self._unconnected_t = t
        self.initialized = self.connected and t > self._unconnected_t + INITIALIZE_S
        cell_v = self.voltage_filtered_v / cells + abs(throttle) * p["BAT1_V_LOAD_DROP"]
        self.volt_based = interpolate(cell_v, p["BAT1_V_EMPTY"], p["BAT1_V_CHARGED"], 0.0, 1.0)
        capacity = p["BAT1_CAPACITY"]
        if capacity > 0 and self.initialized:
            weight = FUSION_GAIN * (1.0 - self.volt_based)
            self.remaining = max((1.0 - weight) * self.remaining + weight * self.volt_based, 0.0)
            self.remaining = min(self.remaining, 1.0)  # the charge drawn (none measured) caps it at full
        else:
            self.remaining = self.volt_based
        if self.initialized:
            self.warning = (3 if self.remaining < p["BAT_EMERGEN_THR"] else 2 if self.remaining < p["BAT_CRIT_THR"]
                            else 1 if self.remaining < p["BAT_LOW_THR"] else 0)
        if not math.isfinite(self.current_average_a) or self.current_average_a < 1.1920929e-07:
            self.current_average_a = p["BAT_AVRG_CURRENT"]
        if armed:  # the average flown current, from no measured current (max(-1 A, 0))
            self.current_average_a += alpha(AVERAGE_CURRENT_TAU_S) * (0.0 - self.current_average_a)
        self.time_remaining_s = (self.remaining * capacity / max(self.current_average_a * 1e3, 1.1920929e-07)
                                 * 3600.0 if capacity > 0 else math.nan)

    def battery_status(self) -> mavlink.MAVLink_battery_status_message:
        """BATTERY_STATUS as PX4's stream fills it: the filtered pack voltage in the first cell, the filtered
        current (-1 A: -100 cA), no charge drawn, remaining rounded, time remaining, charge state; -1 and
        unknown cells while no pack is connected (before the first tick)."""
        if not self.connected:
            return mavlink.MAVLink_battery_status_message(
                0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 32767, [65535] * 10, -1, -1, -1,
                -1, 0, CHARGE_STATES[self.warning], [0, 0, 0, 0], 0, 0,
            )
        voltages = [min(int(self.voltage_filtered_v * 1000.0), 65534)] + [65535] * 9
        time_remaining = max(_px4_int(self.time_remaining_s), 1) if math.isfinite(self.time_remaining_s) else 0
        return mavlink.MAVLink_battery_status_message(
            0, mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO, 32767, voltages,
            int(self.current_filtered_a * 100), 0, -1, round(self.remaining * 100.0), time_remaining,
            CHARGE_STATES[self.warning], [0, 0, 0, 0], 0, 0,
        )

    def sys_status_fields(self) -> tuple[int, int, int]:
        """SYS_STATUS's voltage_battery (mV), current_battery (cA) and battery_remaining (%, rounded up), as PX4."""
        if not self.connected:
            return 65535, -1, -1
        return (int(self.voltage_filtered_v * 1000.0), int(self.current_filtered_a * 100),
                math.ceil(self.remaining * 100.0))


def _px4_int(x: float) -> int:
    """C's (int) cast as PX4's BATTERY_STATUS stream applies it on x86 SITL: truncation, and INT32_MIN for a value
    beyond int32 (cvttsd2si's "integer indefinite"), so an hours-long time remaining at a near-zero current goes out as
    max(INT32_MIN, 1) = 1 s, as PX4 sends it, instead of overflowing the message's int32."""
    return int(x) if -2**31 <= x < 2**31 else -2**31

