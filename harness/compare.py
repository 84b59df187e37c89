"""`harness compare`'s job: one mission flown by the embedded autopilot and by real PX4 SITL on the same
aircraft, wind and seed, and the embedded autopilot's fidelity to PX4 (how far its tracking and time are
from PX4's); the report as JSON and both tracks in one PNG."""

from __future__ import annotations

import datetime as dt
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.flight.orchestrator import Flight, FlightResult
from harness.log.reader import Track
from harness.score import PlanReference, ProgressMatcher, Score
from planner.errors import InputError

AUTOPILOTS = ("embedded", "px4")
FIDELITY_METRICS = {
    "xte_segments_rms_m": "XTE segments RMS",
    "xte_segments_p95_m": "XTE segments p95",
    "xte_turns_rms_m": "XTE turns RMS",
    "xte_turns_p95_m": "XTE turns p95",
    "altitude_error_rms_m": "altitude error RMS",
    "path_time_s": "path time",
    "whole_flight_time_s": "whole-flight time",
}
"""What the embedded autopilot must reproduce of PX4's flights (issue 14: each within FIDELITY_GOAL of PX4's).
The whole-flight time runs from the start of the takeoff (the first throttle) to the end of the log
(`whole_flight_time_s`): the log's own span also holds the time on the ground before arming, which depends on
how soon the ground station arms, not on the autopilot's flying."""
FIDELITY_GOAL = 0.15
THROTTLE_ON = 0.01
"""Throttle above which the takeoff has begun. Not the ground speed: in 5 m/s of wind the unbraked aircraft
already rolls on the runway before it is armed."""


def whole_flight(track: Track) -> slice:
    """The samples from the takeoff's first throttle to the end of the log (all of them if it never had any)."""
    moving = np.flatnonzero(track.throttle > THROTTLE_ON)
    return slice(int(moving[0]) if moving.size else 0, len(track))


def whole_flight_time_s(track: Track) -> float:
    span = track.t_s[whole_flight(track)]
    return float(span[-1] - span[0]) if span.size else math.nan


def track_deviation(reference: Track, track: Track, window_m: float) -> dict[str, float]:
    """How far `track` flew from `reference` over the whole flight, from its takeoff on: each sample's
    horizontal cross-track distance from the reference's polyline, matched progress-aware (`window_m` ahead,
    as the plan's matcher: π·R keeps a sample off another pass of a self-crossing track). RMS, p95 and max
    over the matched samples, and the fraction of samples matched (matching starts within the matcher's
    capture distance of the reference's start and stops near its end)."""
    ref = PlanReference.along(reference.enu_m[whole_flight(reference)])
    matcher = ProgressMatcher(ref, window_m)
    xy = track.enu_m[whole_flight(track), :2]
    xte = [m.xte_m for x, y in xy if (m := matcher.update(float(x), float(y))) is not None]
    a = np.abs(np.asarray(xte))
    if not a.size:
        return {"rms_m": math.nan, "p95_m": math.nan, "max_m": math.nan, "matched_ratio": 0.0}
    return {"rms_m": float(np.sqrt(np.mean(a ** 2))), "p95_m": float(np.percentile(a, 95)),
            "max_m": float(a.max()), "matched_ratio": a.size / len(xy)}


def fidelity_values(score: Mapping[str, Any], track: Track) -> dict[str, float]:
    """One flight's FIDELITY_METRICS values: its score's (`Score.to_dict()`, or a campaign row's metrics), and
    the whole-flight time from its track."""
    def value(key: str) -> float:
        v = whole_flight_time_s(track) if key == "whole_flight_time_s" else score.get(key)
        return math.nan if v is None else float(v)

    return {k: value(k) for k in FIDELITY_METRICS}


def relative_difference(embedded: float, px4: float) -> float:
    """(embedded − PX4) / PX4; NaN where PX4's value is 0 or missing."""
    return (embedded - px4) / px4 if px4 and math.isfinite(px4) and math.isfinite(embedded) else math.nan


def fidelity(embedded: dict[str, float], px4: dict[str, float]) -> dict[str, float]:
    """Relative difference embedded vs PX4 of each FIDELITY_METRICS value (`fidelity_values`)."""
    return {k: relative_difference(embedded[k], px4[k]) for k in FIDELITY_METRICS}


def within_goal(relative: float) -> bool:
    return math.isfinite(relative) and abs(relative) <= FIDELITY_GOAL


@dataclass(frozen=True)
class Comparison:
    """Both flights of one mission, by autopilot, and where their report went."""

    results: dict[str, FlightResult]
    values: dict[str, dict[str, float]]
    """`fidelity_values` by autopilot."""
    deviation: dict[str, float]
    """`track_deviation` of the embedded track from PX4's."""
    json_path: Path
    png_path: Path

    @property
    def scores(self) -> dict[str, Score]:
        return {a: r.score for a, r in self.results.items()}


def compare_flights(flights: Sequence[Flight], fly: Callable[[Flight], FlightResult], out_dir: Path) -> Comparison:
    """Fly the embedded and the PX4 flight (in AUTOPILOTS order, each with `fly`, e.g. under a progress bar),
    refuse an incomplete one, and write `<scenario>-compare-<UTC>.json` and `.png` to `out_dir`."""
    from harness.score.plot import plot_flights

    results: dict[str, FlightResult] = {}
    for flight in flights:
        results[flight.autopilot] = result = fly(flight)
        if result.score is None or not result.completed:
            raise InputError(f"the {flight.autopilot} flight did not complete: {result.reason}; log {result.log_path}")
    first = flights[0]
    scenario, plan, wind = first.scenario, first.plan, first.options.wind
    scores = {a: r.score for a, r in results.items()}
    values = {a: fidelity_values(r.score.to_dict(), r.track) for a, r in results.items()}
    deviation = track_deviation(results["px4"].track, results["embedded"].track, math.pi * plan.turn_radius_m)
    stem = out_dir / f"{scenario.name}-compare-{dt.datetime.now(dt.UTC).strftime('%Y%m%dT%H%M%SZ')}"
    report = {"scenario": scenario.name, "wind": {"speed_m_s": wind.speed_m_s, "from_deg": wind.from_deg,
                                                  "turbulence": wind.turbulence}, "seed": first.options.seed,
              "logs": {a: str(r.log_path) for a, r in results.items()},
              "scores": {a: s.to_dict() for a, s in scores.items()},
              "fidelity_values": values, "fidelity": fidelity(values["embedded"], values["px4"]),
              "fidelity_goal": FIDELITY_GOAL, "embedded_track_from_px4_track": deviation}
    stem.with_suffix(".json").write_text(json.dumps(report, indent=2))
    plot_flights(plan, [(a, r.track, scores[a]) for a, r in results.items()], stem.with_suffix(".png"),
                 f"{scenario.name}, wind {wind.speed_m_s:g} m/s from {wind.from_deg:g}°: embedded vs PX4 SITL (truth)")
    return Comparison(results, values, deviation, stem.with_suffix(".json"), stem.with_suffix(".png"))
