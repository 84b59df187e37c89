"""MAVLink mission items: one typed `MissionItem` (MISSION_ITEM_INT's fields) and its MAVSDK form.

Frames: items with a position use MAV_FRAME_GLOBAL_RELATIVE_ALT (3), altitude above home. MAVLink
deprecated the `_INT` frame variants (6) because MISSION_ITEM_INT already says the coordinates are
integers; QGroundControl writes 3 into `.plan` files and PX4 treats 3 and 6 alike. Using 3 everywhere
is what makes the `.plan` file and the MissionRaw upload the *same* items (MAVSDK's `.plan` importer
copies the frame as written). Commands without a position use MAV_FRAME_MISSION (2), as QGC does.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

# MAV_FRAME
FRAME_GLOBAL = mavlink.MAV_FRAME_GLOBAL
FRAME_MISSION = mavlink.MAV_FRAME_MISSION
FRAME_GLOBAL_RELATIVE_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT

# MAV_CMD
NAV_WAYPOINT = mavlink.MAV_CMD_NAV_WAYPOINT
NAV_LOITER_UNLIM = mavlink.MAV_CMD_NAV_LOITER_UNLIM
NAV_LOITER_TIME = mavlink.MAV_CMD_NAV_LOITER_TIME
NAV_RETURN_TO_LAUNCH = mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH
NAV_LAND = mavlink.MAV_CMD_NAV_LAND
NAV_TAKEOFF = mavlink.MAV_CMD_NAV_TAKEOFF
NAV_LOITER_TO_ALT = mavlink.MAV_CMD_NAV_LOITER_TO_ALT
DO_CHANGE_SPEED = mavlink.MAV_CMD_DO_CHANGE_SPEED
DO_SET_CAM_TRIGG_DIST = mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST
NAV_FENCE_POLYGON_VERTEX_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
NAV_FENCE_POLYGON_VERTEX_EXCLUSION = mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
NAV_FENCE_CIRCLE_INCLUSION = mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
POLYGON_VERTEX_COMMANDS = (NAV_FENCE_POLYGON_VERTEX_INCLUSION, NAV_FENCE_POLYGON_VERTEX_EXCLUSION)
NAV_RALLY_POINT = mavlink.MAV_CMD_NAV_RALLY_POINT

# MAV_MISSION_TYPE
MISSION_TYPE_MISSION = mavlink.MAV_MISSION_TYPE_MISSION
MISSION_TYPE_FENCE = mavlink.MAV_MISSION_TYPE_FENCE
MISSION_TYPE_RALLY = mavlink.MAV_MISSION_TYPE_RALLY

COMMAND_NAMES = {
    command: mavlink.enums["MAV_CMD"][command].name.removeprefix("MAV_CMD_")
    for command in (NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH, NAV_LAND, NAV_TAKEOFF,
                    NAV_LOITER_TO_ALT, DO_CHANGE_SPEED, DO_SET_CAM_TRIGG_DIST, NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                    NAV_FENCE_POLYGON_VERTEX_EXCLUSION, NAV_FENCE_CIRCLE_INCLUSION, NAV_RALLY_POINT)
}

DEG_E7 = 1e7


@dataclass(frozen=True)
class MissionItem:
    """MAVLink MISSION_ITEM_INT: x/y are lat/lon in 1e-7 degrees, z metres in `frame`; params and z are
    rounded to float32 as on the wire."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float = 0.0
    param2: float = 0.0
    param3: float = 0.0
    param4: float = 0.0
    x: int = 0
    y: int = 0
    z: float = 0.0
    mission_type: int = MISSION_TYPE_MISSION

    def __post_init__(self) -> None:
        # params and z are float32 on the wire: store what the vehicle will get, so items compare equal
        # after a trip through MAVSDK or a vehicle
        for name in ("param1", "param2", "param3", "param4", "z"):
            object.__setattr__(self, name, float(np.float32(getattr(self, name))))

    @property
    def lat_deg(self) -> float:
        return self.x / DEG_E7

    @property
    def lon_deg(self) -> float:
        return self.y / DEG_E7

    @property
    def has_position(self) -> bool:
        return self.frame != FRAME_MISSION

    @property
    def name(self) -> str:
        return COMMAND_NAMES.get(self.command, str(self.command))

    def to_mavsdk(self):
        """The `mavsdk` 4.x MissionRaw item (`mavsdk.asyncio.plugins.mission_raw.MissionItem`)."""
        from mavsdk.plugins.mission_raw import MissionItem as MavsdkMissionItem

        return MavsdkMissionItem(self.seq, self.frame, self.command, self.current, self.autocontinue,
                                 self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z,
                                 self.mission_type)

    @classmethod
    def from_mavsdk(cls, item) -> MissionItem:
        return cls(int(item.seq), int(item.frame), int(item.command), int(item.current), int(item.autocontinue),
                   float(item.param1), float(item.param2), float(item.param3), float(item.param4), int(item.x),
                   int(item.y), float(item.z), int(item.mission_type))


def deg_to_e7(deg: float) -> int:
    return round(deg * DEG_E7)


def fence_runs(items: tuple[MissionItem, ...] | list[MissionItem]) -> list[tuple[MissionItem, ...]]:
    """Fence items grouped as PX4's geofence reads them: a polygon's param1 vertices together, other items alone."""
    runs, i = [], 0
    while i < len(items):
        n = max(int(items[i].param1), 1) if items[i].command in POLYGON_VERTEX_COMMANDS else 1
        runs.append(tuple(items[i:i + n]))
        i += n
    return runs


def renumber(items: list[MissionItem]) -> tuple[MissionItem, ...]:
    """Sequence numbers 0..n−1 and `current` on the first item (what MAVSDK's importer produces)."""
    return tuple(replace(it, seq=i, current=int(i == 0)) for i, it in enumerate(items))
