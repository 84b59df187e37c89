"""The embedded autopilot as a MAVLink vehicle: simulator link in, PX4-compatible GCS link out.

One thread, one `select` loop. Each HIL_SENSOR from the simulator is one control step on the sim
clock, answered at once with HIL_ACTUATOR_CONTROLS; telemetry streams are scheduled on the same sim
clock. When the simulator is silent (not started, paused, gone) the vehicle falls back to the wall
clock so that ground stations still get heartbeats and answers, and HEARTBEAT is never slower than
1 Hz wall so MAVSDK does not time the vehicle out.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import select
import socket
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot import mission as mp
from harness.autopilot.battery import SitlBattery
from harness.autopilot.control import State
from harness.autopilot.failsafe import Failsafe
from harness.autopilot.feasibility import RangeNotices, Situation, check_mission
from harness.autopilot.linkpoll import LinkPoll
from harness.autopilot.modes import (
    NAMES,
    NAV_STATE_NAMES,
    MainMode,
    NavMode,
    custom_mode,
    from_px4,
    split_custom_mode,
)
from harness.autopilot.navigator import Navigator
from harness.autopilot.params import (
    MAV_PARAM_TYPE_INT32,
    MAV_PARAM_TYPE_REAL32,
    ParamStore,
    decode_wire,
    encode_wire,
)
from harness.autopilot.sensorfail import (
    AIRSPEED_FAILED_TEXT,
    AIRSPEED_INVALID_TEXT,
    AIRSPEED_TIMEOUT_S,
    FAILOVER_REPEAT_S,
    HEALTH_TEXT_S,
    SENSOR_TIMEOUT_S,
    TIMEOUT_TEXTS,
    SensorFailures,
    dead_reckoning_eph_m,
)
from harness.autopilot.simlink import HilGps, SimLink, state_from_hil

GCS_BASE_PORT = 14540
QGC_PORT = 14550
MAX_INSTANCE = 100
"""The highest instance N the embedded autopilot takes (`--instance`); campaigns count down from it."""
FLIGHT_SW_VERSION = (1 << 24) | (14 << 16) | (0 << 8) | 255  # reports as PX4 v1.14.0 (release)
CAPABILITIES = (
    mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | mavlink.MAV_PROTOCOL_CAPABILITY_FLIGHT_TERMINATION
    | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
)
SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_DIFFERENTIAL_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_AHRS
)
PREARM = mavlink.MAV_SYS_STATUS_PREARM_CHECK
# Default stream intervals in sim seconds (SET_MESSAGE_INTERVAL changes them).
DEFAULT_INTERVALS_S = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 0.2,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 0.2,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 0.25,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1.0,
    mavlink.MAVLINK_MSG_ID_ALTITUDE: 1.0,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 2.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1.0,
}
STATE_WAIT_S = 0.2  # wall seconds to wait for a step's HIL_STATE_QUATERNION after its HIL_SENSOR
HOUSEKEEPING_S = 0.01
SIM_IDLE_S = 0.5  # wall seconds without HIL_SENSOR before the wall-clock fallback takes over
STATUSTEXT_CHUNK = 50
"""Bytes of text in one STATUSTEXT."""
MAX_PEERS = 8  # the two fixed destinations plus ground stations that wrote to us from other ports
GCS_LOST_S = 5.0  # wall seconds since the last GCS heartbeat before arming is refused
DL_LOSS_WALL_S = 3.0
"""The datalink failsafe also needs this much wall-clock silence: MAVSDK's heartbeat runs at 1 Hz of wall time,
so a simulation at 10× real time would otherwise lose a ground station that is there."""
FORCE_MAGIC = 21196


@dataclass(frozen=True)
class CommandArgs:
    """A command's parameters: param1..3, and where it points (COMMAND_INT's x, y, z or COMMAND_LONG's
    param5..7) as lat_deg, lon_deg, alt_m."""

    p1: float
    p2: float
    p3: float
    lat: float
    lon: float
    alt: float


def needs_state(build: Callable) -> Callable:
    """A stream that says nothing before the first valid state from the simulator."""

    @functools.wraps(build)
    def built_if_valid(vehicle: Vehicle, t: float):
        return build(vehicle, t) if vehicle.nav.state.valid else None

    return built_if_valid


def boot_ms(t: float) -> int:
    """time_boot_ms of vehicle time t."""
    return int(t * 1000) & 0xFFFFFFFF


def heading_deg(s: State) -> float:
    """Compass heading (0 = north, clockwise) of the ENU heading, 0..360."""
    return math.degrees(0.5 * math.pi - s.heading) % 360.0


class Vehicle:
    """PX4-compatible MAVLink vehicle for one SITL instance (sysid 1 + instance, compid 1)."""

    def __init__(
        self,
        instance: int,
        params: ParamStore,
        home: tuple[float, float, float] | None = None,
        verbose: bool = False,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.instance = instance
        self.sysid = 1 + instance
        self.compid = mavlink.MAV_COMP_ID_AUTOPILOT1
        self.params = params
        self.verbose = verbose
        self._wall = wall_clock
        self.parent_pid: int | None = None
        """The process that started this one (`--parent-pid`): once it is gone, stop. None: not watched."""
        self._next_parent_check_wall = 0.0
        self._mav = mavlink.MAVLink(None, srcSystem=self.sysid, srcComponent=self.compid)
        self._mav.robust_parsing = True
        self.gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.gcs.bind(("0.0.0.0", 0))
        self.gcs.setblocking(False)
        self.peers: list[tuple[str, int]] = [("127.0.0.1", GCS_BASE_PORT + instance), ("127.0.0.1", QGC_PORT)]
        self.sim = SimLink(instance, self.sysid)
        self._link_poll = LinkPoll()
        self.nav = Navigator(params, self._statustext, self._item_reached, self._mission_current)
        self.failsafe = Failsafe(params, self._statustext)
        self._gcs_heard_t: float | None = None
        self._mode_reject_text_t = -math.inf
        self._gcs_heard_wall = -1e9
        """Sim time anything last came from a ground station: the datalink failsafe's clock. PX4 counts GCS
        heartbeats, but MAVSDK sends those on the wall clock, which may be many sim seconds apart; the harness's
        ground station talks to the vehicle every tick of sim time."""
        self.missions = mp.MissionServer(self._send, self._on_plan, wall_clock)
        self._statustext_id = 0
        self._range_notices = RangeNotices()
        if home is not None:
            self.nav.set_home_geodetic(*home)
        self.intervals = dict(DEFAULT_INTERVALS_S)
        self._due: dict[int, float] = {}
        self._streams_t = 0.0
        self._next_stream_t = 0.0
        self._sim_t = 0.0
        self._sim_wall = -1e9
        self._last_hb_wall = -1e9
        self._last_gcs_hb_wall = -1e9
        self._next_connect_wall = 0.0
        self._next_housekeeping_wall = 0.0
        self._gps: HilGps | None = None
        self._truth_geo: tuple[float, float, float] | None = None
        self._gps_error = (0.0, 0.0, 0.0)
        """GPS fix minus truth (lat_deg, lon_deg, alt_m) at the last fix: PX4's EKF position follows the GPS,
        slow wander and all, so the embedded autopilot navigates on truth plus this error, not on truth alone."""
        self.sensor_failures = SensorFailures()
        """What MAV_CMD_INJECT_FAILURE switched off: those sensor messages from the simulator are not taken."""
        self._gps_lost_t: float | None = None
        """Sim time the GPS failed at: from then on the position is dead-reckoned (on the last fix's error)."""
        self._airspeed_lost_t: float | None = None
        """Sim time the airspeed sensor failed at: AIRSPEED_TIMEOUT_S later the airspeed-less TECS flies."""
        self._timeouts: dict[str, float] = {}
        """Baro or mag off → sim time of its next failover text."""
        self._health_due: dict[str, float | None] = {}
        """Baro or mag off → sim time of the health check's text (None: said)."""
        self._boot_wall = wall_clock()
        self._q = (1.0, 0.0, 0.0, 0.0)
        self.battery = SitlBattery(params)
        """PX4 SITL's simulated pack and PX4's estimate of it: a battery fault is injected through its
        SIM_BAT_DRAIN and SIM_BAT_MIN_PCT, as into PX4 SITL."""
        self._expect_state = False
        self.steps = 0
        self.running = True

    # ------------------------------------------------------------------ clocks and sending
    def now(self) -> float:
        """Vehicle time: the sim clock while the simulator steps, else sim time carried on by wall time."""
        wall = self._wall()
        if wall - self._sim_wall <= SIM_IDLE_S:
            return self._sim_t
        return self._sim_t + (wall - max(self._sim_wall, self._boot_wall))

    def _send(self, *msgs) -> None:
        """`msgs` in one datagram to each ground station (several frames to a datagram, as PX4's mavlink module
        sends them): one `sendto` per peer, not one per message."""
        buf = b"".join(msg.pack(self._mav) for msg in msgs)
        for peer in self.peers:
            with contextlib.suppress(OSError):
                self.gcs.sendto(buf, peer)

    def _statustext(self, severity: int, text: str) -> None:
        if self.verbose:
            print(f"[{self.now():9.2f}] {text}", file=sys.stderr)
        self._send(*statustext_chunks(severity, text, self._statustext_id))
        self._statustext_id = (self._statustext_id + 1) % 65536

    def _console_warning(self, text: str) -> None:
        """What PX4 prints as WARN on its console only (the autopilot's log beside a harness flight)."""
        print(f"WARN  [navigator] {text}", file=sys.stderr, flush=True)

    def _item_reached(self, seq: int) -> None:
        self._send(mavlink.MAVLink_mission_item_reached_message(seq))

    def _mission_current(self, seq: int) -> None:
        self._send_stream(mavlink.MAVLINK_MSG_ID_MISSION_CURRENT)

    def gcs_ok(self) -> bool:
        return self._wall() - self._last_gcs_hb_wall <= GCS_LOST_S

    # ------------------------------------------------------------------ main loop
    def run(self) -> None:
        """Serve both links until `running` is cleared (or KeyboardInterrupt reaches the caller)."""
        try:
            while self.running:
                wall = self._wall()
                if not self.sim.connected and wall >= self._next_connect_wall:
                    self._next_connect_wall = wall + 0.5
                    self.sim.try_connect()
                    if self.sim.connected:
                        self._link_poll = LinkPoll()  # a new simulator: no backoff carried over from the last
                if self.sim.connected:
                    ready = (self._link_poll.ready(self.sim.sock, [self.gcs])
                             or select_readable([self.gcs, self.sim.sock], 0.05))
                else:
                    ready = select_readable([self.gcs], 0.05)
                if self.sim.connected and self.sim.sock in ready:
                    self._on_sim(self._receive_step())
                if self.gcs in ready:
                    self._on_gcs()
                self._housekeeping()
        finally:
            self.close()

    def close(self) -> None:
        self.sim.close()
        self.gcs.close()

    def _housekeeping(self) -> None:
        """Wall-clock duties (every HOUSEKEEPING_S at most, not every step): mission-protocol retries,
        fallback streams, the 1 Hz heartbeat guard."""
        wall = self._wall()
        if wall < self._next_housekeeping_wall:
            return
        self._next_housekeeping_wall = wall + HOUSEKEEPING_S
        self.missions.poll()
        if wall - self._sim_wall > SIM_IDLE_S:
            self._streams(self.now())
        if wall - self._last_hb_wall >= 1.0:
            self._send_stream(mavlink.MAVLINK_MSG_ID_HEARTBEAT)
        if self.parent_pid is not None and wall >= self._next_parent_check_wall:
            self._next_parent_check_wall = wall + 1.0
            if os.getppid() != self.parent_pid:
                # The process that started it is gone (killed mid-start, before it could stop us): a stale
                # autopilot would answer the next flight on this instance's ports.
                print("autopilot: the process that started it is gone, stopping", file=sys.stderr, flush=True)
                self.running = False

    # ------------------------------------------------------------------ simulator side
    def _receive_step(self) -> list[tuple]:
        """One step's messages. Once the simulator is known to follow HIL_SENSOR with
        HIL_STATE_QUATERNION, wait (STATE_WAIT_S at most) for the state of the same time stamp, so
        every step is controlled with its own state whatever the socket timing: deterministic."""
        msgs = self.sim.receive()
        while self._expect_state and self.sim.connected:
            sensor_t = max((v for k, v in msgs if k == "HIL_SENSOR"), default=None)
            state_t = max((v[0] for k, v in msgs if k == "HIL_STATE_QUATERNION"), default=-1)
            if sensor_t is None or state_t >= sensor_t or not select_readable([self.sim.sock], STATE_WAIT_S):
                break
            msgs += self.sim.receive()
        return msgs

    def _on_sim(self, msgs: list[tuple]) -> None:
        nav = self.nav
        sensors = []
        for kind, value in msgs:
            if kind == "HIL_SENSOR":
                sensors.append(value)
            elif kind == "HIL_STATE_QUATERNION":
                if nav.origin is None:
                    nav.set_origin(value[8] * 1e-7, value[9] * 1e-7, value[10] * 1e-3)
                state_from_hil(value, nav.origin, nav.state, self._gps_error)
                self._truth_geo = (value[8] * 1e-7, value[9] * 1e-7, value[10] * 1e-3)
                self._q = value[1:5]
                self._expect_state = True
            elif kind == "HIL_GPS" and not self.sensor_failures.gps_off:
                self._gps = value
                if self._truth_geo is not None:
                    lat, lon, alt = self._truth_geo
                    self._gps_error = (value.lat * 1e-7 - lat, value.lon * 1e-7 - lon, value.alt * 1e-3 - alt)
        for time_usec in sensors:
            t = time_usec * 1e-6
            nav.state.t = t
            self._sim_t = t
            self._sim_wall = self._wall()
            self._airspeed_check(t)
            self._sensor_timeouts(t)
            eph = dead_reckoning_eph_m(t - self._gps_lost_t) if self._gps_lost_t is not None else None
            self.failsafe.update(t, self._gcs_quiet_s(t), nav, self.battery.warning_charge, eph)
            out = nav.step(nav.state) if nav.state.valid else nav.out
            self.sim.send_controls(time_usec, out, nav.armed and not nav.terminated)
            self.steps += 1
            self.battery.update(t, nav.armed, out.throttle if nav.armed else 0.0)
            self._streams(t)

    def _airspeed_check(self, t: float) -> None:
        """PX4's airspeed selector: AIRSPEED_TIMEOUT_S without a measurement and the airspeed is invalid for good;
        the controllers then take FW_AIRSPD_TRIM as the airspeed (fw_att_control's best guess) and TECS flies
        without it."""
        nav = self.nav
        lost = self._airspeed_lost_t
        if lost is not None and nav.tecs.airspeed_enabled and t - lost >= AIRSPEED_TIMEOUT_S:
            nav.tecs.airspeed_enabled = False
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, AIRSPEED_FAILED_TEXT)
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, AIRSPEED_INVALID_TEXT)
        if not nav.tecs.airspeed_enabled:
            nav.state.airspeed = nav.state.airspeed_cas = self.params["FW_AIRSPD_TRIM"]

    def _sensor_timeouts(self, t: float) -> None:
        """A baro or mag that sends nothing: PX4's voter says it failed SENSOR_TIMEOUT_S later and again every
        FAILOVER_REPEAT_S, the health check once at HEALTH_TEXT_S; nothing else (height and heading come from the
        simulator's state here, from GPS and the EKF in PX4)."""
        for name, due in self._timeouts.items():
            failover, health = TIMEOUT_TEXTS[name]
            if t >= due:
                self._statustext(mavlink.MAV_SEVERITY_EMERGENCY, failover)
                self._timeouts[name] = t + FAILOVER_REPEAT_S
            health_due = self._health_due[name]
            if health_due is not None and t >= health_due:
                self._statustext(mavlink.MAV_SEVERITY_CRITICAL, health)
                self._health_due[name] = None

    def _gcs_quiet_s(self, t: float) -> float | None:
        """Sim seconds the ground station has been silent, counted only once it is also DL_LOSS_WALL_S silent in
        wall time (0 before); None if it was never heard."""
        if self._gcs_heard_t is None:
            return None
        return t - self._gcs_heard_t if self._wall() - self._gcs_heard_wall >= DL_LOSS_WALL_S else 0.0

    # ------------------------------------------------------------------ telemetry
    def _streams(self, t: float) -> None:
        """Send every stream that is due at vehicle time t, together; one comparison when none is (most steps)."""
        if self._streams_t <= t < self._next_stream_t:
            self._streams_t = t
            return
        if t < self._streams_t:  # the clock went back (simulator restarted, wall fallback ended)
            self._due.clear()
        self._streams_t = t
        due = self._due
        msgs = []
        for msg_id, interval in self.intervals.items():
            if interval > 0 and t >= due.get(msg_id, 0.0):
                due[msg_id] = t + interval
                msg = self._build(msg_id)
                if msg is not None:
                    msgs.append(msg)
        self._next_stream_t = min(due.values(), default=math.inf)
        if msgs:
            self._send(*msgs)
            if any(msg.get_msgId() == mavlink.MAVLINK_MSG_ID_HEARTBEAT for msg in msgs):
                self._last_hb_wall = self._wall()

    def _send_stream(self, msg_id: int) -> None:
        msg = self._build(msg_id)
        if msg is not None:
            self._send(msg)
            if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
                self._last_hb_wall = self._wall()

    def _build(self, msg_id: int):
        """The stream message msg_id as of now, or None (no builder, or no state yet for a state stream)."""
        builder = self.BUILDERS.get(msg_id)
        return builder(self, self.now()) if builder is not None else None

    def _heartbeat(self, t: float):
        nav = self.nav
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if nav.mode != NavMode.MANUAL:
            base |= (
                mavlink.MAV_MODE_FLAG_AUTO_ENABLED
                | mavlink.MAV_MODE_FLAG_GUIDED_ENABLED
                | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
            )
        if nav.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        status = mavlink.MAV_STATE_ACTIVE if nav.armed else mavlink.MAV_STATE_STANDBY
        if nav.terminated:
            status = mavlink.MAV_STATE_FLIGHT_TERMINATION
        return mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_FIXED_WING, mavlink.MAV_AUTOPILOT_PX4, base, custom_mode(nav.mode), status, 3
        )

    def _sys_status(self, t: float):
        sim_ok = self.nav.state.valid and self._wall() - self._sim_wall <= SIM_IDLE_S
        health = SENSORS if sim_ok else 0
        if self.nav.prearm_ok(self.gcs_ok()) is None:
            health |= PREARM
        mv, ca, rem = self.battery.sys_status_fields()
        return mavlink.MAVLink_sys_status_message(
            SENSORS | PREARM, SENSORS | PREARM, health, 0, mv, ca, rem, 0, 0, 0, 0, 0, 0
        )

    def _extended_sys_state(self, t: float):
        return mavlink.MAVLink_extended_sys_state_message(mavlink.MAV_VTOL_STATE_UNDEFINED, self.nav.landed_state())

    def _mission_current(self, t: float):
        nav, prog = self.nav, self.nav.mission_mode.progress
        total = len(nav.mission)
        if total == 0:
            state = mavlink.MISSION_STATE_NO_MISSION
        elif prog.done or prog.last_item_reached:
            state = mavlink.MISSION_STATE_COMPLETE
        elif nav.mode == NavMode.MISSION and nav.armed:
            state = mavlink.MISSION_STATE_ACTIVE
        elif prog.cur > 0:
            state = mavlink.MISSION_STATE_PAUSED
        else:
            state = mavlink.MISSION_STATE_NOT_STARTED
        return mavlink.MAVLink_mission_current_message(
            min(prog.cur, max(total - 1, 0)), total, state, 1 if nav.mode == NavMode.MISSION else 2
        )

    def _home_position(self, t: float):
        nav = self.nav
        if nav.home is None or nav.origin is None:
            return None
        hx, hy, hz = nav.home
        lat, lon, alt = nav.origin.point_to_geodetic(hx, hy, hz)
        return mavlink.MAVLink_home_position_message(
            round(lat * 1e7),
            round(lon * 1e7),
            round(alt * 1000),
            hy,
            hx,
            -hz,
            [1.0, 0.0, 0.0, 0.0],
            0.0,
            0.0,
            0.0,
            int(t * 1e6),
        )

    def _battery_status(self, t: float):
        return self.battery.battery_status()

    def _home_z(self) -> float:
        nav = self.nav
        return nav.home[2] if nav.home is not None else (nav.ground_z or nav.state.z)

    @needs_state
    def _global_position_int(self, t: float):
        s = self.nav.state
        return mavlink.MAVLink_global_position_int_message(
            boot_ms(t),
            round(s.lat_deg * 1e7),
            round(s.lon_deg * 1e7),
            round(s.alt_m * 1000),
            round((s.z - self._home_z()) * 1000),
            round(s.vn * 100),
            round(s.ve * 100),
            round(-s.vu * 100),
            round(heading_deg(s) * 100) % 36000,
        )

    @needs_state
    def _local_position_ned(self, t: float):
        s = self.nav.state
        return mavlink.MAVLink_local_position_ned_message(boot_ms(t), s.y, s.x, -s.z, s.vn, s.ve, -s.vu)

    @needs_state
    def _attitude(self, t: float):
        s = self.nav.state
        yaw_ned = 0.5 * math.pi - s.heading
        return mavlink.MAVLink_attitude_message(
            boot_ms(t), s.roll, s.pitch, (yaw_ned + math.pi) % (2 * math.pi) - math.pi, s.p, s.q, s.r
        )

    @needs_state
    def _attitude_quaternion(self, t: float):
        s = self.nav.state
        w, x, y, z = self._q
        return mavlink.MAVLink_attitude_quaternion_message(boot_ms(t), w, x, y, z, s.p, s.q, s.r)

    @needs_state
    def _vfr_hud(self, t: float):
        s = self.nav.state
        return mavlink.MAVLink_vfr_hud_message(
            s.airspeed_cas,
            math.hypot(s.ve, s.vn),
            round(heading_deg(s)) % 360,
            round(self.nav.out.throttle * 100),
            s.alt_m,
            s.vu,
        )

    @needs_state
    def _gps_raw_int(self, t: float):
        """The simulator's last HIL_GPS as it came, or a 3D fix at the state's position before the first; nothing
        while the GPS is failed (PX4 sends GPS_RAW_INT only when a GPS report comes in)."""
        if self.sensor_failures.gps_off:
            return None
        g = self._gps
        if g is not None:
            return mavlink.MAVLink_gps_raw_int_message(
                g.time_usec,
                g.fix_type,
                g.lat,
                g.lon,
                g.alt,
                g.eph,
                g.epv,
                g.vel,
                g.cog,
                g.satellites_visible,
            )
        s = self.nav.state
        return mavlink.MAVLink_gps_raw_int_message(
            int(t * 1e6),
            mavlink.GPS_FIX_TYPE_3D_FIX,
            round(s.lat_deg * 1e7),
            round(s.lon_deg * 1e7),
            round(s.alt_m * 1000),
            100,
            100,
            round(math.hypot(s.ve, s.vn) * 100),
            65535,
            10,
        )

    @needs_state
    def _altitude(self, t: float):
        s = self.nav.state
        return mavlink.MAVLink_altitude_message(
            int(t * 1e6), s.alt_m, s.alt_m, s.z, s.z - self._home_z(), math.nan, -1.0
        )

    BUILDERS: ClassVar[dict[int, Callable[[Vehicle, float], object]]] = {
        mavlink.MAVLINK_MSG_ID_HEARTBEAT: _heartbeat,
        mavlink.MAVLINK_MSG_ID_SYS_STATUS: _sys_status,
        mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: _extended_sys_state,
        mavlink.MAVLINK_MSG_ID_MISSION_CURRENT: _mission_current,
        mavlink.MAVLINK_MSG_ID_HOME_POSITION: _home_position,
        mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: _battery_status,
        mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: _global_position_int,
        mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: _local_position_ned,
        mavlink.MAVLINK_MSG_ID_ATTITUDE: _attitude,
        mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: _attitude_quaternion,
        mavlink.MAVLINK_MSG_ID_VFR_HUD: _vfr_hud,
        mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: _gps_raw_int,
        mavlink.MAVLINK_MSG_ID_ALTITUDE: _altitude,
    }
    """Telemetry: message id → builder (how often each is sent: DEFAULT_INTERVALS_S and SET_MESSAGE_INTERVAL)."""

    # ------------------------------------------------------------------ ground-station side
    def _on_gcs(self) -> None:
        while True:
            try:
                data, addr = self.gcs.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            self._gcs_heard_t = self._sim_t
            self._gcs_heard_wall = self._wall()
            if addr not in self.peers and len(self.peers) < MAX_PEERS:
                self.peers.append(addr)
            self._reset_parser()
            for msg in self._mav.parse_buffer(data) or []:
                self._handle_gcs(msg)

    def _on_plan(self, mission_type: int, items: list[mp.Item]) -> None:
        self.nav.set_plan(mission_type, items)
        if mission_type == mp.MISSION and items:
            self._check_new_mission()

    def _check_new_mission(self) -> None:
        """PX4's feasibility check of a mission just stored and acknowledged (`feasibility.check_mission`); a mission
        it fails is dropped, as PX4's MissionBase::resetMission drops it: a download then has no items."""
        nav = self.nav
        position = home = None
        if nav.origin is not None:
            s = nav.state
            if s.valid:
                position = nav.origin.point_to_geodetic(s.x, s.y, s.z)[:2]
            if nav.home is not None or s.valid:  # PX4 sets home at the first position, before arming
                home = nav.origin.point_to_geodetic(*(nav.home if nav.home is not None else (s.x, s.y, s.z)))
        at = Situation(home, position, nav.landed, nav.fence, nav.origin)
        if not check_mission(self.missions.plans[mp.MISSION], at, self.params, self.now(), self._range_notices,
                             self._statustext, self._console_warning):
            self.missions.plans[mp.MISSION] = []
            nav.set_plan(mp.MISSION, [])

    def _reset_parser(self) -> None:
        """A datagram holds whole packets, so a truncated one must not swallow the next datagram."""
        mav = self._mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    def _for_me(self, msg) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid)

    def _handle_gcs(self, msg) -> None:
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                heard_before = self.gcs_ok()
                self._last_gcs_hb_wall = self._wall()
                if not heard_before:
                    # The ground-station pre-arm check has just passed: said at once, as PX4's arming-check
                    # events are, rather than at the next SYS_STATUS (a second later; the clock may be held).
                    self._send_stream(mavlink.MAVLINK_MSG_ID_SYS_STATUS)
            return
        if kind == "BAD_DATA" or not self._for_me(msg):
            return
        if kind.startswith("MISSION_") and kind != "MISSION_SET_CURRENT":
            self.missions.handle(msg)
        elif kind == "MISSION_SET_CURRENT":
            if not self.nav.set_current(msg.seq):
                self._statustext(mavlink.MAV_SEVERITY_WARNING, f"Mission item {msg.seq} does not exist")
        elif kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._command(msg)
        elif kind == "SET_MODE":  # PX4's mavlink_receiver makes it a DO_SET_MODE command: refused the same way
            mode = from_px4(*split_custom_mode(msg.custom_mode))
            if mode is not None:
                self._refused_mode(msg, mode, self.nav.set_mode(mode), announce_only_to_gcs=True)
        elif kind == "PARAM_REQUEST_LIST":
            for i in range(len(self.params)):
                self._param_value(i)
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id
            if msg.param_index >= 0 and msg.param_index < len(self.params):
                self._param_value(msg.param_index)
            elif name in self.params:
                self._param_value(self.params.index(name))
        elif kind == "PARAM_SET":
            self._param_set(msg)
        elif kind == "TIMESYNC" and msg.tc1 == 0:
            self._send(mavlink.MAVLink_timesync_message(int(self.now() * 1e9), msg.ts1))

    def _param_value(self, index: int) -> None:
        name, value, ptype = self.params.entry(index)
        self._send(
            mavlink.MAVLink_param_value_message(
                name.encode(), encode_wire(value, ptype), ptype, len(self.params), index
            )
        )

    def _param_set(self, msg) -> None:
        name = msg.param_id
        if name not in self.params:
            self._statustext(mavlink.MAV_SEVERITY_WARNING, f"Unknown parameter {name}")
            return
        if msg.param_type == MAV_PARAM_TYPE_REAL32:
            value = msg.param_value
        else:
            value = decode_wire(msg.param_value, MAV_PARAM_TYPE_INT32)
        self.params.set(name, value)
        self._param_value(self.params.index(name))

    # ------------------------------------------------------------------ commands
    def _ack(self, msg, result: int) -> None:
        self._send(
            mavlink.MAVLink_command_ack_message(
                msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
            )
        )

    def _command(self, msg) -> None:
        """COMMAND_LONG / COMMAND_INT through the table COMMANDS; every command is acked, unknown ones UNSUPPORTED."""
        handler = self.COMMANDS.get(msg.command)
        if handler is None:
            self._ack(msg, mavlink.MAV_RESULT_UNSUPPORTED)
            return
        if msg.get_type() == "COMMAND_INT":
            lat, lon, alt = msg.x * 1e-7, msg.y * 1e-7, msg.z
        else:
            lat, lon, alt = msg.param5, msg.param6, msg.param7
        handler(self, msg, CommandArgs(msg.param1, msg.param2, msg.param3, lat, lon, alt))

    def _arm(self) -> str | None:
        """Arm; the reason it is refused, None once armed. Refused silently, as PX4's commander refuses a failed
        health check (its checks announce a failure when it appears, "Preflight Fail: …")."""
        return self.nav.arm(self.gcs_ok())

    def _arm_disarm(self, msg, a: CommandArgs) -> None:
        """PX4's answer either way it is refused: TEMPORARILY_REJECTED (Commander::handle_command)."""
        reason = self._arm() if a.p1 >= 0.5 else self.nav.disarm(force=round(a.p2) == FORCE_MAGIC)
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED if reason is None else mavlink.MAV_RESULT_TEMPORARILY_REJECTED)

    def _do_set_mode(self, msg, a: CommandArgs) -> None:
        mode = from_px4(round(a.p2), round(a.p3)) if round(a.p1) & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED else None
        if mode is None:
            unsupported = round(a.p2) != MainMode.AUTO
            self._ack(msg, mavlink.MAV_RESULT_UNSUPPORTED if unsupported else mavlink.MAV_RESULT_DENIED)
            return
        self._mode_ack(msg, mode, self.nav.set_mode(mode), announce_only_to_gcs=True)

    def _nav_takeoff(self, msg, a: CommandArgs) -> None:
        nav = self.nav
        reason = nav.set_mode(NavMode.TAKEOFF)
        if reason is None and math.isfinite(a.alt) and nav.origin is not None:
            nav.set_takeoff_altitude(a.alt - nav.origin.alt_amsl_m)
        self._mode_ack(msg, NavMode.TAKEOFF, reason)

    def _mission_start(self, msg, a: CommandArgs) -> None:
        """PX4's MISSION_START: DENIED without a valid mission; else Mission mode and arming, TEMPORARILY_REJECTED if
        either is refused (Commander::handle_command)."""
        nav = self.nav
        if not nav.mission_raw:
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, "Mission start denied! No valid mission")
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        if not (math.isfinite(a.p1) and -1 <= a.p1 < len(nav.mission)):
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        if a.p1 > 0:
            nav.set_current(round(a.p1))
        reason = nav.set_mode(NavMode.MISSION)
        if reason is None and not nav.armed:
            reason = self._arm()
        self._mode_ack(msg, NavMode.MISSION, reason)

    def _nav_return_to_launch(self, msg, a: CommandArgs) -> None:
        self._mode_ack(msg, NavMode.RTL, self.nav.set_mode(NavMode.RTL))

    def _nav_land(self, msg, a: CommandArgs) -> None:
        self._mode_ack(msg, NavMode.LAND, self.nav.set_mode(NavMode.LAND))

    def _nav_loiter_unlim(self, msg, a: CommandArgs) -> None:
        self._mode_ack(msg, NavMode.HOLD, self.nav.set_mode(NavMode.HOLD))

    def _do_reposition(self, msg, a: CommandArgs) -> None:
        """Hold at (lat, lon, alt) on a circle of radius |param3| (NAV_LOITER_RAD if 0), counter-clockwise if < 0."""
        nav = self.nav
        reason = nav.set_mode(NavMode.HOLD)
        if reason is None and math.isfinite(a.lat) and math.isfinite(a.lon) and nav.origin is not None:
            x, y, _ = nav.origin.point_to_enu(a.lat, a.lon, nav.origin.alt_amsl_m)
            z = a.alt - nav.origin.alt_amsl_m if math.isfinite(a.alt) else nav.state.z
            radius = abs(a.p3) if math.isfinite(a.p3) and a.p3 != 0 else self.params["NAV_LOITER_RAD"]
            nav.hold_at(x, y, z, radius, clockwise=not (math.isfinite(a.p3) and a.p3 < 0))
        self._mode_ack(msg, NavMode.HOLD, reason)

    def _do_change_speed(self, msg, a: CommandArgs) -> None:
        self.nav.change_speed(a.p2)
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)

    def _do_set_home(self, msg, a: CommandArgs) -> None:
        """Home here (param1 = 1) or at (lat, lon, alt)."""
        nav = self.nav
        if round(a.p1) == 1 and nav.state.valid:
            nav.set_home_geodetic(nav.state.lat_deg, nav.state.lon_deg, nav.state.alt_m)
        elif math.isfinite(a.lat) and math.isfinite(a.lon) and math.isfinite(a.alt):
            nav.set_home_geodetic(a.lat, a.lon, a.alt)
        else:
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)
        self._send_stream(mavlink.MAVLINK_MSG_ID_HOME_POSITION)

    def _do_set_mission_current(self, msg, a: CommandArgs) -> None:
        ok = self.nav.set_current(round(a.p1))
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED if ok else mavlink.MAV_RESULT_DENIED)

    def _do_set_cam_trigg_dist(self, msg, a: CommandArgs) -> None:
        self.nav.events.append((self.now(), f"camera trigger distance {a.p1:.1f} m"))
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)

    def _do_flighttermination(self, msg, a: CommandArgs) -> None:
        if a.p1 >= 0.5:
            self.nav.terminated = True
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL, "Flight termination active")
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)

    def _set_message_interval(self, msg, a: CommandArgs) -> None:
        """param2 < 0 stops the stream, 0 restores its default, else its interval in microseconds."""
        msg_id = round(a.p1)
        if msg_id not in DEFAULT_INTERVALS_S:
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        if a.p2 < 0:
            self.intervals[msg_id] = 0.0
        elif a.p2 == 0:
            self.intervals[msg_id] = DEFAULT_INTERVALS_S[msg_id]
        else:
            self.intervals[msg_id] = a.p2 * 1e-6
        self._due.pop(msg_id, None)
        self._next_stream_t = 0.0
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)

    def _request_message(self, msg, a: CommandArgs) -> None:
        msg_id = round(a.p1)
        if msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)
            self._send(self._autopilot_version())
            return
        built = self._build(msg_id) if msg_id in DEFAULT_INTERVALS_S else None
        if built is None:
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)
        self._send(built)

    def _inject_failure(self, msg, a: CommandArgs) -> None:
        """MAV_CMD_INJECT_FAILURE (param1 unit, param2 type) as PX4 answers it: DENIED unless SYS_FAILURE_EN = 1
        (mavlink_receiver.cpp), else what its simulator interface answers (`SensorFailures.inject`)."""
        if round(self.params["SYS_FAILURE_EN"]) != 1:
            self._ack(msg, mavlink.MAV_RESULT_DENIED)
            return
        failures = self.sensor_failures
        result = failures.inject(round(a.p1), round(a.p2))
        if failures.gps_off != (self._gps_lost_t is not None):
            self._gps_lost_t = self._sim_t if failures.gps_off else None  # the clock is held at the command's tick
        if failures.airspeed_off and self._airspeed_lost_t is None:
            self._airspeed_lost_t = self._sim_t
        elif not failures.airspeed_off and self.nav.tecs.airspeed_enabled:
            self._airspeed_lost_t = None  # back before it was declared failed
        off = failures.timed_out()
        self._timeouts = {name: self._timeouts.get(name, self._sim_t + SENSOR_TIMEOUT_S) for name in off}
        self._health_due = {name: self._health_due.get(name, self._sim_t + HEALTH_TEXT_S) for name in off}
        self._ack(msg, result)

    def _request_autopilot_capabilities(self, msg, a: CommandArgs) -> None:
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED)
        self._send(self._autopilot_version())

    COMMANDS: ClassVar[dict[int, Callable[[Vehicle, object, CommandArgs], None]]] = {
        mavlink.MAV_CMD_COMPONENT_ARM_DISARM: _arm_disarm,
        mavlink.MAV_CMD_DO_SET_MODE: _do_set_mode,
        mavlink.MAV_CMD_NAV_TAKEOFF: _nav_takeoff,
        mavlink.MAV_CMD_MISSION_START: _mission_start,
        mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: _nav_return_to_launch,
        mavlink.MAV_CMD_NAV_LAND: _nav_land,
        mavlink.MAV_CMD_NAV_LOITER_UNLIM: _nav_loiter_unlim,
        mavlink.MAV_CMD_DO_REPOSITION: _do_reposition,
        mavlink.MAV_CMD_DO_CHANGE_SPEED: _do_change_speed,
        mavlink.MAV_CMD_DO_SET_HOME: _do_set_home,
        mavlink.MAV_CMD_DO_SET_MISSION_CURRENT: _do_set_mission_current,
        mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST: _do_set_cam_trigg_dist,
        mavlink.MAV_CMD_DO_FLIGHTTERMINATION: _do_flighttermination,
        mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: _set_message_interval,
        mavlink.MAV_CMD_REQUEST_MESSAGE: _request_message,
        mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: _request_autopilot_capabilities,
        mavlink.MAV_CMD_INJECT_FAILURE: _inject_failure,
    }
    """COMMAND_LONG / COMMAND_INT: MAV_CMD → handler; a new command is a handler and its row."""

    def _mode_ack(self, msg, mode: NavMode, reason: str | None, announce_only_to_gcs: bool = False) -> None:
        """ACCEPTED, or PX4's refusal: TEMPORARILY_REJECTED (the mode's requirements may be met later)."""
        self._refused_mode(msg, mode, reason, announce_only_to_gcs)
        self._ack(msg, mavlink.MAV_RESULT_ACCEPTED if reason is None else mavlink.MAV_RESULT_TEMPORARILY_REJECTED)

    def _refused_mode(self, msg, mode: NavMode, reason: str | None, announce_only_to_gcs: bool) -> None:
        """PX4's printRejectMode: "Switching to <nav state> is currently not available", at most once a second of
        vehicle time; for a mode command (DO_SET_MODE, SET_MODE) only to a ground station's request (component
        MAV_COMP_ID_MISSIONPLANNER, as MAVSDK and QGC send), as Commander does. The reason stays in this log only:
        PX4 reports it as a health event, not as text."""
        if reason is None:
            return
        print(f"[{self.now():9.2f}] {NAMES[mode]} mode refused: {reason}", file=sys.stderr, flush=True)
        if announce_only_to_gcs and msg.get_srcComponent() != mavlink.MAV_COMP_ID_MISSIONPLANNER:
            return
        now = self.now()
        if now - self._mode_reject_text_t > 1.0:
            self._mode_reject_text_t = now
            self._statustext(mavlink.MAV_SEVERITY_CRITICAL,
                             f"Switching to {NAV_STATE_NAMES[mode]} is currently not available")

    def _autopilot_version(self):
        uid = 0x4D414A4100000000 + self.instance  # "MAJA" + instance
        return mavlink.MAVLink_autopilot_version_message(
            CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, uid
        )


def statustext_chunks(severity: int, text: str, text_id: int) -> list:
    """One STATUSTEXT, or for a text longer than its 50 bytes several, as PX4's STATUSTEXT stream sends it: chunks
    of 50 with one `id` and `chunk_seq` 0, 1, … (a ground station joins them)."""
    raw = text.encode()
    chunks = [raw[k:k + STATUSTEXT_CHUNK] for k in range(0, len(raw), STATUSTEXT_CHUNK)] or [b""]
    return [mavlink.MAVLink_statustext_message(severity, c, text_id, seq) for seq, c in enumerate(chunks)]


def select_readable(socks: list, timeout_s: float) -> list:
    """`select` for readability; an interrupted wait reads as nothing ready."""
    try:
        return select.select(socks, [], [], timeout_s)[0]
    except InterruptedError:
        return []
