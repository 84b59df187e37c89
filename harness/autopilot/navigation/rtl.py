"""Return (PX4's rtl.cpp with RTL_TYPE 0): climb to max(RTL_RETURN_ALT above home, the height flown), fly to
the closest of home and the rally points, circle it at RTL_DESCEND_ALT above home, and land after
RTL_LAND_DELAY seconds if that is >= 0 (a negative delay circles for ever)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

from harness.autopilot.control import State
from harness.autopilot.navigation.base import SEV_INFO, NavigatorMode
from harness.autopilot.navigation.land import Approach, approach_here, fly_approach

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


class ReturnPhase(Enum):
    RETURN = "return"
    LOITER = "loiter"
    LAND = "land"


@dataclass
class ReturnRoute:
    """Where the return goes and how far it has come."""

    phase: ReturnPhase = ReturnPhase.RETURN
    destination: tuple[float, float] = (0.0, 0.0)
    """x, y (ENU m) of home or the closest rally point."""
    return_z: float = 0.0
    loiter_since_t: float = 0.0
    approach: Approach | None = None


class ReturnMode(NavigatorMode):
    """NavMode.RTL: return, loiter, land, as the phases of `ReturnRoute`."""

    def __init__(self, nav: Navigator) -> None:
        super().__init__(nav)
        self.route = ReturnRoute()

    def on_activation(self) -> None:
        nav, s = self.nav, self.nav.state
        nav.leg_start = (s.x, s.y)
        destination = min([nav.home[:2], *nav.rally], key=lambda p: math.hypot(p[0] - s.x, p[1] - s.y))
        self.route = ReturnRoute(destination=destination, return_z=max(nav.home[2] + nav.p["RTL_RETURN_ALT"], s.z))

    def on_active(self, s: State, dt: float) -> None:
        nav, p, r = self.nav, self.nav.p, self.route
        hx, hy = r.destination
        if r.phase == ReturnPhase.RETURN:
            if math.hypot(s.x - hx, s.y - hy) > p["NAV_LOITER_RAD"]:
                nav.fly_line(s, *nav.leg_start, hx, hy, r.return_z, dt)
                return
            r.phase, r.loiter_since_t = ReturnPhase.LOITER, s.t
            nav.notify(SEV_INFO, "RTL: loiter at home")
        if r.phase == ReturnPhase.LOITER:
            delay = p["RTL_LAND_DELAY"]
            if delay < 0 or s.t - r.loiter_since_t < delay:
                nav.fly_circle(s, hx, hy, p["NAV_LOITER_RAD"], True, nav.home[2] + p["RTL_DESCEND_ALT"], dt)
                return
            r.phase, r.approach = ReturnPhase.LAND, approach_here(nav)
        fly_approach(nav, r.approach, s, dt)

    def landing(self) -> bool:
        return self.route.phase == ReturnPhase.LAND
