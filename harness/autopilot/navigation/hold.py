"""Hold (PX4's loiter.cpp): circle at NAV_LOITER_RAD where the mode was entered, or where DO_REPOSITION or a
completed takeoff put the circle."""

from __future__ import annotations

from typing import TYPE_CHECKING

from harness.autopilot.control import State
from harness.autopilot.navigation.base import NavigatorMode, Orbit

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


class HoldMode(NavigatorMode):
    """NavMode.HOLD: one circle, set on entry or from outside (`Navigator.hold_at`)."""

    def __init__(self, nav: Navigator) -> None:
        super().__init__(nav)
        self.orbit: Orbit | None = None
        """The circle held; None until Hold is first entered (the mode a vehicle boots in)."""

    def here(self) -> Orbit:
        s = self.nav.state
        return Orbit(s.x, s.y, s.z, self.nav.p["NAV_LOITER_RAD"], True)

    def on_activation(self) -> None:
        self.orbit = self.here()

    def on_active(self, s: State, dt: float) -> None:
        if self.orbit is None:
            self.orbit = self.here()
        o = self.orbit
        self.nav.fly_circle(s, o.x, o.y, o.radius, o.clockwise, o.z, dt)
