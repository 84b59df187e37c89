"""The plan a PX4 ULog is scored or replayed against: an .mcap's own, or a plan.json's (with the mission and
fence rebuilt from its scenario as `harness fly` builds them, when the scenario is known here)."""

from __future__ import annotations

from pathlib import Path

from harness.log.reader import read_log
from harness.mission import Fence, Mission, mission_for_scenario
from planner.errors import InputError
from planner.plan import CoveragePlan
from planner.scenario import load_scenario


def load_reference(path: Path) -> tuple[CoveragePlan, Mission | None, Fence | None]:
    """Plan, mission and fence from `--plan FILE` (plan.json or a harness flight's .mcap)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"plan not found: {path}")
    if path.suffix.lower() == ".mcap":
        log = read_log(path)
        if log.plan is None:
            raise InputError(f"{path}: the log has no /plan/coverage_plan message")
        return log.plan, log.mission, log.fence
    try:
        plan = CoveragePlan.load(path)
    except (ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{path}: not a plan written by harness plan --out ({exc})") from exc
    try:
        scenario = load_scenario(plan.scenario)
    except InputError:
        return plan, None, None
    mission, fence = mission_for_scenario(scenario, plan)
    return plan, mission, fence
