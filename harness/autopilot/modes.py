"""PX4's custom flight modes as MAVLink carries them (px4_custom_mode.h): main mode in bits 16-23,
AUTO sub mode in bits 24-31 of HEARTBEAT.custom_mode. The one table of PX4's mode numbers, for the embedded
autopilot that sends them and for the flight that names what a vehicle (embedded or PX4) transmitted."""

from __future__ import annotations

from enum import IntEnum


class MainMode(IntEnum):
    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7


class AutoMode(IntEnum):
    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


class NavMode(IntEnum):
    """The modes this autopilot flies; each maps to exactly one PX4 (main, sub) pair."""

    MANUAL = 0
    TAKEOFF = 1
    HOLD = 2
    MISSION = 3
    RTL = 4
    LAND = 5


_PX4 = {
    NavMode.MANUAL: (MainMode.MANUAL, 0),
    NavMode.TAKEOFF: (MainMode.AUTO, AutoMode.TAKEOFF),
    NavMode.HOLD: (MainMode.AUTO, AutoMode.LOITER),
    NavMode.MISSION: (MainMode.AUTO, AutoMode.MISSION),
    NavMode.RTL: (MainMode.AUTO, AutoMode.RTL),
    NavMode.LAND: (MainMode.AUTO, AutoMode.LAND),
}
_FROM_PX4 = {v: k for k, v in _PX4.items()}
NAMES = {
    NavMode.MANUAL: "Manual",
    NavMode.TAKEOFF: "Takeoff",
    NavMode.HOLD: "Hold",
    NavMode.MISSION: "Mission",
    NavMode.RTL: "Return",
    NavMode.LAND: "Land",
}


NAV_STATE_NAMES = {
    NavMode.MANUAL: "MANUAL",
    NavMode.TAKEOFF: "AUTO_TAKEOFF",
    NavMode.HOLD: "AUTO_LOITER",
    NavMode.MISSION: "AUTO_MISSION",
    NavMode.RTL: "AUTO_RTL",
    NavMode.LAND: "AUTO_LAND",
}
"""PX4's names of its navigation states (commander's mode_util::nav_state_names), as its mode refusals say them."""


MAVSDK_NAMES = {
    (MainMode.AUTO, AutoMode.TAKEOFF): "TAKEOFF", (MainMode.AUTO, AutoMode.LOITER): "HOLD",
    (MainMode.AUTO, AutoMode.MISSION): "MISSION", (MainMode.AUTO, AutoMode.RTL): "RETURN_TO_LAUNCH",
    (MainMode.AUTO, AutoMode.LAND): "LAND", (MainMode.MANUAL, 0): "MANUAL", (MainMode.ALTCTL, 0): "ALTCTL",
    (MainMode.POSCTL, 0): "POSCTL", (MainMode.ACRO, 0): "ACRO", (MainMode.OFFBOARD, 0): "OFFBOARD",
    (MainMode.STABILIZED, 0): "STABILIZED",
}
"""PX4 custom modes (main, sub) by the names MAVSDK's telemetry gives them."""


def custom_mode(mode: NavMode) -> int:
    main, sub = _PX4[mode]
    return (int(main) << 16) | (int(sub) << 24)


def split_custom_mode(custom_mode: int) -> tuple[int, int]:
    """(main, sub) of a HEARTBEAT's or SET_MODE's custom_mode."""
    return (custom_mode >> 16) & 0xFF, custom_mode >> 24


def mavsdk_name(custom_mode: int) -> str:
    """The name MAVSDK gives a transmitted custom mode (the sub mode counts only under AUTO)."""
    main, sub = split_custom_mode(custom_mode)
    return MAVSDK_NAMES.get((main, sub if main == MainMode.AUTO else 0), f"PX4 mode {main}/{sub}")


def from_px4(main: int, sub: int) -> NavMode | None:
    """The NavMode for a DO_SET_MODE (main, sub) request (bare AUTO means Hold), None if not flown."""
    if main == MainMode.AUTO and sub == 0:
        return NavMode.HOLD
    return _FROM_PX4.get((main, sub))
