"""The score of a flown track against its plan: tracking, coverage, time, energy, fence, no-fly zones, completion."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from harness.log.reader import FlightLog, Track
from harness.log.ulog import UlogFlight
from harness.mission.build import Mission
from harness.mission.fence import Fence
from harness.score.footprint import coverage, footprints, half_angle_tangents, imaged_area, spaced
from harness.score.match import Match, ProgressMatcher
from harness.score.nofly import inside_any, no_fly
from planner.errors import InputError
from planner.geometry import wrap_pi
from planner.plan import CoveragePlan

MATCH_RATE_HZ = 50.0
"""Tracking errors are evaluated on the truth thinned to ≤ 50 Hz (0.3 m of flight between samples at
15 m/s): denser samples change no statistic and cost time on 250 Hz logs."""


@dataclass(frozen=True)
class Score:
    completed: bool
    """The flown track reached the end of the planned path (matched progress within `END_M` of its end)."""
    progress_ratio: float
    xte_segments_rms_m: float
    xte_segments_p95_m: float
    xte_segments_max_m: float
    xte_turns_rms_m: float
    xte_turns_p95_m: float
    xte_turns_max_m: float
    altitude_error_rms_m: float
    altitude_error_max_m: float
    heading_error_segments_rms_deg: float
    """Ground course vs the segment's direction (what the camera strip follows, crab angle excluded)."""
    airspeed_mean_m_s: float
    airspeed_min_m_s: float
    bank_max_deg: float
    """Largest |roll| on the scored part (the Maja's limit is 30°)."""
    coverage_ratio: dict[str, Any]
    """{"overall": fraction, "regions": {name: fraction}}."""
    flight_time_s: float
    """Whole log: from the first truth sample to the last."""
    path_time_s: float
    """From capture at the start pose to the end of the plan (or of the log)."""
    distance_m: float
    energy_wh: float
    fence_breaches: int
    wall_time_s: float | None = None
    real_time_factor: float | None = None
    samples_scored: int = 0
    mission_items_reached: int | None = None
    mission_finished: bool | None = None
    """The autopilot reported the item that ends the path reached (None: no mission events in the log)."""
    notes: list[str] = field(default_factory=list)
    no_fly: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Per no-fly zone of the fence (`harness.score.nofly.no_fly`): truth samples inside, closest approach of the
    track, the margin and whether it was kept."""
    failsafe: list[dict[str, Any]] | None = None
    """One entry per injected fault (harness.score.failsafe); None for a flight without faults."""

    def to_dict(self) -> dict[str, Any]:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in asdict(self).items()}

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))


def _stats(x: np.ndarray) -> tuple[float, float, float]:
    if x.size == 0:
        return math.nan, math.nan, math.nan
    a = np.abs(x)
    return float(np.sqrt(np.mean(a * a))), float(np.percentile(a, 95)), float(a.max())


def match_track(plan: CoveragePlan, track: Track, rate_hz: float = MATCH_RATE_HZ, start_after_s: float | None = None
                ) -> tuple[np.ndarray, list[Match], ProgressMatcher]:
    """Indices of the track samples that matched the plan, their matches (see harness.score.match), and the
    matcher (`finished` once the track reached the plan's end); no capture before `start_after_s`."""
    idx = _thin(track.t_s, rate_hz)
    if start_after_s is not None:
        idx = idx[track.t_s[idx] >= start_after_s]
    matcher = ProgressMatcher.for_plan(plan)
    used, matches = [], []
    for i in idx:
        course = math.atan2(track.vel_ned_m_s[i, 0], track.vel_ned_m_s[i, 1])
        m = matcher.update(track.enu_m[i, 0], track.enu_m[i, 1], track.enu_m[i, 2] / plan.altitude_agl_m, course)
        if m is not None:
            used.append(i)
            matches.append(m)
        elif matcher.finished:
            break
    return np.array(used, dtype=int), matches, matcher


def track_matches(plan: CoveragePlan, track: Track, events: list[dict[str, Any]] | None = None,
                  start_item_seq: int | None = None) -> tuple[np.ndarray, list[Match], ProgressMatcher]:
    """`match_track` as the score runs it: with the start pose's item (`start_item_seq`) reached in `events`,
    capture only from shortly before then (see `score_track`). What the score's statistics are taken over."""
    start_after = _event_time(events or [], start_item_seq) if start_item_seq is not None else None
    return match_track(plan, track, start_after_s=None if start_after is None else start_after - 2.0)


def _thin(t_s: np.ndarray, rate_hz: float) -> np.ndarray:
    if len(t_s) == 0:
        return np.zeros(0, dtype=int)
    bins = np.floor((t_s - t_s[0]) * rate_hz)
    return np.flatnonzero(np.diff(bins, prepend=-1.0) > 0)


def fence_breaches(fence: Fence | None, track: Track) -> int:
    """Times the true track went from inside the fence (polygon and ceiling, out of its exclusion polygons) to
    outside, as PX4's geofence counts a breach."""
    if fence is None or len(track) == 0:
        return 0
    import shapely

    outside = ~shapely.contains_xy(fence.polygon, track.enu_m[:, 0], track.enu_m[:, 1])
    outside |= track.enu_m[:, 2] > fence.max_altitude_m
    outside |= inside_any(fence.exclusions, track.enu_m[:, :2])
    return int(np.count_nonzero(outside[1:] & ~outside[:-1]) + bool(outside[0]))


def imaged(plan: CoveragePlan, track: Track, used: np.ndarray, matches: list[Match]):
    """The ground imaged while the camera triggers (samples matched to a coverage segment)."""
    on = np.array([i for i, m in zip(used, matches, strict=True) if m.segment >= 0], dtype=int)
    if on.size == 0:
        return imaged_area(np.zeros((0, 4, 2)))
    on = on[spaced(track.enu_m[on, :2])]
    tan_across, tan_along = half_angle_tangents(plan.footprint_m, plan.altitude_agl_m)
    return imaged_area(footprints(track.enu_m[on], track.quat_wxyz[on], tan_across, tan_along))


def score_track(plan: CoveragePlan, track: Track, fence: Fence | None = None, wall_time_s: float | None = None,
                events: list[dict[str, Any]] | None = None, end_item_seq: int | None = None,
                start_item_seq: int | None = None) -> Score:
    """Score a flown truth track against the plan (thinned to MATCH_RATE_HZ for tracking errors).

    `events` as on /events ("item_reached" events carry data.seq) and the item that ends the path
    (`Mission.path_end_seq`) give `mission_items_reached` and `mission_finished`. With the start pose's item
    (`start_item_seq`) reached in `events`, the path is captured only from then on: an approach that loops
    near the start pose before flying through it is not the path."""
    notes = []
    used, matches, matcher = track_matches(plan, track, events, start_item_seq)
    ref = matcher.ref
    xte = np.array([m.xte_m for m in matches])
    seg = np.array([m.segment for m in matches], dtype=int)
    on_seg = seg >= 0
    s_rms, s_p95, s_max = _stats(xte[on_seg])
    t_rms, t_p95, t_max = _stats(xte[~on_seg])
    if not matches:
        notes.append(f"the track never joined the path near its start ({plan.start.x:.0f}, {plan.start.y:.0f}) m "
                     "at altitude")
    alt_err = track.enu_m[used, 2] - plan.altitude_agl_m if used.size else np.zeros(0)
    a_rms, _, a_max = _stats(alt_err)
    if used.size:
        course = np.arctan2(track.vel_ned_m_s[used, 0], track.vel_ned_m_s[used, 1])  # ENU heading of the track
        planned = ref.heading_rad[[m.index for m in matches]]
        h_rms = _stats(np.degrees(wrap_pi(course - planned))[on_seg])[0]
        air = track.airspeed_m_s[used]
        air_mean, air_min = float(air.mean()), float(air.min())
        bank_max = float(np.degrees(np.abs(track.roll_rad[used]).max()))
        xy = track.enu_m[used[0]:used[-1] + 1, :2]
        distance = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
        path_time = float(track.t_s[used[-1]] - track.t_s[used[0]])
        progress = matches[-1].s_m / ref.length_m
    else:
        h_rms, distance, path_time, progress = math.nan, 0.0, 0.0, 0.0
        air_mean = air_min = bank_max = math.nan
    completed = matcher.finished
    overall, per_region = coverage(plan.image_areas(), imaged(plan, track, used, matches))
    flight_time = float(track.t_s[-1] - track.t_s[0]) if len(track) > 1 else 0.0
    energy = float(track.energy_used_j[-1] - track.energy_used_j[0]) / 3600.0 if len(track) else 0.0
    reached, finished = None, None
    if events:
        seqs = {e.get("data", {}).get("seq") for e in events if e.get("name") == "item_reached"}
        reached = len(seqs)
        if end_item_seq is not None:
            finished = end_item_seq in seqs
    rtf = flight_time / wall_time_s if wall_time_s else None
    return Score(completed, float(progress), s_rms, s_p95, s_max, t_rms, t_p95, t_max, a_rms, a_max, h_rms,
                 air_mean, air_min, bank_max,
                 {"overall": overall, "regions": per_region}, flight_time, path_time, distance, energy,
                 fence_breaches(fence, track), wall_time_s, rtf, int(used.size), reached, finished, notes,
                 no_fly(fence.exclusions if fence else (), track.enu_m))


def _event_time(events: list[dict[str, Any]], seq: int) -> float | None:
    """Sim time of the "item_reached" event of mission item `seq` (live events carry "t", logged ones a
    foxglove timestamp)."""
    for e in events:
        if e.get("name") == "item_reached" and e.get("data", {}).get("seq") == seq:
            if "t" in e:
                return float(e["t"])
            stamp = e.get("timestamp", {})
            return stamp.get("sec", 0) + 1e-9 * stamp.get("nsec", 0)
    return None


def score_log(log: FlightLog, wall_time_s: float | None = None) -> Score:
    """Re-score a flight log from its own /plan channels; wall time from the log's last score if not given."""
    plan = log.plan
    if plan is None:
        raise InputError(f"{log.path}: the log has no /plan/coverage_plan message, nothing to score against")
    if wall_time_s is None and log.score:
        wall_time_s = log.score.get("wall_time_s")
    mission = log.mission
    end = mission.path_end_seq if mission is not None and mission.items else None
    start = mission.path_start_seq if mission is not None else None
    return score_track(plan, log.truth, log.fence, wall_time_s, log.events, end, start)


def score_ulog(flight: UlogFlight, plan: CoveragePlan, mission: Mission | None = None,
               fence: Fence | None = None) -> Score:
    """Score a PX4 ULog's track against a plan, as `score_log` scores an MCAP; with the mission that was
    flown, its start and path-end items gate the capture and give `mission_finished` (else None)."""
    start = mission.path_start_seq if mission is not None else None
    end = mission.path_end_seq if mission is not None and mission.items else None
    if mission is not None and flight.items_total is not None and flight.items_total != len(mission.items):
        raise InputError(f"{flight.path}: PX4 flew a mission of {flight.items_total} items, the plan's has "
                         f"{len(mission.items)}: this log is not a flight of this plan")
    return score_track(plan, flight.track, fence, None, flight.events, end, start)
