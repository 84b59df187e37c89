"""The straight landing (FixedwingPositionControl's straight landing): glide at FW_LND_ANG along the approach
line at the landing airspeed, flare below FW_LND_FLALT (wings level, motor off, nose up) and roll out; the land
detector and COM_DISARM_LAND do the rest. Return's last phase and a mission's NAV_LAND item fly it; the Land
mode lands in a circle (`land_circular.py`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from harness.autopilot.control import State
from harness.autopilot.navigation.base import course_over_ground
from harness.autopilot.params import ParamStore

if TYPE_CHECKING:
    from harness.autopilot.navigator import Navigator


@dataclass
class Approach:
    """The landing line from (ax, ay) to the touchdown point (bx, by), ENU metres, and the ground's height there."""

    ax: float
    ay: float
    bx: float
    by: float
    ground_z: float


def landing_airspeed(p: ParamStore) -> float:
    """FW_LND_AIRSPD, or FW_AIRSPD_MIN when it is unset (PX4's default -1), as FixedwingPositionControl takes it."""
    return p["FW_LND_AIRSPD"] if p["FW_LND_AIRSPD"] > 0.0 else p["FW_AIRSPD_MIN"]


def glide_sink_rate(p: ParamStore, glide_slope: float) -> float:
    """The glide slope's sink rate at the landing airspeed (m/s), as fw_pos_control computes it: V sin(atan(slope))."""
    return landing_airspeed(p) * glide_slope / math.sqrt(glide_slope * glide_slope + 1.0)


def landing_max_sink(p: ParamStore, glide_slope: float) -> float:
    """The maximum sink rate TECS is given in a landing (m/s): opened to the glide slope's sink rate, within
    FW_T_SINK_R_SP and FW_T_SINK_MAX, as fw_pos_control's landings open it."""
    return min(max(glide_sink_rate(p, glide_slope), p["FW_T_SINK_R_SP"]), p["FW_T_SINK_MAX"])


def approach_here(nav: Navigator) -> Approach:
    """Straight ahead from where the aircraft is, long enough to glide down at FW_LND_ANG."""
    s = nav.state
    gz = nav.ground_z if nav.ground_z is not None else s.z
    course = course_over_ground(s)
    run = max(s.z - gz, 0.0) / math.tan(math.radians(max(nav.p["FW_LND_ANG"], 1.0)))
    return Approach(s.x, s.y, s.x + run * math.cos(course), s.y + run * math.sin(course), gz)


def flare(nav: Navigator, s: State, ground_z: float, dt: float) -> None:
    """Below FW_LND_FLALT: wings level, motor off, nose up, at the landing airspeed; TECS runs without underspeed
    detection, as in PX4's flare."""
    nav.fly(s, 0.0, ground_z, landing_airspeed(nav.p), dt, thr_force=0.0, pitch_force=math.radians(4.0),
            landing_sink=nav.p["FW_T_SINK_R_SP"], underspeed=False)


def fly_approach(nav: Navigator, a: Approach, s: State, dt: float) -> None:
    """One step down the glide slope, the flare or (landed) motor off; the line goes on 500 m past touchdown."""
    p = nav.p
    if nav.landed:
        nav.out.zero()
        return
    dx, dy = a.bx - a.ax, a.by - a.ay
    length = max(math.hypot(dx, dy), 1e-3)
    if s.z - a.ground_z < p["FW_LND_FLALT"]:
        flare(nav, s, a.ground_z, dt)
        return
    to_go = ((a.bx - s.x) * dx + (a.by - s.y) * dy) / length
    z_sp = a.ground_z + max(to_go, 0.0) * math.tan(math.radians(p["FW_LND_ANG"]))
    roll_sp, cas = nav.guide_line(s, a.ax, a.ay, a.bx + dx / length * 500.0, a.by + dy / length * 500.0,
                                  landing_airspeed(p))
    nav.fly(s, nav.roll_near_ground(roll_sp, s, a.ground_z), z_sp, cas, dt,
            landing_sink=landing_max_sink(p, math.tan(math.radians(p["FW_LND_ANG"]))))
