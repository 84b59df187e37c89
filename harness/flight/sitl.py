"""One SITL instance: the simulator (a thread of this process) and an autopilot (its own process),
joined only on the wire — TCP 4560+N — exactly as PX4 SITL joins its simulator.

The embedded autopilot is `python -m harness.autopilot`; real PX4 is a user's SITL build
(`--autopilot px4 --px4-build DIR` or HARNESS_PX4_BUILD): `DIR/bin/px4` started for an external
MAVLink simulator in a fresh working directory, airframe 1033_jsbsim_rascal (its output map is the
simulator's, `harness.sim.actuators`) with the Maja's parameters on top. Every process started here is
stopped by its PID when the instance stops, also after errors.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from harness.autopilot.params import MAV_PARAM_TYPE_INT32, parse_param_file
from harness.sim.server import SimConfig, Simulator
from planner.errors import InputError
from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin

REPO = Path(__file__).resolve().parent.parent.parent
MAJA_PARAMS = REPO / "aircraft" / "maja" / "maja.params"
MAVSDK_BASE_PORT = 14540
"""The ground station's side of the autopilot's MAVLink link: MAVSDK listens on UDP 14540+N."""
QGC_PORT = 14550
PX4_MAX_INSTANCE = 9
"""PX4 serves MAVSDK on 14540+N only for N ≤ 9 (above, it shares 14549)."""
EXCHANGE_RATE_HZ = {"embedded": 25, "px4": 250}
"""The embedded autopilot agrees 25 Hz with 10 JSBSim sub-steps (docs/BENCHMARKS.md); PX4 needs 250 Hz."""
LOCKSTEP_FROM_START = {"embedded"}
"""Autopilots that answer the first HIL_SENSOR at once: no real-time boot stream (PX4 needs one)."""
PX4_MAX_SPEED_FACTOR = 5.0
"""The fastest real PX4 is flown (the simulator paces to it): PX4 declares its ground station lost after COM_DL_LOSS_T
(10 s) of its lockstep clock without a heartbeat, and MAVSDK sends one each wall second, so above 10x real time PX4
loses the ground station and fails safe (RTL). At 5x a heartbeat comes every 5 s of PX4's clock. (The flight cards
met it: their simulator peer ran PX4 at about 12x, and 10 of 16 cards ended in RTL.)"""
PX4_BUILD_ENV = "HARNESS_PX4_BUILD"
PX4_SIM_MODEL = "jsbsim_rascal"
"""PX4's airframe 1033_jsbsim_rascal: a fixed-wing for an external simulator whose outputs are our map."""
PX4_STOP_TIMEOUT_S = 10.0


def port_free(kind: int, port: int) -> bool:
    """Whether a local port of this kind (socket.SOCK_STREAM or SOCK_DGRAM) can be bound now."""
    with socket.socket(socket.AF_INET, kind) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def px4_build_from(path: str | Path | None) -> Path:
    """The PX4 SITL build folder (`build/px4_sitl_default`) from an option or HARNESS_PX4_BUILD, checked."""
    text = path if path is not None else os.environ.get(PX4_BUILD_ENV)
    if not text:
        raise InputError(f"--autopilot px4 needs a PX4 SITL build: pass --px4-build DIR or set {PX4_BUILD_ENV} "
                         f"(DIR is PX4-Autopilot/build/px4_sitl_default)")
    build = Path(text).expanduser().resolve()
    for needed in (build / "bin" / "px4", build / "etc" / "init.d-posix" / "airframes"):
        if not needed.exists():
            raise InputError(f"not a PX4 SITL build folder: {build} has no {needed.relative_to(build)} "
                             f"(build it with `make px4_sitl_default` and pass build/px4_sitl_default)")
    if not any(f.name.endswith("_" + PX4_SIM_MODEL) for f in (build / "etc" / "init.d-posix" / "airframes").iterdir()):
        raise InputError(f"the PX4 build {build} has no {PX4_SIM_MODEL} airframe (1033_{PX4_SIM_MODEL})")
    return build


def px4_params_script(params: Path) -> str:
    """The Maja's parameters as `param set` lines: PX4's rcS sources `px4-rc.params` from PATH after the
    airframe's defaults, so these win over the rascal's; names this PX4 does not know are reported and skipped."""
    lines = ["#!/bin/sh", f"# from {params.name}, written by coverage-harness"]
    lines += [f"param set {name} {int(value) if kind == MAV_PARAM_TYPE_INT32 else repr(value)}"
              for name, (value, kind) in parse_param_file(params).items()]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class AutopilotChoice:
    """Which autopilot flies, on which SITL instance (`--autopilot`, `--instance`, `--px4-build`)."""

    autopilot: str = "embedded"
    instance: int = 0
    px4_build: Path | None = None
    """The PX4 SITL build folder for autopilot "px4" (`px4_build_from`); None: the embedded autopilot."""

    def __post_init__(self) -> None:
        if self.instance < 0:
            raise InputError(f"--instance must be ≥ 0, got {self.instance}")
        if self.autopilot == "px4" and self.instance > PX4_MAX_INSTANCE:
            raise InputError(f"--instance must be in 0..{PX4_MAX_INSTANCE} for PX4 (above {PX4_MAX_INSTANCE} it "
                             f"shares MAVSDK port {MAVSDK_BASE_PORT + PX4_MAX_INSTANCE}), got {self.instance}")


@dataclass(frozen=True)
class SitlOptions:
    """One SITL instance: the simulator's configuration (instance, home, wind, seed, fence, speed factor) and
    the autopilot that joins it. `Sitl` gives the simulator the exchange rate and lockstep of the autopilot."""

    sim: SimConfig = field(default_factory=SimConfig)
    autopilot: str = "embedded"
    params: Path = MAJA_PARAMS
    console_log: Path | None = None
    """Where the autopilot process's stdout/stderr go (beside the flight log); None discards them."""
    exchange_rate_hz: int | None = None
    """Simulator ↔ autopilot exchange rate; None: the autopilot's own (EXCHANGE_RATE_HZ)."""
    px4_build: Path | None = None
    """PX4 SITL build folder for autopilot "px4"; None: HARNESS_PX4_BUILD."""
    ulog_path: Path | None = None
    """Where PX4's ULog of the run is kept; PX4's own working directory is a fresh temporary one, removed at stop."""
    hold_at_s: float | None = None
    """Hold the sim clock at this sim time from the start (`Simulator.advance_to` and `release` move it on)."""

    @classmethod
    def flown_by(cls, choice: AutopilotChoice, sim: SimConfig | None = None, **options) -> SitlOptions:
        """The options of `choice`'s autopilot on its instance (`sim`'s own instance is replaced)."""
        return cls(replace(sim or SimConfig(), instance=choice.instance), choice.autopilot,
                   px4_build=choice.px4_build, **options)

    @property
    def instance(self) -> int:
        return self.sim.instance

    @property
    def mavsdk_address(self) -> str:
        return f"udpin://0.0.0.0:{MAVSDK_BASE_PORT + self.instance}"

    def sim_config(self) -> SimConfig:
        """The simulator's configuration with this autopilot's exchange rate and lockstep; real PX4 at most
        PX4_MAX_SPEED_FACTOR."""
        factor = self.sim.speed_factor
        if self.autopilot == "px4":
            factor = min(factor or PX4_MAX_SPEED_FACTOR, PX4_MAX_SPEED_FACTOR)
        return replace(self.sim, exchange_rate_hz=self.exchange_rate_hz or EXCHANGE_RATE_HZ[self.autopilot],
                       lockstep_from_start=self.autopilot in LOCKSTEP_FROM_START, speed_factor=factor)


class AutopilotProcess:
    """The autopilot as its own process, joined to a simulator only through TCP 4560+instance.

    Embedded: `python -m harness.autopilot --verbose --parent-pid` with the parameter file (its status texts on its
    console, as PX4 prints its own; it stops itself should this process die without stopping it). PX4: `bin/px4`
    of a SITL build in a fresh temporary working directory (a stale parameters.bson would otherwise leak between
    runs), with the parameter file as `px4-rc.params`; at stop its logger is stopped first so the ULog is complete
    and is copied to `ulog_path`. Stopped by PID, every wait bounded: PX4 ignores signals while it
    waits for the simulator."""

    def __init__(self, autopilot: str, instance: int, params: Path = MAJA_PARAMS,
                 home: GeodeticOrigin = THESIS_AIRFIELD, px4_build: Path | None = None,
                 console_log: Path | None = None, ulog_path: Path | None = None):
        if autopilot not in EXCHANGE_RATE_HZ:
            raise InputError(f"unknown autopilot {autopilot!r}; known: {', '.join(EXCHANGE_RATE_HZ)}")
        if not params.is_file():
            raise InputError(f"parameter file not found: {params}")
        self.autopilot, self.instance, self.params, self.home = autopilot, instance, params, home
        self.px4_build = px4_build_from(px4_build) if autopilot == "px4" else None
        self.console_log, self.ulog_path = console_log, ulog_path
        self.process: subprocess.Popen | None = None
        self.workdir: Path | None = None
        self._console = None

    def _command(self) -> tuple[list[str], dict[str, str], Path]:
        if self.px4_build is None:
            lat, lon, alt = self.home.lat_deg, self.home.lon_deg, self.home.alt_amsl_m
            return ([sys.executable, "-m", "harness.autopilot", "--instance", str(self.instance), "--params",
                     str(self.params), "--home", f"{lat},{lon},{alt}", "--verbose", "--parent-pid", str(os.getpid())],
                    dict(os.environ), REPO)
        self.workdir = Path(tempfile.mkdtemp(prefix=f"harness-px4-{self.instance}-"))
        (self.workdir / "px4-rc.params").write_text(px4_params_script(self.params))
        env = {**os.environ, "PX4_SIM_MODEL": PX4_SIM_MODEL, "PATH": f"{self.workdir}:{os.environ.get('PATH', '')}"}
        env.pop("PX4_SYS_AUTOSTART", None)
        cmd = [str(self.px4_build / "bin" / "px4"), "-i", str(self.instance), "-d", "-w", str(self.workdir),
               str(self.px4_build / "etc")]
        return cmd, env, self.workdir

    def start(self) -> None:
        cmd, env, cwd = self._command()
        self._console = open(self.console_log, "w") if self.console_log else subprocess.DEVNULL  # noqa: SIM115
        self.process = subprocess.Popen(cmd, stdout=self._console, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        start_new_session=True, cwd=cwd, env=env)

    @property
    def pid(self) -> int | None:
        return self.process.pid if self.process else None

    def alive(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def returncode(self) -> int | None:
        return self.process.poll() if self.process else None

    def stop(self) -> None:
        if self.alive():
            if self.px4_build is not None:
                self._px4_client("logger", "stop")
            os.killpg(self.process.pid, signal.SIGTERM)
            try:
                self.process.wait(timeout=PX4_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait(timeout=5.0)
        if self._console not in (None, subprocess.DEVNULL):
            self._console.close()
            self._console = None
        if self.workdir is not None:
            ulogs = sorted((self.workdir / "log").rglob("*.ulg"))
            if ulogs and self.ulog_path is not None:
                shutil.copyfile(ulogs[-1], self.ulog_path)
            shutil.rmtree(self.workdir, ignore_errors=True)
            self.workdir = None

    def _px4_client(self, *command: str) -> None:
        """A PX4 shell command through the running instance's `px4-<module>` client."""
        client = self.px4_build / "bin" / f"px4-{command[0]}"
        with contextlib.suppress(OSError, subprocess.TimeoutExpired):
            subprocess.run([str(client), "--instance", str(self.instance), *command[1:]], cwd=self.workdir,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=PX4_STOP_TIMEOUT_S)


class Sitl:
    """Context manager: `with Sitl(options) as sitl:` runs simulator and autopilot until the block ends."""

    def __init__(self, options: SitlOptions):
        self.options = options
        self.autopilot = AutopilotProcess(options.autopilot, options.instance, options.params, options.sim.home,
                                          options.px4_build, options.console_log, options.ulog_path)
        self.simulator = Simulator(options.sim_config())
        if options.hold_at_s is not None:
            self.simulator.hold_at(options.hold_at_s)

    def start(self, connect_timeout_s: float = 60.0) -> None:
        o = self.options
        self.simulator.start()
        self.autopilot.start()
        deadline = time.monotonic() + connect_timeout_s
        while time.monotonic() < deadline:
            if self.simulator.wait_for_event("lockstep", wall_guard_s=0.5) is not None:
                return
            if not self.autopilot.alive():
                raise RuntimeError(f"the {o.autopilot} autopilot exited with code {self.autopilot.returncode()} "
                                   f"before it joined the simulator")
            if self.simulator.error:
                raise RuntimeError(str(self.simulator.error))
        raise RuntimeError(f"the {o.autopilot} autopilot did not join the simulator within {connect_timeout_s:g} s")

    def autopilot_alive(self) -> bool:
        return self.autopilot.alive()

    def stop(self) -> None:
        self.autopilot.stop()
        self.simulator.stop()

    def __enter__(self) -> Sitl:
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
