"""Fixtures for the embedded autopilot: one SITL instance per test, every process stopped by PID."""

from __future__ import annotations

import pytest

from planner.geodesy import THESIS_AIRFIELD
from tests.autopilot.sitl import Gcs, free_instance, start_autopilot, stop_process

HOME_ARG = f"{THESIS_AIRFIELD.lat_deg},{THESIS_AIRFIELD.lon_deg},{THESIS_AIRFIELD.alt_amsl_m}"


@pytest.fixture
def instance() -> int:
    return free_instance()


@pytest.fixture
def autopilot(instance):
    """The autopilot with its simulator link idle (no simulator listening on 4560+N) and home given from outside, so
    that a mission uploaded to it passes PX4's feasibility check, which needs home."""
    proc = start_autopilot(instance, "--home", HOME_ARG)
    yield proc
    stop_process(proc)


@pytest.fixture
def gcs(instance, autopilot):
    g = Gcs(instance)
    assert g.wait_heartbeat(10.0), "no HEARTBEAT from the autopilot"
    yield g
    g.close()
