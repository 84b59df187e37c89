"""Fixtures for the embedded autopilot: one SITL instance per test, every process stopped by PID."""

from __future__ import annotations

import pytest

from tests.autopilot.sitl import Gcs, free_instance, start_autopilot, stop_process


@pytest.fixture
def instance() -> int:
    return free_instance()


@pytest.fixture
def autopilot(instance):
    """The autopilot with its simulator link idle (no simulator listening on 4560+N)."""
    proc = start_autopilot(instance)
    yield proc
    stop_process(proc)


@pytest.fixture
def gcs(instance, autopilot):
    g = Gcs(instance)
    assert g.wait_heartbeat(10.0), "no HEARTBEAT from the autopilot"
    yield g
    g.close()
