"""SITL instance numbers for flights that run at the same time on one machine: each flight holds an exclusive
lock on its number (a file lock, so every process of every campaign on the machine sees it) and its ports
(simulator TCP 4560+N, MAVSDK UDP 14540+N) are checked free before it is used."""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import tempfile
from collections.abc import Iterator
from pathlib import Path

from harness.autopilot.vehicle import MAX_INSTANCE as EMBEDDED_MAX_INSTANCE
from harness.flight.sitl import MAVSDK_BASE_PORT, PX4_MAX_INSTANCE, QGC_PORT, port_free
from harness.sim.server import BASE_PORT as SIM_BASE_PORT

EMBEDDED_INSTANCES = range(EMBEDDED_MAX_INSTANCE, 40, -1)
"""Counted down from the embedded autopilot's highest instance, away from the tests' (20 + pid % 40 upwards)."""
PX4_INSTANCES = range(PX4_MAX_INSTANCE, 0, -1)
LOCK_DIR = Path(tempfile.gettempdir()) / "coverage-harness-instances"


@contextlib.contextmanager
def claim_instance(autopilot: str = "embedded") -> Iterator[int]:
    """An instance number held by this process until the block ends."""
    LOCK_DIR.mkdir(exist_ok=True)
    for n in PX4_INSTANCES if autopilot == "px4" else EMBEDDED_INSTANCES:
        if MAVSDK_BASE_PORT + n == QGC_PORT:
            continue
        fd = os.open(LOCK_DIR / f"{n}.lock", os.O_CREAT | os.O_RDWR, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        try:
            if port_free(socket.SOCK_STREAM, SIM_BASE_PORT + n) and port_free(socket.SOCK_DGRAM,
                                                                                  MAVSDK_BASE_PORT + n):
                yield n
                return
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
    raise RuntimeError("no free SITL instance number (every one locked or its ports in use)")
