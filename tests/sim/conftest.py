"""Fixtures for simulator-side tests: a free instance number per test, a simulator that is always
stopped in teardown, and the raw-pymavlink autopilot of raw_autopilot.py connected to it."""

from __future__ import annotations

import itertools
import os
import socket
from collections.abc import Iterator

import pytest
from raw_autopilot import RawAutopilot

from harness.sim.server import BASE_PORT, SimConfig, Simulator

_instances = itertools.count(600 + (os.getpid() % 40) * 8)


def _port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


@pytest.fixture
def instance() -> int:
    """An instance number whose TCP port 4560+N is free now and unused by earlier tests."""
    for n in _instances:
        if n >= 1000:
            break
        if _port_free(BASE_PORT + n):
            return n
    pytest.fail("no free simulator instance in 600..999")


@pytest.fixture
def make_sim(instance: int) -> Iterator:
    """Factory `make_sim(**config)` -> started Simulator on this test's instance; stopped in teardown."""
    started: list[Simulator] = []

    def make(**kwargs) -> Simulator:
        sim = Simulator(SimConfig(instance=instance, **kwargs))
        sim.start()
        started.append(sim)
        return sim

    yield make
    for sim in started:
        sim.stop()


@pytest.fixture
def autopilot_for() -> Iterator:
    """Factory `autopilot_for(sim)` -> RawAutopilot connected to it; closed in teardown."""
    opened: list[RawAutopilot] = []

    def connect(sim: Simulator) -> RawAutopilot:
        ap = RawAutopilot(sim.port)
        opened.append(ap)
        return ap

    yield connect
    for ap in opened:
        ap.close()
