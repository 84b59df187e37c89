"""One flight for the flight cards: the simulator peer (`sim_peer.py`, a checkout's `harness.sim` in its own process,
never imported by the autopilot) recording truth to a JSONL file, the autopilot joined to it on the wire, and an
`AutopilotTester` on MAVSDK's port. Every process is stopped by its PID, also on failure.

HARNESS_SIM_CHECKOUT: another checkout's simulator (HARNESS_SIM_PYTHON: an interpreter with jsbsim for it).
HARNESS_PX4_BUILD=<PX4 build folder>: real PX4 SITL (airframe 1033_jsbsim_rascal) in place of the embedded autopilot.
HARNESS_SIM_WIND=`speed_m_s,from_deg,turbulence` for hand runs; the cards' bounds are for calm air.
"""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import time
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import TypeVar

from harness.flight.sitl import MAJA_PARAMS, PX4_MAX_SPEED_FACTOR, AutopilotProcess
from harness.tester import AutopilotTester, TruthRow
from planner.geodesy import THESIS_AIRFIELD
from tests.autopilot.sitl import GCS_BASE_PORT, REPO, free_instance, stop_process

CHECKOUT = Path(os.environ.get("HARNESS_SIM_CHECKOUT") or REPO)
HOME = THESIS_AIRFIELD
"""The simulator's default home (the thesis airfield): the cards' ENU origin."""
PX4_BUILD = os.environ.get("HARNESS_PX4_BUILD")
EXCHANGE_HZ = int(os.environ.get("HARNESS_SIM_EXCHANGE_HZ", "250" if PX4_BUILD else "50"))
WIND = os.environ["HARNESS_SIM_WIND"].split(",") if os.environ.get("HARNESS_SIM_WIND") else []
R = TypeVar("R")


class PeerTruth:
    """The peer's truth file read incrementally: a row per 0.1 s of sim time, and the simulator's events."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: list[TruthRow] = []
        self.events: list[dict] = []
        self._pos = 0

    def poll(self) -> float:
        if self.path.exists():
            with self.path.open() as f:
                f.seek(self._pos)
                while (line := f.readline()).endswith("\n"):
                    self._pos = f.tell()
                    rec = json.loads(line)
                    if isinstance(rec, dict):
                        self.events.append(rec)
                    else:
                        self.rows.append(TruthRow(*rec))
        return self.rows[-1].t_s if self.rows else 0.0


def fly(tmp_path_factory, flight: Callable[[AutopilotTester], Awaitable[R]],
        wind: tuple[float, float, str] | None = None) -> R:
    """Start the simulator peer and the autopilot, fly `flight` with a tester on them, stop both; in `wind`
    (m/s, from °, turbulence) where given, else HARNESS_SIM_WIND's or calm air."""
    instance = free_instance(px4=bool(PX4_BUILD))
    rundir = tmp_path_factory.mktemp("flight")
    truth = PeerTruth(rundir / "truth.jsonl")
    params = CHECKOUT / "aircraft" / "maja" / "maja.params"
    autopilot = AutopilotProcess("px4" if PX4_BUILD else "embedded", instance,
                                 params if params.exists() else MAJA_PARAMS,
                                 px4_build=Path(PX4_BUILD) if PX4_BUILD else None,
                                 console_log=rundir / "autopilot.log", ulog_path=rundir / "flight.ulg")
    py = os.environ.get("HARNESS_SIM_PYTHON") or sys.executable
    pace = {"HARNESS_SIM_SPEED_FACTOR": str(PX4_MAX_SPEED_FACTOR)} if PX4_BUILD else {}
    sim = subprocess.Popen([py, str(REPO / "tests" / "autopilot" / "sim_peer.py"), str(CHECKOUT), str(instance),
                            str(EXCHANGE_HZ), str(truth.path), *(map(str, wind) if wind else WIND)],
                           cwd=CHECKOUT, env={**os.environ, "PYTHONPATH": str(CHECKOUT), **pace})
    try:
        time.sleep(1.0)
        autopilot.start()

        async def run() -> R:
            async with AutopilotTester.connect(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", truth, HOME,
                                               autopilot.alive, console_log=rundir / "autopilot.log") as tester:
                return await flight(tester)

        result = asyncio.run(run())
        truth.poll()
        return result
    finally:
        autopilot.stop()
        stop_process(sim)
