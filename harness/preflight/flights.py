"""The SITL flights of a preflight: the mission in the forecast wind from directions all around it.

`fly_winds` is the one place that flies them: in turn, through `harness.fly.Flight`, until the campaign
engine (harness/campaign/) exists to run them side by side.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from harness.fly import Flight, FlightResult, FlightStatus
from harness.mission.source import FlyableMission
from harness.preflight.checks import GO, NO_GO, Check
from harness.preflight.limits import Limits
from harness.sim.wind import CosineGust, WindSettings


@dataclass(frozen=True)
class PreflightFlight:
    wind: WindSettings
    result: FlightResult

    @property
    def label(self) -> str:
        return f"from {self.wind.from_deg:03.0f}°"


def preflight_winds(speed_m_s: float, from_deg: float, gust_m_s: float, directions: int, lim: Limits,
                    sim_duration_s: float, turbulence: str = "none", seed: int = 1) -> list[WindSettings]:
    """The forecast wind turned to `directions` bearings evenly around the forecast one (which comes first),
    each with a 1-cosine gust of `gust_m_s` from the same bearing every `gust_every_s`. In calm air without
    gusts the bearing means nothing: one flight."""
    if speed_m_s == 0.0 and gust_m_s == 0.0 and turbulence == "none":
        directions = 1
    winds = []
    for k in range(directions):
        bearing = (from_deg + 360.0 * k / directions) % 360.0
        gusts = ()
        if gust_m_s > 0:
            third = lim.flights.gust_duration_s / 3.0
            starts = np.arange(lim.flights.gust_every_s, sim_duration_s, lim.flights.gust_every_s)
            gusts = tuple(CosineGust(float(t), gust_m_s, bearing, third, third, third) for t in starts)
        winds.append(WindSettings(speed_m_s, bearing, gusts=gusts, turbulence=turbulence, seed=seed))
    return winds


def fly_winds(m: FlyableMission, winds: list[WindSettings], *, out_dir: Path, params_path: Path, autopilot: dict,
              seed: int, on_flight: Callable[[int, WindSettings], None] | None = None,
              status: Callable[[FlightStatus], None] | None = None) -> list[PreflightFlight]:
    """One SITL flight per wind, in turn (each logged and scored in `out_dir`)."""
    flown = []
    for k, wind in enumerate(winds):
        if on_flight:
            on_flight(k, wind)
        label = f"{m.scenario.name}-from{wind.from_deg:03.0f}"
        flight = Flight(m.scenario, m.plan, m.mission, m.fence, wind, seed, out_dir, label=label, params=params_path,
                        status=status, **autopilot)
        flown.append(PreflightFlight(wind, flight.run()))
    return flown


def flight_checks(flights: list[PreflightFlight], battery_wh: float, reserve: float, lim: Limits) -> list[Check]:
    """All must hold in every flight; each line shows the worst flight."""
    src = "SITL flights (JSBSim Maja, embedded or PX4 autopilot)"
    rules = lim.flights
    out = []
    failed = [f for f in flights if not f.result.completed]
    out.append(Check("flights", "all flights complete", f"{len(flights) - len(failed)} of {len(flights)}",
                     "all", GO if not failed else NO_GO, src,
                     "; ".join(f"{f.label}: {f.result.reason}" for f in failed)))
    scored = [f for f in flights if f.result.score is not None]
    if not scored:
        return out
    breaches = [(f.result.score.fence_breaches, f) for f in scored]
    worst_b = max(breaches, key=lambda b: b[0])
    out.append(Check("flights", "fence breaches", f"{sum(b for b, _ in breaches)} (worst {worst_b[1].label}: "
                     f"{worst_b[0]})", "0", GO if worst_b[0] == 0 else NO_GO, src))
    p95 = [(f.result.score.xte_segments_p95_m, f) for f in scored]
    p95_bad = [(x if math.isfinite(x) else math.inf, f) for x, f in p95]
    worst_x = max(p95_bad, key=lambda b: b[0])
    out.append(Check("flights", "cross-track error p95 on segments", f"{worst_x[0]:.2f} m (worst, {worst_x[1].label})",
                     f"≤ {rules.xte_segments_p95_m:g} m", GO if worst_x[0] <= rules.xte_segments_p95_m else NO_GO,
                     src, "the Maja does not hold the coverage track" if worst_x[0] > rules.xte_segments_p95_m else ""))
    region_worst: dict[str, tuple[float, PreflightFlight]] = {}
    for f in scored:
        for name, ratio in f.result.score.coverage_ratio["regions"].items():
            if name not in region_worst or ratio < region_worst[name][0]:
                region_worst[name] = (ratio, f)
    for name, (ratio, f) in region_worst.items():
        out.append(Check("flights", f"coverage of {name}", f"{ratio:.1%} (worst, {f.label})",
                         f"≥ {rules.coverage_min:.0%}", GO if ratio >= rules.coverage_min else NO_GO, src))
    left = [(1.0 - f.result.score.energy_wh / battery_wh, f) for f in scored]
    worst_l = min(left, key=lambda b: b[0])
    out.append(Check("flights", "battery left at the end of the path",
                     f"{worst_l[0]:.0%} ({worst_l[1].result.score.energy_wh:.1f} Wh used, {worst_l[1].label})",
                     f"≥ {reserve:.0%} of {battery_wh:g} Wh", GO if worst_l[0] >= reserve else NO_GO, src))
    return out
