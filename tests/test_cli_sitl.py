"""`harness sitl` as a user runs it: a PX4 fixed-wing appears on MAVSDK's port, becomes armable on
the simulator's sensors, and Ctrl-C stops both processes."""

import asyncio
import signal
import subprocess
import sys
import time

from tests.autopilot.sitl import GCS_BASE_PORT, free_instance, stop_process


def _autopilot_running(instance: int) -> bool:
    found = subprocess.run(["pgrep", "-f", f"harness.autopilot --instance {instance} "], capture_output=True)
    return found.returncode == 0


async def test_card_harness_sitl_serves_mavsdk_and_stops_cleanly_on_ctrl_c():
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    instance = free_instance()
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli", "sitl", "--instance", str(instance),
                             "--speed-factor", "4"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(cfg) as sdk:
            await sdk.add_any_connection(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}")
            system = await sdk.first_autopilot(timeout_s=30.0)
            assert system is not None
            assert (await system.autopilot_type()).name == "PX4"
            assert (await system.vehicle_type()).name == "FIXED_WING"
            telemetry = TelemetryAsync(system)
            deadline = time.monotonic() + 30.0
            while not (await telemetry.health()).is_armable:
                assert time.monotonic() < deadline, "never armable on the simulator's sensors"
                await asyncio.sleep(0.2)
        assert _autopilot_running(instance)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, err
        assert f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}" in out and "SITL stopped." in out
        assert not _autopilot_running(instance)
    finally:
        stop_process(proc)
