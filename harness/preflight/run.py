"""One preflight: the static checks, then (unless they already say no-go) the SITL flights, then the verdict."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from harness.autopilot.params import param_values, parse_param_file
from harness.mission.source import FlyableMission
from harness.preflight.checks import (
    NO_GO,
    Check,
    Conditions,
    aircraft_checks,
    energy_checks,
    mission_checks,
    parameter_checks,
)
from harness.preflight.flights import PreflightFlight, flight_checks, fly_specs, preflight_specs
from harness.preflight.limits import Limits


@dataclass(frozen=True)
class PreflightRequest:
    mission: FlyableMission
    params_path: Path
    conditions: Conditions
    limits: Limits
    directions: int
    autopilot: str
    px4_build: Path | None
    out_dir: Path
    workers: int = 2
    """Flights flown at a time."""
    seed: int = 1
    turbulence: str = "none"
    fly_anyway: bool = False
    """Fly even when the static checks already say no-go."""
    failsafes: bool = True
    """Also fly the limits' `failsafe_faults`, one flight each."""


@dataclass
class PreflightReport:
    request: PreflightRequest
    checks: list[Check]
    flights: list[PreflightFlight] = field(default_factory=list)
    flights_note: str = ""
    wall_time_s: float = 0.0

    @property
    def failures(self) -> list[Check]:
        return [c for c in self.checks if c.verdict == NO_GO]

    @property
    def go(self) -> bool:
        return not self.failures


def static_checks(req: PreflightRequest, params: dict[str, float]) -> list[Check]:
    m, c, lim = req.mission, req.conditions, req.limits
    return (aircraft_checks(m, params, c, lim) + parameter_checks(m, params, c, lim, req.params_path.name)
            + mission_checks(m, params, c, lim) + energy_checks(m, params, c, lim))


def run_preflight(req: PreflightRequest, progress: Callable[[int, int], None] | None = None) -> PreflightReport:
    """`progress(done, total)` as the flights end."""
    t0 = time.monotonic()
    params = param_values(req.params_path)
    report = PreflightReport(req, static_checks(req, params))
    c = req.conditions
    if report.failures and not req.fly_anyway:
        report.flights_note = ("not flown: the static checks already say no-go (fix them, or --fly-anyway to fly "
                               "regardless)")
    else:
        specs = preflight_specs(req.mission, c.wind_m_s, c.wind_from_deg, c.gust_m_s, req.directions, req.limits,
                                req.autopilot, req.turbulence, req.seed, _overrides(req.params_path),
                                req.failsafes)
        if sum(s.fault == "none" for s in specs) < req.directions:
            report.flights_note = "calm air without gusts: one flight (the wind direction has no meaning)"
        report.flights = fly_specs(req.mission, specs, out_dir=req.out_dir / "flights", workers=req.workers,
                                   px4_build=req.px4_build, progress=progress)
        report.checks += flight_checks(report.flights, c.battery_wh, c.reserve, req.limits)
    report.wall_time_s = time.monotonic() - t0
    return report


def _overrides(params_path: Path) -> dict[str, float]:
    """The user's parameter file as overrides over aircraft/maja/maja.params (what the flights are configured
    from): every value that differs."""
    from harness.flight.sitl import MAJA_PARAMS

    base = parse_param_file(MAJA_PARAMS)
    return {name: value for name, (value, _) in parse_param_file(params_path).items()
            if base.get(name, (None,))[0] != value}
