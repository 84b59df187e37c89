"""Land (PX4's land.cpp with FixedwingPositionControl's circular landing): PX4's Land mode puts the landing
point where the mode was entered and drops the previous setpoint, so its fixed-wing position controller lands
in a circle (FW_POSCTRL_MODE_AUTO_LANDING_CIRCULAR) rather than on a line: it orbits that point at
NAV_LOITER_RAD, sinks at the glide slope's rate at the landing airspeed (TECS's height-rate set-point, as
control_auto_landing_circular gives it), and flares below FW_LND_FLALT above the landing point, a point of no
return. PX4's set_land_item gives that point the altitude 0 m AMSL (absolute,
not above home), so on a field above sea level PX4 never flares: it meets the ground still sinking under TECS
and taxis round the circle (measured on PX4 476b5d5594 at the 300 m AMSL airfield). PX4 goes on orbiting in the
flare with the bank limited near the ground; here the flare is wings level, as the straight approach's is."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import TYPE_CHECKING

from harness.autopilot.control import State
from harness.autopilot.navigation.base import SEV_INFO, NavigatorMode, Orbit
from harness.autopilot.navigation.land import flare, glide_sink_rate, landing_airspeed, landing_max_sink

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


class CirclePhase(Enum):
    DESCEND = "descend"
    FLARE = "flare"


@dataclass
class LandingCircle:
    """The orbit landed on and the landing point's height (ENU m)."""

    orbit: Orbit
    land_z: float
    phase: CirclePhase = CirclePhase.DESCEND


class CircularLandMode(NavigatorMode):
    """NavMode.LAND: down in a circle round the point where the mode was entered."""

    def __init__(self, nav: Navigator) -> None:
        super().__init__(nav)
        self.circle: LandingCircle | None = None
        """Set when the mode is entered."""

    def on_activation(self) -> None:
        nav, s = self.nav, self.nav.state
        land_z = -nav.origin.alt_amsl_m if nav.origin is not None else nav.ground_z  # 0 m AMSL, as set_land_item
        if land_z is None:
            land_z = s.z
        self.circle = LandingCircle(Orbit(s.x, s.y, land_z, nav.p["NAV_LOITER_RAD"], True), land_z)

    def sink_rate(self) -> float:
        """The glide slope's sink rate (m/s); control_auto_landing_circular takes FW_LND_ANG in radians as the slope."""
        return glide_sink_rate(self.nav.p, math.radians(self.nav.p["FW_LND_ANG"]))

    def on_active(self, s: State, dt: float) -> None:
        nav, c = self.nav, self.circle
        if nav.landed:
            nav.out.zero()
            return
        if c.phase == CirclePhase.DESCEND and s.z - c.land_z < nav.p["FW_LND_FLALT"]:
            c.phase = CirclePhase.FLARE
            nav.notify(SEV_INFO, "Landing, flaring")
        if c.phase == CirclePhase.FLARE:
            flare(nav, s, c.land_z, dt)
            return
        o = c.orbit
        roll_sp, cas = nav.guide_loiter(s, o.x, o.y, o.radius, o.clockwise, landing_airspeed(nav.p))
        nav.fly(s, nav.roll_near_ground(roll_sp, s, c.land_z), s.z, cas, dt,
                landing_sink=landing_max_sink(nav.p, math.radians(nav.p["FW_LND_ANG"])), height_rate=-self.sink_rate())

    def landing(self) -> bool:
        return True
