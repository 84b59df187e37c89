"""The simulator side of PX4's simulator MAVLink protocol: TCP server, lockstep, truth stream.

Wire behaviour (what PX4's simulator_mavlink and px4-jsbsim-bridge do):
  - listen on TCP 127.0.0.1:4560+instance; the autopilot connects as the client; MAVLink 2,
    simulator system id 1, component 200 (as the bridge).
  - every exchange: HIL_SENSOR (id 0, time_usec = sim clock, all 13 fields_updated bits), HIL_GPS
    when 1/gps_rate_hz of sim time has passed, HIL_STATE_QUATERNION (ground truth); then wait for
    one HIL_ACTUATOR_CONTROLS and only then step JSBSim by one exchange period.
  - until the first HIL_ACTUATOR_CONTROLS arrives the simulator streams sensors at real time
    without waiting (PX4 needs its clock to advance while it boots, the bridge does the same);
    from the first one on it is in lockstep. An autopilot that answers from its first HIL_SENSOR
    on (the embedded one) is put in lockstep at once (`lockstep_from_start`), so that no
    wall-timed boot stream reaches the flight. Both waits have a wall-clock guard: no first
    controls within first_controls_timeout_s, or a missing answer within controls_timeout_s in
    lockstep, is reported as a SimulatorTimeout (event "timeout" and `error`), never a hang.
  - the clock can be held (`advance_to`, `hold_at`, `release`): the loop stops before the
    HIL_SENSOR of the hold time, so whatever a ground station does meanwhile reaches the autopilot
    between the same two steps in every run — the same seed gives the same flight.
"""

from __future__ import annotations

import contextlib
import math
import queue
import select
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink2

from harness.mavwire import FramePacker, FrameReader
from harness.sim.actuators import SurfaceCommands, surfaces_from_controls
from harness.sim.fdm import FDM_DT_S, FdmState, MajaFdm
from harness.sim.geofence import Breach, GeofenceMonitor
from harness.sim.sensors import NoiseSettings, SensorModel
from harness.sim.wind import WindInjector, WindSettings, wind_ned_from
from planner.errors import InputError
from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin

BASE_PORT = 4560
SIM_SYSTEM_ID = 1
SIM_COMPONENT_ID = 200
HIL_SENSOR_ALL_FIELDS = (1 << 13) - 1
"""Bits 0-12: accel xyz, gyro xyz, mag xyz, abs pressure, diff pressure, pressure alt, temperature."""
SETTLE_ON_GEAR_S = 1.0
"""Sim time the aircraft spends settling on its gear before the link opens (clock starts there)."""

class SimulatorTimeout(RuntimeError):
    """The autopilot did not answer in time (wall clock); the simulator stopped stepping."""


@dataclass(frozen=True)
class FenceSpec:
    """Inclusion polygon as (lat, lon) degrees, a ceiling in metres above home, and named exclusion polygons
    (no-fly zones) as (lat, lon) degrees."""

    vertices_deg: Sequence[tuple[float, float]]
    max_alt_m: float
    exclusions_deg: Sequence[tuple[str, Sequence[tuple[float, float]]]] = ()


@dataclass(frozen=True)
class SimConfig:
    instance: int = 0
    home: GeodeticOrigin = THESIS_AIRFIELD
    """Where the aircraft starts; truth and fence are ENU about it."""
    heading_deg: float = 68.0
    wind: WindSettings = field(default_factory=WindSettings)
    seed: int = 0
    fence: FenceSpec | None = None
    exchange_rate_hz: int = 250
    speed_factor: float | None = None
    """Sim seconds per wall second in lockstep; None runs as fast as the loop goes ("max")."""
    gps_rate_hz: float = 10.0
    start_alt_agl_m: float = 0.0
    start_airspeed_m_s: float = 0.0
    """Non-zero starts the aircraft flying level (tests, characterisation); default: on its gear."""
    lockstep_from_start: bool = False
    """Wait for the answer to every HIL_SENSOR from the first on (an autopilot that answers at once);
    False streams at real time until the first answer, as PX4 needs while it boots."""
    first_controls_timeout_s: float = 120.0
    controls_timeout_s: float = 30.0
    """Wall time an autopilot in lockstep may take to answer one step before the link is given up: generous,
    since on a loaded machine a process can wait seconds for a core (a dead one is noticed by its exit)."""
    accept_timeout_s: float = 120.0
    noise: NoiseSettings = field(default_factory=NoiseSettings)
    host: str = "127.0.0.1"

    def __post_init__(self) -> None:
        fdm_rate = round(1.0 / FDM_DT_S)
        if self.exchange_rate_hz <= 0 or fdm_rate % self.exchange_rate_hz:
            raise InputError(f"exchange rate must divide the {fdm_rate} Hz JSBSim rate, "
                             f"not {self.exchange_rate_hz} Hz")
        if self.speed_factor is not None and self.speed_factor <= 0:
            raise InputError(f"speed factor must be > 0 or max, not {self.speed_factor}")
        if not 0 <= self.instance < 1000:
            raise InputError(f"instance must be 0..999, not {self.instance}")

    @property
    def port(self) -> int:
        return BASE_PORT + self.instance

    @property
    def substeps(self) -> int:
        return round(1.0 / FDM_DT_S) // self.exchange_rate_hz


@dataclass(frozen=True)
class TruthSample:
    """Ground truth after one exchange, for the logger (full exchange rate)."""

    state: FdmState
    enu_m: tuple[float, float, float]
    """Position about home (x east, y north, z up)."""
    commands: SurfaceCommands


@dataclass(frozen=True)
class SimEvent:
    kind: str
    """connected | lockstep | armed | disarmed | fence_breach | timeout | disconnected | error"""
    time_s: float
    message: str
    breach: Breach | None = None


class Simulator:
    """One simulator instance: JSBSim Maja + wind + fence behind PX4's TCP simulator protocol.

    `start()` binds the port (so an autopilot may connect as soon as it returns) and runs the loop
    in a thread; `stop()` ends it and closes the sockets. Subscribe to truth with `subscribe` or
    `truth_queue`; events (breaches, timeouts, arming) arrive in `events` and `event_queue()`.
    """

    def __init__(self, config: SimConfig) -> None:
        self.config = config
        self.fdm = MajaFdm()
        self.wind = WindInjector(config.wind)
        self.sensors = SensorModel(config.seed, config.home, config.noise)
        self.fence = (GeofenceMonitor.from_latlon(config.fence.vertices_deg, config.fence.max_alt_m, config.home,
                                                  config.fence.exclusions_deg)
                      if config.fence else None)
        self.events: list[SimEvent] = []
        self.error: Exception | None = None
        self.steps = 0
        self.lockstep = False
        self.state: FdmState | None = None
        self._mav = mavlink2.MAVLink(None, srcSystem=SIM_SYSTEM_ID, srcComponent=SIM_COMPONENT_ID)
        self._hil_sensor = FramePacker(mavlink2.MAVLink_hil_sensor_message, self._mav)
        self._hil_gps = FramePacker(mavlink2.MAVLink_hil_gps_message, self._mav)
        self._hil_state = FramePacker(mavlink2.MAVLink_hil_state_quaternion_message, self._mav)
        self._rx = FrameReader(mavlink2.MAVLink_hil_actuator_controls_message)
        self._pending_controls: deque = deque()
        self._subscribers: list[Callable[[TruthSample], None]] = []
        self._event_queues: list[queue.Queue] = []
        self._stop = threading.Event()
        self._tick = threading.Condition()
        self._thread: threading.Thread | None = None
        self._listener: socket.socket | None = None
        self._conn: socket.socket | None = None
        self._commands = SurfaceCommands(0.0, 0.0, 0.0, 0.0, False)
        self._next_gps_s = 0.0
        self._last_gps_s: float | None = None
        self._hold_s = math.inf
        self._held_at: float | None = None
        self._wake_at_s = math.inf
        """The earliest sim time a `wait_for_sim_time` waits for: a step wakes the waiters only from there on, not at
        every step (a woken thread takes the GIL from this one, 25 times per second of sim time for nothing)."""
        self._stall_wall_s = 0.0
        self._pending_state: FdmState | None = None
        self.stalls: list[tuple[float, float]] = []
        """(sim time, wall seconds) of each stall (`stall`), as it happened."""
        self._reset_fdm()

    # ---------------------------------------------------------------- public API
    @property
    def port(self) -> int:
        return self.config.port

    @property
    def sim_time_s(self) -> float:
        return self.fdm.time_s

    def subscribe(self, callback: Callable[[TruthSample], None]) -> None:
        """Call `callback(TruthSample)` after every exchange, on the simulator thread (keep it short)."""
        self._subscribers.append(callback)

    def truth_queue(self, maxsize: int = 100_000) -> queue.Queue:
        """A queue that receives every TruthSample; when full, new samples are dropped, never blocking."""
        q: queue.Queue = queue.Queue(maxsize)

        def put(sample: TruthSample) -> None:
            with contextlib.suppress(queue.Full):
                q.put_nowait(sample)

        self.subscribe(put)
        return q

    def event_queue(self) -> queue.Queue:
        q: queue.Queue = queue.Queue()
        self._event_queues.append(q)
        return q

    def start(self) -> None:
        if self._thread is not None:
            raise RuntimeError("simulator already started")
        ls = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        ls.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            ls.bind((self.config.host, self.config.port))
        except OSError as exc:
            ls.close()
            raise InputError(f"cannot listen on {self.config.host}:{self.config.port} "
                             f"(instance {self.config.instance}): {exc.strerror}") from exc
        ls.listen(1)
        self._listener = ls
        self._thread = threading.Thread(target=self._run, name=f"sim-{self.config.instance}", daemon=True)
        self._thread.start()

    def stop(self, timeout_s: float = 5.0) -> None:
        self._stop.set()
        with self._tick:
            self._tick.notify_all()
        if self._thread is not None:
            self._thread.join(timeout_s)
        self._close()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def wait_for_sim_time(self, t_s: float, wall_guard_s: float = 60.0) -> bool:
        """Block until the sim clock reaches `t_s` (True), or the loop ended / the guard ran out."""
        deadline = time.monotonic() + wall_guard_s
        with self._tick:
            while self.state.time_s < t_s:
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not self.running:
                    return False
                self._wake_at_s = min(self._wake_at_s, t_s)
                self._tick.wait(min(remaining, 0.5))
        return True

    def hold_at(self, t_s: float) -> None:
        """Hold the clock at the first exchange at or after sim time `t_s` (before its HIL_SENSOR), until
        `release` or a later hold; callable before `start`."""
        with self._tick:
            self._hold_s = t_s
            self._tick.notify_all()

    def stall(self, wall_s: float) -> None:
        """Stop answering for `wall_s` seconds of wall time before the next exchange (a simulator that hangs:
        the autopilot hears no HIL_SENSOR meanwhile); the sim clock stands still, then steps on as before."""
        self._stall_wall_s = wall_s

    def release(self) -> None:
        """Run freely again (at the speed factor)."""
        self.hold_at(math.inf)

    @property
    def held_at(self) -> float | None:
        """The sim time the clock is held at, None while it runs."""
        return self._held_at

    def advance_to(self, t_s: float, stall_guard_s: float = 60.0) -> bool:
        """Run to sim time `t_s` and hold there: True once held; False if the loop ended, or if the clock stood
        still for `stall_guard_s` of wall time (however slowly a loaded machine steps, it steps).
        While held, the autopilot has answered every step before `t_s` and has not seen the next."""
        deadline = time.monotonic() + stall_guard_s
        seen = self.state.time_s
        with self._tick:
            self._hold_s = t_s
            self._tick.notify_all()
            while self._held_at is None or self._held_at < t_s - self._half_step_s:
                if self.state.time_s != seen:
                    seen, deadline = self.state.time_s, time.monotonic() + stall_guard_s
                remaining = deadline - time.monotonic()
                if remaining <= 0 or (self._thread is not None and not self.running):
                    return False
                self._tick.wait(min(remaining, 0.5))
        return True

    @property
    def _half_step_s(self) -> float:
        return 0.5 / self.config.exchange_rate_hz

    def wait_for_event(self, kind: str, wall_guard_s: float = 60.0) -> SimEvent | None:
        deadline = time.monotonic() + wall_guard_s
        with self._tick:
            while True:
                for ev in self.events:
                    if ev.kind == kind:
                        return ev
                remaining = deadline - time.monotonic()
                if remaining <= 0 or (not self.running and self._thread is not None):
                    return None
                self._tick.wait(min(remaining, 0.5))

    # ---------------------------------------------------------------- loop
    def _reset_fdm(self) -> None:
        c = self.config
        self.fdm.reset(c.home, c.heading_deg,
                       airspeed_m_s=c.start_airspeed_m_s, alt_agl_m=c.start_alt_agl_m,
                       wind_ned_m_s=wind_ned_from(c.wind.speed_m_s, c.wind.from_deg))
        self.wind.apply(self.fdm)
        on_gear = c.start_airspeed_m_s == 0 and c.start_alt_agl_m == 0
        settle = SETTLE_ON_GEAR_S if on_gear else 1.0 / c.exchange_rate_hz
        self.fdm.step(max(1, round(settle / FDM_DT_S)))
        self.state = self.fdm.state()
        self._next_gps_s = self.state.time_s

    def _emit(self, kind: str, message: str, breach: Breach | None = None) -> None:
        ev = SimEvent(kind, self.fdm.time_s, message, breach)
        self.events.append(ev)
        for q in self._event_queues:
            q.put(ev)
        with self._tick:
            self._tick.notify_all()

    def _run(self) -> None:
        try:
            self._accept()
            if self._conn is None:
                return
            self._emit("connected", f"autopilot connected on TCP {self.config.port}")
            self._loop()
        except SimulatorTimeout as exc:
            self.error = exc
            self._emit("timeout", str(exc))
        except ConnectionError as exc:
            if not self._stop.is_set():
                self._emit("disconnected", f"autopilot closed the link: {exc}")
        except Exception as exc:
            self.error = exc
            self._emit("error", f"{type(exc).__name__}: {exc}")
        finally:
            self._close()
            with self._tick:
                self._tick.notify_all()

    def _accept(self) -> None:
        assert self._listener is not None
        deadline = time.monotonic() + self.config.accept_timeout_s
        self._listener.settimeout(0.2)
        while not self._stop.is_set():
            try:
                conn, _ = self._listener.accept()
            except TimeoutError:
                if time.monotonic() > deadline:
                    raise SimulatorTimeout(
                        f"no autopilot connected to TCP {self.config.port} within "
                        f"{self.config.accept_timeout_s:g} s (wall clock)") from None
                continue
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.setblocking(False)
            self._conn = conn
            return

    def _loop(self) -> None:
        c = self.config
        link_up_wall = time.monotonic()
        pace_wall0 = time.monotonic()
        pace_sim0 = self.fdm.time_s
        half_step = self._half_step_s
        state = self.state
        try:
            while not self._stop.is_set():
                if state.time_s >= self._hold_s - half_step:
                    self._publish_pending()
                    if not self._hold():
                        break
                    pace_wall0, pace_sim0 = time.monotonic(), self.fdm.time_s
                if self._stall_wall_s > 0:
                    self._publish_pending()
                    wall0 = time.monotonic()
                    self._stop.wait(self._stall_wall_s)
                    self._stall_wall_s = 0.0
                    self.stalls.append((state.time_s, time.monotonic() - wall0))
                    pace_wall0, pace_sim0 = time.monotonic(), self.fdm.time_s
                self._send_sensors(state)
                self._publish_pending()
                if self.lockstep or c.lockstep_from_start:
                    timeout = c.controls_timeout_s if self.lockstep else c.first_controls_timeout_s
                    msg = self._wait_controls(timeout)
                    if self._stop.is_set():
                        break
                    if msg is None:
                        raise SimulatorTimeout(
                            f"no HIL_ACTUATOR_CONTROLS within {timeout:g} s (wall clock) after "
                            f"HIL_SENSOR at sim time {state.time_s:.3f} s; simulator stopped stepping")
                else:
                    msg = self._wait_controls(0.0)
                    if msg is None and time.monotonic() - link_up_wall > c.first_controls_timeout_s:
                        raise SimulatorTimeout(
                            f"autopilot connected but sent no HIL_ACTUATOR_CONTROLS within "
                            f"{c.first_controls_timeout_s:g} s (wall clock); simulator stopped")
                if msg is not None and not self.lockstep:
                    self.lockstep = True
                    pace_wall0, pace_sim0 = time.monotonic(), self.fdm.time_s
                    self._emit("lockstep", "first HIL_ACTUATOR_CONTROLS: lockstep from here on")
                if msg is not None:
                    self._apply_controls(msg)
                if self._stop.is_set():
                    break
                state = self._pending_state = self._step_physics()
                if not self.lockstep:
                    self._pace(pace_wall0, pace_sim0, 1.0)
                elif c.speed_factor is not None:
                    self._pace(pace_wall0, pace_sim0, c.speed_factor)
        finally:
            self._publish_pending()

    def _hold(self) -> bool:
        """Wait while the clock is held at the current time; False if stopped meanwhile."""
        with self._tick:
            self._held_at = self.state.time_s
            self._tick.notify_all()
            while self.state.time_s >= self._hold_s - self._half_step_s and not self._stop.is_set():
                self._tick.wait(0.5)
            self._held_at = None
        return not self._stop.is_set()

    def _pace(self, wall0: float, sim0: float, factor: float) -> None:
        ahead = (self.fdm.time_s - sim0) / factor - (time.monotonic() - wall0)
        if ahead > 0:
            self._stop.wait(ahead)

    def _step_physics(self) -> FdmState:
        """One exchange period of JSBSim with the last controls, and the wind after it."""
        c = self.config
        self.fdm.set_controls(self._commands.aileron, self._commands.elevator, self._commands.rudder,
                              self._commands.throttle)
        self.fdm.step(c.substeps)
        self.wind.update(self.fdm, self.fdm.time_s)
        self.steps += 1
        return self.fdm.state()

    def _publish_pending(self) -> None:
        """The last stepped state to the world, once: fence check, `state`, the sim-time waiters, the truth
        subscribers. The loop calls it once the state's HIL_SENSOR is on the wire, so that this work runs while the
        autopilot computes its answer (two cores, one each) rather than before the autopilot hears the step."""
        state, self._pending_state = self._pending_state, None
        if state is None:
            return
        c = self.config
        enu = c.home.point_to_enu(state.lat_deg, state.lon_deg, state.alt_amsl_m)
        if self.fence is not None:
            for b in self.fence.check_enu(state.time_s, *enu):
                self._emit("fence_breach", f"{b.limit} breached at t={b.time_s:.2f} s, ENU "
                           f"({b.east_m:.1f}, {b.north_m:.1f}, {b.up_m:.1f}) m", b)
        with self._tick:
            self.state = state
            if state.time_s >= self._wake_at_s:
                self._wake_at_s = math.inf
                self._tick.notify_all()
        sample = TruthSample(state, enu, self._commands)
        for cb in self._subscribers:
            cb(sample)

    # ---------------------------------------------------------------- wire
    def _send(self, data: bytes) -> None:
        """Write one exchange's messages in a single send (one TCP segment, one wake-up)."""
        assert self._conn is not None
        view = memoryview(data)
        while view:
            try:
                sent = self._conn.send(view)
            except BlockingIOError:
                select.select([], [self._conn], [], 1.0)
                continue
            view = view[sent:]

    def _send_sensors(self, s: FdmState) -> None:
        t_us = round(s.time_s * 1e6)
        imu = self.sensors.imu(s)
        out = [self._hil_sensor.pack(
            t_us, *imu.accel_frd, *imu.gyro_frd, *imu.mag_frd_gauss, imu.abs_pressure_hpa,
            imu.diff_pressure_hpa, imu.pressure_alt_m, imu.temperature_degc, HIL_SENSOR_ALL_FIELDS, 0)]
        if s.time_s + 1e-9 >= self._next_gps_s:
            dt = 0.0 if self._last_gps_s is None else s.time_s - self._last_gps_s
            self._last_gps_s = s.time_s
            self._next_gps_s += 1.0 / self.config.gps_rate_hz
            g = self.sensors.gps(s, dt)
            vn, ve, vd = g.vel_ned_m_s
            gs = math.hypot(vn, ve)
            cog = round(math.degrees(math.atan2(ve, vn)) % 360.0 * 100) % 36000 if gs > 0.5 else 65535
            out.append(self._hil_gps.pack(
                t_us, 3, round(g.lat_deg * 1e7), round(g.lon_deg * 1e7), round(g.alt_amsl_m * 1000),
                round(g.eph_m * 100), round(g.epv_m * 100), round(gs * 100), round(vn * 100), round(ve * 100),
                round(vd * 100), cog, g.satellites, 0, 0))
        vn, ve, vd = s.vel_ned_m_s
        ax, ay, az = (round(a / 9.80665 * 1000) for a in s.specific_force_frd_m_s2)
        out.append(self._hil_state.pack(
            t_us, s.quat_wxyz, *s.rates_frd_rps, round(s.lat_deg * 1e7), round(s.lon_deg * 1e7),
            round(s.alt_amsl_m * 1000), _i16(vn * 100), _i16(ve * 100), _i16(vd * 100),
            min(round(s.airspeed_cas_m_s * 100), 65535), min(round(s.airspeed_tas_m_s * 100), 65535),
            _i16(ax), _i16(ay), _i16(az)))
        self._send(b"".join(out))

    def _wait_controls(self, timeout_s: float) -> tuple | None:
        """The fields of the next HIL_ACTUATOR_CONTROLS, waiting at most `timeout_s` of wall time (None if none)."""
        assert self._conn is not None
        deadline = time.monotonic() + timeout_s
        while True:
            if self._pending_controls:
                return self._pending_controls.popleft()
            if self._stop.is_set():
                return None
            remaining = max(0.0, deadline - time.monotonic())
            readable, _, _ = select.select([self._conn], [], [], min(remaining, 0.1))
            if not readable:
                if remaining <= 0.1:
                    return None
                continue
            try:
                data = self._conn.recv(65536)
            except BlockingIOError:
                continue
            if not data:
                raise ConnectionError("connection closed by the autopilot")
            self._pending_controls.extend(self._rx.feed(data))

    def _apply_controls(self, fields: tuple) -> None:
        _time_usec, controls, mode, _flags = fields
        cmd = surfaces_from_controls(controls, mode)
        if cmd.armed != self._commands.armed:
            self._emit("armed" if cmd.armed else "disarmed",
                       "autopilot armed" if cmd.armed else "autopilot disarmed")
        self._commands = cmd

    def _close(self) -> None:
        for s in (self._conn, self._listener):
            if s is not None:
                with contextlib.suppress(OSError):
                    s.close()
        self._conn = None
        self._listener = None


def _i16(x: float) -> int:
    return max(-32768, min(32767, round(x)))
