"""JSON schemas of the log's channels: Foxglove's own where one exists (exact Foxglove field names, so
the file opens in Foxglove's map, 3D and log panels), the harness's own (`coverage_harness.*`) else."""

from __future__ import annotations

from typing import Any

_TIME = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
                                                           "nsec": {"type": "integer", "minimum": 0}}}
_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_NUM = {"type": "number"}
_NUM_OR_NULL = {"type": ["number", "null"]}


def _obj(title: str, props: dict[str, Any], description: str = "") -> dict[str, Any]:
    return {"title": title, "description": description, "type": "object", "properties": props}


LOCATION_FIX = _obj("foxglove.LocationFix", {
    "timestamp": _TIME,
    "frame_id": {"type": "string"},
    "latitude": _NUM, "longitude": _NUM, "altitude": _NUM,
    "position_covariance": {"type": "array", "items": _NUM, "minItems": 9, "maxItems": 9},
    "position_covariance_type": {"type": "integer", "description": "0 unknown, 1 approximated, 2 diagonal known, "
                                                                  "3 known"},
}, "A navigation satellite fix for any Global Navigation Satellite System")

_XYZ = _obj("foxglove.Vector3", {"x": _NUM, "y": _NUM, "z": _NUM})
_QUAT = _obj("foxglove.Quaternion", {"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
POSE_IN_FRAME = _obj("foxglove.PoseInFrame", {
    "timestamp": _TIME,
    "frame_id": {"type": "string"},
    "pose": _obj("foxglove.Pose", {"position": _XYZ, "orientation": _QUAT}),
}, "A timestamped pose for an object or reference frame in 3D space")

GEOJSON = _obj("foxglove.GeoJSON", {"geojson": {"type": "string"}}, "GeoJSON data for annotating maps")

LOG = _obj("foxglove.Log", {
    "timestamp": _TIME,
    "level": {"type": "integer", "description": "0 UNKNOWN, 1 DEBUG, 2 INFO, 3 WARNING, 4 ERROR, 5 FATAL"},
    "message": {"type": "string"},
    "name": {"type": "string", "description": "event kind (mode, item_reached, fence_breach, error, …)"},
    "file": {"type": "string"},
    "line": {"type": "integer"},
    "data": {"type": "object", "description": "harness extension: the event's structured fields"},
}, "A log message; the harness adds `data` with the event's fields (Foxglove ignores it)")

TRUTH = _obj("coverage_harness.Truth", {
    "timestamp": _TIME, "time_s": _NUM,
    "lat_deg": _NUM, "lon_deg": _NUM, "alt_amsl_m": _NUM, "alt_agl_m": _NUM,
    "enu_home_m": {**_VEC3, "description": "ENU about the simulator's home (not necessarily the plan origin)"},
    "vel_ned_m_s": _VEC3,
    "quat_wxyz": {"type": "array", "items": _NUM, "minItems": 4, "maxItems": 4,
                  "description": "rotation body FRD → NED, scalar first"},
    "roll_rad": _NUM, "pitch_rad": _NUM, "heading_rad": {"type": "number", "description": "0 north, clockwise"},
    "airspeed_m_s": _NUM, "ground_speed_m_s": _NUM, "throttle": _NUM,
    "electrical_power_w": _NUM, "energy_used_j": _NUM, "wind_ned_m_s": _VEC3, "on_ground": {"type": "boolean"},
}, "Simulator ground truth at the exchange rate")

TELEMETRY = _obj("coverage_harness.Telemetry", {
    "timestamp": _TIME,
    "lat_deg": _NUM_OR_NULL, "lon_deg": _NUM_OR_NULL, "rel_alt_m": _NUM_OR_NULL, "abs_alt_m": _NUM_OR_NULL,
    "roll_rad": _NUM_OR_NULL, "pitch_rad": _NUM_OR_NULL, "yaw_rad": _NUM_OR_NULL,
    "ground_speed_m_s": _NUM_OR_NULL, "airspeed_m_s": _NUM_OR_NULL,
    "flight_mode": {"type": ["string", "null"]}, "armed": {"type": ["boolean", "null"]},
    "in_air": {"type": ["boolean", "null"]},
    "mission_current": {"type": ["integer", "null"]}, "mission_total": {"type": ["integer", "null"]},
}, "What the ground station (MAVSDK) saw; null where it has not heard yet")

WIND = _obj("coverage_harness.Wind", {
    "timestamp": _TIME, "wind_ned_m_s": _VEC3, "speed_m_s": _NUM,
    "from_deg": {"type": "number", "description": "compass direction the wind blows from"},
    "settings": {"type": "object"},
}, "Wind at the aircraft (truth) and the injector's settings")

MISSION = _obj("coverage_harness.Mission", {
    "items": {"type": "array", "items": {"type": "object", "description": "MAVLink MISSION_ITEM_INT fields"}},
    "fence_items": {"type": "array", "items": {"type": "object"}},
    "rally_items": {"type": "array", "items": {"type": "object"}},
    "roles": {"type": "array", "items": {"type": "string"}},
    "segment": {"type": "array", "items": {"type": "integer"}},
    "home_deg": _VEC3, "cruise_speed_m_s": _NUM, "fence_max_altitude_m": _NUM_OR_NULL,
}, "The mission as uploaded")

COVERAGE_PLAN = _obj("coverage_harness.CoveragePlan", {"plan": {"type": "object"}},
                     "The planner's CoveragePlan JSON (planner/plan.py), enough to re-score the log")

SCORE = _obj("coverage_harness.Score", {"score": {"type": "object"}}, "The flight's score (harness/score)")
