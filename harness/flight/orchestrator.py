"""`harness fly`'s orchestrator: plan → mission → SITL flight → MCAP → score, the thesis's
computed-vs-flown comparison automated.

It starts the SITL instance (simulator thread + autopilot process), logs the simulator's truth and
events to MCAP as they happen, flies the mission through unmodified MAVSDK exactly as a ground
station would (upload mission and fence, arm, start), waits on simulation time for the mission to end,
stops everything and scores the flown track. Whatever happens, the log is closed and readable.

With the embedded autopilot one seed is one flight, whatever the machine's load and speed factor: the
ground station acts on the sim clock only. The simulator holds its clock at `ARM_AT_S` while the ground
station connects, uploads, arms and starts the mission, and then every `GCS_TICK_S` of sim time while it
reads the vehicle's progress (after a round trip, so it has all the vehicle sent up to then); events are
stamped with those times and the flight ends at one of them. Real PX4 runs on a clock of its own while it
boots and answers nothing while the simulator holds, so with it the simulator runs freely and the ground
station looks every 0.1 s of wall time: its flights are close, not identical, run to run.
"""

from __future__ import annotations

import asyncio
import contextlib
import datetime as dt
import functools
import importlib
import math
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Protocol

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot.battery import CHARGE_STATES, settling_floor
from harness.autopilot.modes import mavsdk_name
from harness.autopilot.params import ParamStore, write_with_overrides
from harness.flight.faults import BATTERY_KINDS, SENSOR_FAILURES, Fault, resolve_faults
from harness.flight.gcs import (
    again_on_timeout,
    ground_station,
    route_mavsdk_logs,
    start_mission,
    sync_with_autopilot,
    wait_armable,
)
from harness.flight.linkproxy import GcsLinkProxy
from harness.flight.sitl import MAJA_PARAMS, MAVSDK_BASE_PORT, AutopilotChoice, Sitl, SitlOptions
from harness.log import FlightLogWriter, Track, read_log
from harness.log.writer import Telemetry, live_event
from harness.mission import Fence, Mission, fence_items, home_from_scenario
from harness.score import Score, score_track
from harness.score.failsafe import failsafe_section
from harness.score.match import ProgressMatcher
from harness.sim.server import FenceSpec, SimConfig, TruthSample
from harness.sim.wind import WindSettings
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.geometry import enu_rad_to_compass_deg
from planner.plan import CoveragePlan
from planner.scenario import Scenario

GRAVITY_M_S2 = 9.80665
FENCE_CYLINDER_MARGIN_M = 10.0
GROUND_SPEED_MARGIN_M_S = 3.0
"""The aircraft must still make this much ground speed flying straight into the wind at trim airspeed."""
ARM_AT_S = 5.0
"""Sim time from which the ground station arms and starts the mission (the clock held meanwhile), once the
aircraft stands still on its gear (`AT_REST_*`)."""
AT_REST_GROUND_SPEED_M_S = 0.1
AT_REST_YAW_RATE_RPS = math.radians(1.0)
AT_REST_STEP_S = 0.5
AT_REST_WAIT_MAX_S = 30.0
"""Parked with the wind behind it the Maja weathervanes on its gear for seconds (from 270° at 5 m/s it turns from
68° to 274° in about 9 s): the ground station arms only once it stands (ground speed and yaw rate below these,
looked at every AT_REST_STEP_S of sim time, at most AT_REST_WAIT_MAX_S past ARM_AT_S), as a pilot would, and as PX4's
estimator needs (its tilt alignment waits for a still aircraft: PX4 armed at 8–11 s in the fidelity campaign, 274°);
armed mid-turn the launch ran along 303° and the climb-out lay up to 28 m off PX4's."""
HELD_ARMABLE_WALL_S = 5.0
"""Wall time the ground station waits for an armable vehicle while the sim clock is held at the arming time: the
greeting is answered at once (0.7 s in a normal flight), and nothing else on the vehicle moves."""
GCS_TICK_S = 1.0
"""Sim time between two looks of the ground station at the vehicle (the clock held for each)."""
FREE_TICK_WALL_S = 0.1
"""Wall time between two looks when the simulator runs freely (real PX4)."""
HOLD_STALL_S = 60.0
"""Wall time the sim clock may stand still on its way to a hold before the flight is given up."""
HOME_HOLD_S = 30.0
"""After a fault, sim seconds the aircraft must stay over home (within NAV_LOITER_RAD + HOME_MARGIN_M) for the
flight to end as returned home."""
HOME_MARGIN_M = 30.0
AIRBORNE_AGL_M = 10.0
SYNC_ATTEMPTS = 5
"""Round trips tried per tick on a lossy link before the ground station gives up on it."""
BATTERY_DRAIN_S = 5.0
"""SIM_BAT_DRAIN of a battery fault: 100 % of charge in 5 s, so the simulated pack empties within seconds."""
BATTERY_FAULTS = {"battery-low": (1, "BAT_LOW_THR", "BAT_CRIT_THR"),
                  "battery-critical": (2, "BAT_CRIT_THR", "BAT_EMERGEN_THR")}
"""Battery fault → the battery_status warning it must reach (1 low, 2 critical) and the thresholds around it."""
SILENT_PACE = 1.0
"""While the link is silent and the vehicle has not yet said it lost the ground station, the sim clock runs at
most at real time: the embedded autopilot's datalink failsafe wants wall-clock silence as well (MAVSDK's
heartbeat is wall-paced), and at real time its sim-clock COM_DL_LOSS_T is the one that decides, the same at
any machine speed."""
FAILURE_INJECTION_PARAM = "SYS_FAILURE_EN"
"""Set to 1 for a flight with a sensor fault only (PX4 denies MAV_CMD_INJECT_FAILURE without it; a real aircraft's
parameters must not have it); an explicit --param wins, so that the refusal can be flown."""
LOSSY_TICK_S = 3.0
"""Sim time between the ground station's looks while packets are being lost: each look is a round trip that
MAVSDK retries on its wall-clock timeout; well inside COM_DL_LOSS_T, so the vehicle still hears it."""


class FlightObserver(Protocol):
    """Watches a flight from the side (live replay): `start(flight)` before it flies, `stop()` after."""

    def start(self, flight: Flight) -> None: ...

    def stop(self) -> None: ...


@dataclass(frozen=True)
class FlightOptions:
    """How a mission is flown: the air, the seed, which autopilot on which instance, its parameters, the faults
    injected, and how fast and how long the simulation may run."""

    wind: WindSettings = field(default_factory=WindSettings)
    seed: int = 1
    """Seed of turbulence and sensor noise: with the embedded autopilot, one seed is one flight."""
    autopilot: AutopilotChoice = field(default_factory=AutopilotChoice)
    speed_factor: float | None = None
    """Sim seconds per wall second at most; None: as fast as the loop goes."""
    param_overrides: Mapping[str, float] = field(default_factory=dict)
    """PX4 parameters over aircraft/maja/maja.params, for either autopilot (kept as `<stem>.params`)."""
    faults: Sequence[Fault] = ()
    """Resolved faults (`flight_faults`): injected on the sim clock as the flight reaches them."""
    sim_timeout_s: float | None = None
    """Sim time the mission may take; None: three times the plan's flight time plus 10 minutes."""


@dataclass(frozen=True)
class FlightStatus:
    """What the progress bar shows."""

    sim_time_s: float
    item: int
    items: int
    xte_m: float | None
    mode: str


@dataclass
class FlightResult:
    log_path: Path
    score: Score | None
    completed: bool
    reason: str
    wall_time_s: float
    track: Track | None = None
    """The flown truth, about the plan's origin."""
    failsafe_outcome: str | None = None
    """After an injected fault: "home" (returned and held over home) or "landed"; None otherwise."""


def refuse_unflyable_wind(wind_speed_m_s: float, params: dict[str, float]) -> None:
    """Refuse (InputError) a steady wind that leaves less than `GROUND_SPEED_MARGIN_M_S` of ground speed upwind
    at FW_AIRSPD_TRIM; it needs no plan, so commands refuse it before planning."""
    trim = params["FW_AIRSPD_TRIM"]
    limit = trim - GROUND_SPEED_MARGIN_M_S
    if wind_speed_m_s >= limit:
        raise InputError(f"wind {wind_speed_m_s:g} m/s is beyond what the Maja can fly: at its trim airspeed "
                         f"FW_AIRSPD_TRIM = {trim:g} m/s it needs wind below {limit:g} m/s to keep "
                         f"{GROUND_SPEED_MARGIN_M_S:g} m/s of ground speed upwind")


def check_wind(wind: WindSettings, plan: CoveragePlan, params: dict[str, float]) -> list[str]:
    """Refuse wind the Maja cannot fly in (`refuse_unflyable_wind`); warn where the planned turns cannot be held:
    downwind, a turn at ground speed V + W with the bank limit FW_R_LIM has radius (V + W)² / (g·tan φ); above
    the plan's radius the autopilot cannot hold the Dubins arcs."""
    refuse_unflyable_wind(wind.speed_m_s, params)
    trim = params["FW_AIRSPD_TRIM"]
    warnings = []
    bank = math.radians(params["FW_R_LIM"])
    radius = (trim + wind.speed_m_s) ** 2 / (GRAVITY_M_S2 * math.tan(bank))
    if radius > plan.turn_radius_m:
        warnings.append(f"downwind the tightest turn at FW_R_LIM = {params['FW_R_LIM']:g}° is {radius:.0f} m, "
                        f"wider than the planned {plan.turn_radius_m:g} m: expect the turns to be flown wide")
    return warnings


def _level(mavsdk_level: str) -> str:
    return {"warn": "warning", "err": "error"}.get(mavsdk_level, mavsdk_level)


def mission_end_estimate_s(mission: Mission, plan: CoveragePlan, trim_airspeed_m_s: float) -> float:
    """Sim time the mission should end at: armed at ARM_AT_S, then its items' polyline from home at trim
    airspeed (in still air; what `--fault` checks T against)."""
    home = mission_home_xy(mission, plan)
    pts = [home, *(xy for _, *xy in mission_items_enu(mission, plan))]
    length = float(np.sum(np.hypot(*np.diff(np.asarray(pts), axis=0).T)))
    return ARM_AT_S + length / trim_airspeed_m_s


def mission_items_enu(mission: Mission, plan: CoveragePlan) -> list[tuple[int, float, float]]:
    """(seq, x, y) of the mission items that have a position, about the plan's origin."""
    out = []
    for it in mission.items:
        if it.x == 0 and it.y == 0:
            continue
        x, y, _ = plan.origin.to_enu(it.x * 1e-7, it.y * 1e-7, plan.origin.alt_amsl_m)
        out.append((it.seq, float(x), float(y)))
    return out


def mission_home_xy(mission: Mission, plan: CoveragePlan) -> tuple[float, float]:
    lat, lon, _ = mission.home_deg
    x, y, _ = plan.origin.to_enu(lat, lon, plan.origin.alt_amsl_m)
    return float(x), float(y)


def _import_meanwhile(module: str) -> None:
    """Import `module` on a thread while this one waits for the autopilot process to boot and join (half a wall
    second; the GIL is free meanwhile), so that the score's figure module (matplotlib: half a second too) is ready
    when the flight ends instead of being imported then."""
    threading.Thread(target=importlib.import_module, args=(module,), name=f"import {module}", daemon=True).start()


def flight_faults(faults: Sequence[Fault], mission: Mission, plan: CoveragePlan, params: dict[str, float]
                  ) -> list[Fault]:
    """The `--fault`s against this mission: `farthest` made an item, T or N beyond the flight refused."""
    if not faults:
        return []
    return resolve_faults(list(faults), mission_items_enu(mission, plan), len(mission.items),
                          mission_home_xy(mission, plan),
                          mission_end_estimate_s(mission, plan, params["FW_AIRSPD_TRIM"]))


def log_name(scenario: str, now: dt.datetime | None = None) -> str:
    now = now or dt.datetime.now(dt.UTC)
    return f"{scenario}-{now.strftime('%Y%m%dT%H%M%SZ')}"


def output_folder(path: Path) -> Path:
    """The folder a command writes into, created now: one that cannot be made is bad input, said before
    any work starts."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create the output folder {path}: {exc.strerror or exc}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"the output folder {path} is not writable")
    return path


class Flight:
    """One flight of a mission in SITL, logged and scored."""

    def __init__(self, scenario: Scenario, plan: CoveragePlan, mission: Mission, fence: Fence, out_dir: Path,
                 options: FlightOptions | None = None, *, label: str | None = None, stem: Path | None = None,
                 status: Callable[[FlightStatus], None] | None = None, observers: Sequence[FlightObserver] = ()):
        self.scenario, self.plan, self.mission, self.fence = scenario, plan, mission, fence
        self.options = options = options or FlightOptions()
        self.out_dir = out_dir
        self.autopilot = options.autopilot.autopilot
        self.synchronous = self.autopilot == "embedded"
        """The ground station acts on held sim times only (see the module docstring)."""
        self.sim_timeout_s = options.sim_timeout_s or 3.0 * plan.flight_time_s + 600.0
        self.status = status
        self.observers = tuple(observers)
        """Started once the log holds the plan, stopped when the flight has ended (also on failure); they read
        `samples` and `events` on their own threads and must not block (e.g. harness.replay.live)."""
        self.label = label or scenario.name
        """Stem of the log's file names (before the time stamp)."""
        self.stem = stem
        """The log's path without suffix; None: `out_dir/<label>-<UTC time stamp>`."""
        self.samples: list[TruthSample] = []
        self.events: list[dict] = []
        self._latest: TruthSample | None = None
        self._lock = threading.Lock()
        self.autopilot_pid: int | None = None
        self._sim_events_seen = 0
        self._stalls_seen = 0
        self._sitl: Sitl | None = None
        self._battery_requests: list[str] = []
        self._battery_floors: dict[str, float] = {}
        """Battery fault → the SIM_BAT_MIN_PCT that keeps PX4's estimate between its thresholds."""
        self._battery_hold: str | None = None
        """The battery fault whose pack drains to empty until the vehicle reports its warning."""
        self._failure_requests: list[tuple[Fault, bool, dict]] = []
        self.faults = list(options.faults)
        self.proxy: GcsLinkProxy | None = None
        self._pending = list(self.faults)
        self._active: list[tuple[Fault, dict]] = []
        self.faults_begun: list[dict] = []
        self.vehicle_modes: list[tuple[float, str]] = []
        self.vehicle_texts: list[tuple[float, str]] = []
        self._heard_seen = 0
        self._home_since: float | None = None
        self._airborne = False
        self._loiter_radius_m = 0.0

    def run(self) -> FlightResult:
        stem = self.stem or output_folder(self.out_dir) / log_name(self.label)
        stem.parent.mkdir(parents=True, exist_ok=True)
        log_path = stem.with_suffix(".mcap")
        o = self.options
        params = MAJA_PARAMS
        overrides = dict(o.param_overrides)
        if any(f.kind in SENSOR_FAILURES for f in self.faults):
            overrides = {FAILURE_INJECTION_PARAM: 1, **overrides}
        if overrides:
            params = write_with_overrides(MAJA_PARAMS, overrides, stem.with_suffix(".params"),
                                          check_names=self.autopilot == "embedded")
        origin = self.plan.origin
        home = home_from_scenario(self.scenario)
        lat, lon, _ = origin.to_geodetic(home.x, home.y)
        sim = SimConfig(
            home=GeodeticOrigin(float(lat), float(lon), origin.alt_amsl_m),
            heading_deg=enu_rad_to_compass_deg(home.heading), wind=o.wind, seed=o.seed,
            fence=FenceSpec(self.fence.vertices_deg(origin), self.fence.max_altitude_m,
                            self.fence.exclusions_deg(origin)), speed_factor=o.speed_factor,
        )
        options = SitlOptions.flown_by(
            o.autopilot, sim, params=params, console_log=stem.with_suffix(".autopilot.log"),
            ulog_path=stem.with_suffix(".ulg") if self.autopilot == "px4" else None,
            hold_at_s=ARM_AT_S if self.synchronous else None,
        )
        flown = ParamStore(params)  # what the embedded autopilot flies with; PX4 has the same names
        self._loiter_radius_m = flown["NAV_LOITER_RAD"]
        self._battery_floors = {kind: 100.0 * settling_floor((flown[upper] + flown[lower]) / 2, flown)
                                for kind, (_, upper, lower) in BATTERY_FAULTS.items()}
        wall0 = time.monotonic()
        reason, completed = "not started", False
        outcome = None
        with contextlib.ExitStack() as stack, FlightLogWriter(log_path) as writer:
            if self.faults:  # the link's proxy also hears the vehicle's reaction, whatever the fault
                self.proxy = stack.enter_context(GcsLinkProxy(MAVSDK_BASE_PORT + options.instance, self._sim_time,
                                                              o.seed))
                self._update_faults(writer, set())  # those due at 0 s: a lossy link from the first packet
            writer.write_plan(0.0, self.plan, self.mission, self.fence)
            writer.write_wind(0.0, (0.0, 0.0, 0.0), {"speed_m_s": o.wind.speed_m_s, "from_deg": o.wind.from_deg,
                                                     "turbulence": o.wind.turbulence, "seed": o.seed})
            for observer in self.observers:
                observer.start(self)
            try:
                sitl = Sitl(options)
                sitl.simulator.subscribe(lambda s: self._on_truth(writer, s))  # before it starts: every step logged
                _import_meanwhile("harness.score.plot")
                with sitl:
                    self.autopilot_pid = sitl.autopilot.pid
                    completed, reason = asyncio.run(self._fly(sitl, writer))
                    self._drain_sim_events(sitl, writer)
                    self._drain_heard(writer)
                    outcome = self._outcome
            except (RuntimeError, OSError) as exc:
                reason = f"SITL failed: {exc}"
                self._event(writer, "error", reason, "error")
            except KeyboardInterrupt:
                reason = "interrupted"
                self._event(writer, "error", "interrupted by the user", "error")
                raise
            finally:
                for observer in self.observers:
                    observer.stop()
                wall = time.monotonic() - wall0
                track = self._track() if len(self.samples) > 1 else None
                score = self._score(writer, stem, wall, track) if track is not None else None
        if score is not None and score.failsafe is not None:
            score = self._check_log_kept(log_path, stem, score)
        return FlightResult(log_path, score, completed, reason, wall, track, outcome)

    def _on_truth(self, writer: FlightLogWriter, sample: TruthSample) -> None:
        writer.write_truth(sample)
        with self._lock:
            self.samples.append(sample)
            self._latest = sample

    def _event(self, writer: FlightLogWriter, kind: str, message: str, level: str = "info", **data) -> None:
        t = self._latest.state.time_s if self._latest else 0.0
        writer.write_event(t, kind, message, level, **data)
        self.events.append(live_event(t, kind, message, **data))

    def _drain_sim_events(self, sitl: Sitl, writer: FlightLogWriter) -> None:
        for ev in sitl.simulator.events[self._sim_events_seen:]:
            if ev.kind in ("fence_breach", "timeout", "error"):
                self._event(writer, ev.kind, ev.message, "warning" if ev.kind == "fence_breach" else "error")
        self._sim_events_seen = len(sitl.simulator.events)
        for t, wall in sitl.simulator.stalls[self._stalls_seen:]:
            writer.write_event(t, "sim_stall", f"the simulator stood still for {wall:.1f} s of wall time at "
                                               f"t = {t:.1f} s of sim time", "warning", wall_s=wall)
            self.events.append(live_event(t, "sim_stall", "", wall_s=wall))
            stalled = [e for e in self.faults_begun if e["kind"] == "sim-stall" and "stall_wall_s" not in e]
            if stalled:
                stalled[0]["stall_wall_s"] = wall
        self._stalls_seen = len(sitl.simulator.stalls)

    def _sim_time(self) -> float:
        return self._latest.state.time_s if self._latest else 0.0

    async def _fly(self, sitl: Sitl, writer: FlightLogWriter) -> tuple[bool, str]:
        from mavsdk.asyncio.plugins.action.action import ActionAsync
        from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
        from mavsdk.exceptions import MavsdkError

        route_mavsdk_logs(lambda level, message: self._event(writer, "gcs", message, _level(level)))
        self._outcome = None
        self._sitl = sitl
        try:
            address = self.proxy.mavsdk_address if self.proxy is not None else sitl.options.mavsdk_address
            async with ground_station(address) as system:  # listening while the clock runs to ARM_AT_S: heard at once
                held = {}
                if self.synchronous:  # on a held clock nothing changes but the greeting's answer: seconds
                    await self._advance_until_at_rest(sitl)
                    held = {"sim_timeout_s": 0.0, "wall_minimum_s": HELD_ARMABLE_WALL_S}
                await wait_armable(system, self._sim_time, sitl.autopilot_alive, console_log=sitl.options.console_log,
                                   **held)
                await self._configure_fence(system, writer)
                mission_raw = MissionRawAsync(system)
                fence = [i.to_mavsdk() for i in fence_items(self.fence, self.plan.origin)]
                await again_on_timeout(lambda: mission_raw.upload_geofence(fence))
                await again_on_timeout(lambda: mission_raw.upload_mission([i.to_mavsdk() for i in self.mission.items]))
                await again_on_timeout(ActionAsync(system).arm)
                self._event(writer, "armed", "armed through MAVSDK")
                await again_on_timeout(lambda: start_mission(mission_raw, self._sim_time))
                return await self._watch(sitl, writer, system, mission_raw)
        except RuntimeError as exc:
            self._event(writer, "error", str(exc), "error")
            return False, str(exc)
        except MavsdkError as exc:
            message = f"the autopilot refused a ground-station command ({exc}); its console log says why"
            self._event(writer, "error", message, "error")
            return False, message

    async def _advance_until_at_rest(self, sitl: Sitl) -> None:
        """To ARM_AT_S, then on in AT_REST_STEP_S while the aircraft still rolls or turns on the ground."""
        t = ARM_AT_S
        await self._advance(sitl, t)
        while t < ARM_AT_S + AT_REST_WAIT_MAX_S and not self._at_rest():
            t += AT_REST_STEP_S
            await self._advance(sitl, t)

    def _at_rest(self) -> bool:
        s = self._latest.state if self._latest else None
        return s is None or (s.ground_speed_m_s < AT_REST_GROUND_SPEED_M_S
                             and abs(s.rates_frd_rps[2]) < AT_REST_YAW_RATE_RPS)

    async def _advance(self, sitl: Sitl, t_s: float) -> None:
        """Let the simulator run to sim time `t_s` and hold there."""
        if await asyncio.to_thread(sitl.simulator.advance_to, t_s, HOLD_STALL_S):
            return
        for _ in range(20):  # the link closes a moment before a killed autopilot's exit status is known
            if not sitl.autopilot_alive():
                raise RuntimeError(f"the autopilot process died at t = {self._sim_time():.1f} s of sim time")
            await asyncio.sleep(0.1)
        problem = sitl.simulator.error or (f"its clock stood still at {sitl.simulator.sim_time_s:.2f} s for "
                                           f"{HOLD_STALL_S:g} s of wall time on the way to {t_s:g} s")
        raise RuntimeError(f"the simulator stopped: {problem}")

    async def _configure_fence(self, system, writer: FlightLogWriter) -> None:
        """The uploaded polygon is this flight's fence: PX4's own cylinder (GF_MAX_HOR_DIST about home,
        GF_MAX_VER_DIST) is set to enclose it, so that a parameter file made for another site cannot end the
        mission early with its own, smaller limit."""
        from mavsdk.asyncio.plugins.param.param import ParamAsync

        home = home_from_scenario(self.scenario)
        reach = float(np.hypot(*(self.fence.polygon_enu - (home.x, home.y)).T).max()) + FENCE_CYLINDER_MARGIN_M
        params = ParamAsync(system)
        await again_on_timeout(lambda: params.set_param_float("GF_MAX_HOR_DIST", reach))
        await again_on_timeout(lambda: params.set_param_float("GF_MAX_VER_DIST", float(self.fence.max_altitude_m)))
        self._event(writer, "gcs", f"GF_MAX_HOR_DIST {reach:.0f} m, GF_MAX_VER_DIST "
                                   f"{self.fence.max_altitude_m:.0f} m: around the uploaded fence polygon")

    async def _tick(self, sitl: Sitl, params) -> None:
        """Until the ground station's next look: GCS_TICK_S of sim time (LOSSY_TICK_S on a lossy link; sooner
        where a fault starts or ends), held, with MAVSDK caught up to it through `params` (the system's
        ParamAsync; synchronous); else FREE_TICK_WALL_S of wall time."""
        if not self.synchronous:
            await asyncio.sleep(FREE_TICK_WALL_S)
            return
        held = sitl.simulator.held_at
        now = held if held is not None else self._sim_time()
        tick = LOSSY_TICK_S if self.proxy is not None and self.proxy.loss > 0 else GCS_TICK_S
        target = min(now + tick, self._next_fault_time(now))
        wall0 = time.monotonic()
        await self._advance(sitl, target)
        if self.proxy is not None and self.proxy.silent:
            if not self._loss_heard():  # real time until the vehicle says it lost us (see SILENT_PACE)
                await asyncio.sleep(max(0.0, (target - now) / SILENT_PACE - (time.monotonic() - wall0)))
            return  # the ground station hears nothing: no round trip to wait for
        from mavsdk.exceptions import MavsdkError

        for attempt in range(SYNC_ATTEMPTS):
            try:
                await sync_with_autopilot(params)
                return
            except MavsdkError:
                if attempt == SYNC_ATTEMPTS - 1:
                    raise RuntimeError(f"the ground station lost the autopilot: {SYNC_ATTEMPTS} round trips "
                                       f"unanswered at t = {self._sim_time():.1f} s") from None

    def _loss_heard(self) -> bool:
        """Whether the vehicle has said, since the link fell silent, that it lost the ground station."""
        since = max((e["t_s"] for e in self.faults_begun if e["kind"] == "datalink-loss"), default=math.inf)
        return any(t >= since and text.startswith("Connection to ground station lost")
                   for t, text in self.vehicle_texts)

    def _next_fault_time(self, after: float) -> float:
        """The next sim time after `after` at which a fault starts or ends (inf: none)."""
        times = [f.at_s for f in self._pending if f.at_s is not None]
        times += [entry["end_s"] for _, entry in self._active if entry["end_s"] is not None]
        return min((t for t in times if t > after + 1e-6), default=math.inf)

    def _update_faults(self, writer: FlightLogWriter, reached: set[int]) -> None:
        """Start the faults whose time or mission item has come, end those whose duration is over."""
        t = self._sim_time()
        for f in list(self._pending):
            if f.kind == "sim-stall" and self._sitl is None:
                continue  # before the simulator runs there is nothing to stall: at its first tick
            if (f.at_s is not None and t >= f.at_s - 1e-6) or (f.at_item is not None and f.at_item in reached):
                self._pending.remove(f)
                entry = {"kind": f.kind, "text": f.text, "t_s": t,
                         "end_s": t + f.duration_s if f.duration_s is not None else None}
                self._set_fault(f, True, entry)
                self._active.append((f, entry))
                self.faults_begun.append(entry)
                self._event(writer, "fault", f"fault injected: {f.text}", "warning", fault=f.kind)
        for f, entry in list(self._active):
            if entry["end_s"] is not None and t >= entry["end_s"] - 1e-6:
                self._active.remove((f, entry))
                self._set_fault(f, False, entry)
                self._event(writer, "fault_end", f"fault ended: {f.text}", fault=f.kind)

    def _set_fault(self, f: Fault, on: bool, entry: dict) -> None:
        if f.kind in SENSOR_FAILURES:
            self._failure_requests.append((f, on, entry))
        elif f.kind == "sim-stall" and on:
            self._sitl.simulator.stall(f.value)
        elif f.kind in BATTERY_KINDS and on:
            self._battery_requests.append(f.kind)
        elif f.kind == "datalink-loss":
            self.proxy.silent = on
        elif f.kind == "packet-loss":
            self.proxy.loss = f.value if on else 0.0

    async def _inject_failures(self, system, writer: FlightLogWriter) -> None:
        """Sensor faults through MAVSDK's Failure plugin, as a user injects them into PX4 SITL: MAV_CMD_INJECT_FAILURE
        with the kind's unit and type (FAILURE_TYPE_OK when the fault ends). The autopilot's answer, the MAV_RESULT
        of its COMMAND_ACK as heard on the link (and MAVSDK's reading of it), goes into the fault's entry as
        `injection` (`recovery` for the OK); a refusal is logged as a warning, and the flight goes on."""
        from mavsdk.asyncio.plugins.failure.failure import FailureAsync
        from mavsdk.plugins.failure import FailureError, FailureType, FailureUnit

        while self._failure_requests:
            f, on, entry = self._failure_requests.pop(0)
            unit, kind = SENSOR_FAILURES[f.kind]
            kind = kind if on else mavlink.FAILURE_TYPE_OK
            heard_before = len(self.proxy.command_acks)
            try:
                await FailureAsync(system).inject(FailureUnit(unit), FailureType(kind), 0)
                mavsdk_result = "SUCCESS"
            except FailureError as exc:
                mavsdk_result = exc.result.name
            acks = [(t, r) for t, c, r in self.proxy.command_acks[heard_before:] if c == mavlink.MAV_CMD_INJECT_FAILURE]
            result = mavlink.enums["MAV_RESULT"][acks[-1][1]].name if acks else None
            answer = {"unit": mavlink.enums["FAILURE_UNIT"][unit].name,
                      "type": mavlink.enums["FAILURE_TYPE"][kind].name, "mav_result": result,
                      "mavsdk_result": mavsdk_result, "t_s": acks[-1][0] if acks else None}
            entry["injection" if on else "recovery"] = answer
            accepted = result == "MAV_RESULT_ACCEPTED"
            self._event(writer, "failure_injection", f"MAV_CMD_INJECT_FAILURE {answer['unit']} {answer['type']} "
                                                     f"({f.text}): {result or 'no answer'} (MAVSDK {mavsdk_result})",
                        "info" if accepted else "warning", fault=f.kind, mav_result=result)

    async def _drain_battery(self, system, writer: FlightLogWriter) -> None:
        """Battery faults through the simulated battery, as a user does in PX4 SITL, in two steps. PX4 estimates
        the charge from the simulated voltage through a filter that lags it by tens of seconds (see
        harness/autopilot/battery.py), so a floor between the thresholds is reached late or, with the voltage
        raised by PX4's load compensation, never. First SIM_BAT_MIN_PCT 0 and SIM_BAT_DRAIN BATTERY_DRAIN_S: the
        pack empties and the estimate falls as fast as PX4 lets it; once the vehicle's BATTERY_STATUS reports the
        asked-for warning, SIM_BAT_MIN_PCT rises to where the estimate settles between that warning's thresholds
        (low: between BAT_LOW_THR and BAT_CRIT_THR), so that it goes no further (critical: no emergency)."""
        from mavsdk.asyncio.plugins.param.param import ParamAsync

        while self._battery_requests:
            kind = self._battery_requests.pop(0)
            params = ParamAsync(system)
            await again_on_timeout(functools.partial(params.set_param_float, "SIM_BAT_DRAIN", BATTERY_DRAIN_S))
            await again_on_timeout(functools.partial(params.set_param_float, "SIM_BAT_MIN_PCT", 0.0))
            self._battery_hold = kind
            self._event(writer, "gcs", f"{kind}: SIM_BAT_MIN_PCT 0 %, SIM_BAT_DRAIN {BATTERY_DRAIN_S:g} s until "
                                       "the vehicle reports the warning (the simulated battery)")
        kind = self._battery_hold
        if kind is None or self.proxy is None:
            return
        reported = self.proxy.battery_charge_state
        if CHARGE_STATES[BATTERY_FAULTS[kind][0]] <= reported <= CHARGE_STATES[-1]:
            self._battery_hold = None
            floor = self._battery_floors[kind]
            await again_on_timeout(functools.partial(ParamAsync(system).set_param_float, "SIM_BAT_MIN_PCT", floor))
            self._event(writer, "gcs", f"{kind}: warning reported (charge state {reported}); SIM_BAT_MIN_PCT "
                                       f"{floor:.1f} %, where the estimate settles between the thresholds")

    def _drain_heard(self, writer: FlightLogWriter) -> None:
        """What the vehicle transmitted (heard on its side of the link) into the log's events."""
        if self.proxy is None:
            return
        for h in self.proxy.heard[self._heard_seen:]:
            if h.kind == "mode":
                name = mavsdk_name(int(h.value))
                self.vehicle_modes.append((h.t_s, name))
                writer.write_event(h.t_s, "vehicle_mode", f"the vehicle transmitted mode {name}", "info", mode=name)
            else:
                self.vehicle_texts.append((h.t_s, str(h.value)))
                writer.write_event(h.t_s, "vehicle_text", str(h.value), "info")
        self._heard_seen = len(self.proxy.heard)

    def _failsafe_end(self) -> str | None:
        """After a fault, once airborne: "landed" once back on the ground; "home" once returning (the vehicle
        transmits RETURN_TO_LAUNCH) and over home for HOME_HOLD_S; else None."""
        if not self.faults_begun or self._latest is None:
            return None
        s = self._latest.state
        if s.alt_agl_m > AIRBORNE_AGL_M:
            self._airborne = True
        if not self._airborne:
            return None
        x, y, _ = self.plan.origin.to_enu(s.lat_deg, s.lon_deg, s.alt_amsl_m)
        if s.alt_agl_m < 1.0 and math.hypot(s.vel_ned_m_s[0], s.vel_ned_m_s[1]) < 1.0:
            return "landed"
        home = home_from_scenario(self.scenario)
        returning = bool(self.vehicle_modes) and self.vehicle_modes[-1][1] == "RETURN_TO_LAUNCH"
        if not returning or math.hypot(x - home.x, y - home.y) > self._loiter_radius_m + HOME_MARGIN_M:
            self._home_since = None
            return None
        self._home_since = self._home_since if self._home_since is not None else s.time_s
        return "home" if s.time_s - self._home_since >= HOME_HOLD_S else None

    async def _watch(self, sitl: Sitl, writer: FlightLogWriter, system, mission_raw) -> tuple[bool, str]:
        from mavsdk.asyncio.plugins.param.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

        telemetry = TelemetryAsync(system)
        params = ParamAsync(system)  # the looks' round trips, through one plugin (not one made per look)
        end_item = self.mission.path_end_seq
        state = {"mode": "", "current": 0, "reached": set()}

        async def positions() -> None:
            async for pos in telemetry.subscribe_position():
                writer.write_telemetry(self._sim_time(), Telemetry(
                    lat_deg=pos.latitude_deg, lon_deg=pos.longitude_deg, rel_alt_m=pos.relative_altitude_m,
                    abs_alt_m=pos.absolute_altitude_m, flight_mode=state["mode"] or None,
                    mission_current=state["current"], mission_total=len(self.mission.items)))

        task = asyncio.ensure_future(positions())
        matcher = ProgressMatcher.for_plan(self.plan)
        deadline = self._sim_time() + self.sim_timeout_s
        try:
            while True:
                await self._tick(sitl, params)
                self._drain_sim_events(sitl, writer)
                self._drain_heard(writer)
                mode = (await telemetry.flight_mode()).name
                if mode != state["mode"]:
                    state["mode"] = mode
                    self._event(writer, "mode", f"flight mode {mode}", mode=mode)
                p = await mission_raw.mission_progress()
                for seq in range(state["current"], min(p.current, p.total)):
                    if seq not in state["reached"]:
                        state["reached"].add(seq)
                        self._event(writer, "item_reached", f"mission item {seq} reached", seq=seq)
                state["current"] = max(state["current"], p.current)
                self._update_faults(writer, state["reached"])
                await self._drain_battery(system, writer)
                await self._inject_failures(system, writer)
                xte = None
                if self._latest is not None:
                    s = self._latest.state
                    x, y, z = self.plan.origin.to_enu(s.lat_deg, s.lon_deg, s.alt_amsl_m)
                    course = math.atan2(s.vel_ned_m_s[0], s.vel_ned_m_s[1])
                    match = matcher.update(x, y, z / self.plan.altitude_agl_m, course)
                    xte = match.xte_m if match else None
                if self.status:
                    self.status(FlightStatus(self._sim_time(), state["current"], len(self.mission.items), xte,
                                             state["mode"]))
                if end_item in state["reached"] or await mission_raw.is_mission_finished():
                    self._event(writer, "mission_finished", f"the autopilot reached mission item {end_item}, the "
                                                            f"end of the path; it now holds over home")
                    return True, "mission finished"
                outcome = self._failsafe_end()
                if outcome is not None:
                    self._outcome = outcome
                    message = ("the aircraft landed after the fault" if outcome == "landed" else
                               f"the aircraft returned home after the fault and held there {HOME_HOLD_S:g} s")
                    self._event(writer, "failsafe_end", message, outcome=outcome)
                    return False, message
                if not sitl.autopilot_alive():
                    message = f"the autopilot process died at t = {self._sim_time():.1f} s of sim time"
                    self._event(writer, "error", message, "error")
                    return False, message
                if sitl.simulator.error:
                    message = f"the simulator stopped: {sitl.simulator.error}"
                    self._event(writer, "error", message, "error")
                    return False, message
                if self._sim_time() > deadline:
                    message = f"the mission did not finish within {self.sim_timeout_s:.0f} s of sim time"
                    self._event(writer, "timeout", message, "error")
                    return False, message
        finally:
            task.cancel()

    def _track(self) -> Track:
        with self._lock:
            return Track.from_truth(self.samples, self.plan.origin)

    def _score(self, writer: FlightLogWriter, stem: Path, wall_time_s: float, track: Track) -> Score:
        from harness.score.plot import plot_flight

        score = score_track(self.plan, track, self.fence, wall_time_s, self.events, self.mission.path_end_seq,
                            self.mission.path_start_seq)
        if self.faults_begun:
            home = home_from_scenario(self.scenario)
            score = replace(score, failsafe=failsafe_section(
                self.faults_begun, self.vehicle_modes, self.vehicle_texts, track, (home.x, home.y),
                self._loiter_radius_m, self.fence, self.proxy.battery_pct if self.proxy else None))
        writer.write_score(track.t_s[-1], score.to_dict())
        score.save(stem.with_suffix(".score.json"))
        plot_flight(self.plan, track, score, stem.with_suffix(".png"))
        return score

    def _check_log_kept(self, log_path: Path, stem: Path, score: Score) -> Score:
        """Read the closed log back: did it keep every truth record up to the end? Into the failsafe section
        and the .score.json (the log's own /score record was written before this could be known)."""
        with self._lock:
            flown = len(self.samples)
        log = read_log(log_path)
        truth = log.messages.get("/sim/truth", [])
        kept = {"log_truth_records": len(truth), "truth_samples_flown": flown,
                "log_complete": len(truth) == flown and bool(truth)}
        score = replace(score, failsafe=[{**entry, **kept} for entry in score.failsafe])
        score.save(stem.with_suffix(".score.json"))
        return score
