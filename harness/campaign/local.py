"""The local engine: each flight in a process of its own (at most `workers` at a time), supervised by PID.

A flight process that raises, dies or outlives its wall-time guard becomes a failed row and the campaign
goes on. The guard first asks the process to stop (SIGTERM: it stops its SITL and closes its log), then
kills it and the autopilot it started, by their PIDs."""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

from harness.campaign.flight import failed_row, fly_spec
from harness.campaign.row import Row
from harness.campaign.spec import FlightSpec
from harness.mission.source import FlyableMission

STOP_GRACE_S = 15.0
POLL_S = 0.2


def _stop_on_sigterm(*_) -> None:
    raise KeyboardInterrupt


def _child(conn, spec: FlightSpec, planned: FlyableMission, out_dir: Path, px4_build: Path | None) -> None:
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    try:
        row = fly_spec(spec, planned, out_dir, px4_build, on_start=lambda pid: conn.send(("pid", pid)))
    except KeyboardInterrupt:
        row = failed_row(spec, planned, "stopped by the campaign")
    except Exception as exc:  # every failure of one flight is that flight's row, never the campaign's end
        row = failed_row(spec, planned, f"{type(exc).__name__}: {exc}")
    conn.send(("row", row.to_dict()))
    conn.close()


@dataclass
class _Running:
    spec: FlightSpec
    process: mp.Process
    conn: object
    started: float
    autopilot_pid: int | None = None
    row: Row | None = None
    stopping_since: float | None = None

    def poll(self) -> None:
        with contextlib.suppress(EOFError, OSError):
            while self.conn.poll():
                kind, value = self.conn.recv()
                if kind == "pid":
                    self.autopilot_pid = value
                else:
                    self.row = Row.from_dict(value)


def run_local(specs: Iterable[FlightSpec], plans: dict[str, FlyableMission], out_dir: Path, workers: int,
              wall_timeout_s: float, on_row: Callable[[Row], None], px4_build: Path | None = None) -> None:
    """Fly `specs` on up to `workers` processes; `on_row` is called in this process as each flight ends."""
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["harness.campaign.flight"])
    pending = list(specs)
    running: list[_Running] = []
    try:
        while pending or running:
            while pending and len(running) < workers:
                spec = pending.pop(0)
                parent, child = ctx.Pipe(duplex=False)
                p = ctx.Process(target=_child, args=(child, spec, plans[spec.scenario], out_dir, px4_build),
                                name=f"flight {spec.key}", daemon=False)
                p.start()
                child.close()
                running.append(_Running(spec, p, parent, time.monotonic()))
            time.sleep(POLL_S)
            for r in list(running):
                r.poll()
                if r.process.is_alive():
                    _guard(r, wall_timeout_s)
                    continue
                r.process.join()
                r.poll()
                running.remove(r)
                guarded = r.stopping_since is not None
                on_row(r.row if r.row and not guarded else failed_row(r.spec, plans[r.spec.scenario],
                                                                        _death(r, wall_timeout_s)))
    finally:  # Ctrl-C (every flight process got it too) or an error here: let them stop, then make them
        deadline = time.monotonic() + STOP_GRACE_S
        for r in running:
            r.process.join(max(0.0, deadline - time.monotonic()))
            _stop(r)


def _death(r: _Running, wall_timeout_s: float) -> str:
    if r.stopping_since is not None:
        return f"wall-time guard: the flight took longer than {wall_timeout_s:g} s of wall time"
    return f"the flight process exited with code {r.process.exitcode} before reporting a result"


def _guard(r: _Running, wall_timeout_s: float) -> None:
    now = time.monotonic()
    if r.stopping_since is None and now - r.started > wall_timeout_s:
        r.stopping_since = now
        os.kill(r.process.pid, signal.SIGTERM)
    elif r.stopping_since is not None and now - r.stopping_since > STOP_GRACE_S:
        _stop(r)


def _stop(r: _Running) -> None:
    """Stop a flight process by its PID: SIGTERM (it stops its SITL), else SIGKILL and then the autopilot it
    had started (its own process group) by that PID too."""
    if not r.process.is_alive():
        return
    r.process.terminate()
    r.process.join(STOP_GRACE_S)
    if r.process.is_alive():
        r.process.kill()
        r.process.join(5.0)
        r.poll()
        if r.autopilot_pid is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(r.autopilot_pid, signal.SIGKILL)
