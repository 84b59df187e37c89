"""PX4's fixed-wing land detector's in-air test (land_detector's FixedwingLandDetector::_get_landed_state, 476b5d5594):
the aircraft is flying as soon as one of the low-passed ground speed, true airspeed or vertical speed passes its
LNDFW_* bound. On a runway takeoff that is during the ground roll, before the rotation, and from then on
fw_pos_control runs TECS freely: its altitude reference climbs ahead of the aircraft before it leaves the ground.

PX4 filters once per local-position update, 125 Hz in its SITL (the ULogs of docs/PX4.md's campaign); here each
filter keeps PX4's per-sample weight for that period and is stepped with the simulator's dt, so the time
constants are PX4's whatever the step rate. The horizontal-acceleration bound (LNDFW_XYACC_MAX) is left out: the
state has no accelerometer, and on the ground roll it stays below the bound (PX4's log: 5.7 of 8 m/s^2 when the
ground speed trips it)."""

from __future__ import annotations

import math

from harness.autopilot.control import State
from harness.autopilot.params import ParamStore

SAMPLE_PERIOD_S = 0.008
"""PX4 SITL's local-position period, at which FixedwingLandDetector's filter weights apply."""
KEEP_VEL_XY = 0.97
KEEP_AIRSPEED = 0.95
KEEP_VEL_Z = 0.99


class FixedwingLandDetector:
    """The filtered speeds, advanced only while armed (PX4 returns "landed" unarmed before it filters)."""

    def __init__(self) -> None:
        self.vel_xy = self.airspeed = self.vel_z = 0.0

    def update(self, s: State, dt: float) -> None:
        n = dt / SAMPLE_PERIOD_S
        k = KEEP_VEL_XY**n
        self.vel_xy = k * self.vel_xy + (1.0 - k) * math.hypot(s.ve, s.vn)
        k = KEEP_AIRSPEED**n
        self.airspeed = k * self.airspeed + (1.0 - k) * s.airspeed
        k = KEEP_VEL_Z**n
        self.vel_z = k * self.vel_z + (1.0 - k) * abs(s.vu)

    def flying(self, p: ParamStore) -> bool:
        """Not "landed" by PX4's test: one filtered speed at or above its bound."""
        return (self.airspeed >= p["LNDFW_AIRSPD_MAX"] or self.vel_xy >= p["LNDFW_VEL_XY_MAX"]
                or self.vel_z >= p["LNDFW_VEL_Z_MAX"])
