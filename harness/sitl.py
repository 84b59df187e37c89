"""One SITL instance: the simulator (a thread of this process) and an autopilot (its own process),
joined only on the wire — TCP 4560+N — exactly as PX4 SITL joins its simulator.

The embedded autopilot is `python -m harness.autopilot`; real PX4 is a user's build (`--autopilot px4`).
Every process started here is stopped by its PID when the instance stops, also after errors.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from harness.sim.server import THESIS_HOME, FenceSpec, SimConfig, Simulator
from harness.sim.wind import WindSettings
from planner.errors import InputError

REPO = Path(__file__).resolve().parent.parent
MAJA_PARAMS = REPO / "aircraft" / "maja" / "maja.params"
MAVSDK_BASE_PORT = 14540
QGC_PORT = 14550
EXCHANGE_RATE_HZ = {"embedded": 25, "px4": 250}
"""The embedded autopilot agrees 25 Hz with 10 JSBSim sub-steps (docs/BENCHMARKS.md); PX4 needs 250 Hz."""


@dataclass(frozen=True)
class SitlOptions:
    instance: int = 0
    home: tuple[float, float, float] = THESIS_HOME
    """lat_deg, lon_deg, alt_amsl_m of the launch point."""
    heading_deg: float = 68.0
    wind: WindSettings = field(default_factory=WindSettings)
    seed: int = 0
    fence: FenceSpec | None = None
    speed_factor: float | None = None
    autopilot: str = "embedded"
    params: Path = MAJA_PARAMS
    console_log: Path | None = None
    """Where the autopilot process's stdout/stderr go (beside the flight log); None discards them."""
    exchange_rate_hz: int | None = None
    """Simulator ↔ autopilot exchange rate; None: the autopilot's own (EXCHANGE_RATE_HZ)."""

    @property
    def mavsdk_address(self) -> str:
        return f"udpin://0.0.0.0:{MAVSDK_BASE_PORT + self.instance}"


class Sitl:
    """Context manager: `with Sitl(options) as sitl:` runs simulator and autopilot until the block ends."""

    def __init__(self, options: SitlOptions):
        if options.autopilot not in EXCHANGE_RATE_HZ:
            raise InputError(f"unknown autopilot {options.autopilot!r}; known: {', '.join(EXCHANGE_RATE_HZ)}")
        if not options.params.is_file():
            raise InputError(f"parameter file not found: {options.params}")
        self.options = options
        lat, lon, alt = options.home
        self.simulator = Simulator(SimConfig(
            instance=options.instance, home_lat_deg=lat, home_lon_deg=lon, home_alt_amsl_m=alt,
            heading_deg=options.heading_deg, wind=options.wind, seed=options.seed, fence=options.fence,
            speed_factor=options.speed_factor,
            exchange_rate_hz=options.exchange_rate_hz or EXCHANGE_RATE_HZ[options.autopilot],
        ))
        self.process: subprocess.Popen | None = None
        self._console = None

    def start(self, connect_timeout_s: float = 60.0) -> None:
        o = self.options
        self.simulator.start()
        lat, lon, alt = o.home
        cmd = [sys.executable, "-m", "harness.autopilot", "--instance", str(o.instance), "--params", str(o.params),
               "--home", f"{lat},{lon},{alt}"]
        self._console = open(o.console_log, "w") if o.console_log else subprocess.DEVNULL  # noqa: SIM115
        self.process = subprocess.Popen(cmd, stdout=self._console, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        start_new_session=True, cwd=REPO)
        deadline = time.monotonic() + connect_timeout_s
        while time.monotonic() < deadline:
            if self.simulator.wait_for_event("lockstep", wall_guard_s=0.5) is not None:
                return
            if self.process.poll() is not None:
                raise RuntimeError(f"the {o.autopilot} autopilot exited with code {self.process.returncode} "
                                   f"before it joined the simulator")
            if self.simulator.error:
                raise RuntimeError(str(self.simulator.error))
        raise RuntimeError(f"the {o.autopilot} autopilot did not join the simulator within {connect_timeout_s:g} s")

    def autopilot_alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5.0)
        self.simulator.stop()
        if self._console not in (None, subprocess.DEVNULL):
            self._console.close()

    def __enter__(self) -> Sitl:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
