"""Sensor failures injected with MAV_CMD_INJECT_FAILURE, as PX4 SITL takes them.

PX4's mavlink receiver denies the command unless SYS_FAILURE_EN = 1 (mavlink_receiver.cpp); otherwise the
simulator interface applies it to the sensor messages it receives from the simulator
(src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp, check_failure_injections): GPS off (no HIL_GPS
passed on), airspeed off (no differential pressure), baro off or stuck, mag off or stuck, each also back to OK;
another type of a unit it handles is answered UNSUPPORTED. The embedded autopilot answers the same for the units
it reads (GPS, airspeed, baro, mag). PX4 also takes accel and gyro (off, stuck) and VIO (off), which this
autopilot does not read, and sends no answer at all for units its simulator does not handle (MAVSDK times out);
here both are answered UNSUPPORTED: nothing is applied, and nothing is claimed to be.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import common as mav

OFF, STUCK, OK = mav.FAILURE_TYPE_OFF, mav.FAILURE_TYPE_STUCK, mav.FAILURE_TYPE_OK
APPLIED = {
    mav.FAILURE_UNIT_SENSOR_GPS: (OFF, OK),
    mav.FAILURE_UNIT_SENSOR_AIRSPEED: (OFF, OK),
    mav.FAILURE_UNIT_SENSOR_BARO: (OFF, STUCK, OK),
    mav.FAILURE_UNIT_SENSOR_MAG: (OFF, STUCK, OK),
}
"""Unit → the failure types PX4's simulator_mavlink applies to it (and this autopilot too)."""
AIRSPEED_TIMEOUT_S = 1.0
"""PX4's airspeed selector declares the airspeed invalid 1 s after its last measurement (airspeed_selector_main.cpp)
and, flying, says "Airspeed sensor failure detected. Return to launch (RTL) is advised."; with ASPD_FS_T_START -1
(its default) it never takes the sensor back in flight."""
AIRSPEED_FAILED_TEXT = "Airspeed sensor failure detected. Return to launch (RTL) is advised."
AIRSPEED_INVALID_TEXT = "Preflight Fail: Airspeed invalid"
"""What the commander's health check (airspeedCheck.cpp) then says of the invalid airspeed, also in flight."""
SENSOR_TIMEOUT_S = 0.3
"""PX4's sensor voters (VehicleAirData.cpp, VehicleMagnetometer.cpp: SENSOR_TIMEOUT) fail a baro or mag that has sent
nothing for 300 ms and say so ("BARO #0 failed:  TIMEOUT!", an emergency) at most every FAILOVER_REPEAT_S while it
stays failed; the commander's health check adds "Preflight Fail: No valid data from ..." once, HEALTH_TEXT_S after
the sensor fell silent."""
FAILOVER_REPEAT_S = 3.0
HEALTH_TEXT_S = 1.1
"""When PX4's health check said it in PX4's flights (baro off: 1.1 s; airspeed off: 1.2 s), on the commander's
own cycle."""
TIMEOUT_TEXTS = {
    "baro": ("BARO #0 failed:  TIMEOUT!", "Preflight Fail: No valid data from Baro 0"),
    "mag": ("MAG #0 failed:  TIMEOUT!", "Preflight Fail: No valid data from Compass 0"),
}
"""Sensor → (the voter's failover text, the health check's text), as PX4 words them (baroCheck.cpp,
magnetometerCheck.cpp)."""


@dataclass
class SensorFailures:
    """Which of the simulator's sensor messages the autopilot no longer takes (off) or takes frozen (stuck)."""

    gps_off: bool = False
    airspeed_off: bool = False
    baro_off: bool = False
    baro_stuck: bool = False
    mag_off: bool = False
    mag_stuck: bool = False

    def timed_out(self) -> list[str]:
        """The sensors (TIMEOUT_TEXTS' keys) that send nothing now."""
        return [name for name, off in (("baro", self.baro_off), ("mag", self.mag_off)) if off]

    def inject(self, unit: int, kind: int) -> int:
        """Apply MAV_CMD_INJECT_FAILURE's unit and type (instance: all); the MAV_RESULT PX4's simulator answers."""
        if kind not in APPLIED.get(unit, ()):
            return mav.MAV_RESULT_UNSUPPORTED
        if unit == mav.FAILURE_UNIT_SENSOR_GPS:
            self.gps_off = kind == OFF
        elif unit == mav.FAILURE_UNIT_SENSOR_AIRSPEED:
            self.airspeed_off = kind == OFF
        elif unit == mav.FAILURE_UNIT_SENSOR_BARO:
            self.baro_off, self.baro_stuck = kind == OFF, kind == STUCK
        else:
            self.mag_off, self.mag_stuck = kind == OFF, kind == STUCK
        return mav.MAV_RESULT_ACCEPTED


DEAD_RECKONING_EPH = (
    (0.0, 1.03), (5.0, 1.43), (10.0, 2.75), (15.0, 4.44), (20.0, 6.06), (30.0, 8.95), (40.0, 11.69),
    (50.0, 14.24), (60.0, 16.30), (70.0, 18.54), (80.0, 19.97), (90.0, 21.76), (100.0, 23.83),
)
"""(seconds since the GPS failed, eph m) of PX4's EKF2 in wind dead reckoning (airspeed and sideslip fused, as on a
fixed-wing), read from vehicle_global_position in the ULog of PX4's gps-off flight at the farthest point of
scenario 3 in 5 m/s wind; the embedded autopilot has no EKF and takes this growth as it is."""


def dead_reckoning_eph_m(since_s: float) -> float:
    """The dead-reckoned position's horizontal accuracy `since_s` after the GPS failed: PX4's measured growth,
    carried on at its last slope beyond the table."""
    (t1, e1), (t2, e2) = DEAD_RECKONING_EPH[-2:]
    if since_s >= t2:
        return e2 + (since_s - t2) * (e2 - e1) / (t2 - t1)
    return float(np.interp(since_s, *zip(*DEAD_RECKONING_EPH, strict=True)))
