"""PX4's commander failsafes (src/modules/commander/failsafe/), reduced to the conditions this autopilot sees.

Datalink: the ground station is lost once nothing was heard from it for COM_DL_LOSS_T seconds of sim time
("Connection to ground station lost"); NAV_DLL_ACT picks the action (0 none, 1 Hold, 2 Return, 3 Land,
5 Terminate, 6 Lockdown), not while landing. As in PX4's framework, a Hold/Return/Land action is delayed by
COM_FAIL_ACT_T seconds in Hold ("Failsafe activated, entering Hold for N seconds"); Return and Land then
stay until the user changes mode (ClearCondition OnModeChangeOrDisarm), a Hold action ends when the link
comes back ("GCS connection regained") and the vehicle resumes the mode it flew.

Geofence: a breach (the navigator's `fence_action`) enters GF_ACTION's mode the same way, Return and Land after
COM_FAIL_ACT_T in Hold, Hold at once (Failsafe::fromGfActParam: only Hold escapes the delay; Terminate never
waits and stays in the navigator).

Battery: below BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR of charge PX4's warnings rise (never fall while
armed); COM_LOW_BAT_ACT turns critical into Return (1, 3) or Land (2) and emergency into Land (2, 3) or
Return (1), delayed in Hold the same way; low only warns.

Attitude failure (the failure detector's roll or pitch beyond FD_FAIL_R / FD_FAIL_P, PX4's fd_critical_failure):
within COM_LKDOWN_TKO + COM_SPOOLUP_TIME of arming the vehicle disarms ("Disarmed by failsafe"); later it
terminates where the flight-termination circuit breaker CBRK_FLIGHTTERM is not set (121212, PX4's default, sets
it), else only warns; PX4's text is "Failsafe activated" each time. Before arming, the health check denies arming.

Position accuracy (estimatorCheck.cpp, failsafe.cpp): while the position is dead-reckoned (GPS lost) its
horizontal accuracy eph grows; above COM_POS_LOW_EPH, flying Mission or Hold, Return (PX4's "Local position
estimate has low accuracy" is a MAVLink event, not a STATUSTEXT: its flight sent none), delayed in Hold the same
way and cleared when the accuracy comes back (the vehicle resumes its mode); above 0.9 × (or 10 m below)
2.5 × COM_POS_FS_EPH "Estimated position error is approaching the failsafe threshold". Beyond 2.5 × COM_POS_FS_EPH
PX4 declares the global position invalid and descends (Descend, FW_GPSF_LT / FW_GPSF_R): not built here (see
docs/FAILSAFES.md, Limits).
"""

from __future__ import annotations

from collections.abc import Callable

from pymavlink.dialects.v20 import common as mav

from harness.autopilot.modes import NavMode
from harness.autopilot.params import ParamStore

DLL_ACTIONS = {1: NavMode.HOLD, 2: NavMode.RTL, 3: NavMode.LAND}
"""NAV_DLL_ACT values that are a mode (5 Terminate and 6 Lockdown are handled apart)."""
NAV_DLL_TERMINATE = 5
NAV_DLL_LOCKDOWN = 6
CBRK_FLIGHTTERM_KEY = 121212
"""CBRK_FLIGHTTERM at this value disables flight termination (circuit_breaker_constants.h)."""
BATTERY_NONE, BATTERY_LOW, BATTERY_CRITICAL, BATTERY_EMERGENCY = 0, 1, 2, 3
"""battery_status warning levels (MAV_BATTERY_CHARGE_STATE order)."""
BATTERY_TEXTS = {
    BATTERY_LOW: (mav.MAV_SEVERITY_WARNING, "Low battery level, return advised"),
    BATTERY_CRITICAL: (mav.MAV_SEVERITY_CRITICAL, "Critical battery level, land now"),
    BATTERY_EMERGENCY: (mav.MAV_SEVERITY_EMERGENCY, "Emergency battery level, land immediately"),
}
"""PX4's notices (failsafe/framework.cpp, notifyUser)."""
BATTERY_ACTIONS = {
    (BATTERY_CRITICAL, 1): NavMode.RTL, (BATTERY_CRITICAL, 3): NavMode.RTL, (BATTERY_CRITICAL, 2): NavMode.LAND,
    (BATTERY_EMERGENCY, 1): NavMode.RTL, (BATTERY_EMERGENCY, 2): NavMode.LAND, (BATTERY_EMERGENCY, 3): NavMode.LAND,
}
"""(warning, COM_LOW_BAT_ACT) → mode, as Failsafe::fromBatteryWarningActParam (1 Return, 2 Land, 3 Return or
Land); low only warns."""


class Failsafe:
    """Decides, once per control step, whether a failsafe takes the vehicle over, and into which mode."""

    def __init__(self, params: ParamStore, notify: Callable[[int, str], None]) -> None:
        self.p = params
        self._notify = notify
        self.gcs_lost = False
        self.action: NavMode | None = None
        """The failsafe mode now in force (None: the user's mode flies)."""
        self._pending: tuple[float, NavMode] | None = None
        """(sim time, mode) the delayed action starts at, while the vehicle holds."""
        self._resume: NavMode | None = None
        self.battery_warning = BATTERY_NONE
        """PX4's battery_status warning: it only rises while armed."""
        self.position_accuracy_low = False
        self._position_warned = False
        self._accuracy_action = False
        """Whether the failsafe mode now in force is the low position accuracy's Return (it clears with it)."""
        self._attitude_failed = False

    def update(self, t: float, gcs_quiet_s: float | None, nav, battery_fraction: float = 1.0,
               eph_m: float | None = None) -> None:
        """`gcs_quiet_s`: sim seconds since the ground station was last heard (None: never heard, not
        monitored, as PX4 before the first GCS heartbeat); `nav` the Navigator it acts on; `battery_fraction`
        the pack's remaining charge; `eph_m` the dead-reckoned position's horizontal accuracy (None: GPS-aided)."""
        self._battery(t, battery_fraction, nav)
        self._position_accuracy(t, eph_m, nav)
        self._attitude_failure(t, nav)
        if nav.fence_action is not None:
            mode, nav.fence_action = nav.fence_action, None
            self._trigger_mode(t, mode, nav)
        lost = gcs_quiet_s is not None and gcs_quiet_s > self.p["COM_DL_LOSS_T"]
        if lost and not self.gcs_lost:
            self.gcs_lost = True
            self._notify(mav.MAV_SEVERITY_INFO, "Connection to ground station lost")
            if nav.armed and not nav.landed and nav.mode != NavMode.LAND:
                self._trigger(t, round(self.p["NAV_DLL_ACT"]), nav)
        elif not lost and self.gcs_lost:
            self.gcs_lost = False
            self._notify(mav.MAV_SEVERITY_INFO, "GCS connection regained")
            if self._pending is not None or self.action == NavMode.HOLD:
                self._pending = self.action = None
                if self._resume is not None:
                    nav.set_mode(self._resume, "failsafe cleared")
        if self._pending is not None and nav.mode != NavMode.HOLD:
            self._pending = self.action = None  # the user switched mode during the delay: taken over
        if self._pending is not None and t >= self._pending[0]:
            mode = self._pending[1]
            self._pending = None
            self.action = mode
            nav.set_mode(mode, "failsafe")
        if self.action is not None and self._pending is None and nav.mode != self.action:
            self.action = None  # the user chose another mode: taken over

    def _battery(self, t: float, fraction: float, nav) -> None:
        """PX4's battery warnings (BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR) and COM_LOW_BAT_ACT: low only warns;
        critical returns (2 Land: lands); emergency lands (3) or returns (1)."""
        if not nav.armed:
            self.battery_warning = BATTERY_NONE
            return
        level = BATTERY_NONE
        for warning, name in ((BATTERY_LOW, "BAT_LOW_THR"), (BATTERY_CRITICAL, "BAT_CRIT_THR"),
                              (BATTERY_EMERGENCY, "BAT_EMERGEN_THR")):
            if fraction < self.p[name]:
                level = warning
        if level <= self.battery_warning:
            return
        self.battery_warning = level
        severity, text = BATTERY_TEXTS[level]
        self._notify(severity, text)
        act = round(self.p["COM_LOW_BAT_ACT"])
        mode = BATTERY_ACTIONS.get((level, act))
        if mode is not None and not nav.landed and nav.mode != mode and nav.mode != NavMode.LAND:
            self._trigger_mode(t, mode, nav)

    def _attitude_failure(self, t: float, nav) -> None:
        """fd_critical_failure's action once, when the failure detector's flag rises while armed (failsafe.cpp)."""
        failed = nav.armed and nav.failure_detector.failure is not None
        rising = failed and not self._attitude_failed
        self._attitude_failed = failed
        if not rising:
            return
        self._notify(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated")
        if t < nav.armed_t + self.p["COM_LKDOWN_TKO"] + self.p["COM_SPOOLUP_TIME"]:
            nav.disarm(force=True, by="failsafe")
        elif round(self.p["CBRK_FLIGHTTERM"]) != CBRK_FLIGHTTERM_KEY:
            nav.terminated = True

    def _position_accuracy(self, t: float, eph_m: float | None, nav) -> None:
        """COM_POS_LOW_EPH's Return, cleared when the accuracy comes back; the warning near
        2.5 × COM_POS_FS_EPH (estimatorCheck.cpp: lowPositionAccuracy, setModeRequirementFlags)."""
        low_eph, fs_eph = self.p["COM_POS_LOW_EPH"], 2.5 * self.p["COM_POS_FS_EPH"]
        low = eph_m is not None and low_eph > 0 and eph_m > low_eph
        if low and not self.position_accuracy_low:
            self.position_accuracy_low = True  # PX4 says "Local position estimate has low accuracy" as an event only
            if nav.armed and not nav.landed and nav.mode in (NavMode.MISSION, NavMode.HOLD) and self.action is None:
                self._trigger_mode(t, NavMode.RTL, nav)
                self._accuracy_action = True
        elif not low and self.position_accuracy_low:
            self.position_accuracy_low = False
            if self._accuracy_action and (self._pending is not None or self.action is not None):
                self._pending = self.action = None
                if self._resume is not None:
                    nav.set_mode(self._resume, "failsafe cleared")
            self._accuracy_action = False
        if eph_m is not None and not self._position_warned and eph_m > max(0.9 * fs_eph, fs_eph - 10.0):
            self._position_warned = True
            self._notify(mav.MAV_SEVERITY_CRITICAL, "Estimated position error is approaching the failsafe threshold")
        elif eph_m is None:
            self._position_warned = False

    def _trigger(self, t: float, act: int, nav) -> None:
        if act == NAV_DLL_TERMINATE:
            nav.terminated = True
            self._notify(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated, triggering Terminate")
            return
        if act == NAV_DLL_LOCKDOWN:
            nav.armed = False
            self._notify(mav.MAV_SEVERITY_CRITICAL, "Failsafe activated, triggering Disarm")
            return
        mode = DLL_ACTIONS.get(act)
        if mode is not None:
            self._trigger_mode(t, mode, nav)

    def _trigger_mode(self, t: float, mode: NavMode, nav) -> None:
        """Into `mode`, first COM_FAIL_ACT_T in Hold (PX4's delayed action) unless the action is Hold itself."""
        self._resume = nav.mode
        delay = self.p["COM_FAIL_ACT_T"]
        if delay > 0.1 and mode != NavMode.HOLD:
            self._notify(mav.MAV_SEVERITY_CRITICAL, f"Failsafe activated, entering Hold for {round(delay)} seconds")
            nav.set_mode(NavMode.HOLD, "failsafe")
            self.action = NavMode.HOLD
            self._pending = (t + delay, mode)
            return
        self.action = mode
        nav.set_mode(mode, "failsafe")
