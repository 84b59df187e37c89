"""`harness sitl` as a user runs it: a PX4 fixed-wing appears on MAVSDK's port, becomes armable on
the simulator's sensors, and Ctrl-C stops both processes."""

import asyncio
import signal
import subprocess
import sys
import time

from harness.gcs import ground_station
from tests.autopilot.sitl import GCS_BASE_PORT, free_instance, stop_process


def _autopilot_running(instance: int) -> bool:
    found = subprocess.run(["pgrep", "-f", f"harness.autopilot --instance {instance} "], capture_output=True)
    return found.returncode == 0


async def test_card_harness_sitl_serves_mavsdk_and_stops_cleanly_on_ctrl_c():
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    instance = free_instance()
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli", "sitl", "--instance", str(instance),
                             "--speed-factor", "4"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 30.0) as system:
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
