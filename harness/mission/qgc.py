"""QGroundControl `.plan` files (fileType Plan, version 1) to and from `Mission`.

Written the way QGC writes them (SimpleItem with command/frame/params/autoContinue/doJumpId;
firmwareType 12 = PX4, vehicleType 1 = fixed wing; geoFence polygons with the inclusion flag and
circles; rallyPoints), so the file the harness flies is the one a user loads into QGC for the real
aircraft. Reading gives back the items MAVSDK's `import_qgroundcontrol_mission` gives.

Reading also takes QGC's survey complex items (`"type": "ComplexItem"`, `"complexItemType": "survey"`,
QGC's documented plan format): QGC stores the simple items it generated for the survey under
`TransectStyleComplexItem.Items` and uploads exactly those, so they become the mission items here; the
survey's `polygon` is the region it images, `VisualTransectPoints` its transects (entry, exit, … in flight
order) and `CameraCalc.AdjustedFootprintSide` the footprint width across track (`QgcSurvey`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from harness.mission.build import Mission
from harness.mission.items import (
    FRAME_GLOBAL,
    FRAME_GLOBAL_RELATIVE_ALT,
    FRAME_MISSION,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_RALLY,
    NAV_FENCE_CIRCLE_INCLUSION,
    NAV_FENCE_POLYGON_VERTEX_EXCLUSION,
    NAV_FENCE_POLYGON_VERTEX_INCLUSION,
    NAV_RALLY_POINT,
    POLYGON_VERTEX_COMMANDS,
    MissionItem,
    deg_to_e7,
    fence_runs,
    renumber,
)
from planner.errors import InputError

FIRMWARE_PX4 = mavlink.MAV_AUTOPILOT_PX4
VEHICLE_FIXED_WING = mavlink.MAV_TYPE_FIXED_WING
ALTITUDE_MODE_RELATIVE = 1
"""QGroundControl's own AltitudeMode (not MAVLink's): relative to home."""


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
    polygons, circles = [], []
    for run in fence_runs(mission.fence_items):
        it = run[0]
        if it.command in POLYGON_VERTEX_COMMANDS:
            polygons.append({"inclusion": it.command == NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             "polygon": [[v.lat_deg, v.lon_deg] for v in run], "version": 1})
        elif it.command == NAV_FENCE_CIRCLE_INCLUSION:
            circles.append({"circle": {"center": [it.lat_deg, it.lon_deg], "radius": it.param1},
                            "inclusion": True, "version": 1})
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


@dataclass(frozen=True)
class QgcSurvey:
    """One QGC survey complex item: what it images and how, in lat/lon degrees."""

    polygon_deg: np.ndarray
    """(n, 2) lat, lon of the survey area's vertices."""
    transects_deg: np.ndarray
    """(2k, 2) lat, lon: entry and exit of each transect, in the order flown."""
    footprint_m: float | None
    """Across-track footprint width (CameraCalc.AdjustedFootprintSide), when the camera is specified."""
    first_item: int
    last_item: int
    """Index range (inclusive) of the mission items QGC generated for it."""


def _simple_item(j: dict[str, Any], where: str) -> MissionItem:
    if j.get("type") != "SimpleItem":
        raise InputError(f"{where} is a {j.get('type')!r}; expected a SimpleItem")
    p = [_f(v) for v in j["params"]]
    frame = int(j["frame"])
    x, y = (deg_to_e7(p[4]), deg_to_e7(p[5])) if frame != FRAME_MISSION else (0, 0)
    z = p[6] if frame != FRAME_MISSION else 0.0
    return MissionItem(0, frame, int(j["command"]), 0, int(bool(j["autoContinue"])), p[0], p[1], p[2], p[3],
                       x, y, z)


def _survey(j: dict[str, Any], first: int, where: str) -> tuple[QgcSurvey, list[MissionItem]]:
    transect = j["TransectStyleComplexItem"]
    generated = transect.get("Items")
    if not generated:
        raise InputError(f"{where}: the survey has no generated 'Items' (QGC writes them when it saves a plan; "
                         "open and save the plan in QGroundControl)")
    items = [_simple_item(g, f"{where}: generated item {i}") for i, g in enumerate(generated)]
    polygon = np.asarray(j["polygon"], dtype=float)
    points = np.asarray(transect["VisualTransectPoints"], dtype=float)
    if polygon.ndim != 2 or len(polygon) < 3 or polygon.shape[1] != 2:
        raise InputError(f"{where}: a survey polygon needs at least 3 [lat, lon] vertices")
    if points.ndim != 2 or len(points) < 2 or len(points) % 2 or points.shape[1] != 2:
        raise InputError(f"{where}: VisualTransectPoints must be [lat, lon] pairs, an entry and an exit per transect")
    side = transect.get("CameraCalc", {}).get("AdjustedFootprintSide")
    survey = QgcSurvey(polygon, points, float(side) if side else None, first, first + len(items) - 1)
    return survey, items


def from_qgc_plan(d: dict[str, Any], where: str = ".plan") -> Mission:
    """A Mission from a `.plan` dict; survey complex items become the items QGC generated for them."""
    return read_qgc_dict(d, where)[0]


def read_qgc_dict(d: dict[str, Any], where: str = ".plan") -> tuple[Mission, list[QgcSurvey]]:
    """The Mission of a `.plan` dict and its surveys. With surveys, the mission's roles mark the first survey
    item "start" and the last survey waypoint "end": the coverage path that is scored."""
    if not isinstance(d, dict) or d.get("fileType") != "Plan":
        raise InputError(f"{where}: not a QGroundControl plan (fileType must be 'Plan')")
    try:
        m = d["mission"]
        items: list[MissionItem] = []
        surveys: list[QgcSurvey] = []
        for k, j in enumerate(m["items"]):
            if j.get("type") == "ComplexItem" and j.get("complexItemType") == "survey":
                survey, generated = _survey(j, len(items), f"{where}: mission item {k}")
                surveys.append(survey)
                items += generated
            elif j.get("type") == "SimpleItem":
                items.append(_simple_item(j, f"{where}: mission item {k}"))
            else:
                kind = j.get("complexItemType", j.get("type"))
                raise InputError(f"{where}: mission item {k} is a {kind!r}; only SimpleItem and survey "
                                 "complex items are supported")
        fence = []
        for poly in d.get("geoFence", {}).get("polygons", []):
            command = NAV_FENCE_POLYGON_VERTEX_INCLUSION if poly.get("inclusion", True) else \
                NAV_FENCE_POLYGON_VERTEX_EXCLUSION
            vs = poly["polygon"]
            fence += [MissionItem(0, FRAME_GLOBAL, command, 0, 0, float(len(vs)), 0.0, 0.0, 0.0, deg_to_e7(lat),
                                  deg_to_e7(lon), 0.0, MISSION_TYPE_FENCE)
                      for lat, lon in vs]
        for c in d.get("geoFence", {}).get("circles", []):
            lat, lon = c["circle"]["center"]
            fence.append(MissionItem(0, FRAME_GLOBAL, NAV_FENCE_CIRCLE_INCLUSION, 0, 0, float(c["circle"]["radius"]),
                                     0.0, 0.0, 0.0, deg_to_e7(lat), deg_to_e7(lon), 0.0, MISSION_TYPE_FENCE))
        rally = [MissionItem(0, FRAME_GLOBAL_RELATIVE_ALT, NAV_RALLY_POINT, 0, 0, 0.0, 0.0, 0.0, 0.0,
                             deg_to_e7(lat), deg_to_e7(lon), float(alt), MISSION_TYPE_RALLY)
                 for lat, lon, alt in d.get("rallyPoints", {}).get("points", [])]
        home = tuple(float(v) for v in m["plannedHomePosition"])
        roles: tuple[str, ...] = ()
        if surveys:
            marks = [""] * len(items)
            marks[surveys[0].first_item] = "start"
            last = [i for i in range(surveys[-1].first_item, surveys[-1].last_item + 1) if items[i].has_position]
            marks[last[-1] if last else surveys[-1].last_item] = "end"
            roles = tuple(marks)
        mission = Mission(renumber(items), home, float(m.get("cruiseSpeed", 15.0)), renumber(fence), renumber(rally),
                          roles=roles)
        return mission, surveys
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise InputError(f"{where}: malformed QGroundControl plan ({exc.__class__.__name__}: {exc})") from None


def read_qgc_plan(path: str | Path) -> Mission:
    return read_qgc_plan_surveys(path)[0]


def read_qgc_plan_surveys(path: str | Path) -> tuple[Mission, list[QgcSurvey]]:
    """A `.plan` file's Mission and its survey complex items."""
    try:
        d = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: cannot read a .plan ({exc})") from None
    return read_qgc_dict(d, str(path))
