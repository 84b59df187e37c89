"""Flight log reader: every message of an MCAP, also of one whose writer was killed, and typed tracks.

Reads by streaming (`mcap.stream_reader.StreamReader`) rather than through the summary, so a log cut off
mid-flight (no summary, a half-written last chunk) yields everything up to its last complete chunk and
is marked `truncated`.
"""

from __future__ import annotations

import json
import math
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import orjson
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Schema
from mcap.writer import MCAP0_MAGIC

from harness.log.writer import truth_message
from harness.mission.build import Mission
from harness.mission.fence import Fence
from harness.mission.items import MissionItem
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin
from planner.plan import CoveragePlan
from planner.scenario import NoFlyZone

if TYPE_CHECKING:
    from harness.sim.server import TruthSample

_TRACK_KEYS = ("roll_rad", "pitch_rad", "heading_rad", "airspeed_m_s", "ground_speed_m_s", "throttle",
               "electrical_power_w", "energy_used_j", "alt_agl_m")


@dataclass(frozen=True)
class Track:
    """Ground truth as arrays over samples: time (s), ENU position (m), attitude, speeds, energy."""

    t_s: np.ndarray
    enu_m: np.ndarray
    """(n, 3), about the plan's origin; z is height above the origin's ground (flat ground)."""
    vel_ned_m_s: np.ndarray
    """(n, 3)."""
    quat_wxyz: np.ndarray
    """(n, 4), body FRD → NED."""
    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    heading_rad: np.ndarray
    """0 = north, clockwise (as FdmState)."""
    airspeed_m_s: np.ndarray
    ground_speed_m_s: np.ndarray
    throttle: np.ndarray
    electrical_power_w: np.ndarray
    energy_used_j: np.ndarray
    alt_agl_m: np.ndarray

    def __len__(self) -> int:
        return len(self.t_s)

    @classmethod
    def from_messages(cls, msgs: list[dict[str, Any]], origin: GeodeticOrigin) -> Track:
        """Arrays from /sim/truth messages; positions recomputed from lat/lon/alt about the plan's origin,
        since the simulator's own ENU is about its home, which need not be the origin."""
        def arr(key: str, width: int | None = None) -> np.ndarray:
            a = np.array([m[key] for m in msgs], dtype=float)
            return a.reshape(0, width) if width and not len(msgs) else a

        enu = origin.to_enu(arr("lat_deg"), arr("lon_deg"), arr("alt_amsl_m")).reshape(-1, 3)
        return cls(arr("time_s"), enu, arr("vel_ned_m_s", 3), arr("quat_wxyz", 4), *(arr(k) for k in _TRACK_KEYS))

    @classmethod
    def from_truth(cls, samples: list[TruthSample], origin: GeodeticOrigin) -> Track:
        """The same arrays straight from the simulator's samples (live use, tests), without a log."""
        return cls.from_messages([truth_message(s) for s in samples], origin)


@dataclass
class FlightLog:
    path: Path
    channels: dict[str, str]
    """topic → schema name."""
    messages: dict[str, list[dict[str, Any]]]
    log_times_ns: np.ndarray
    """Log time of every message in file order."""
    truncated: bool
    truth: Track = field(init=False)
    """ENU about the plan's origin (or, in a log without a plan, about the first sample's ground point)."""

    def __post_init__(self) -> None:
        msgs = self.messages.get("/sim/truth", [])
        plan = self.plan
        if plan is not None:
            origin = plan.origin
        elif msgs:
            first = msgs[0]
            origin = GeodeticOrigin(first["lat_deg"], first["lon_deg"], first["alt_amsl_m"] - first["alt_agl_m"])
        else:
            origin = GeodeticOrigin(0.0, 0.0)
        self.truth = Track.from_messages(msgs, origin)

    def count(self, topic: str) -> int:
        return len(self.messages.get(topic, []))

    @property
    def plan(self) -> CoveragePlan | None:
        m = self.messages.get("/plan/coverage_plan")
        return CoveragePlan.from_dict(m[-1]["plan"]) if m else None

    @property
    def mission(self) -> Mission | None:
        m = self.messages.get("/plan/mission")
        if not m:
            return None
        d = m[-1]

        def item(it: dict[str, Any]) -> MissionItem:
            return MissionItem(**{k: math.nan if v is None else v for k, v in it.items()})

        return Mission(tuple(item(it) for it in d["items"]), tuple(d["home_deg"]), d["cruise_speed_m_s"],
                       tuple(item(it) for it in d["fence_items"]),
                       tuple(item(it) for it in d["rally_items"]), d["fence_max_altitude_m"],
                       tuple(d["roles"]), tuple(d["segment"]))

    @property
    def fence(self) -> Fence | None:
        m, plan = self.messages.get("/plan/fence"), self.plan
        if not m or plan is None:
            return None
        features = json.loads(m[-1]["geojson"])["features"]

        def enu(feature: dict[str, Any]) -> np.ndarray:
            lonlat = np.asarray(feature["geometry"]["coordinates"][0][:-1], dtype=float)
            return plan.origin.to_enu(lonlat[:, 1], lonlat[:, 0])[:, :2]

        fence = next(f for f in features if f["properties"]["kind"] == "fence")
        zones = tuple(NoFlyZone(str(f["properties"]["name"]), enu(f), float(f["properties"]["margin_m"]))
                      for f in features if f["properties"]["kind"] == "no_fly")
        return Fence(enu(fence), float(fence["properties"]["max_altitude_m"]), str(fence["properties"]["source"]),
                     zones)

    @property
    def events(self) -> list[dict[str, Any]]:
        return self.messages.get("/events", [])

    @property
    def score(self) -> dict[str, Any] | None:
        m = self.messages.get("/score")
        return m[-1]["score"] if m else None


def _decode(data: bytes) -> dict[str, Any]:
    """One message's JSON: orjson (5× json.loads on a 250 Hz PX4 flight's 140,000 truth records), json where it
    refuses (a NaN literal, as logs written before the writer used orjson may hold)."""
    try:
        return orjson.loads(data)
    except orjson.JSONDecodeError:
        return json.loads(bytes(data))


_RECORD = struct.Struct("<BQ")
"""A record's opcode and body length."""
_CHUNK = struct.Struct("<QQQII")
"""A chunk's start and end time, uncompressed size and CRC, and its compression name's length."""
_MESSAGE = struct.Struct("<HIQQ")
"""A message's channel id, sequence, log time and publish time, before its data."""
_U64 = struct.Struct("<Q")


def _records(buf: bytes | memoryview, at: int) -> Iterator[tuple[int, memoryview]]:
    """(opcode, body) of each whole record in `buf` from `at`; stops at the first one cut off."""
    view, end = memoryview(buf), len(buf)
    while at + 9 <= end:
        opcode, length = _RECORD.unpack_from(view, at)
        at += 9
        if at + length > end:
            return
        yield opcode, view[at:at + length]
        at += length


def _chunk_records(body: memoryview) -> memoryview:
    """A chunk's records, decompressed and checked against its CRC (ValueError when it does not match)."""
    _start, _end, size, crc, name_length = _CHUNK.unpack_from(body, 0)
    at = _CHUNK.size
    compression = bytes(body[at:at + name_length]).decode()
    at += name_length
    (length,) = _U64.unpack_from(body, at)
    data = body[at + 8:at + 8 + length]
    if compression == "zstd":  # the writer's
        raw = zstandard.decompress(data, size)
    elif compression == "":
        raw = bytes(data)
    else:
        raise ValueError(f"unsupported chunk compression {compression!r}")
    if crc and zlib.crc32(raw) != crc:
        raise ValueError("chunk CRC mismatch")
    return memoryview(raw)


def read_log(path: str | Path) -> FlightLog:
    """All messages of a flight log, decoded; a log cut off mid-write reads up to its last whole chunk.

    The records are cut out with `struct` rather than the mcap library's StreamReader (its per-record Python
    was half of reading a PX4 flight's 190,000 messages); schemas and channels still go through its record
    classes, and every chunk's CRC is checked as StreamReader's `validate_crcs` did."""
    path = Path(path)
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    messages: dict[str, list[dict[str, Any]]] = {}
    times: list[int] = []
    truncated = True

    def take(opcode: int, body: memoryview) -> None:
        if opcode == Opcode.MESSAGE:
            channel_id, _seq, log_time, _pub = _MESSAGE.unpack_from(body, 0)
            messages[channels[channel_id][0]].append(_decode(body[_MESSAGE.size:]))
            times.append(log_time)
        elif opcode == Opcode.CHANNEL:
            c = Channel.read(ReadDataStream(BytesIO(body)))
            channels[c.id] = (c.topic, c.schema_id)
            messages.setdefault(c.topic, [])
        elif opcode == Opcode.SCHEMA:
            sc = Schema.read(ReadDataStream(BytesIO(body)))
            schemas[sc.id] = sc.name

    try:
        data = path.read_bytes()
        if not data.startswith(MCAP0_MAGIC):
            raise ValueError("no MCAP magic")
        for opcode, body in _records(data, len(MCAP0_MAGIC)):
            if opcode == Opcode.CHUNK:
                for inner, inner_body in _records(_chunk_records(body), 0):
                    take(inner, inner_body)
            elif opcode == Opcode.FOOTER:
                truncated = False
            else:
                take(opcode, body)
    except FileNotFoundError:
        raise InputError(f"no such log: {path}") from None
    except (McapError, struct.error, EOFError, ValueError, KeyError, zstandard.ZstdError) as exc:
        if not times and not channels:
            raise InputError(f"{path}: not a readable MCAP log ({exc.__class__.__name__}: {exc})") from None
    if not times and not channels:
        raise InputError(f"{path}: not a readable MCAP log (no channel or message after its magic)")
    topics = {topic: schemas.get(sid, "") for topic, sid in channels.values()}
    return FlightLog(path, topics, messages, np.array(times, dtype=np.int64), truncated)
