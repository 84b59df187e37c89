"""SITL helpers for the autopilot cards: instance numbers, process start/stop by PID, a raw GCS."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from pymavlink import mavutil

from harness.flight.sitl import port_free

REPO = Path(__file__).resolve().parents[2]
GCS_BASE_PORT = 14540
SIM_BASE_PORT = 4560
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


class Gcs:
    """A raw pymavlink ground station on the MAVSDK port 14540+N (sysid 245, compid 190)."""

    def __init__(self, instance: int) -> None:
        self.target = 1 + instance
        self.conn = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{GCS_BASE_PORT + instance}",
            source_system=245,
            source_component=190,
            dialect="common",
        )
        self.mav = self.conn.mav

    def wait_heartbeat(self, timeout_s: float = 10.0):
        hb = self.conn.wait_heartbeat(timeout=timeout_s)
        assert hb is not None, "no HEARTBEAT from the autopilot"
        return hb

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def recv(self, kind: str | list[str], timeout_s: float = 3.0, cond=None):
        """Next message of that type (and condition) within timeout_s wall seconds, else None."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(
                type=kind, blocking=True, timeout=max(deadline - time.monotonic(), 0.01)
            )
            if msg is not None and (cond is None or cond(msg)):
                return msg
        return None

    def drain(self) -> None:
        while self.conn.recv_match(blocking=False) is not None:
            pass

    def close(self) -> None:
        self.conn.close()
