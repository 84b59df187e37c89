"""The replay's entities streamed while a flight is flown (`harness fly … --rerun`, `--rerun-save OUT.rrd`).

Off the flight's critical path: the flight only appends its truth samples and events to lists, as it does
anyway; this observer's own thread looks every PERIOD_S of wall time and, once BATCH_SIM_S of sim time has
come in, sends it as time columns. The flight never waits for it and nothing flows back, so the same seed
still gives the same flight (the thread costs CPU, i.e. wall time, not sim time). Cross-track errors are
matched as the score matches them: thinned to the score's rate, capture from shortly before the start item."""

from __future__ import annotations

import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from harness.log import Track
from harness.log.writer import live_event
from harness.mission import Fence
from harness.replay.flight import Event, FlightData, Site, site_of
from harness.replay.record import FlightRecorder
from harness.score.match import ProgressMatcher
from harness.score.score import MATCH_RATE_HZ
from harness.sim.server import Simulator, TruthSample

PERIOD_S = 0.5
BATCH_SIM_S = 5.0
"""Send only once this much sim time has come in: the cost per batch (a few dozen rerun calls) stays a small
part of the flight's however fast the machine runs it (at 1× sim speed 0.5 s of wall time would be 12
samples a batch)."""
WIND_EVERY = 25
"""Wind arrow and series from every 25th truth sample (as the log's /sim/wind)."""
START_MARGIN_S = 2.0
"""Capture from this long before the start item is reached (as harness.score.track_matches)."""
LEVELS = {"error": "ERROR", "timeout": "ERROR", "fence_breach": "WARN"}
"""TextLog level by event kind (the flight's own event list keeps no level); INFO otherwise."""


@dataclass
class SitlSession:
    """What `harness sitl --rerun` streams: the simulator's truth and events. The user flies their own
    mission through their own ground station, so there is no plan, mission or cross-track error."""

    simulator: Simulator
    site: Site
    fence: Fence | None = None
    out_dir: Path = Path(".")
    plan: None = None
    mission: None = None
    samples: list[TruthSample] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.simulator.subscribe(self.samples.append)  # before it starts: every step

    @property
    def events(self) -> list[dict[str, Any]]:
        return [live_event(e.time_s, e.kind, e.message) for e in self.simulator.events]


class LiveRerun:
    """A flight observer (`start(flight)`, `stop()`) that streams the flight to a rerun recording."""

    def __init__(self, rec: rr.RecordingStream, name: str, rgb: tuple[int, int, int], period_s: float = PERIOD_S,
                 batch_sim_s: float = BATCH_SIM_S):
        self.rec, self.name, self.period_s, self.batch_sim_s = rec, name, period_s, batch_sim_s
        self.recorder = FlightRecorder(rec, name, rgb)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._flight: Any = None
        self._n = self._e = self._part = 0
        self._t0: float | None = None
        self._last_bin = -1.0
        self._matcher: ProgressMatcher | None = None
        self._start_after: float | None = None

    def start(self, flight: Any) -> None:
        """`flight` has plan, mission, fence, samples (TruthSample list) and events (dicts with t) — a
        harness.flight.orchestrator Flight, or a SitlSession (no plan: nothing matched)."""
        self._flight = flight
        self._matcher = ProgressMatcher.for_plan(flight.plan) if flight.plan is not None else None
        self.recorder.static_scene(flight)
        self._thread = threading.Thread(target=self._run, name=f"rerun-live-{self.name}", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Send what is left and flush (called once the flight has ended, also after a failure)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self._drain(final=True)
        self.rec.flush()

    def _run(self) -> None:
        while not self._stop.wait(self.period_s):
            self._drain()

    def _start_time(self, events: list[dict[str, Any]]) -> float | None:
        if self._flight.mission is None:
            return None
        seq = self._flight.mission.path_start_seq
        if seq is None:
            return -np.inf
        for e in events:
            if e["name"] == "item_reached" and e["data"].get("seq") == seq:
                return e["t"] - START_MARGIN_S
        return None

    def _drain(self, final: bool = False) -> None:
        flight = self._flight
        samples = flight.samples[self._n:]
        if not final and (not samples or samples[-1].state.time_s - samples[0].state.time_s < self.batch_sim_s):
            return
        events = flight.events[self._e:]
        if self._start_after is None:
            self._start_after = self._start_time(flight.events)
        if not samples and not events:
            return
        self._n += len(samples)
        self._e += len(events)
        batch_events = [Event(e["t"], e["name"], e["message"], LEVELS.get(e["name"], "INFO")) for e in events]
        if not samples:
            self.recorder.events(batch_events)
            return
        reached = [e for e in events if e["name"] == "item_reached"]
        wind = samples[::WIND_EVERY]
        part = FlightData(self.name, flight.out_dir, "live", flight.plan, flight.mission, flight.fence,
                          Track.from_truth(samples, site_of(flight).origin), batch_events,
                          np.array([e["t"] for e in reached]),
                          np.array([e["data"]["seq"] + 1 for e in reached], dtype=int),
                          np.array([s.state.time_s for s in wind]), np.array([s.state.wind_ned_m_s for s in wind]),
                          site=None if flight.plan is not None else flight.site)
        used, matches = self._match(part.track) if self._matcher is not None else (np.zeros(0, dtype=int), [])
        self.recorder.track(part, used, matches, f"/live/{self._part}")
        self._part += 1

    def _match(self, track: Track) -> tuple[np.ndarray, list]:
        """The score's thinning (one sample per 1/MATCH_RATE_HZ bin from the first sample) and capture gate."""
        if self._t0 is None:
            self._t0 = float(track.t_s[0])
        used, matches = [], []
        plan = self._flight.plan
        for i, t in enumerate(track.t_s):
            b = np.floor((t - self._t0) * MATCH_RATE_HZ)
            if b <= self._last_bin:
                continue
            self._last_bin = b
            if self._start_after is None or t < self._start_after:
                continue
            course = np.arctan2(track.vel_ned_m_s[i, 0], track.vel_ned_m_s[i, 1])
            m = self._matcher.update(track.enu_m[i, 0], track.enu_m[i, 1], track.enu_m[i, 2] / plan.altitude_agl_m,
                                     course)
            if m is not None:
                used.append(i)
                matches.append(m)
        return np.array(used, dtype=int), matches
