"""Takeoff (PX4's takeoff.cpp for fixed-wing): after the launch, climb on the launch course at the takeoff airspeed
to MIS_TAKEOFF_ALT above the ground (or the altitude NAV_TAKEOFF asked for), then hold there."""

from __future__ import annotations

from typing import TYPE_CHECKING

from harness.autopilot.control import State
from harness.autopilot.modes import NavMode
from harness.autopilot.navigation.base import SEV_INFO, TAKEOFF_CLEARANCE_M, NavigatorMode

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


class TakeoffMode(NavigatorMode):
    """NavMode.TAKEOFF: the climb after the launch, then Hold at the height reached."""

    def __init__(self, nav: Navigator) -> None:
        super().__init__(nav)
        self.target_z: float | None = None
        """Height to climb to (ENU m); None: MIS_TAKEOFF_ALT above the ground, fixed at the first step."""

    def on_activation(self) -> None:
        self.target_z = None

    def on_active(self, s: State, dt: float) -> None:
        nav, p = self.nav, self.nav.p
        if self.target_z is None:
            self.target_z = nav.ground_z + p["MIS_TAKEOFF_ALT"]
        line = nav.launch.takeoff_line(s)
        if s.z > self.target_z:  # a fixed-wing takeoff is reached once above its altitude, as PX4's mission_block
            nav.notify(SEV_INFO, "Takeoff complete")
            nav.set_mode(NavMode.HOLD)
            nav.hold_at(s.x, s.y, self.target_z, p["NAV_LOITER_RAD"], True)
            nav.modes[NavMode.HOLD].on_active(s, dt)
            return
        roll_sp, cas = nav.guide_line(s, line.x, line.y, *nav.launch.takeoff_target(line), nav.takeoff_airspeed())
        nav.fly(s, nav.roll_near_ground(roll_sp, s, nav.ground_z), self.target_z + TAKEOFF_CLEARANCE_M, cas, dt,
                takeoff=True)
