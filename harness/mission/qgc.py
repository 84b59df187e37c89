"""QGroundControl `.plan` files (fileType Plan, version 1) to and from `Mission`.

Written the way QGC writes them (SimpleItem with command/frame/params/autoContinue/doJumpId;
firmwareType 12 = PX4, vehicleType 1 = fixed wing; geoFence polygons with the inclusion flag and
circles; rallyPoints), so the file the harness flies is the one a user loads into QGC for the real
aircraft. Reading gives back the items MAVSDK's `import_qgroundcontrol_mission` gives.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from harness.mission.build import Mission
from harness.mission.items import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    NAV_FENCE_CIRCLE_INCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    NAV_RALLY_POINT,
    MissionItem,
    deg_to_e7,
    renumber,
)
from planner.errors import InputError

FIRMWARE_PX4 = 12
VEHICLE_FIXED_WING = 1
ALTITUDE_MODE_RELATIVE = 1


def _param(v: float) -> float | None:
    return None if math.isnan(v) else v


def _item_json(it: MissionItem) -> dict[str, Any]:
    positioned = it.frame != FRAME_MISSION
    lat, lon, alt = (it.lat_deg, it.lon_deg, it.z) if positioned else (0, 0, 0)
    d: dict[str, Any] = {
        "autoContinue": bool(it.autocontinue),
        "command": it.command,
        "doJumpId": it.seq + 1,
        "frame": it.frame,
        "params": [_param(p) for p in (it.param1, it.param2, it.param3, it.param4)] + [lat, lon, alt],
        "type": "SimpleItem",
    }
    if positioned:
        d.update({"AMSLAltAboveTerrain": None, "Altitude": alt, "AltitudeMode": ALTITUDE_MODE_RELATIVE})
    return d


def to_qgc_plan(mission: Mission) -> dict[str, Any]:
    polygons, circles, i = [], [], 0
    fence = mission.fence_items
    while i < len(fence):
        it = fence[i]
        if it.command == NAV_FENCE_POLYGON_VERTEX_INCLUSION:
            n = int(it.param1)
            polygons.append({"inclusion": True, "polygon": [[v.lat_deg, v.lon_deg] for v in fence[i:i + n]],
                             "version": 1})
            i += n
        elif it.command == NAV_FENCE_CIRCLE_INCLUSION:
            circles.append({"circle": {"center": [it.lat_deg, it.lon_deg], "radius": it.param1},
                            "inclusion": True, "version": 1})
            i += 1
        else:
            raise ValueError(f"fence item {it.seq}: command {it.command} is not written to .plan files")
    return {
        "fileType": "Plan",
        "version": 1,
        "groundStation": "coverage-harness",
        "mission": {
            "cruiseSpeed": mission.cruise_speed_m_s,
            "firmwareType": FIRMWARE_PX4,
            "globalPlanAltitudeMode": ALTITUDE_MODE_RELATIVE,
            "hoverSpeed": 5,
            "items": [_item_json(it) for it in mission.items],
            "plannedHomePosition": list(mission.home_deg),
            "vehicleType": VEHICLE_FIXED_WING,
            "version": 2,
        },
        "geoFence": {"circles": circles, "polygons": polygons, "version": 2},
        "rallyPoints": {"points": [[it.lat_deg, it.lon_deg, it.z] for it in mission.rally_items], "version": 2},
    }


def write_qgc_plan(mission: Mission, path: str | Path) -> None:
    Path(path).write_text(json.dumps(to_qgc_plan(mission), indent=2))


def _f(v: Any) -> float:
    return math.nan if v is None else float(v)


def from_qgc_plan(d: dict[str, Any], where: str = ".plan") -> Mission:
    """A Mission from a `.plan` dict (SimpleItems only: complex items such as surveys are refused)."""
    if not isinstance(d, dict) or d.get("fileType") != "Plan":
        raise InputError(f"{where}: not a QGroundControl plan (fileType must be 'Plan')")
    try:
        m = d["mission"]
        items = []
        for k, j in enumerate(m["items"]):
            if j.get("type") != "SimpleItem":
                raise InputError(f"{where}: mission item {k} is a {j.get('type')!r}; only SimpleItem is supported")
            p = [_f(v) for v in j["params"]]
            frame = int(j["frame"])
            x, y = (deg_to_e7(p[4]), deg_to_e7(p[5])) if frame != FRAME_MISSION else (0, 0)
            z = p[6] if frame != FRAME_MISSION else 0.0
            items.append(MissionItem(0, frame, int(j["command"]), 0, int(bool(j["autoContinue"])),
                                     p[0], p[1], p[2], p[3], x, y, z))
        fence = []
        for poly in d.get("geoFence", {}).get("polygons", []):
            if not poly.get("inclusion", True):
                raise InputError(f"{where}: exclusion fence polygons are not supported")
            vs = poly["polygon"]
            fence += [MissionItem(0, FRAME_GLOBAL, NAV_FENCE_POLYGON_VERTEX_INCLUSION, 0, 0, float(len(vs)), 0.0,
                                  0.0, 0.0, deg_to_e7(lat), deg_to_e7(lon), 0.0, MISSION_TYPE_FENCE)
                      for lat, lon in vs]
        for c in d.get("geoFence", {}).get("circles", []):
            lat, lon = c["circle"]["center"]
            fence.append(MissionItem(0, FRAME_GLOBAL, NAV_FENCE_CIRCLE_INCLUSION, 0, 0, float(c["circle"]["radius"]),
                                     0.0, 0.0, 0.0, deg_to_e7(lat), deg_to_e7(lon), 0.0, MISSION_TYPE_FENCE))
        rally = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT, NAV_RALLY_POINT, 0, 0, 0.0, 0.0, 0.0, 0.0,
                             deg_to_e7(lat), deg_to_e7(lon), float(alt), MISSION_TYPE_RALLY)
                 for lat, lon, alt in d.get("rallyPoints", {}).get("points", [])]
        home = tuple(float(v) for v in m["plannedHomePosition"])
        return Mission(renumber(items), home, float(m.get("cruiseSpeed", 15.0)), renumber(fence), renumber(rally))
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"{where}: malformed QGroundControl plan ({exc.__class__.__name__}: {exc})") from None


def read_qgc_plan(path: str | Path) -> Mission:
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read a .plan ({exc})") from None
    return from_qgc_plan(d, str(path))
