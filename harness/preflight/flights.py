"""The SITL flights of a preflight: the mission in the forecast wind from directions all around it, flown by the
campaign engine (harness/campaign: each flight on its own SITL instance, `workers` at a time)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from harness.campaign import FlightSpec, Row, run_campaign
from harness.campaign.report import fault_reaction
from harness.log import Track, read_log
from harness.mission.source import FlyableMission
from harness.preflight.checks import GO, NA, NO_GO, Check
from harness.preflight.limits import Limits

GUST_START_S = 120.0
"""A forecast gust hits each flight once, at this sim time after half the planned path time (takeoff and climb
take about 2 min): in the middle of the coverage, not on the runway. The campaign's FlightSpec carries one gust."""


@dataclass(frozen=True)
class PreflightFlight:
    """One flown direction: the campaign's row (settings, completion, flattened score) and its log."""

    row: Row
    log_path: Path

    @property
    def from_deg(self) -> float:
        return self.row.spec.wind_dir_deg

    @property
    def fault(self) -> str:
        """`none`, or the fault this flight was flown with (a failsafe flight)."""
        return self.row.spec.fault

    @property
    def label(self) -> str:
        where = f"from {self.from_deg:03.0f}°"
        return where if self.fault == "none" else f"{self.fault}, {where}"

    @property
    def completed(self) -> bool:
        return self.row.completed

    @property
    def scored(self) -> bool:
        return bool(self.row.metrics)

    def metric(self, name: str) -> float:
        value = self.row.metrics.get(name)
        return math.nan if value is None else float(value)

    @property
    def coverage(self) -> dict[str, float]:
        prefix = "coverage_ratio.regions."
        return {k[len(prefix):]: float(v) for k, v in self.row.metrics.items() if k.startswith(prefix)}

    @cached_property
    def track(self) -> Track | None:
        """The flown truth, read back from the flight's MCAP (for the map)."""
        try:
            return read_log(self.log_path).truth
        except Exception:  # a flight that crashed may have left no readable log; the map just omits it
            return None

    def summary(self) -> dict[str, Any]:
        return {"wind_from_deg": self.from_deg, "wind_m_s": self.row.spec.wind_m_s, "gust": self.row.spec.gust,
                "fault": self.fault, "status": self.row.status, "completed": self.completed,
                "reason": self.row.reason, "log": str(self.log_path), "score": self.row.metrics or None}


def preflight_specs(m: FlyableMission, speed_m_s: float, from_deg: float, gust_m_s: float, directions: int,
                    lim: Limits, autopilot: str = "embedded", turbulence: str = "none", seed: int = 1,
                    params: dict[str, float] | None = None, failsafes: bool = True) -> list[FlightSpec]:
    """The forecast wind turned to `directions` bearings evenly around the forecast one (which comes first), each
    with the forecast gust from the same bearing once in mid-coverage. In calm air without gusts or turbulence
    the bearing means nothing: one flight. With `failsafes`, one more flight per fault of the limits'
    `failsafe_faults`, in the forecast wind from the forecast bearing."""
    if speed_m_s == 0.0 and gust_m_s == 0.0 and turbulence == "none":
        directions = 1
    gust = "none"
    if gust_m_s > 0:
        start = GUST_START_S + 0.5 * m.plan.flight_time_s
        gust = f"{gust_m_s:g}@{start:.0f}+{lim.flights.gust_duration_s:g}"
    overrides = tuple((params or {}).items())
    specs = [FlightSpec(m.scenario.name, speed_m_s, (from_deg + 360.0 * k / directions) % 360.0, turbulence, gust,
                        seed, autopilot, overrides) for k in range(directions)]
    faults = lim.flights.failsafe_faults if failsafes else []
    return specs + [FlightSpec(m.scenario.name, speed_m_s, from_deg % 360.0, turbulence, gust, seed, autopilot,
                               overrides, fault) for fault in faults]


def fly_specs(m: FlyableMission, specs: list[FlightSpec], *, out_dir: Path, workers: int,
              px4_build: Path | None = None, progress: Callable[[int, int], None] | None = None
              ) -> list[PreflightFlight]:
    """Every spec flown through `run_campaign` with this mission as its (already planned) scenario."""
    rows = run_campaign(specs, out_dir=out_dir, workers=workers, engine="local", plans={m.scenario.name: m},
                        resume=False, px4_build=px4_build, progress=progress)
    return [PreflightFlight(row, out_dir / row.log) for row in rows]


def flight_checks(flights: list[PreflightFlight], battery_wh: float, reserve: float, lim: Limits) -> list[Check]:
    """All must hold in every flight in the forecast wind; each line shows the worst flight. Then one line per
    failsafe flight (`failsafe_checks`)."""
    return (direction_checks([f for f in flights if f.fault == "none"], battery_wh, reserve, lim)
            + failsafe_checks([f for f in flights if f.fault != "none"], reserve))


def failsafe_checks(flights: list[PreflightFlight], reserve: float) -> list[Check]:
    """A fault at its point must end with the aircraft home (returned and holding, or landed there), no fence
    breach after the fault, and — unless the fault is the battery's own — the reserve left. A GPS loss asks for
    PX4's GPS-failure behaviour without a breach: on dead reckoning PX4 flies on (the mission may finish) until its
    position accuracy passes COM_POS_LOW_EPH, then returns (docs/FAILSAFES.md); either way inside the fence."""
    src = "SITL failsafe flights (the fault injected as harness fly --fault)"
    out = []
    for f in flights:
        name = f"{f.fault} (wind from {f.from_deg:03.0f}°)"
        if not any(k.startswith("failsafe.0.") for k in f.row.metrics):
            out.append(Check("failsafes", name, f"no reaction scored ({f.row.reason})", "home, no breach", NO_GO, src))
            continue
        fs = fault_reaction(f.row)
        gps_fault = f.fault.startswith("gps-")
        ended = f.metric("flight_time_s") - float(fs["fault_t_s"] or 0.0)  # sim s from the fault to the end
        if f.completed and fs["reaction_mode"] is None and not gps_fault:  # e.g. the farthest item near the end
            out.append(Check("failsafes", name, f"no reaction: the mission ended {ended:.0f} s after the fault",
                             "home, no breach", NA, src,
                             "the mission's end came before the failsafe's reaction; not tested on this mission"))
            continue
        breaches = int(fs["fence_breaches_after_fault"] or 0)
        left = fs["battery_left_pct"]
        battery_fault = f.fault.startswith("battery-")
        reserve_ok = battery_fault or (left is not None and left >= 100.0 * reserve)
        home = bool(fs["reached_home"])
        finished = gps_fault and f.completed  # flew the mission out on dead reckoning, as PX4 does
        mode = fs["reaction_mode"] or "no mode change"
        after = fs["time_to_reaction_s"]
        where = (f"mission finished on dead reckoning, {ended:.0f} s after the loss" if finished
                 else f"{'home' if home else 'not home'} ({f.row.reason})")
        value = (f"{mode}" + (f" {after:.1f} s after the fault" if after is not None else "")
                 + f"; {where}; {breaches} fence breaches after it"
                 + ("" if left is None else f"; {left:.0f} % battery left"))
        threshold = ("mission finished or home" if gps_fault else "home") + ", no breach" + (
            "" if battery_fault else f", ≥ {reserve:.0%} battery left")
        good = (home or finished) and breaches == 0 and reserve_ok
        note = ("" if good else "the aircraft did not get home" if not (home or finished)
                else "it crossed the fence after the fault" if breaches else "it came home below the reserve")
        out.append(Check("failsafes", name, value, threshold, GO if good else NO_GO, src, note))
    return out


def direction_checks(flights: list[PreflightFlight], battery_wh: float, reserve: float, lim: Limits) -> list[Check]:
    """All must hold in every flight; each line shows the worst flight."""
    src = "SITL flights (JSBSim Maja, embedded or PX4 autopilot)"
    rules = lim.flights
    failed = [f for f in flights if not f.completed]
    out = [Check("flights", "all flights complete", f"{len(flights) - len(failed)} of {len(flights)}", "all",
                 GO if not failed else NO_GO, src, "; ".join(f"{f.label}: {f.row.reason}" for f in failed))]
    scored = [f for f in flights if f.scored]
    if not scored:
        return out

    def worst(name: str) -> tuple[float, PreflightFlight]:
        """The largest value of a metric over the flights (a missing one counts as the worst)."""
        values = [(f.metric(name) if math.isfinite(f.metric(name)) else math.inf, f) for f in scored]
        return max(values, key=lambda b: b[0])

    breaches, fb = worst("fence_breaches")
    out.append(Check("flights", "fence breaches", f"{breaches:.0f} (worst, {fb.label})", "0",
                     GO if breaches == 0 else NO_GO, src))
    p95, fx = worst("xte_segments_p95_m")
    bad = p95 > rules.xte_segments_p95_m
    out.append(Check("flights", "cross-track error p95 on segments", f"{p95:.2f} m (worst, {fx.label})",
                     f"≤ {rules.xte_segments_p95_m:g} m", NO_GO if bad else GO, src,
                     "the Maja does not hold the coverage track" if bad else ""))
    region_worst: dict[str, tuple[float, PreflightFlight]] = {}
    for f in scored:
        for name, ratio in f.coverage.items():
            if name not in region_worst or ratio < region_worst[name][0]:
                region_worst[name] = (ratio, f)
    for name, (ratio, f) in region_worst.items():
        out.append(Check("flights", f"coverage of {name}", f"{ratio:.1%} (worst, {f.label})",
                         f"≥ {rules.coverage_min:.0%}", GO if ratio >= rules.coverage_min else NO_GO, src))
    used, fe = worst("energy_wh")
    left = 1.0 - used / battery_wh
    out.append(Check("flights", "battery left at the end of the path", f"{left:.0%} ({used:.1f} Wh used, {fe.label})",
                     f"≥ {reserve:.0%} of {battery_wh:g} Wh", GO if left >= reserve else NO_GO, src))
    return out
