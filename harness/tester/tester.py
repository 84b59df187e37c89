"""A ground station that flies one vehicle through MAVSDK with the verbs of PX4's mavsdk_tests `AutopilotTester`
(test/mavsdk_tests/autopilot_tester.h): wait_until_ready, arm, takeoff, land, goto, upload_mission,
execute_mission, execute_rtl, wait_until_disarmed, ….

Every wait is on the simulator's clock (the truth), bounded by a wall-clock guard, and reports how it ended
instead of failing: a flight is flown once and several cards read it, each with its own verdict. What the ground
station saw (flight modes, landed states, status texts, mission progress) is kept, stamped with sim time.
Positions are ENU metres about the tester's origin (home); missions are `harness.mission` items.
"""

from __future__ import annotations

import asyncio
import inspect
import math
import time
from collections.abc import AsyncIterator, Awaitable, Callable, Sequence
from contextlib import asynccontextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Generic, NamedTuple, TypeVar

from harness.flight.gcs import ground_station, start_mission, wait_armable
from harness.mission.items import FRAME_GLOBAL_RELATIVE_ALT, FRAME_MISSION, MissionItem, deg_to_e7, renumber
from harness.tester.truth import Truth, TruthRow
from planner.geodesy import GeodeticOrigin

V = TypeVar("V")
POLL_S = 0.05
"""Wall time between two looks at a wait's condition."""


class Seen(NamedTuple, Generic[V]):
    """Something the ground station saw, at the sim time it saw it."""

    t_s: float
    value: V


@dataclass(frozen=True)
class Waited:
    """How a wait ended: whether its condition held, the sim times it began and ended, the wall time it took."""

    ok: bool
    start_s: float
    end_s: float
    wall_s: float

    def __bool__(self) -> bool:
        return self.ok

    @property
    def real_time_factor(self) -> float:
        return (self.end_s - self.start_s) / self.wall_s


def nav_item(origin: GeodeticOrigin, command: int, east_m: float, north_m: float, alt_m: float, p1: float = 0.0,
             p2: float = 0.0, p3: float = 0.0) -> MissionItem:
    """An item with a position (ENU metres about `origin`, altitude above home); yaw (param4) NaN: unchanged."""
    lat, lon, _ = origin.to_geodetic(east_m, north_m)
    return MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT, command, 0, 1, p1, p2, p3, math.nan, deg_to_e7(lat),
                       deg_to_e7(lon), alt_m)


def do_item(command: int, p1: float = 0.0, p2: float = 0.0) -> MissionItem:
    """An item without a position (MAV_FRAME_MISSION)."""
    return MissionItem(0, FRAME_MISSION, command, 0, 1, p1, p2)


class AutopilotTester:
    """One MAVSDK ground station on one vehicle; `async with AutopilotTester.connect(…) as tester:`."""

    def __init__(self, system: Any, truth: Truth, origin: GeodeticOrigin, alive: Callable[[], bool],
                 console_log: Path | None = None) -> None:
        from mavsdk.asyncio.plugins.action.action import ActionAsync
        from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
        from mavsdk.asyncio.plugins.param.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

        self.system, self.truth, self.origin, self.alive = system, truth, origin, alive
        self.console_log = console_log
        """Where the autopilot's console goes: what it says there that a late ground station never hears."""
        self.telemetry, self.action = TelemetryAsync(system), ActionAsync(system)
        self.mission_raw, self.param = MissionRawAsync(system), ParamAsync(system)
        self.modes: list[Seen[str]] = []
        """Flight modes as entered (MAVSDK's names)."""
        self.landed_states: list[Seen[str]] = []
        self.texts: list[Seen[str]] = []
        self.progress: list[Seen[int]] = []
        """Every mission progress report: the current item's seq."""

    @classmethod
    @asynccontextmanager
    async def connect(cls, address: str, truth: Truth, origin: GeodeticOrigin, alive: Callable[[], bool],
                      timeout_s: float = 20.0, console_log: Path | None = None) -> AsyncIterator[AutopilotTester]:
        """The tester on the first autopilot heard on `address`, watching it until the block ends."""
        async with ground_station(address, timeout_s) as system:
            tester = cls(system, truth, origin, alive, console_log)
            t = tester.telemetry
            watchers = [asyncio.ensure_future(w) for w in (
                tester._watch(t.subscribe_flight_mode(), tester.modes, lambda m: m.name, changes_only=True),
                tester._watch(t.subscribe_landed_state(), tester.landed_states, lambda s: s.name, changes_only=True),
                tester._watch(t.subscribe_status_text(), tester.texts, lambda s: s.text),
                tester._watch(tester.mission_raw.subscribe_mission_progress(), tester.progress, lambda p: p.current),
            )]
            try:
                yield tester
            finally:
                for w in watchers:
                    w.cancel()

    async def _watch(self, stream: AsyncIterator[Any], seen: list[Seen], value: Callable[[Any], Any],
                     changes_only: bool = False) -> None:
        async for msg in stream:
            v = value(msg)
            if not (changes_only and seen and seen[-1].value == v):
                seen.append(Seen(self.truth.poll(), v))

    @property
    def now_s(self) -> float:
        return self.truth.poll()

    @property
    def last(self) -> TruthRow:
        """The latest truth row."""
        return self.truth.rows[-1]

    @property
    def flight_mode(self) -> str | None:
        return self.modes[-1].value if self.modes else None

    async def wait_until_ready(self) -> None:
        """Until the vehicle can arm (its pre-arm checks on the simulator's sensors, a ground station heard)."""
        await wait_armable(self.system, self.truth.poll, self.alive, console_log=self.console_log)

    async def arm(self) -> None:
        await self.action.arm()

    async def takeoff(self) -> None:
        await self.action.takeoff()

    async def land(self) -> None:
        await self.action.land()

    async def execute_rtl(self) -> None:
        await self.action.return_to_launch()

    async def goto(self, east_m: float, north_m: float, alt_m: float) -> None:
        """Reposition to a point (altitude above home): MAVSDK's goto_location, DO_REPOSITION."""
        lat, lon, _ = self.origin.to_geodetic(east_m, north_m)
        await self.action.goto_location(float(lat), float(lon), self.origin.alt_amsl_m + alt_m, 0.0)

    async def upload_mission(self, items: Sequence[MissionItem]) -> tuple[MissionItem, ...]:
        """Upload the items numbered 0..n−1, the first current; returns them as sent."""
        sent = renumber(list(items))
        await self.mission_raw.upload_mission([it.to_mavsdk() for it in sent])
        return sent

    async def download_mission(self) -> tuple[MissionItem, ...]:
        return tuple(MissionItem.from_mavsdk(it) for it in await self.mission_raw.download_mission())

    async def upload_geofence(self, items: Sequence[MissionItem]) -> None:
        await self.mission_raw.upload_geofence([it.to_mavsdk() for it in items])

    async def download_geofence(self) -> tuple[MissionItem, ...]:
        return tuple(MissionItem.from_mavsdk(it) for it in await self.mission_raw.download_geofence())

    async def start_mission(self) -> None:
        await start_mission(self.mission_raw, self.truth.poll)

    async def execute_mission(self, sim_timeout_s: float, wall_guard_s: float = 120.0) -> Waited:
        """Start the uploaded mission and wait until MAVSDK reports it finished."""
        await self.start_mission()
        return await self.wait_until(self.mission_raw.is_mission_finished, sim_timeout_s, wall_guard_s)

    async def wait_until(self, condition: Callable[[], bool | Awaitable[bool]], sim_timeout_s: float,
                         wall_guard_s: float = 120.0) -> Waited:
        """Until `condition()` (a function or a coroutine function) holds, at most `sim_timeout_s` of sim time."""
        start, wall0 = self.truth.poll(), time.monotonic()
        ok = False
        while time.monotonic() - wall0 < wall_guard_s:
            now = self.truth.poll()
            held = condition()
            if inspect.isawaitable(held):
                held = await held
            if held:
                ok = True
                break
            if now > start + sim_timeout_s:
                break
            await asyncio.sleep(POLL_S)
        return Waited(ok, start, self.truth.poll(), time.monotonic() - wall0)

    async def sleep_for(self, sim_s: float) -> Waited:
        return await self.wait_until(lambda: False, sim_s)

    async def wait_for_flight_mode(self, mode: str, sim_timeout_s: float) -> Waited:
        return await self.wait_until(lambda: self.flight_mode == mode, sim_timeout_s)

    async def wait_until_disarmed(self, sim_timeout_s: float, wall_guard_s: float = 120.0) -> Waited:
        async def disarmed() -> bool:
            return not await self.telemetry.armed()

        return await self.wait_until(disarmed, sim_timeout_s, wall_guard_s)

    async def wait_until_near(self, east_m: float, north_m: float, radius_m: float, sim_timeout_s: float,
                              alt_m: float | None = None, alt_tolerance_m: float = 5.0) -> Waited:
        """Until the aircraft is within `radius_m` of the point (and `alt_tolerance_m` of `alt_m` if given)."""
        def near() -> bool:
            r = self.last
            return r.distance_m(east_m, north_m) < radius_m and (alt_m is None or abs(r.up_m - alt_m) < alt_tolerance_m)

        return await self.wait_until(near, sim_timeout_s)

    def mode_names(self) -> list[str]:
        return [s.value for s in self.modes]

    def entered(self, mode: str) -> list[float]:
        """Sim times at which the flight mode was entered."""
        return [s.t_s for s in self.modes if s.value == mode]

    def item_window(self, seq: int) -> tuple[float, float]:
        """Sim times from when mission item `seq` became current to when a later one did."""
        t0 = next(s.t_s for s in self.progress if s.value == seq)
        return t0, next(s.t_s for s in self.progress if s.value > seq)

    def rows_between(self, t0_s: float, t1_s: float) -> list[TruthRow]:
        return [r for r in self.truth.rows if t0_s <= r.t_s <= t1_s]
