"""The ground-station side: unmodified MAVSDK (4.x, ctypes core) talking to whichever autopilot runs.

MAVSDK's core prints its own log lines on stdout; they go to a sink here instead (the flight log's
events, or nowhere), so that tables and progress bars stay readable.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import AsyncIterator, Callable, Sequence
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from mavsdk.logging import LogLevel, log_subscribe
from pymavlink.dialects.v20 import common as mavlink

LogSink = Callable[[str, str], None]


def route_mavsdk_logs(sink: LogSink | None = None, min_level: LogLevel = LogLevel.WARN) -> None:
    """Send MAVSDK's log lines at `min_level` or above to sink(level, message); drop the rest."""

    def handle(level: LogLevel, message: str, file: str | None, line: int) -> bool:
        if sink is not None and level >= min_level:
            sink(level.name.lower(), message)
        return True

    log_subscribe(handle)


@asynccontextmanager
async def ground_station(address: str, timeout_s: float = 30.0) -> AsyncIterator[Any]:
    """A MAVSDK ground station connected to the first autopilot heard on `address`; yields its System."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        await sdk.add_any_connection(address)
        system = await sdk.first_autopilot(timeout_s=timeout_s)
        if system is None:
            raise RuntimeError(f"no autopilot appeared on {address} within {timeout_s:g} s")
        yield system


async def _greet(system: Any) -> None:
    """One ground-station HEARTBEAT now: MAVSDK's own 1 Hz timer sends its first a second after it hears the
    autopilot, and until then the autopilot's pre-arm check for a ground station fails (a wall second of every
    flight, with the sim clock held meanwhile)."""
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync, MavlinkMessage

    fields = {"type": mavlink.MAV_TYPE_GCS, "autopilot": mavlink.MAV_AUTOPILOT_INVALID, "base_mode": 0,
              "custom_mode": 0, "system_status": mavlink.MAV_STATE_ACTIVE, "mavlink_version": 3}
    await MavlinkDirectAsync(system).send_message(MavlinkMessage("HEARTBEAT", fields_json=json.dumps(fields)))


PREFLIGHT_FAIL = "Preflight Fail: "
"""How PX4's health checks (and the embedded autopilot's) begin the text of a failed check."""


def last_preflight_failure(texts: Sequence[str], console_log: Path | None) -> str | None:
    """The newest failed pre-flight check the autopilot announced: among the STATUSTEXTs heard, else on its console
    (PX4 says a check's result when it changes, so a ground station that came later never heard it)."""
    lines = list(texts)
    if console_log is not None and console_log.is_file():
        lines = [*console_log.read_text(errors="replace").splitlines(), *lines]
    failed = [line[line.index(PREFLIGHT_FAIL):].strip() for line in lines if PREFLIGHT_FAIL in line]
    return failed[-1] if failed else None


async def wait_armable(system: Any, sim_time: Callable[[], float], alive: Callable[[], bool],
                       sim_timeout_s: float = 120.0, wall_minimum_s: float = 15.0, wall_guard_s: float = 120.0,
                       console_log: Path | None = None) -> None:
    """Until the autopilot reports it can arm (its pre-arm checks on the simulator's sensors).

    Bounded by sim time, but never by less than `wall_minimum_s` of wall time: one pre-arm check, a
    ground-station heartbeat, runs on MAVSDK's wall clock (1 Hz), and at 100× real time 120 s of sim time
    pass in about a second; and never by more than `wall_guard_s`, for a clock that is held meanwhile (a caller
    that holds it passes `sim_timeout_s` 0: nothing on the vehicle changes then but the ground station's check).
    The error quotes the newest failed pre-flight check (`last_preflight_failure`), which says why."""
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    telemetry = TelemetryAsync(system)  # listening for SYS_STATUS before the greeting that the answer reports
    texts: list[str] = []

    async def listen() -> None:
        async for status in telemetry.subscribe_status_text():
            texts.append(status.text.rstrip("\t"))

    listener = asyncio.ensure_future(listen())
    try:
        await _greet(system)
        sim0 = sim_time()
        wall0 = time.monotonic()
        while not (await telemetry.health()).is_armable:
            if not alive():
                raise RuntimeError("the autopilot process died before it was armable")
            wall = time.monotonic() - wall0
            if (sim_time() >= sim0 + sim_timeout_s and wall > wall_minimum_s) or wall > wall_guard_s:
                failure = last_preflight_failure(texts, console_log)
                said = f": {failure}" if failure else ""
                elapsed = sim_time() - sim0
                when = f"in {elapsed:.1f} s of sim time" if elapsed > 0 else f"with the sim clock held at {sim0:.1f} s"
                raise RuntimeError(f"the autopilot never became armable {when} ({wall:.0f} s of wall time){said}")
            await asyncio.sleep(0.05)
    finally:
        listener.cancel()


async def start_mission(mission_raw: Any, sim_time: Callable[[], float], sim_timeout_s: float = 10.0,
                        wall_guard_s: float = 30.0) -> None:
    """Start the uploaded mission, retrying while the autopilot DENIES it: PX4's navigator checks a new
    mission asynchronously, and until it has, AUTO_MISSION "is currently not available". Bounded by sim time,
    and by `wall_guard_s` for a clock that is held meanwhile."""
    from mavsdk.plugins.mission_raw.mission_raw import MissionRawError, MissionRawResult

    deadline = sim_time() + sim_timeout_s
    wall_deadline = time.monotonic() + wall_guard_s
    while True:
        try:
            await mission_raw.start_mission()
            return
        except MissionRawError as exc:
            if exc.result != MissionRawResult.DENIED or sim_time() > deadline or time.monotonic() > wall_deadline:
                raise
        await asyncio.sleep(0.1)


GCS_ATTEMPTS = 5
"""How often the ground station repeats a command or transfer that MAVSDK gave up on with a timeout."""


async def again_on_timeout(call: Callable[[], Any], attempts: int = GCS_ATTEMPTS) -> Any:
    """`await call()`, repeated while MAVSDK reports a TIMEOUT (its own retries spent, as on a lossy link): what
    an operator does with QGroundControl's upload button. Any other result is raised at once."""
    from mavsdk.exceptions import MavsdkError

    for attempt in range(attempts):
        try:
            return await call()
        except MavsdkError as exc:
            if getattr(getattr(exc, "result", None), "name", "") != "TIMEOUT" or attempt == attempts - 1:
                raise
    return None


SYNC_PARAM = "NAV_LOITER_RAD"
"""Any parameter both autopilots have: reading it is the round trip of `sync_with_autopilot`."""


async def sync_with_autopilot(params: Any) -> None:
    """One request-and-answer through the autopilot (a parameter read through the system's ParamAsync). MAVSDK
    handles an autopilot's messages in the order they arrive, so when this returns it has handled everything the
    autopilot sent before answering: with the sim clock held, the ground station's view is exactly that of the held
    time."""
    await params.get_param_float(SYNC_PARAM)
