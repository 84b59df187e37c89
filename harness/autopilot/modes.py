"""PX4's custom flight modes as MAVLink carries them (px4_custom_mode.h): main mode in bits 16-23,
AUTO sub mode in bits 24-31 of HEARTBEAT.custom_mode."""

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


def custom_mode(mode: NavMode) -> int:
    main, sub = _PX4[mode]
    return (int(main) << 16) | (int(sub) << 24)


def from_px4(main: int, sub: int) -> NavMode | None:
    """The NavMode for a DO_SET_MODE (main, sub) request (bare AUTO means Hold), None if not flown."""
    if main == MainMode.AUTO and sub == 0:
        return NavMode.HOLD
    return _FROM_PX4.get((main, sub))
