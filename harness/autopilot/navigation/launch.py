"""The launch and climb-out (PX4's runway takeoff, RunwayTakeoff and FixedwingPositionControl's
control_auto_takeoff): RWTO_MAX_THR on the launch heading, rotate at RWTO_ROT_AIRSPD (0.9 x the takeoff airspeed
if unset), then TECS's throttle faded in over RWTO_ROT_TIME and a climb-out with pitch >= FW_TKO_PITCH_MIN until
FW_CLMBOUT_DIFF above the ground, at the takeoff airspeed (`Navigator.takeoff_airspeed`). It is no NavMode of its
own: it flies before the Takeoff or Mission mode that started it, which then take over (still at the takeoff
airspeed until the takeoff altitude), and its line stays as their takeoff course."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from harness.autopilot.control import State, clamp, wrap_pi
from harness.autopilot.modes import NavMode
from harness.autopilot.navigation.base import SEV_INFO, NavigatorMode

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


TAXI_PITCH_MARGIN_RAD = math.radians(0.01)
"""RunwayTakeoff's band about RWTO_PSP the pitch is held in before the rotation (getMinPitch / getMaxPitch)."""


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
        self.started_t = 0.0
        """When the launch began (RunwayTakeoff's time_initialized_): the throttle ramps up over RWTO_RAMP_TIME."""
        self.rotated_t: float | None = None
        """When the ground roll reached the rotation airspeed (RunwayTakeoff's takeoff_time_)."""

    @property
    def active(self) -> bool:
        """Still rolling or climbing out: the launch flies instead of the mode."""
        return self.line is not None and not self.climbed_out

    def takeoff_line(self, s: State) -> LaunchLine:
        """The line to climb out on: the launch line, or from here along the heading after a flying start."""
        return self.line if self.line is not None else LaunchLine(s.x, s.y, s.heading)

    def takeoff_target(self, line: LaunchLine) -> tuple[float, float]:
        """A point 1 km along PX4's takeoff bearing from the runway start (control_auto_takeoff): towards the
        mission's takeoff waypoint in Mission, else the launch course (RWTO_HDG 0: the yaw at the start)."""
        wp = self.nav.mission_mode.takeoff_waypoint() if self.nav.mode == NavMode.MISSION else None
        if wp is None or math.hypot(wp[0] - line.x, wp[1] - line.y) <= 1e-3:
            return line.ahead(1000.0)
        course = math.atan2(wp[1] - line.y, wp[0] - line.x)
        return line.x + 1000.0 * math.cos(course), line.y + 1000.0 * math.sin(course)

    def on_activation(self) -> None:
        s = self.nav.state
        self.line = LaunchLine(s.x, s.y, s.heading)  # RunwayTakeoff::init's initial yaw: the heading, not the course
        self.climbed_out = False
        self.started_t = s.t
        self.rotated_t = None
        self.nav.notify(SEV_INFO, "Takeoff: launch")

    def rotation_airspeed(self) -> float:
        p, takeoff = self.nav.p, self.nav.takeoff_airspeed()
        return min(p["RWTO_ROT_AIRSPD"], takeoff) if p["RWTO_ROT_AIRSPD"] > 0 else 0.9 * takeoff

    def on_active(self, s: State, dt: float) -> None:
        nav, p, line = self.nav, self.nav.p, self.line
        thr = p["RWTO_MAX_THR"]
        if s.z - nav.ground_z >= p["FW_CLMBOUT_DIFF"]:
            self.climbed_out = True
        ramp = clamp((s.t - self.started_t) / p["RWTO_RAMP_TIME"], 0.0, 1.0) if p["RWTO_RAMP_TIME"] > 0 else 1.0
        z_sp = nav.ground_z + p["FW_CLMBOUT_DIFF"] + 20.0
        taxi = math.radians(p["RWTO_PSP"])
        lo, hi = taxi - TAXI_PITCH_MARGIN_RAD, taxi + TAXI_PITCH_MARGIN_RAD
        if self.rotated_t is None and (ramp < 1.0 or s.airspeed_cas < self.rotation_airspeed()):
            # TECS runs on the ground roll as in control_auto_takeoff, its integrators reset (resetIntegrators):
            # once the land detector says airborne, its altitude reference climbs before the rotation
            nav.tecs.control.reset_integrals()
            nav.update_tecs(s, z_sp, nav.takeoff_airspeed(), pitch_min=lo, pitch_max=hi, takeoff=True)
            heading_err = wrap_pi(line.course - s.heading)  # ground roll: wings level, rudder on the course
            out = nav.out
            out.roll, out.pitch, _ = nav.att.update(s, 0.0, taxi, dt, integrate=False)
            idle = p["FW_THR_IDLE"]  # THROTTLE_RAMP: idle to RWTO_MAX_THR over RWTO_RAMP_TIME, no rotation before
            out.yaw, out.throttle = clamp(-2.0 * heading_err, -1.0, 1.0), idle + (thr - idle) * ramp
            return
        if self.rotated_t is None:
            self.rotated_t = s.t
        roll_sp, cas = nav.guide_line(s, line.x, line.y, *self.takeoff_target(line), nav.takeoff_airspeed())
        fade = clamp((s.t - self.rotated_t) / max(p["RWTO_ROT_TIME"], 1e-3), 0.0, 1.0)
        # the pitch limits open from the taxi pitch over RWTO_ROT_TIME
        pmin = lo + (math.radians(p["FW_TKO_PITCH_MIN"]) - lo) * fade
        pmax = hi + (math.radians(p["FW_P_LIM_MAX"]) - hi) * fade
        nav.fly(s, nav.roll_near_ground(roll_sp, s, nav.ground_z), z_sp, cas, dt, pitch_min=pmin, pitch_max=pmax,
                takeoff=True)
        nav.out.throttle = thr + (nav.out.throttle - thr) * fade
