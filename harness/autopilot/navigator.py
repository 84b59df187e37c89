"""Flight modes and mission execution (PX4's commander + navigator + fixed-wing position control).

One `step` per simulator step turns the state into surface and throttle commands. Mode semantics
follow PX4 for fixed-wing: Takeoff climbs on the launch heading to MIS_TAKEOFF_ALT and then holds;
Hold circles the current position at NAV_LOITER_RAD; Mission flies item to item, switching at the
acceptance radius (max of NAV_ACC_RAD and NPFG's switch distance, as PX4 does) or once past the
item along its leg, and within
NAV_FW_ALT_RAD of the item's altitude, and loiters at the last item when done; Return climbs to
max(RTL_RETURN_ALT, current height), flies to the closest of home and the rally points and circles
it at RTL_DESCEND_ALT above home (lands after RTL_LAND_DELAY s if that is >= 0); Land glides at
FW_LND_ANG, flares below FW_LND_FLALT and disarms COM_DISARM_LAND s after touchdown. The geofence
is checked at 2 Hz and breaches trigger GF_ACTION.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from harness.autopilot import mission as mp
from harness.autopilot.control import (
    AttitudeControl,
    State,
    Tecs,
    clamp,
    course_rate_circle,
    course_rate_line,
    roll_for_course_rate,
    wrap_pi,
)
from harness.autopilot.geofence import Geofence
from harness.autopilot.modes import NAMES, NavMode
from harness.autopilot.params import ParamStore
from planner.geodesy import GeodeticOrigin

mav = mp.mavlink
SEV_INFO = mav.MAV_SEVERITY_INFO
SEV_WARNING = mav.MAV_SEVERITY_WARNING
SEV_CRITICAL = mav.MAV_SEVERITY_CRITICAL
GF_NONE, GF_WARN, GF_HOLD, GF_RTL, GF_TERMINATE, GF_LAND = range(6)
LOITER_COMMANDS = frozenset(
    {
        mav.MAV_CMD_NAV_LOITER_UNLIM,
        mav.MAV_CMD_NAV_LOITER_TIME,
        mav.MAV_CMD_NAV_LOITER_TO_ALT,
    }
)


@dataclass
class NavItem:
    """A mission item in the local frame: target x, y and z (ENU metres) when it has a position."""

    seq: int
    command: int
    x: float
    y: float
    z: float
    has_position: bool
    param1: float
    param2: float
    param3: float
    param4: float


@dataclass
class Outputs:
    """Normalised actuator demand: torques in [-1, 1] (+ roll right, pitch up, yaw right), throttle 0..1."""

    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    throttle: float = 0.0


class Navigator:
    """Commander + navigator + position/attitude control for one fixed-wing vehicle."""

    def __init__(
        self,
        params: ParamStore,
        notify: Callable[[int, str], None],
        on_reached: Callable[[int], None],
        on_current: Callable[[int], None],
    ) -> None:
        self.p = params
        self._notify = notify
        self._notify_reached = on_reached
        self._on_current = on_current
        self.tecs = Tecs(params)
        self.att = AttitudeControl(params)
        self._params_version = params.version
        self.mode = NavMode.HOLD
        self.armed = False
        self.terminated = False
        self.origin: GeodeticOrigin | None = None
        self.home: tuple[float, float, float] | None = None
        self.home_forced = False
        self.ground_z: float | None = None
        self.landed = True
        self.mission_raw: list[mp.Item] = []
        self._jumps_done: dict[int, int] = {}
        """DO_JUMPs made so far, by the jump item's sequence number (PX4's do_jump_current_count)."""
        self.fence_raw: list[mp.Item] = []
        self.rally_raw: list[mp.Item] = []
        self.rally: list[tuple[float, float]] = []
        self._rtl_dest: tuple[float, float] = (0.0, 0.0)
        self.mission: list[NavItem] = []
        self.fence = Geofence()
        self.cur = 0
        self.mission_done = False
        self.last_item_reached = False
        self.airspeed_sp = params["FW_AIRSPD_TRIM"]
        self.events: list[tuple[float, str]] = []
        self.out = Outputs()
        self._last_t: float | None = None
        self._next_fence_check = 0.0
        self._breached = False
        self._launch: tuple[float, float, float] | None = None  # x, y, course of the launch line
        self._has_flown = False  # since arming: only the first ground roll is a takeoff
        self._climbed_out = False
        self._leg_start: tuple[float, float] = (0.0, 0.0)
        self._loiter: tuple[float, float, float, float, bool] | None = None  # cx, cy, z, radius, cw
        self._item_arrived_t: float | None = None
        self._rtl_phase = ""
        self._rtl_t = 0.0
        self._land: tuple[float, float, float, float, float] | None = None  # ax, ay, bx, by, ground z
        self._touchdown_t: float | None = None
        self.state = State()

    def _on_reached(self, seq: int) -> None:
        if seq == len(self.mission) - 1:
            self.last_item_reached = True
        self._notify_reached(seq)

    # ------------------------------------------------------------------ plan and origin
    def set_origin(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self.origin = GeodeticOrigin(lat_deg, lon_deg, alt_m)
        self._convert_plans()

    def set_home_geodetic(self, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        """DO_SET_HOME / --home: home fixed from outside, not overwritten at arming."""
        if self.origin is None:
            self.set_origin(lat_deg, lon_deg, alt_m)
        self.home = self.origin.point_to_enu(lat_deg, lon_deg, alt_m)
        self.home_forced = True
        self._convert_plans()

    def set_plan(self, mission_type: int, items: list[mp.Item]) -> None:
        if mission_type == mp.MISSION:
            self.mission_raw = list(items)
            self._jumps_done = {}
            self.cur = 0
            self.mission_done = False
            self.last_item_reached = False
            self._on_current(0)
        elif mission_type == mp.FENCE:
            self.fence_raw = list(items)
        elif mission_type == mp.RALLY:
            self.rally_raw = list(items)
        self._convert_plans()

    def _convert_plans(self) -> None:
        if self.origin is None:
            return
        ref_z = self.home[2] if self.home is not None else (self.ground_z or 0.0)
        out = []
        for it in self.mission_raw:
            has_pos = it.command in mp.NAV_POSITION_COMMANDS
            x = y = z = 0.0
            if has_pos:
                if it.x == 0 and it.y == 0:
                    has_pos = False
                else:
                    x, y, _ = self.origin.point_to_enu(it.lat_deg, it.lon_deg, self.origin.alt_amsl_m)
                z = ref_z + it.z if it.frame in mp.RELATIVE_FRAMES else it.z - self.origin.alt_amsl_m
            out.append(
                NavItem(it.seq, it.command, x, y, z, has_pos, it.param1, it.param2, it.param3, it.param4)
            )
        self.mission = out
        self.fence = Geofence.from_items(self.fence_raw, self.origin)
        self.rally = [self.origin.point_to_enu(r.lat_deg, r.lon_deg, self.origin.alt_amsl_m)[:2]
                      for r in self.rally_raw]

    # ------------------------------------------------------------------ commander
    def prearm_ok(self, gcs_ok: bool) -> str | None:
        """None if arming is allowed, else the reason (PX4's pre-arm checks reduced to what applies)."""
        if not self.state.valid or self.origin is None:
            return "simulator not connected"
        if not gcs_ok:
            return "no ground station connection"
        if self.terminated:
            return "flight terminated, reboot required"
        if self.fence_violation() is not None:
            return "vehicle outside geofence"
        return None

    def arm(self, gcs_ok: bool) -> str | None:
        reason = self.prearm_ok(gcs_ok)
        if reason is not None:
            return reason
        if not self.armed:
            self.armed = True
            self._has_flown = False
            s = self.state
            if not self.home_forced:
                self.home = (s.x, s.y, s.z)
                self._convert_plans()
            self.tecs.reset()
            self.att.reset()
            self.airspeed_sp = self.p["FW_AIRSPD_TRIM"]
            self._notify(SEV_INFO, "Armed by external command")
        return None

    def disarm(self, force: bool = False) -> str | None:
        if not self.landed and not force:
            return "in air: disarm refused (use force)"
        if self.armed:
            self.armed = False
            self._launch = None
            self._notify(SEV_INFO, "Disarmed by external command" if not self.landed or force else "Disarmed")
        return None

    def set_mode(self, mode: NavMode, reason: str = "") -> str | None:
        """Switch flight mode; None on success, else why not (PX4 refuses e.g. Mission without a plan)."""
        if mode == NavMode.MANUAL:
            return "no manual control input"
        if mode == NavMode.MISSION and not self.mission_raw:
            return "no mission available"
        if mode != NavMode.HOLD and (not self.state.valid or self.origin is None):
            return "no global position estimate"
        if mode == NavMode.RTL and self.home is None:
            return "no home position"
        if self.terminated:
            return "flight terminated"
        s = self.state
        if mode == NavMode.HOLD:
            self._loiter = (s.x, s.y, s.z, self.p["NAV_LOITER_RAD"], True)
        elif mode == NavMode.MISSION:
            if self.mission_done or self.cur >= len(self.mission):
                self._set_current(0)
                self.mission_done = False
                self.last_item_reached = False
            self._enter_item()
        elif mode == NavMode.RTL:
            self._rtl_phase = "return"
            self._leg_start = (s.x, s.y)
            self._rtl_z = max(self.home[2] + self.p["RTL_RETURN_ALT"], s.z)
            self._rtl_dest = min(
                [self.home[:2], *self.rally], key=lambda p: math.hypot(p[0] - s.x, p[1] - s.y)
            )
        elif mode == NavMode.LAND:
            self._start_land_here()
        elif mode == NavMode.TAKEOFF:
            self._takeoff_z = None
        if mode != self.mode:
            self.mode = mode
            self._notify(SEV_INFO, f"{NAMES[mode]} mode{(' (' + reason + ')') if reason else ''}")
        return None

    def set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.mission):
            return False
        self._set_current(seq)
        self.mission_done = False
        self.last_item_reached = False
        if self.mode == NavMode.MISSION:
            self._leg_start = (self.state.x, self.state.y)
            self._enter_item()
        return True

    def hold_at(self, x: float, y: float, z: float, radius_m: float, clockwise: bool) -> None:
        """Circle (x, y) at height z: DO_REPOSITION's Hold at a given place."""
        self._loiter = (x, y, z, radius_m, clockwise)

    def landed_state(self) -> int:
        """MAV_LANDED_STATE for EXTENDED_SYS_STATE."""
        if self.landed:
            return mav.MAV_LANDED_STATE_ON_GROUND
        if self.mode == NavMode.LAND or (self.mode == NavMode.RTL and self._rtl_phase == "land"):
            return mav.MAV_LANDED_STATE_LANDING
        if self._launch is not None and not self._climbed_out:
            return mav.MAV_LANDED_STATE_TAKEOFF
        in_mission = self.mode == NavMode.MISSION and self.cur < len(self.mission)
        if in_mission and self.mission[self.cur].command == mav.MAV_CMD_NAV_LAND:
            return mav.MAV_LANDED_STATE_LANDING
        return mav.MAV_LANDED_STATE_IN_AIR

    def change_speed(self, airspeed: float) -> None:
        if airspeed == -2:
            self.airspeed_sp = self.p["FW_AIRSPD_TRIM"]
        elif airspeed > 0:
            self.airspeed_sp = clamp(airspeed, self.p["FW_AIRSPD_MIN"], self.p["FW_AIRSPD_MAX"])

    def fence_violation(self) -> str | None:
        s = self.state
        if self.home is None:
            hx, hy, hz = s.x, s.y, s.z
        else:
            hx, hy, hz = self.home
        return self.fence.violation(
            s.x, s.y, s.z - hz, (hx, hy), self.p["GF_MAX_HOR_DIST"], self.p["GF_MAX_VER_DIST"]
        )

    # ------------------------------------------------------------------ per step
    def step(self, s: State) -> Outputs:
        """Advance one simulator step with state s (its t is the sim clock) and return the demand."""
        self.state = s
        dt = 0.0 if self._last_t is None else s.t - self._last_t
        self._last_t = s.t
        if dt <= 0.0 or dt > 0.5:
            dt = 0.0
        if self.p.version != self._params_version:
            self._params_version = self.p.version
            self.tecs.configure(self.p)
            self.att.configure(self.p)
        if self.ground_z is None:
            self._first_state(s)
        self._update_landed(s)
        if s.t >= self._next_fence_check:
            self._next_fence_check = s.t + 0.5
            self._check_fence(s)
        out = self.out
        if not self.armed or self.terminated:
            out.roll = out.pitch = out.yaw = out.throttle = 0.0
            return out
        if self.landed and self._launch is None:
            if (
                self.mode in (NavMode.TAKEOFF, NavMode.MISSION)
                and not self.mission_done
                and not self._has_flown
            ):
                course = math.atan2(s.vn, s.ve) if math.hypot(s.ve, s.vn) > 3.0 else s.heading
                self._launch = (s.x, s.y, course)
                self._climbed_out = False
                self._notify(SEV_INFO, "Takeoff: launch")
            else:
                out.roll = out.pitch = out.yaw = out.throttle = 0.0
                return out
        if self._launch is not None and not self._climbed_out:
            return self._fly_launch(s, dt)
        if self.mode == NavMode.TAKEOFF:
            self._run_takeoff_mode(s, dt)
        elif self.mode == NavMode.MISSION:
            self._run_mission(s, dt)
        elif self.mode == NavMode.RTL:
            self._run_rtl(s, dt)
        elif self.mode == NavMode.LAND:
            self._run_land(s, dt)
        else:
            self._run_hold(s, dt)
        return out

    def _first_state(self, s: State) -> None:
        """Ground level from the first state: where the aircraft sits, or for a flying start (the
        simulator's air start) the --home altitude if given, else the start height itself."""
        if s.airspeed > 0.8 * self.p["FW_AIRSPD_MIN"]:
            self.landed = False
            self._has_flown = True
            self.ground_z = self.home[2] if self.home_forced and self.home is not None else s.z
            self._notify(
                SEV_WARNING,
                "Flying start: ground level taken from home"
                if self.home_forced
                else "Flying start: ground level unknown, heights relative to start",
            )
        else:
            self.ground_z = s.z
        self._convert_plans()

    def _update_landed(self, s: State) -> None:
        """Landed below 1 m, slow and level; airborne again only above 2 m *and* faster over the ground than
        PX4's LNDFW_VEL_XY_MAX: PX4's fixed-wing land detector trusts speeds, not height, and a GPS height
        wanders by metres on the runway (which must not read as a flight and a landing)."""
        agl = s.z - (self.ground_z if self.ground_z is not None else s.z)
        gs = math.hypot(s.ve, s.vn)
        if self.landed:
            if agl > 2.0 and gs > self.p["LNDFW_VEL_XY_MAX"]:
                self.landed = False
                self._has_flown = True
        elif agl < 1.0 and gs < 3.0 and abs(s.vu) < 0.5:
            self.landed = True
            self._launch = None
            self._touchdown_t = s.t
            self._notify(SEV_INFO, "Landing detected")
            cur = (
                self.mission[self.cur]
                if self.mode == NavMode.MISSION and self.cur < len(self.mission)
                else None
            )
            if cur is not None and cur.command == mav.MAV_CMD_NAV_LAND:
                self._on_reached(cur.seq)
                self._set_current(self.cur + 1)
                self._finish_mission()
        if (
            self.landed
            and self.armed
            and self._touchdown_t is not None
            and self._launch is None
            and s.t - self._touchdown_t > self.p["COM_DISARM_LAND"]
        ):
            self._touchdown_t = None
            self.armed = False
            self._notify(SEV_INFO, "Disarmed by landing")

    def _check_fence(self, s: State) -> None:
        if not self.armed or self.landed:
            self._breached = False
            return
        why = self.fence_violation()
        if why is None:
            self._breached = False
            return
        if self._breached:
            return
        self._breached = True
        action = int(self.p["GF_ACTION"])
        self.events.append((s.t, f"geofence breach: {why}"))
        if action == GF_NONE:
            return
        self._notify(SEV_CRITICAL, f"Geofence breached: {why}")
        if action == GF_HOLD:
            self.set_mode(NavMode.HOLD, "geofence")
        elif action == GF_RTL:
            self.set_mode(NavMode.RTL, "geofence")
        elif action == GF_LAND:
            self.set_mode(NavMode.LAND, "geofence")
        elif action == GF_TERMINATE:
            self.terminated = True
            self._notify(SEV_CRITICAL, "Flight termination active")

    # ------------------------------------------------------------------ guidance primitives
    def _fly(
        self,
        s: State,
        course_rate: float,
        z_sp: float,
        tas_sp: float,
        dt: float,
        pitch_min: float | None = None,
        thr_force: float | None = None,
        pitch_force: float | None = None,
    ) -> Outputs:
        roll_lim = math.radians(self.p["FW_R_LIM"])
        roll_sp = roll_for_course_rate(course_rate, math.hypot(s.ve, s.vn), roll_lim)
        pitch_sp, thr = self.tecs.update(
            s.z, s.vu, s.airspeed, z_sp, tas_sp, s.roll, dt, pitch_min, thr_force
        )
        if pitch_force is not None:
            pitch_sp = pitch_force
        pitch_sp += math.radians(self.p["FW_PSP_OFF"])
        out = self.out
        out.roll, out.pitch, out.yaw = self.att.update(s, roll_sp, pitch_sp, dt, integrate=not self.landed)
        out.throttle = thr
        return out

    def _fly_line(
        self, s: State, ax: float, ay: float, bx: float, by: float, z_sp: float, dt: float
    ) -> Outputs:
        rate, _ = course_rate_line(
            s.x, s.y, s.ve, s.vn, ax, ay, bx, by, self.p["NPFG_PERIOD"], self.p["NPFG_DAMPING"]
        )
        return self._fly(s, rate, z_sp, self.airspeed_sp, dt)

    def _fly_circle(
        self, s: State, cx: float, cy: float, radius: float, cw: bool, z_sp: float, dt: float
    ) -> Outputs:
        rate = course_rate_circle(
            s.x, s.y, s.ve, s.vn, cx, cy, radius, cw, self.p["NPFG_PERIOD"], self.p["NPFG_DAMPING"]
        )
        return self._fly(s, rate, z_sp, self.airspeed_sp, dt)

    def _fly_launch(self, s: State, dt: float) -> Outputs:
        """Runway or hand launch: full throttle on the launch heading, rotate at FW_TKO_AIRSPD, climb out
        with pitch >= FW_TKO_PITCH_MIN until FW_CLMBOUT_DIFF above the ground."""
        x0, y0, course = self._launch
        agl = s.z - self.ground_z
        thr = self.p["FW_THR_MAX"]
        if agl >= self.p["FW_CLMBOUT_DIFF"]:
            self._climbed_out = True
        bx, by = x0 + 1000.0 * math.cos(course), y0 + 1000.0 * math.sin(course)
        if self.landed and s.airspeed < self.p["FW_TKO_AIRSPD"]:
            heading_err = wrap_pi(course - s.heading)
            roll_u, pitch_u, _ = self.att.update(
                s, 0.0, math.radians(self.p["RWTO_PSP"]), dt, integrate=False
            )
            out = self.out
            out.roll, out.pitch, out.yaw, out.throttle = (
                roll_u,
                pitch_u,
                clamp(-2.0 * heading_err, -1.0, 1.0),
                thr,
            )
            return out
        rate, _ = course_rate_line(
            s.x, s.y, s.ve, s.vn, x0, y0, bx, by, self.p["NPFG_PERIOD"], self.p["NPFG_DAMPING"]
        )
        z_sp = self.ground_z + self.p["FW_CLMBOUT_DIFF"] + 20.0
        pmin = math.radians(self.p["FW_TKO_PITCH_MIN"])
        return self._fly(s, rate, z_sp, self.p["FW_AIRSPD_TRIM"], dt, pitch_min=pmin, thr_force=thr)

    # ------------------------------------------------------------------ modes
    def _run_hold(self, s: State, dt: float) -> None:
        if self._loiter is None:
            self._loiter = (s.x, s.y, s.z, self.p["NAV_LOITER_RAD"], True)
        cx, cy, z, r, cw = self._loiter
        self._fly_circle(s, cx, cy, r, cw, z, dt)

    def _run_takeoff_mode(self, s: State, dt: float) -> None:
        if self._takeoff_z is None:
            self._takeoff_z = self.ground_z + self.p["MIS_TAKEOFF_ALT"]
        x0, y0, course = self._launch if self._launch is not None else (s.x, s.y, s.heading)
        bx, by = x0 + 1000.0 * math.cos(course), y0 + 1000.0 * math.sin(course)
        if s.z >= self._takeoff_z - self.p["NAV_FW_ALT_RAD"]:
            self._notify(SEV_INFO, "Takeoff complete")
            self.set_mode(NavMode.HOLD)
            self._loiter = (s.x, s.y, self._takeoff_z, self.p["NAV_LOITER_RAD"], True)
            self._run_hold(s, dt)
            return
        self._fly_line(s, x0, y0, bx, by, self._takeoff_z, dt)

    def set_takeoff_altitude(self, z_enu: float) -> None:
        self._takeoff_z = z_enu

    def _run_rtl(self, s: State, dt: float) -> None:
        """Return to the closest of home and the rally points (PX4's RTL_TYPE 0), circle it there."""
        hx, hy = self._rtl_dest
        hz = self.home[2]
        if self._rtl_phase == "return":
            if math.hypot(s.x - hx, s.y - hy) <= self.p["NAV_LOITER_RAD"]:
                self._rtl_phase = "loiter"
                self._rtl_t = s.t
                self._notify(SEV_INFO, "RTL: loiter at home")
            else:
                ax, ay = self._leg_start
                self._fly_line(s, ax, ay, hx, hy, self._rtl_z, dt)
                return
        if self._rtl_phase == "loiter":
            delay = self.p["RTL_LAND_DELAY"]
            if delay >= 0 and s.t - self._rtl_t >= delay:
                self._rtl_phase = "land"
                self._start_land_here()
            else:
                self._fly_circle(
                    s, hx, hy, self.p["NAV_LOITER_RAD"], True, hz + self.p["RTL_DESCEND_ALT"], dt
                )
                return
        self._run_land(s, dt)

    def _start_land_here(self) -> None:
        s = self.state
        gz = self.ground_z if self.ground_z is not None else s.z
        course = math.atan2(s.vn, s.ve) if math.hypot(s.ve, s.vn) > 3.0 else s.heading
        run = max(s.z - gz, 0.0) / math.tan(math.radians(max(self.p["FW_LND_ANG"], 1.0)))
        self._land = (s.x, s.y, s.x + run * math.cos(course), s.y + run * math.sin(course), gz)

    def _run_land(self, s: State, dt: float) -> bool:
        """Glide-slope approach along the landing line, flare, roll out; True once landed."""
        if self._land is None:
            self._start_land_here()
        ax, ay, bx, by, gz = self._land
        if self.landed:
            out = self.out
            out.roll = out.pitch = out.yaw = out.throttle = 0.0
            return True
        dx, dy = bx - ax, by - ay
        length = max(math.hypot(dx, dy), 1e-3)
        to_go = ((bx - s.x) * dx + (by - s.y) * dy) / length
        slope = math.tan(math.radians(self.p["FW_LND_ANG"]))
        z_sp = gz + max(to_go, 0.0) * slope
        agl = s.z - gz
        rate, _ = course_rate_line(
            s.x,
            s.y,
            s.ve,
            s.vn,
            ax,
            ay,
            bx + dx / length * 500.0,
            by + dy / length * 500.0,
            self.p["NPFG_PERIOD"],
            self.p["NPFG_DAMPING"],
        )
        if agl < self.p["FW_LND_FLALT"]:  # flare: wings level, motor off, nose up
            self._fly(s, 0.0, gz, self.p["FW_LND_AIRSPD"], dt, thr_force=0.0, pitch_force=math.radians(4.0))
        else:
            saved = self.airspeed_sp
            self.airspeed_sp = self.p["FW_LND_AIRSPD"]
            self._fly(s, rate, z_sp, self.airspeed_sp, dt)
            self.airspeed_sp = saved
        return False

    # ------------------------------------------------------------------ mission
    def _set_current(self, seq: int) -> None:
        self.cur = seq
        self._on_current(seq)

    def _enter_item(self) -> None:
        """Prepare the current item: run DO items at once, reset per-item timers and the leg start."""
        s = self.state
        self._item_arrived_t = None
        self._land = None
        while self.cur < len(self.mission):
            it = self.mission[self.cur]
            if it.command == mav.MAV_CMD_DO_CHANGE_SPEED:
                self.change_speed(it.param2)
            elif it.command == mav.MAV_CMD_DO_SET_CAM_TRIGG_DIST:
                self.events.append((s.t, f"camera trigger distance {it.param1:.1f} m"))
                self._notify(SEV_INFO, f"Camera trigger distance {it.param1:.1f} m")
            elif it.command == mav.MAV_CMD_DO_LAND_START:
                pass
            elif it.command == mav.MAV_CMD_DO_JUMP:
                if self._jump(it):
                    continue
            elif it.command not in mp.FLOWN_COMMANDS:
                self._notify(SEV_WARNING, f"Mission item {it.seq}: command {it.command} not flown here, skipped")
            else:
                return
            self._on_reached(it.seq)
            self._set_current(self.cur + 1)
        self._finish_mission()

    def _jump(self, it: NavItem) -> bool:
        """DO_JUMP as PX4's mission does it: to item param1 while fewer than param2 jumps were made from here."""
        target, repeats = int(it.param1), int(it.param2)
        done = self._jumps_done.get(it.seq, 0)
        if done >= repeats:
            return False
        if not 0 <= target < len(self.mission):
            self._notify(SEV_WARNING, f"Mission item {it.seq}: DO_JUMP to item {target}, not in the mission")
            return False
        self._jumps_done[it.seq] = done + 1
        self._set_current(target)
        return True

    def _finish_mission(self) -> None:
        if not self.mission_done:
            self.mission_done = True
            s = self.state
            last = next((m for m in reversed(self.mission) if m.has_position), None)
            cx, cy, z = (last.x, last.y, last.z) if last is not None else (s.x, s.y, s.z)
            self._loiter = (cx, cy, max(z, s.z - 5.0) if last is None else z, self.p["NAV_LOITER_RAD"], True)
            self._notify(SEV_INFO, "Mission finished, loitering")

    def _advance(self, s: State, reached: NavItem) -> None:
        self._on_reached(reached.seq)
        if reached.has_position:
            self._leg_start = (reached.x, reached.y)
        else:
            self._leg_start = (s.x, s.y)
        if reached.command == mav.MAV_CMD_NAV_TAKEOFF:
            self._leg_start = (s.x, s.y)
        self._set_current(self.cur + 1)
        self._enter_item()

    def _acceptance_radius(self, s: State) -> float:
        """PX4's fixed-wing rule: max(NAV_ACC_RAD, NPFG's switch distance NPFG_SW_DST_MLT x track-error bound
        (ground speed x NPFG_PERIOD x NPFG_DAMPING), at most 500 m). PX4 uses an item's own acceptance
        radius (param2) only for multicopters, so it is ignored here too."""
        ground_speed = max(math.hypot(s.ve, s.vn), 1.0)
        bound = ground_speed * self.p["NPFG_PERIOD"] * self.p["NPFG_DAMPING"]
        return max(self.p["NAV_ACC_RAD"], min(self.p["NPFG_SW_DST_MLT"] * bound, 500.0))

    def _run_mission(self, s: State, dt: float) -> None:
        if self.mission_done or self.cur >= len(self.mission):
            if not self.mission_done:
                self._finish_mission()
            cx, cy, z, r, cw = self._loiter
            self._fly_circle(s, cx, cy, r, cw, z, dt)
            return
        it = self.mission[self.cur]
        alt_ok = abs(s.z - it.z) <= self.p["NAV_FW_ALT_RAD"]
        cmd = it.command
        if cmd == mav.MAV_CMD_NAV_TAKEOFF:
            if s.z >= it.z - self.p["NAV_FW_ALT_RAD"]:
                self._advance(s, it)
                self._run_mission(s, dt)
                return
            if it.has_position and math.hypot(it.x - s.x, it.y - s.y) > 2.0 * self.p["NAV_LOITER_RAD"]:
                ax, ay = self._launch[:2] if self._launch is not None else self._leg_start
                self._fly_line(s, ax, ay, it.x, it.y, it.z, dt)
            else:
                x0, y0, course = self._launch if self._launch is not None else (s.x, s.y, s.heading)
                self._fly_line(
                    s, x0, y0, x0 + 1000.0 * math.cos(course), y0 + 1000.0 * math.sin(course), it.z, dt
                )
            return
        if cmd == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            hx, hy, hz = self.home
            if math.hypot(s.x - hx, s.y - hy) <= self.p["NAV_LOITER_RAD"]:
                self._advance(s, it)
                self._run_mission(s, dt)
                return
            ax, ay = self._leg_start
            self._fly_line(
                s, ax, ay, hx, hy, max(hz + self.p["RTL_RETURN_ALT"], it.z if it.has_position else hz), dt
            )
            return
        if cmd == mav.MAV_CMD_NAV_LAND:
            if self._land is None:
                ax, ay = self._leg_start
                gz = it.z if it.has_position else self.ground_z
                bx, by = (
                    (it.x, it.y)
                    if it.has_position
                    else (s.x + 200.0 * math.cos(s.heading), s.y + 200.0 * math.sin(s.heading))
                )
                self._land = (ax, ay, bx, by, gz)
            self._run_land(s, dt)
            return
        if not it.has_position:
            self._advance(s, it)
            return
        dist = math.hypot(it.x - s.x, it.y - s.y)
        if cmd in LOITER_COMMANDS:
            self._run_loiter_item(s, it, dist, alt_ok, dt)
            return
        acc = self._acceptance_radius(s)
        ax, ay = self._leg_start
        lx, ly = it.x - ax, it.y - ay
        length = math.hypot(lx, ly)
        along = ((s.x - ax) * lx + (s.y - ay) * ly) / length if length > 1e-3 else 0.0
        passed = length > 1e-3 and along >= length
        if (dist <= acc or passed) and alt_ok:
            self._advance(s, it)
            self._run_mission(s, dt)
            return
        if passed and not alt_ok:
            self._fly_circle(s, it.x, it.y, self.p["NAV_LOITER_RAD"], True, it.z, dt)
            return
        if passed:
            self._leg_start = (s.x, s.y)
        self._fly_line(s, ax, ay, it.x, it.y, it.z, dt)

    def _run_loiter_item(self, s: State, it: NavItem, dist: float, alt_ok: bool, dt: float) -> None:
        signed = it.param2 if it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT else it.param3  # PX4's radius param
        radius = abs(signed) if signed != 0 else self.p["NAV_LOITER_RAD"]
        cw = signed >= 0
        if self._item_arrived_t is None:
            if dist <= radius + self.p["NAV_ACC_RAD"] and (
                alt_ok or it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT
            ):
                self._item_arrived_t = s.t
                if it.command == mav.MAV_CMD_NAV_LOITER_UNLIM:
                    self._on_reached(it.seq)
            else:
                ax, ay = self._leg_start
                if dist > 2.0 * radius:
                    self._fly_line(s, ax, ay, it.x, it.y, it.z, dt)
                else:
                    self._fly_circle(s, it.x, it.y, radius, cw, it.z, dt)
                return
        done = False
        if it.command == mav.MAV_CMD_NAV_LOITER_TIME:
            done = s.t - self._item_arrived_t >= it.param1
        elif it.command == mav.MAV_CMD_NAV_LOITER_TO_ALT:
            done = alt_ok
        if done:
            self._advance(s, it)
            return
        self._fly_circle(s, it.x, it.y, radius, cw, it.z, dt)
