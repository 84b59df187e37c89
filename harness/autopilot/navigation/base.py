"""The base of every flight mode (PX4's `NavigatorMode`, navigator_mode.h) and the setpoints modes share.

The commander calls `on_activation` when it switches into a mode (also into the mode already flown: a fresh
start, as a second Hold command re-centres the circle); the navigator calls `on_active` once per control
step while the mode flies. A mode steers only through its navigator's guidance calls (NPFG's `guide_*`, then
`fly`; or `fly_line`, `fly_circle`), so every mode flies with the same NPFG, TECS and attitude loops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mav

from harness.autopilot.control import State

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator

SEV_INFO = mav.MAV_SEVERITY_INFO
SEV_WARNING = mav.MAV_SEVERITY_WARNING
SEV_CRITICAL = mav.MAV_SEVERITY_CRITICAL
TAKEOFF_CLEARANCE_M = 10.0
"""How far above the takeoff altitude a takeoff aims (fw_pos_control's kClearanceAltitudeBuffer), so that it climbs
past the altitude at which the takeoff is reached."""


@dataclass
class Orbit:
    """A circle to fly: centre x, y and height z (ENU metres), radius (m), clockwise or not."""

    x: float
    y: float
    z: float
    radius: float
    clockwise: bool


def course_over_ground(s: State) -> float:
    """The course flown (ENU, rad); the heading when too slow over the ground for the course to mean much."""
    return math.atan2(s.vn, s.ve) if math.hypot(s.ve, s.vn) > 3.0 else s.heading


class NavigatorMode:
    """One flight mode: what it does when switched into and on every step while it flies."""

    def __init__(self, nav: Navigator) -> None:
        self.nav = nav

    def on_activation(self) -> None:
        """The commander switched into this mode; start from the navigator's current state."""

    def on_active(self, s: State, dt: float) -> None:
        """Fly one control step of dt seconds with state s."""
        raise NotImplementedError

    def landing(self) -> bool:
        """Whether the mode is landing now (MAV_LANDED_STATE_LANDING)."""
        return False

    def on_touchdown(self) -> None:
        """The land detector has just seen the touchdown while this mode flew."""
