"""The plan a PX4 ULog is scored or replayed against: an .mcap's own, or a plan.json's (with the mission and
fence rebuilt from its scenario as `harness fly` builds them, when the scenario is known here: the one rule of
`harness.mission.source.read_plan_json`)."""

from __future__ import annotations

from pathlib import Path

from harness.log.reader import read_log
from harness.mission import Fence, Mission, mission_for_scenario
from harness.mission.source import read_plan_json
from planner.errors import InputError
from planner.plan import CoveragePlan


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
    plan, scenario = read_plan_json(path)
    if scenario is None:
        return plan, None, None
    mission, fence = mission_for_scenario(scenario, plan)
    return plan, mission, fence
