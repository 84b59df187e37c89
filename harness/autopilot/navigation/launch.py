"""The launch and climb-out (PX4's fixed-wing runway/hand launch in FixedwingPositionControl): full throttle
on the launch heading, rotate at FW_TKO_AIRSPD, climb out with pitch >= FW_TKO_PITCH_MIN until FW_CLMBOUT_DIFF
above the ground. It is no NavMode of its own: it flies before the Takeoff or Mission mode that started it,
which then take over, and its line stays as their takeoff course."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from harness.autopilot.control import State, clamp, wrap_pi
from harness.autopilot.navigation.base import SEV_INFO, NavigatorMode, course_over_ground

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


@dataclass
class LaunchLine:
    """Where the ground roll started (x, y, ENU metres) and its course (ENU, rad)."""

    x: float
    y: float
    course: float

    def ahead(self, distance_m: float) -> tuple[float, float]:
        """The point distance_m along the line."""
        return self.x + distance_m * math.cos(self.course), self.y + distance_m * math.sin(self.course)


class Launch(NavigatorMode):
    """Started by the navigator at the first ground roll after arming in Takeoff or Mission."""

    def __init__(self, nav: Navigator) -> None:
        super().__init__(nav)
        self.line: LaunchLine | None = None
        """The launch line since the ground roll began; None on the ground before it and after a landing."""
        self.climbed_out = False

    @property
    def active(self) -> bool:
        """Still rolling or climbing out: the launch flies instead of the mode."""
        return self.line is not None and not self.climbed_out

    def takeoff_line(self, s: State) -> LaunchLine:
        """The line to climb out on: the launch line, or from here along the heading after a flying start."""
        return self.line if self.line is not None else LaunchLine(s.x, s.y, s.heading)

    def on_activation(self) -> None:
        s = self.nav.state
        self.line = LaunchLine(s.x, s.y, course_over_ground(s))
        self.climbed_out = False
        self.nav.notify(SEV_INFO, "Takeoff: launch")

    def on_active(self, s: State, dt: float) -> None:
        nav, p, line = self.nav, self.nav.p, self.line
        thr = p["FW_THR_MAX"]
        if s.z - nav.ground_z >= p["FW_CLMBOUT_DIFF"]:
            self.climbed_out = True
        bx, by = line.ahead(1000.0)
        if nav.landed and s.airspeed_cas < p["FW_TKO_AIRSPD"]:  # ground roll: wings level, rudder on the course
            heading_err = wrap_pi(line.course - s.heading)
            out = nav.out
            out.roll, out.pitch, _ = nav.att.update(s, 0.0, math.radians(p["RWTO_PSP"]), dt, integrate=False)
            out.yaw, out.throttle = clamp(-2.0 * heading_err, -1.0, 1.0), thr
            return
        rate = nav.line_course_rate(s, line.x, line.y, bx, by)
        z_sp = nav.ground_z + p["FW_CLMBOUT_DIFF"] + 20.0
        pmin = math.radians(p["FW_TKO_PITCH_MIN"])
        nav.fly(s, rate, z_sp, p["FW_AIRSPD_TRIM"], dt, pitch_min=pmin, thr_force=thr)
