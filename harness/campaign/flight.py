"""The one flight function both engines run: a `FlightSpec` and its scenario's plan in, a `Row` out.

Planning happens once per scenario in the campaign's own process (`plan_once`); the planned mission (a
`FlyableMission`: scenario, plan, mission and fence) travels to the workers with the spec."""

from __future__ import annotations

import math
from pathlib import Path

from harness.autopilot.params import check_override_names, param_values
from harness.campaign.instances import claim_instance
from harness.campaign.row import Row, flatten
from harness.campaign.spec import FlightSpec
from harness.flight.faults import parse_fault
from harness.flight.orchestrator import Flight, FlightOptions, flight_faults, refuse_unflyable_wind
from harness.flight.sitl import MAJA_PARAMS, AutopilotChoice
from harness.mission.source import FlyableMission
from harness.sim.wind import WindSettings, parse_gust
from planner.plan import plan_scenario
from planner.scenario import load_scenario

FLIGHTS_DIR = "flights"
"""Each flight's MCAP, score, PNG, autopilot log (and overrides as .params) under the campaign folder."""


def plan_once(name: str) -> FlyableMission:
    """A scenario of missions/ planned with the defaults of `harness plan`."""
    scenario = load_scenario(name)
    return FlyableMission.of_scenario(scenario, plan_scenario(scenario))


def wind_of(spec: FlightSpec) -> WindSettings:
    gusts = () if spec.gust == "none" else (parse_gust(spec.gust, spec.wind_dir_deg),)
    return WindSettings(spec.wind_m_s, spec.wind_dir_deg, gusts=gusts, turbulence=spec.turbulence, seed=spec.seed)


def flown_params(spec: FlightSpec) -> dict[str, float]:
    """maja.params with the spec's overrides: what the flight flies with."""
    params = param_values(MAJA_PARAMS)
    params.update(spec.params)
    return params


def check_flyable(spec: FlightSpec) -> None:
    """Refuse (InputError) a wind the Maja cannot fly in, with the spec's parameter overrides, and overrides the
    embedded autopilot does not know; before any planning."""
    if spec.autopilot == "embedded":
        check_override_names(MAJA_PARAMS, dict(spec.params))
    refuse_unflyable_wind(spec.wind_m_s, flown_params(spec))


def spec_faults(spec: FlightSpec, planned: FlyableMission) -> tuple:
    """The spec's fault resolved against its mission (`farthest` made an item); InputError if T or N lies beyond
    the flight, so a campaign refuses it once planned, before any flight."""
    if spec.fault == "none":
        return ()
    return tuple(flight_faults([parse_fault(spec.fault)], planned.mission, planned.plan, flown_params(spec)))


def fly_spec(spec: FlightSpec, planned: FlyableMission, out_dir: Path, px4_build: Path | None = None,
             on_start=None) -> Row:
    """Fly one spec on an instance of its own; `on_start(autopilot_pid)` is told the autopilot's PID so that
    a supervisor can stop it by PID if this process has to be killed."""
    stem = out_dir / FLIGHTS_DIR / spec.key
    with claim_instance(spec.autopilot) as instance:
        options = FlightOptions(wind_of(spec), spec.seed, AutopilotChoice(spec.autopilot, instance, px4_build),
                                param_overrides=dict(spec.params), faults=spec_faults(spec, planned))
        flight = Flight(planned.scenario, planned.plan, planned.mission, planned.fence, stem.parent, options,
                        label=spec.key, stem=stem)
        if on_start is not None:
            flight.status = _once(lambda _: on_start(flight.autopilot_pid))
        result = flight.run()
    metrics = flatten(result.score.to_dict()) if result.score is not None else {}
    return Row(spec, result.completed, result.reason, metrics, planned.plan.total_length_m,
               str(result.log_path.relative_to(out_dir)), result.failsafe_outcome)


def failed_row(spec: FlightSpec, planned: FlyableMission | None, reason: str) -> Row:
    """The row of a flight that left no result: it crashed, was killed or timed out."""
    return Row(spec, False, reason, {}, planned.plan.total_length_m if planned else math.nan,
               f"{FLIGHTS_DIR}/{spec.key}.mcap")


def _once(fn):
    done = []

    def call(arg) -> None:
        if not done:
            done.append(True)
            fn(arg)
    return call
