"""PX4's failure detector, its attitude check (src/modules/commander/failure_detector/FailureDetector.cpp).

While the attitude is controlled (every mode but Manual, armed or not: PX4 boots into Hold), a roll beyond
FD_FAIL_R or a pitch beyond FD_FAIL_P held for FD_FAIL_R_TTRI / FD_FAIL_P_TTRI seconds is an attitude failure,
gone as soon as the attitude is back within the limit (systemlib::Hysteresis, set_hysteresis_time_from(false, T)).
A limit of 0 disables its check. What the commander makes of it is the caller's (Navigator.prearm_ok: PX4's health
check "Preflight Fail: Attitude failure (roll)" denies arming; Failsafe: fd_critical_failure). It is how PX4 refuses
a Maja the wind has turned over on its gear before the flight.
"""

from __future__ import annotations

import math

from harness.autopilot.params import ParamStore


class Hysteresis:
    """PX4's systemlib::Hysteresis with a delay only into the true state: true once the input has been true for
    `delay_s`, false at once."""

    def __init__(self) -> None:
        self.state = False
        self._since: float | None = None

    def update(self, value: bool, t: float, delay_s: float) -> None:
        if not value:
            self.state, self._since = False, None
        elif not self.state:
            if self._since is None:
                self._since = t
            self.state = t - self._since >= delay_s


class FailureDetector:
    """The roll and pitch failure flags (vehicle_status.failure_detector_status FAILURE_ROLL / FAILURE_PITCH)."""

    def __init__(self, params: ParamStore) -> None:
        self.configure(params)
        self._roll = Hysteresis()
        self._pitch = Hysteresis()

    def configure(self, p: ParamStore) -> None:
        """Cache the FD_FAIL_* parameters (called again whenever a parameter changes: this runs every step)."""
        self._max_roll = abs(math.radians(p["FD_FAIL_R"]))
        self._max_pitch = abs(math.radians(p["FD_FAIL_P"]))
        self._roll_delay = p["FD_FAIL_R_TTRI"]
        self._pitch_delay = p["FD_FAIL_P_TTRI"]

    @property
    def failure(self) -> str | None:
        """PX4's health-check text for the failure ("Attitude failure (roll)"), roll first as PX4 reports it;
        None without one."""
        if self._roll.state:
            return "Attitude failure (roll)"
        if self._pitch.state:
            return "Attitude failure (pitch)"
        return None

    def update(self, t: float, roll_rad: float, pitch_rad: float) -> None:
        self._roll.update(self._max_roll > 0.0 and abs(roll_rad) > self._max_roll, t, self._roll_delay)
        self._pitch.update(self._max_pitch > 0.0 and abs(pitch_rad) > self._max_pitch, t, self._pitch_delay)
