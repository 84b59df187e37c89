"""Plan once: a cache of coverage plans on disk, so that flying, exporting or comparing a scenario again
does not re-plan it.

A plan is stored under a key that hashes everything it depends on: the scenario's planning inputs
(origin, regions and their holes, no-fly zones and their margins, start and end, altitude, footprint, turn
radius, cruise speed, name), the planner
settings (`PlanSettings`) and the planner's own source code (every planner/*.py), so that changing
any of them re-plans. The cache lives in `$HARNESS_PLAN_CACHE`, else `$XDG_CACHE_HOME/coverage-harness/plans`,
else `~/.cache/coverage-harness/plans`; `--no-plan-cache` (or `HARNESS_PLAN_CACHE=off`) bypasses it.
A cache that cannot be written is skipped with a warning, never an error.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from planner.plan import CoveragePlan, plan_scenario
from planner.scenario import Scenario
from planner.search import Progress, SolverOptions

PLANNER_DIR = Path(__file__).resolve().parent.parent.parent / "planner"
CACHE_ENV = "HARNESS_PLAN_CACHE"


@dataclass(frozen=True)
class PlanSettings:
    """The planner settings a plan depends on (the arguments of `plan_scenario` but the scenario)."""

    no_reentry: bool = False
    search: str = "auto"
    step_deg: float = 5.0
    refine_step_deg: float = 1.0
    options: SolverOptions = field(default_factory=lambda: SolverOptions(solver="auto"))


def cache_dir() -> Path | None:
    """Where plans are cached, or None when `HARNESS_PLAN_CACHE=off`."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return None if env.lower() in ("off", "0", "none") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "coverage-harness" / "plans"


@functools.cache
def planner_version() -> str:
    """Hash of the planner's source: a changed planner never reads an older planner's plans."""
    h = hashlib.sha256()
    for path in sorted(PLANNER_DIR.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def plan_key(scenario: Scenario, settings: PlanSettings) -> str:
    inputs = {
        "scenario": {
            "name": scenario.name,
            "origin": dataclasses.astuple(scenario.origin),
            "regions": [(r.name, r.vertices.tolist(), [h.tolist() for h in r.holes]) for r in scenario.regions],
            "no_fly": [(z.name, z.vertices.tolist(), z.margin_m) for z in scenario.no_fly],
            "start": dataclasses.astuple(scenario.start),
            "end": dataclasses.astuple(scenario.end),
            "altitude_agl_m": scenario.altitude_agl_m,
            "footprint_m": scenario.footprint_m,
            "turn_radius_m": scenario.turn_radius_m,
            "cruise_speed_m_s": scenario.cruise_speed_m_s,
        },
        "settings": dataclasses.asdict(settings),
        "planner": planner_version(),
    }
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:24]


def plan_cached(
    scenario: Scenario,
    settings: PlanSettings | None = None,
    workers: int = 2,
    progress: Progress | None = None,
    use_cache: bool = True,
) -> tuple[CoveragePlan, Path | None]:
    """The scenario's plan, from the cache if it was planned before with the same inputs, else planned
    and stored. Returns the plan and the cache file it was read from (None when it was planned)."""
    settings = settings or PlanSettings()
    folder = cache_dir() if use_cache else None
    path = folder / f"{scenario.name}-{plan_key(scenario, settings)}.json" if folder else None
    if path is not None and path.is_file():
        try:
            return CoveragePlan.load(path), path
        except (OSError, ValueError, KeyError) as exc:
            warnings.warn(f"ignoring unreadable cached plan {path}: {exc}", stacklevel=2)
    plan = plan_scenario(scenario, settings.no_reentry, settings.search, settings.step_deg,
                         settings.refine_step_deg, settings.options, workers, progress)
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            plan.save(tmp)
            tmp.replace(path)
        except OSError as exc:
            warnings.warn(f"plan not cached ({exc})", stacklevel=2)
    return plan, None
