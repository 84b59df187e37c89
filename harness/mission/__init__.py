"""CoveragePlan → mission: MAVLink items (MAVSDK MissionRaw), QGC `.plan`, GeoJSON, geofence."""

from harness.mission.build import (
    Home,
    Mission,
    MissionOptions,
    build_mission,
    fence_items,
    home_from_scenario,
    lead_length_m,
    mission_for_scenario,
    trigger_distance_m,
)
from harness.mission.fence import Fence, default_fence, require_inside, scenario_fence
from harness.mission.geojson import to_geojson
from harness.mission.items import MissionItem
from harness.mission.qgc import from_qgc_plan, read_qgc_plan, to_qgc_plan, write_qgc_plan

__all__ = [
    "Fence", "Home", "Mission", "MissionItem", "MissionOptions", "build_mission", "default_fence", "fence_items",
    "from_qgc_plan", "home_from_scenario", "lead_length_m", "mission_for_scenario", "read_qgc_plan",
    "require_inside", "scenario_fence", "to_geojson", "to_qgc_plan", "trigger_distance_m", "write_qgc_plan",
]
