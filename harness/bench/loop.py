"""The real-time factor of the SITL lockstep loop (simulator + embedded autopilot), with and without a MAVSDK
client. In-flight figures come from `harness fly` (its score's real-time factor), which adds guidance, logging
and scoring."""

from __future__ import annotations

import asyncio
import time
from collections.abc import Iterator, Sequence

from harness.bench import machine
from harness.flight.gcs import ground_station, route_mavsdk_logs
from harness.flight.sitl import Sitl, SitlOptions
from harness.sim.server import SimConfig


def loop(rates_hz: Sequence[int], sim_seconds: float, instance: int) -> Iterator[str]:
    """The lockstep loop's own cost at each exchange rate: the aircraft on its gear, the autopilot running its
    loops and telemetry, with and without a MAVSDK client streaming."""
    route_mavsdk_logs(None)
    yield machine()
    yield "| exchange rate | MAVSDK client attached | sim s | wall s | real-time factor |\n|---|---|---|---|---|"
    for rate in rates_hz:
        for with_client in (False, True):
            with Sitl(SitlOptions(SimConfig(instance=instance), exchange_rate_hz=rate)) as sitl:
                t0, s0 = time.monotonic(), sitl.simulator.sim_time_s
                if with_client:
                    asyncio.run(_attached(sitl, s0 + sim_seconds))
                else:
                    sitl.simulator.wait_for_sim_time(s0 + sim_seconds, wall_guard_s=600.0)
                wall, sim = time.monotonic() - t0, sitl.simulator.sim_time_s - s0
            yield f"| {rate} Hz | {'yes' if with_client else 'no'} | {sim:.0f} | {wall:.1f} | {sim / wall:.0f}× |"


async def _attached(sitl: Sitl, until_s: float) -> None:
    """A MAVSDK client streaming positions until the sim clock reaches `until_s`."""
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    async with ground_station(sitl.options.mavsdk_address) as system:
        async def drain() -> None:
            async for _ in TelemetryAsync(system).subscribe_position():
                pass

        task = asyncio.ensure_future(drain())
        while sitl.simulator.sim_time_s < until_s:
            await asyncio.sleep(0.05)
        task.cancel()
