"""What a replay shows of one flight, read from its log: an MCAP of `harness fly`/`compare`, or a PX4 ULog
against its plan (as `harness score` takes them). Only reads; never flies."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from harness.log import FlightLog, Track, read_log
from harness.log.reference import load_reference
from harness.mission import Fence, Mission
from harness.score import Match, track_matches
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.plan import CoveragePlan

LEVELS = {1: "DEBUG", 2: "INFO", 3: "WARN", 4: "ERROR", 5: "CRITICAL"}
"""foxglove.Log levels → rerun TextLog levels."""


@dataclass(frozen=True)
class Event:
    t_s: float
    kind: str
    message: str
    level: str = "INFO"


@dataclass(frozen=True)
class Site:
    """Where a flight without a plan is flown (a `harness sitl` session, the user's own mission): the ENU
    frame's origin and, given a scenario, its regions."""

    origin: GeodeticOrigin
    regions: tuple[tuple[str, np.ndarray], ...] = ()


def site_of(flight: Any) -> Site:
    """The frame and regions a flight is drawn in: its plan's or, without a plan, its site's (a FlightData,
    a harness.flight Flight or a SitlSession)."""
    plan = flight.plan
    return Site(plan.origin, plan.regions) if plan is not None else flight.site


@dataclass
class FlightData:
    """One flight, in the plan's ENU frame, on the simulation-time axis (s)."""

    name: str
    path: Path
    source: str
    """"mcap" (simulator truth) or "ulog" (PX4's own estimate)."""
    plan: CoveragePlan | None
    """None for a `harness sitl` session (see `site`): nothing to match the track against."""
    mission: Mission | None
    fence: Fence | None
    track: Track
    events: list[Event]
    mission_item_t_s: np.ndarray
    mission_item: np.ndarray
    """The current mission item over time (what the ground station saw; for a ULog, from mission_result)."""
    wind_t_s: np.ndarray
    wind_ned_m_s: np.ndarray
    """(n, 3); empty where the log has no wind (a ULog)."""
    truncated: bool = False
    raw_events: list[dict[str, Any]] = field(default_factory=list)
    """Events as the score reads them (for the start-gated capture)."""
    site: Site | None = None
    """Origin and regions where there is no plan."""

    def matches(self) -> tuple[np.ndarray, list[Match]]:
        """Track indices and matches exactly as the score takes them (harness.score.track_matches)."""
        start = self.mission.path_start_seq if self.mission is not None else None
        used, matches, _ = track_matches(self.plan, self.track, self.raw_events, start)
        return used, matches

    def crop(self, t_from_s: float | None, t_to_s: float | None) -> FlightData:
        """The part of the flight within [t_from_s, t_to_s] of sim time (the plan, mission and fence whole)."""
        if t_from_s is None and t_to_s is None:
            return self
        lo = -np.inf if t_from_s is None else t_from_s
        hi = np.inf if t_to_s is None else t_to_s
        keep = (self.track.t_s >= lo) & (self.track.t_s <= hi)
        if not keep.any():
            raise InputError(f"{self.path}: no samples between {lo:g} s and {hi:g} s (the flight spans "
                             f"{self.track.t_s[0]:.1f}–{self.track.t_s[-1]:.1f} s of sim time)")
        track = Track(*(getattr(self.track, f)[keep] for f in Track.__dataclass_fields__))
        item = (self.mission_item_t_s >= lo) & (self.mission_item_t_s <= hi)
        wind = (self.wind_t_s >= lo) & (self.wind_t_s <= hi)
        return replace(self, track=track, events=[e for e in self.events if lo <= e.t_s <= hi],
                       mission_item_t_s=self.mission_item_t_s[item], mission_item=self.mission_item[item],
                       wind_t_s=self.wind_t_s[wind], wind_ned_m_s=self.wind_ned_m_s[wind])


def _stamp_s(message: dict[str, Any]) -> float:
    stamp = message["timestamp"]
    return stamp["sec"] + 1e-9 * stamp["nsec"]


def load_flight(path: str | Path, plan: Path | None = None, name: str | None = None) -> FlightData:
    """A flight from an .mcap (carries its plan) or a PX4 .ulg (needs `plan`: plan.json or a flight's .mcap)."""
    path = Path(path)
    name = name or path.stem
    if path.suffix.lower() == ".ulg":
        if plan is None:
            raise InputError(f"{path}: a ULog carries no plan; pass --plan plan.json or --plan FLIGHT.mcap")
        return _from_ulog(path, plan, name)
    if not path.exists():
        raise InputError(f"no such log: {path}")
    return _from_mcap(read_log(path), name)


def _from_mcap(log: FlightLog, name: str) -> FlightData:
    plan = log.plan
    if plan is None or not len(log.truth):
        missing = "/plan/coverage_plan" if plan is None else "/sim/truth"
        raise InputError(f"{log.path}: not a flight log of harness fly (no {missing} messages)")
    t_end = log.truth.t_s[-1]
    events = [Event(_stamp_s(m), m.get("name", ""), m.get("message", ""), LEVELS.get(m.get("level", 2), "INFO"))
              for m in log.events]
    telemetry = [m for m in log.messages.get("/gcs/telemetry", []) if m.get("mission_current") is not None]
    wind = [m for m in log.messages.get("/sim/wind", []) if _stamp_s(m) <= t_end and not m.get("settings")]
    return FlightData(
        name, log.path, "mcap", plan, log.mission, log.fence, log.truth, events,
        np.array([_stamp_s(m) for m in telemetry]), np.array([m["mission_current"] for m in telemetry], dtype=int),
        np.array([_stamp_s(m) for m in wind]), np.array([m["wind_ned_m_s"] for m in wind]).reshape(-1, 3),
        log.truncated, log.events)


def _from_ulog(path: Path, plan_path: Path, name: str) -> FlightData:
    from harness.log.ulog import read_ulog

    plan, mission, fence = load_reference(plan_path)
    flight = read_ulog(path, plan.origin)
    events = [Event(e["t"], e["name"], e["message"]) for e in flight.events]
    reached = [e for e in flight.events if e["name"] == "item_reached"]
    return FlightData(
        name, path, "ulog", plan, mission, fence, flight.track, events,
        np.array([e["t"] for e in reached]), np.array([e["data"]["seq"] + 1 for e in reached], dtype=int),
        np.zeros(0), np.zeros((0, 3)), False, flight.events)
