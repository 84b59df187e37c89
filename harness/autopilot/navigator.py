"""The embedded autopilot's navigator: commander (arming, mode switching, the geofence), landed detection and
the guidance every flight mode steers with (PX4's commander + navigator + fixed-wing position control).

One `step` per simulator step turns the state into surface and throttle commands: the launch while it rolls
and climbs out, else the mode flown, looked up in the table NavMode → mode object. Each mode is a file in
`harness/autopilot/navigation/` on one base (`NavigatorMode`), as in PX4's navigator: Takeoff, Hold, Mission,
Return, Land. The geofence is checked at 2 Hz; a breach asks the commander's failsafe for GF_ACTION's mode
(`fence_action`) or terminates at once.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from harness.autopilot import mission as mp
from harness.autopilot.control import AttitudeControl, State, clamp
from harness.autopilot.failure_detector import FailureDetector
from harness.autopilot.geofence import Geofence
from harness.autopilot.land_detector import FixedwingLandDetector
from harness.autopilot.modes import NAMES, NavMode
from harness.autopilot.navigation.base import SEV_CRITICAL, SEV_INFO, SEV_WARNING, NavigatorMode, Orbit
from harness.autopilot.navigation.hold import HoldMode
from harness.autopilot.navigation.land import landing_airspeed
from harness.autopilot.navigation.land_circular import CircularLandMode
from harness.autopilot.navigation.launch import Launch
from harness.autopilot.navigation.mission_mode import MissionMode, NavItem
from harness.autopilot.navigation.rtl import ReturnMode
from harness.autopilot.navigation.takeoff import TakeoffMode
from harness.autopilot.npfg import Npfg, NpfgSettings
from harness.autopilot.params import ParamStore
from harness.autopilot.tecs import Tecs
from harness.autopilot.wind_estimator import WindEstimator
from planner.geodesy import GeodeticOrigin

mav = mp.mavlink
GF_NONE, GF_WARN, GF_HOLD, GF_RTL, GF_TERMINATE, GF_LAND = range(6)
DENSITY_SCALE_MAX = math.sqrt(1.225 / 0.7363)
"""calculateTrimThrottle scales the trim throttle by sqrt(rho0 / rho) (kg/m^3), at most as at 5000 m AMSL."""
WEIGHT_RATIO_LIMITS = (0.5, 2.0)
"""fw_pos_control's MIN_WEIGHT_RATIO / MAX_WEIGHT_RATIO for WEIGHT_GROSS / WEIGHT_BASE."""
GF_MODES = {GF_HOLD: NavMode.HOLD, GF_RTL: NavMode.RTL, GF_LAND: NavMode.LAND}
"""GF_ACTION values that switch mode (Warn only warns, Terminate stops the motor and the surfaces)."""


@dataclass
class Outputs:
    """Normalised actuator demand: torques in [-1, 1] (+ roll right, pitch up, yaw right), throttle 0..1."""

    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    throttle: float = 0.0

    def zero(self) -> None:
        """Motor off, surfaces neutral: disarmed, terminated, or on the ground."""
        self.roll = self.pitch = self.yaw = self.throttle = 0.0


@dataclass(slots=True)
class TecsCall:
    """The parameters fw_pos_control's tecs_update_pitch_throttle and its callers read, cached per parameter change
    (a ParamStore lookup per step each would cost more than TECS itself)."""

    psp_off: float
    p_lim_min: float
    p_lim_max: float
    thr_min: float
    thr_max: float
    thr_trim: float
    climb_sp: float
    sink_sp: float
    climb_max: float
    alt_tc: float
    land_alt_tc: float
    airspeed_min: float
    trim_below: float
    """Trim throttle per m/s below FW_AIRSPD_TRIM (FW_THR_ASPD_MIN's slope), 0 where unset."""
    trim_above: float
    airspeed_trim: float
    weight_scale: float
    """sqrt(WEIGHT_GROSS / WEIGHT_BASE) within the weight ratio limits, 1 where unset."""

    @classmethod
    def from_params(cls, p: ParamStore) -> TecsCall:
        trim, as_trim, as_min, as_max = p["FW_THR_TRIM"], p["FW_AIRSPD_TRIM"], p["FW_AIRSPD_MIN"], p["FW_AIRSPD_MAX"]
        below = above = 0.0
        if p["FW_THR_ASPD_MIN"] > 0.0 and as_trim != as_min:
            below = (trim - p["FW_THR_ASPD_MIN"]) / (as_trim - as_min)
        if p["FW_THR_ASPD_MAX"] > 0.0 and as_max != as_trim:
            above = (p["FW_THR_ASPD_MAX"] - trim) / (as_max - as_trim)
        weight = 1.0
        if p["WEIGHT_BASE"] > 0.0 and p["WEIGHT_GROSS"] > 0.0:
            weight = math.sqrt(clamp(p["WEIGHT_GROSS"] / p["WEIGHT_BASE"], *WEIGHT_RATIO_LIMITS))
        return cls(
            psp_off=math.radians(p["FW_PSP_OFF"]),
            p_lim_min=math.radians(p["FW_P_LIM_MIN"]),
            p_lim_max=math.radians(p["FW_P_LIM_MAX"]),
            thr_min=p["FW_THR_MIN"],
            thr_max=p["FW_THR_MAX"],
            thr_trim=trim,
            climb_sp=p["FW_T_CLMB_R_SP"],
            sink_sp=p["FW_T_SINK_R_SP"],
            climb_max=p["FW_T_CLMB_MAX"],
            alt_tc=p["FW_T_ALT_TC"],
            land_alt_tc=p["FW_LND_THRTC_SC"] * p["FW_T_ALT_TC"],
            airspeed_min=as_min,
            trim_below=below,
            trim_above=above,
            airspeed_trim=as_trim,
            weight_scale=weight,
        )

    def trim_throttle(self, thr_min: float, thr_max: float, cas_sp: float, eas2tas: float) -> float:
        """calculateTrimThrottle: FW_THR_TRIM mapped to the airspeed set-point through FW_THR_ASPD_MIN / _MAX (where
        set), scaled for the weight and by sqrt(rho0 / rho), the true over equivalent airspeed (PX4 has rho from
        the baro)."""
        trim = self.thr_trim
        if cas_sp < self.airspeed_trim:
            trim -= self.trim_below * (self.airspeed_trim - cas_sp)
        elif cas_sp > self.airspeed_trim:
            trim += self.trim_above * (cas_sp - self.airspeed_trim)
        density = clamp(eas2tas, 1.0, DENSITY_SCALE_MAX)
        return clamp(trim * self.weight_scale * density, thr_min, thr_max)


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
        self.notify = notify
        self.tecs = Tecs(params)
        self.tecs_call = TecsCall.from_params(params)
        self.att = AttitudeControl(params)
        self.npfg = Npfg(NpfgSettings.from_params(params))
        self.wind = WindEstimator(params)
        """The wind estimate NPFG flies with (EKF2's wind states): zero until the first airborne airspeed fusion."""
        self._params_version = params.version
        self.mode = NavMode.HOLD
        self.armed = False
        self.armed_t = 0.0
        """Sim time of the last arming (vehicle_status.armed_time)."""
        self.terminated = False
        self.origin: GeodeticOrigin | None = None
        self.home: tuple[float, float, float] | None = None
        self.home_forced = False
        self.ground_z: float | None = None
        self.landed = True
        self.land_detector = FixedwingLandDetector()
        self.failure_detector = FailureDetector(params)
        self.mission_raw: list[mp.Item] = []
        self.fence_raw: list[mp.Item] = []
        self.rally_raw: list[mp.Item] = []
        self.rally: list[tuple[float, float]] = []
        self.mission: list[NavItem] = []
        self.fence = Geofence()
        self.airspeed_sp = params["FW_AIRSPD_TRIM"]
        self.events: list[tuple[float, str]] = []
        self.out = Outputs()
        self.state = State()
        self.leg_start: tuple[float, float] = (0.0, 0.0)
        """Start of the line being flown (PX4's previous position setpoint), shared by the modes as PX4's
        triplet is: a mission resumed after Hold goes on along its leg."""
        self._last_t: float | None = None
        self._next_fence_check = 0.0
        self._breached = False
        self.fence_action: NavMode | None = None
        """GF_ACTION's mode after a breach, for the commander's failsafe to enter (`Failsafe.update`): PX4 delays a
        Return or Land by COM_FAIL_ACT_T in Hold there, as for every other failsafe."""
        self._has_flown = False  # since arming: only the first launch (or a flying start) is a takeoff
        self._was_in_air = False  # fw_pos_control's: TECS initialises once on leaving the ground
        self._touchdown_t: float | None = None
        self.launch = Launch(self)
        self.mission_mode = MissionMode(self, on_reached, on_current)
        self._takeoff = TakeoffMode(self)
        self._hold = HoldMode(self)
        self.modes: dict[NavMode, NavigatorMode] = {
            NavMode.TAKEOFF: self._takeoff,
            NavMode.HOLD: self._hold,
            NavMode.MISSION: self.mission_mode,
            NavMode.RTL: ReturnMode(self),
            NavMode.LAND: CircularLandMode(self),
        }
        """The modes flown, one object each (MANUAL is refused, so it has none)."""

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
            self.mission_mode.restart()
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
        return self.failure_detector.failure

    def arm(self, gcs_ok: bool) -> str | None:
        reason = self.prearm_ok(gcs_ok)
        if reason is not None:
            return reason
        if not self.armed:
            self.armed = True
            self._has_flown = not self.landed  # armed in the air (a flying start): no launch
            s = self.state
            self.armed_t = s.t
            if not self.home_forced:
                self.home = (s.x, s.y, s.z)
                self._convert_plans()
            self.att.reset()
            self.airspeed_sp = self.p["FW_AIRSPD_TRIM"]
            self.notify(SEV_INFO, "Armed by external command")
        return None

    def disarm(self, force: bool = False, by: str = "external command") -> str | None:
        """Disarm ("Disarmed by {reason}", as PX4's commander says it); in the air only when forced, else PX4's
        "Disarming denied: not landed" and the reason returned."""
        if not self.landed and not force:
            self.notify(SEV_CRITICAL, "Disarming denied: not landed")
            return "not landed"
        if self.armed:
            self.armed = False
            self.launch.line = None
            self.notify(SEV_INFO, f"Disarmed by {by}")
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
        self.modes[mode].on_activation()
        if mode != self.mode:
            self.mode = mode
            self.notify(SEV_INFO, f"{NAMES[mode]} mode{(' (' + reason + ')') if reason else ''}")
        return None

    def set_current(self, seq: int) -> bool:
        return self.mission_mode.set_current(seq)

    def hold_at(self, x: float, y: float, z: float, radius_m: float, clockwise: bool) -> None:
        """Circle (x, y) at height z: DO_REPOSITION's Hold at a given place."""
        self._hold.orbit = Orbit(x, y, z, radius_m, clockwise)

    def set_takeoff_altitude(self, z_enu: float) -> None:
        """NAV_TAKEOFF's altitude (ENU m) instead of MIS_TAKEOFF_ALT."""
        self._takeoff.target_z = z_enu

    def landed_state(self) -> int:
        """MAV_LANDED_STATE for EXTENDED_SYS_STATE, in PX4's order: on the ground, landing, taking off."""
        if self.landed:
            return mav.MAV_LANDED_STATE_ON_GROUND
        if self.modes[self.mode].landing():
            return mav.MAV_LANDED_STATE_LANDING
        if self.launch.active:
            return mav.MAV_LANDED_STATE_TAKEOFF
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
            self.tecs_call = TecsCall.from_params(self.p)
            self.att.configure(self.p)
            self.wind.configure(self.p)
            self.failure_detector.configure(self.p)
            self.npfg.settings = NpfgSettings.from_params(self.p)
            self.npfg.period_s = self.npfg.settings.period_s
        self.npfg.dt = dt
        if self.ground_z is None:
            self._first_state(s)
        self._update_landed(s, dt)
        self.wind.update(s, dt, not self.landed)
        self._detect_attitude_failure(s)
        if self.landed:
            self._was_in_air = False
        elif not self._was_in_air:  # update_in_air_states
            self._was_in_air = True
            self.tecs.initialize(s.t, s.z, s.vu, s.airspeed_cas, s.eas2tas)
        if s.t >= self._next_fence_check:
            self._next_fence_check = s.t + 0.5
            self._check_fence(s)
        out = self.out
        if not self.armed or self.terminated:
            out.zero()
            return out
        if (
            self.launch.line is None
            and not self._has_flown
            and self.mode in (NavMode.TAKEOFF, NavMode.MISSION)
            and not self.mission_mode.progress.done
        ):  # not gated on "landed": in wind above LNDFW_AIRSPD_MAX the parked aircraft is "in air" already
            self._has_flown = True
            self.launch.on_activation()
        elif self.landed and self.launch.line is None:
            out.zero()
            return out
        if self.launch.active:
            self.launch.on_active(s, dt)
        else:
            self.modes[self.mode].on_active(s, dt)
        return out

    def _first_state(self, s: State) -> None:
        """Ground level from the first state: where the aircraft sits, or for a flying start (the
        simulator's air start) the --home altitude if given, else the start height itself."""
        if s.airspeed > 0.8 * self.p["FW_AIRSPD_MIN"]:
            self.landed = False
            self._has_flown = True
            self.ground_z = self.home[2] if self.home_forced and self.home is not None else s.z
            self.notify(
                SEV_WARNING,
                "Flying start: ground level taken from home"
                if self.home_forced
                else "Flying start: ground level unknown, heights relative to start",
            )
        else:
            self.ground_z = s.z
        self._convert_plans()

    def _update_landed(self, s: State, dt: float) -> None:
        """Airborne once PX4's fixed-wing land detector says so (`land_detector`: filtered speeds, no height, so a
        GPS height wandering by metres on the runway reads as no flight; on a takeoff it trips during the ground
        roll, as PX4's does); landed again below 1 m, slow and level."""
        agl = s.z - (self.ground_z if self.ground_z is not None else s.z)
        gs = math.hypot(s.ve, s.vn)
        if self.armed:
            self.land_detector.update(s, dt)
        if self.landed:
            if self.armed and self.land_detector.flying(self.p):
                self.landed = False
        elif agl < 1.0 and gs < 3.0 and abs(s.vu) < 0.5 and not self.land_detector.flying(self.p):
            self.landed = True
            self.launch.line = None
            self._touchdown_t = s.t
            self.notify(SEV_INFO, "Landing detected")
            self.modes[self.mode].on_touchdown()
        if (
            self.landed
            and self.armed
            and self._touchdown_t is not None
            and self.launch.line is None
            and s.t - self._touchdown_t > self.p["COM_DISARM_LAND"]
        ):
            self._touchdown_t = None
            self.armed = False
            self.notify(SEV_INFO, "Disarmed by landing")

    def _detect_attitude_failure(self, s: State) -> None:
        """PX4's failure detector, in every mode this autopilot flies (each controls the attitude; Manual is
        refused); its health check says a new failure at once, as PX4's reporter says a changed result."""
        before = self.failure_detector.failure
        self.failure_detector.update(s.t, s.roll, s.pitch)
        failure = self.failure_detector.failure
        if failure is not None and failure != before:
            self.notify(SEV_CRITICAL, f"Preflight Fail: {failure}")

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
        self.notify(SEV_CRITICAL, "Preflight Fail: Geofence violation")  # PX4's health check says it so, in flight too
        if action in GF_MODES:
            self.fence_action = GF_MODES[action]
        elif action == GF_TERMINATE:
            self.terminated = True
            self.notify(SEV_CRITICAL, "Flight termination active")

    # ------------------------------------------------------------------ guidance, shared by the modes
    def fly(
        self,
        s: State,
        roll_sp: float,
        z_sp: float,
        cas_sp: float,
        dt: float,
        pitch_force: float | None = None,
        **tecs_options: Any,
    ) -> None:
        """Roll set-point (from `guide_*`), TECS → pitch and throttle (`update_tecs`, which takes and documents
        `tecs_options`), attitude loops → surfaces; pitch_force replaces TECS's pitch."""
        self.update_tecs(s, z_sp, cas_sp, **tecs_options)
        tecs = self.tecs
        pitch_sp = (tecs.pitch_setpoint if pitch_force is None else pitch_force) + self.tecs_call.psp_off
        out = self.out
        out.roll, out.pitch, out.yaw = self.att.update(s, roll_sp, pitch_sp, dt, integrate=not self.landed)
        out.throttle = min(tecs.throttle_setpoint, 1.0)

    def update_tecs(
        self,
        s: State,
        z_sp: float,
        cas_sp: float,
        pitch_min: float | None = None,
        thr_force: float | None = None,
        pitch_max: float | None = None,
        takeoff: bool = False,
        landing_sink: float | None = None,
        underspeed: bool = True,
        height_rate: float | None = None,
    ) -> None:
        """fw_pos_control's tecs_update_pitch_throttle. `cas_sp` is a calibrated airspeed, as PX4's airspeed
        set-points are; pitch_min / pitch_max (rad) replace FW_P_LIM_MIN / _MAX; thr_force pins TECS's throttle
        limits (PX4's glide and flare do so). A takeoff climbs at FW_T_CLMB_MAX and detects underspeed below the
        takeoff airspeed; a landing (landing_sink: its desired maximum sink rate) tightens the altitude loop by
        FW_LND_THRTC_SC and detects underspeed below the landing airspeed; `underspeed` False: none (the flare).
        `height_rate` (m/s, up positive) is flown instead of z_sp (TECS's hgt_rate_sp)."""
        c, tecs = self.tecs_call, self.tecs
        lo = c.p_lim_min if pitch_min is None else pitch_min
        hi = c.p_lim_max if pitch_max is None else pitch_max
        thr_min, thr_max = (c.thr_min, c.thr_max) if thr_force is None else (thr_force, thr_force)
        climb, sink, alt_tc, eas_min = c.climb_sp, c.sink_sp, c.alt_tc, c.airspeed_min
        if takeoff:
            climb = c.climb_max
            eas_min = min(eas_min, self.takeoff_airspeed())
        elif landing_sink is not None:
            sink, alt_tc = landing_sink, c.land_alt_tc
            eas_min = min(eas_min, landing_airspeed(self.p))
        tecs.set_altitude_error_time_constant(alt_tc)
        tecs.eas_min = eas_min
        tecs.detect_underspeed_enabled = underspeed
        tecs.control.load_factor = 1.0 / math.cos(s.roll)  # vehicle_attitude_poll's, from the roll flown
        tecs.update(s.t, s.z, z_sp, cas_sp, s.airspeed_cas, s.eas2tas, thr_min, thr_max, c.thr_trim,
                    c.trim_throttle(thr_min, thr_max, cas_sp, s.eas2tas), lo - c.psp_off, hi - c.psp_off, climb,
                    sink, s.vu, math.nan if height_rate is None else height_rate, landed=self.landed)

    def takeoff_airspeed(self) -> float:
        """PX4's takeoff airspeed (calibrated): FW_TKO_AIRSPD, or FW_AIRSPD_MIN where it is unset (≤ 0)."""
        return self.p["FW_TKO_AIRSPD"] if self.p["FW_TKO_AIRSPD"] > 0 else self.p["FW_AIRSPD_MIN"]

    def roll_near_ground(self, roll_sp: float, s: State, ground_z: float) -> float:
        """The roll set-point limited to the wing-tip strike angle, about 2 h / FW_WING_SPAN with h the height of
        the wing above the ground less FW_WING_HEIGHT (constrainRollNearGround: PX4's takeoffs and landings)."""
        h = max(s.z - (ground_z + self.p["FW_WING_HEIGHT"]), 0.0)
        limit = 2.0 * h / self.p["FW_WING_SPAN"]
        return clamp(roll_sp, -limit, limit)

    def _guide(self, s: State, cas_sp: float, navigate: Callable[..., None], *where) -> tuple[float, float]:
        """One NPFG call as fw_pos_control makes it: its nominal and maximum airspeeds set (true, from the calibrated
        `cas_sp` and FW_AIRSPD_MAX), `navigate(*where)`, then (roll set-point, the calibrated airspeed NPFG asks
        for: raised only in excess wind)."""
        e2t = s.eas2tas
        self.npfg.airspeed_nom = cas_sp * e2t
        self.npfg.airspeed_max = self.p["FW_AIRSPD_MAX"] * e2t
        navigate(*where)
        return self.npfg.roll_setpoint, self.npfg.airspeed_ref / e2t

    def guide_waypoints(self, s: State, ax: float, ay: float, bx: float, by: float,
                        cas_sp: float) -> tuple[float, float]:
        """(roll set-point, calibrated airspeed) along the leg (ax, ay) → (bx, by): PX4's navigateWaypoints."""
        return self._guide(s, cas_sp, self.npfg.navigate_waypoints, (ay, ax), (by, bx), (s.y, s.x), (s.vn, s.ve),
                           self.wind.wind_ne)

    def guide_line(self, s: State, ax: float, ay: float, bx: float, by: float,
                   cas_sp: float) -> tuple[float, float]:
        """(roll set-point, calibrated airspeed) along the infinite line through A towards B: navigateLine."""
        return self._guide(s, cas_sp, self.npfg.navigate_line, (ay, ax), (by, bx), (s.y, s.x), (s.vn, s.ve),
                           self.wind.wind_ne)

    def guide_loiter(self, s: State, cx: float, cy: float, radius: float, cw: bool,
                     cas_sp: float) -> tuple[float, float]:
        """(roll set-point, calibrated airspeed) round the circle at (cx, cy): navigateLoiter."""
        return self._guide(s, cas_sp, self.npfg.navigate_loiter, (cy, cx), (s.y, s.x), radius, not cw,
                           (s.vn, s.ve), self.wind.wind_ne)

    def fly_line(self, s: State, ax: float, ay: float, bx: float, by: float, z_sp: float, dt: float,
                 cas_sp: float | None = None) -> None:
        """Along the leg from (ax, ay) to (bx, by) at height z_sp and `cas_sp` (default: the airspeed set-point)."""
        roll_sp, cas = self.guide_waypoints(s, ax, ay, bx, by, self.airspeed_sp if cas_sp is None else cas_sp)
        self.fly(s, roll_sp, z_sp, cas, dt)

    def fly_circle(
        self, s: State, cx: float, cy: float, radius: float, cw: bool, z_sp: float, dt: float
    ) -> None:
        """Round the circle at (cx, cy) at height z_sp and the airspeed set-point."""
        roll_sp, cas = self.guide_loiter(s, cx, cy, radius, cw, self.airspeed_sp)
        self.fly(s, roll_sp, z_sp, cas, dt)
