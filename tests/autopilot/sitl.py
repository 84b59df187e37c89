"""SITL helpers for the autopilot cards: instance numbers, process start/stop by PID, a raw GCS."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")


from harness.flight.sitl import MAVSDK_BASE_PORT as GCS_BASE_PORT
from harness.flight.sitl import port_free
from harness.sim.server import BASE_PORT as SIM_BASE_PORT
from harness.upload_parity import RawGcs
from planner.geodesy import THESIS_AIRFIELD

REPO = Path(__file__).resolve().parents[2]
_used: set[int] = set()


def free_instance(px4: bool = False) -> int:
    """An instance number whose simulator and MAVSDK ports are free (never 10: 14540+10 is QGC's).

    PX4 serves MAVSDK on 14540+N only for N <= 9 (above, all instances share 14549)."""
    for n in range(1, 10) if px4 else range(20 + os.getpid() % 40, 100):
        if n in _used:
            continue
        if port_free(socket.SOCK_STREAM, SIM_BASE_PORT + n) and port_free(
            socket.SOCK_DGRAM, GCS_BASE_PORT + n
        ):
            _used.add(n)
            return n
    raise RuntimeError("no free SITL instance number")


def stop_process(proc: subprocess.Popen, timeout_s: float = 5.0) -> int | None:
    """SIGINT by PID (the clean path), SIGKILL if it does not exit in time."""
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout_s)
    return proc.returncode


def start_autopilot(instance: int, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "harness.autopilot", "--instance", str(instance), *extra],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


class Gcs(RawGcs):
    """The harness's raw ground station, home at the thesis airfield."""

    def __init__(self, instance: int) -> None:
        super().__init__(instance, THESIS_AIRFIELD)
