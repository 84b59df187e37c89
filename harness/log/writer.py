"""Flight log writer: MCAP, JSON messages with JSON schemas, log time = sim time in nanoseconds.

Crash safety: MCAP's default 1 MiB chunks mean a killed writer leaves nothing readable (the summary and
the unfinished chunk are lost). Here chunks are 32 KiB (about 0.4 s of 250 Hz truth) and mcap's writer
flushes the file after each one, so every finished chunk is in the operating system's hands at once; a
SIGKILL mid-flight loses at most the last unfinished chunk, and `harness.log.reader` recovers the rest
by streaming. Log times are forced monotonic (a message stamped earlier than the previous one, e.g.
telemetry arriving late from another thread, is logged at the previous time; its own `timestamp` field
keeps the time it was stamped with). Thread-safe: the simulator thread and the ground-station loop
write concurrently.
"""

from __future__ import annotations

import json
import math
import threading
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import orjson
from mcap.writer import CompressionType, Writer

from harness.log import schemas
from harness.mission.build import Mission
from harness.mission.fence import Fence
from harness.mission.geojson import to_geojson
from harness.mission.items import MissionItem
from planner.plan import CoveragePlan

if TYPE_CHECKING:
    from harness.sim.server import TruthSample

EVENT_KINDS = ("mode", "armed", "disarmed", "item_reached", "mission_finished", "fence_breach", "timeout",
               "error", "gcs", "fault", "fault_end", "failure_injection", "vehicle_mode", "vehicle_text",
               "failsafe_end", "sim_stall")
"""Event names on /events (foxglove.Log `name`); "item_reached" carries data.seq, which the score reads;
"gcs" is what the ground station did or was told (parameters set, MAVSDK's own warnings); "fault" and
"fault_end" an injected fault's start and end; "failure_injection" a sensor fault's MAV_CMD_INJECT_FAILURE and
the MAV_RESULT the vehicle answered (data.mav_result); "vehicle_mode" and "vehicle_text" what the vehicle transmitted
(heard on its side of the ground-station link, also while the ground station hears nothing)."""
CHUNK_SIZE = 32 * 1024
DECIMATION = 25
"""Every 25th truth sample (10 Hz at the 250 Hz exchange rate) also goes to /sim/location, /sim/pose and
/sim/wind: enough for maps and 3D views, which do not need the full rate kept in /sim/truth."""

CHANNELS: dict[str, dict[str, Any]] = {
    "/sim/truth": schemas.TRUTH,
    "/sim/location": schemas.LOCATION_FIX,
    "/sim/pose": schemas.POSE_IN_FRAME,
    "/sim/wind": schemas.WIND,
    "/gcs/telemetry": schemas.TELEMETRY,
    "/plan/coverage_plan": schemas.COVERAGE_PLAN,
    "/plan/path": schemas.GEOJSON,
    "/plan/mission": schemas.MISSION,
    "/plan/fence": schemas.GEOJSON,
    "/events": schemas.LOG,
    "/score": schemas.SCORE,
}
POSE_FRAME = "home_enu"
"""/sim/pose frame: ENU about the simulator's home, body axes FLU (Foxglove's and ROS's convention)."""

LEVELS = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}


@dataclass(frozen=True)
class Telemetry:
    """One snapshot of what the ground station saw (None where nothing was heard yet)."""

    lat_deg: float | None = None
    lon_deg: float | None = None
    rel_alt_m: float | None = None
    abs_alt_m: float | None = None
    roll_rad: float | None = None
    pitch_rad: float | None = None
    yaw_rad: float | None = None
    ground_speed_m_s: float | None = None
    airspeed_m_s: float | None = None
    flight_mode: str | None = None
    armed: bool | None = None
    in_air: bool | None = None
    mission_current: int | None = None
    mission_total: int | None = None


def live_event(t_s: float, kind: str, message: str, **data: Any) -> dict[str, Any]:
    """An event as a flight keeps it in memory, for the score and the live replay: the /events record's name,
    message and data, with its sim time as "t" (logged ones carry a foxglove timestamp instead)."""
    return {"name": kind, "message": message, "data": data, "t": t_s}


def stamp(t_ns: int) -> dict[str, int]:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def to_ns(t_s: float) -> int:
    if not math.isfinite(t_s) or t_s < 0:
        raise ValueError(f"log time must be finite and ≥ 0 s, got {t_s}")
    return round(t_s * 1e9)


def quat_frd_ned_to_flu_enu(q_wxyz) -> tuple[float, float, float, float]:
    """Body FRD → NED (MAVLink) as body FLU → ENU (Foxglove), returned as x, y, z, w: the product
    a ⊗ q ⊗ b with a = NED→ENU (half a turn about (1, 1, 0)/√2) and b = FLU→FRD (half a turn about x), written
    out (scipy's Rotation gives the same numbers, and costs 0.4 s to import)."""
    w, x, y, z = (float(v) for v in q_wxyz)
    k = math.sqrt(0.5) / math.sqrt(w * w + x * x + y * y + z * z)
    return (-k * (x + y), k * (y - x), k * (z - w), -k * (w + z))


def item_to_dict(item: MissionItem) -> dict[str, Any]:
    """A mission item as JSON: NaN params (PX4's "unchanged", e.g. a takeoff's yaw in a QGC .plan) as null, as
    QGC writes them."""
    return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in asdict(item).items()}


def mission_to_dict(mission: Mission) -> dict[str, Any]:
    return {
        "items": [item_to_dict(it) for it in mission.items],
        "fence_items": [item_to_dict(it) for it in mission.fence_items],
        "rally_items": [item_to_dict(it) for it in mission.rally_items],
        "roles": list(mission.roles), "segment": list(mission.segment),
        "home_deg": list(mission.home_deg), "cruise_speed_m_s": mission.cruise_speed_m_s,
        "fence_max_altitude_m": mission.fence_max_altitude_m,
    }


def truth_message(sample: TruthSample) -> dict[str, Any]:
    """The /sim/truth message of one simulator sample."""
    s = sample.state
    t = to_ns(s.time_s)
    return {
        "timestamp": stamp(t), "time_s": s.time_s,
        "lat_deg": s.lat_deg, "lon_deg": s.lon_deg, "alt_amsl_m": s.alt_amsl_m, "alt_agl_m": s.alt_agl_m,
        "enu_home_m": [float(v) for v in sample.enu_m], "vel_ned_m_s": list(s.vel_ned_m_s),
        "quat_wxyz": list(s.quat_wxyz),
        "roll_rad": s.roll_rad, "pitch_rad": s.pitch_rad, "heading_rad": s.heading_rad,
        "airspeed_m_s": s.airspeed_tas_m_s, "ground_speed_m_s": s.ground_speed_m_s, "throttle": s.throttle,
        "electrical_power_w": s.electrical_power_w, "energy_used_j": s.energy_used_j,
        "wind_ned_m_s": list(s.wind_ned_m_s), "on_ground": bool(s.on_ground),
    }


class FlightLogWriter:
    """Writes one flight's MCAP incrementally (module docstring: crash safety, time stamps)."""

    def __init__(self, path: str | Path, chunk_size: int = CHUNK_SIZE, decimation: int = DECIMATION) -> None:
        self.path = Path(path)
        self._file = open(self.path, "wb")  # noqa: SIM115 (closed in close()); mcap flushes it after every chunk
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library="coverage-harness")
        self._lock = threading.Lock()
        self._last_ns = 0
        self._seq: dict[str, int] = {}
        self._truth_count = 0
        self._decimation = max(1, int(decimation))
        self._channel: dict[str, int] = {}
        schema_ids: dict[str, int] = {}
        for topic, schema in CHANNELS.items():
            name = schema["title"]
            if name not in schema_ids:
                schema_ids[name] = self._writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
            self._channel[topic] = self._writer.register_channel(topic, "json", schema_ids[name])
        self._closed = False

    def __enter__(self) -> FlightLogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def write(self, topic: str, t_ns: int, message: dict[str, Any]) -> None:
        """One message on a channel; `t_ns` is sim time (forced monotonic). orjson, because this runs for every
        truth sample on the simulator's thread (12× faster than json.dumps here); like the mission items, a NaN
        is written as null, so the file stays valid JSON."""
        data = orjson.dumps(message, option=orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS)
        with self._lock:
            if self._closed:
                raise ValueError(f"{self.path}: log already closed")
            t = max(int(t_ns), self._last_ns)
            self._last_ns = t
            seq = self._seq.get(topic, 0)
            self._seq[topic] = seq + 1
            self._writer.add_message(self._channel[topic], log_time=t, data=data, publish_time=t, sequence=seq)

    def write_plan(self, t_s: float, plan: CoveragePlan, mission: Mission | None = None,
                   fence: Fence | None = None) -> None:
        """The plan (re-scorable), its GeoJSON, the mission items and the fence, once before the flight."""
        t = to_ns(t_s)
        self.write("/plan/coverage_plan", t, {"plan": plan.to_dict(ds=10.0)})
        self.write("/plan/path", t, {"geojson": json.dumps(to_geojson(plan))})
        if mission is not None:
            self.write("/plan/mission", t, mission_to_dict(mission))
        if fence is not None:
            g = to_geojson(plan, None, fence)
            g["features"] = [f for f in g["features"] if f["properties"]["kind"] in ("fence", "no_fly")]
            self.write("/plan/fence", t, {"geojson": json.dumps(g)})

    def write_truth(self, sample: TruthSample) -> None:
        """One simulator ground-truth sample (/sim/truth; every `decimation`-th also location, pose, wind)."""
        s = sample.state
        t = to_ns(s.time_s)
        message = truth_message(sample)
        self.write("/sim/truth", t, message)
        self._truth_count += 1
        if (self._truth_count - 1) % self._decimation:
            return
        self.write("/sim/location", t, {
            "timestamp": stamp(t), "frame_id": "wgs84", "latitude": s.lat_deg, "longitude": s.lon_deg,
            "altitude": s.alt_amsl_m, "position_covariance": [0.0] * 9, "position_covariance_type": 0,
        })
        qx, qy, qz, qw = quat_frd_ned_to_flu_enu(s.quat_wxyz)
        self.write("/sim/pose", t, {
            "timestamp": stamp(t), "frame_id": POSE_FRAME,
            "pose": {"position": dict(zip("xyz", message["enu_home_m"], strict=True)),
                     "orientation": {"x": qx, "y": qy, "z": qz, "w": qw}},
        })
        self.write_wind(s.time_s, s.wind_ned_m_s)

    def write_wind(self, t_s: float, wind_ned_m_s, settings: dict[str, Any] | None = None) -> None:
        n, e, d = (float(v) for v in wind_ned_m_s)
        t = to_ns(t_s)
        self.write("/sim/wind", t, {
            "timestamp": stamp(t), "wind_ned_m_s": [n, e, d], "speed_m_s": math.hypot(n, e),
            "from_deg": math.degrees(math.atan2(-e, -n)) % 360.0, "settings": settings or {},
        })

    def write_telemetry(self, t_s: float, telemetry: Telemetry) -> None:
        t = to_ns(t_s)
        self.write("/gcs/telemetry", t, {"timestamp": stamp(t), **asdict(telemetry)})

    def write_event(self, t_s: float, kind: str, message: str, level: str = "info", **data: Any) -> None:
        """An event (mode change, item reached, fence breach, error …) on /events as a foxglove.Log."""
        if kind not in EVENT_KINDS:
            raise ValueError(f"unknown event kind {kind!r}; known: {', '.join(EVENT_KINDS)}")
        t = to_ns(t_s)
        self.write("/events", t, {"timestamp": stamp(t), "level": LEVELS[level], "message": message, "name": kind,
                                  "file": "", "line": 0, "data": data})

    def write_score(self, t_s: float, score: dict[str, Any]) -> None:
        self.write("/score", to_ns(t_s), {"score": score})

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            self._writer.finish()
            self._file.close()
