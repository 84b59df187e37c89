"""Upload parity: a corpus of mission, fence and rally uploads sent over raw MAVLink to an autopilot, and the
MAV_MISSION_RESULT each one gets back.

The embedded autopilot claims to answer uploads as PX4 does; this is the check. Every variant is uploaded the
way a ground station does it (MISSION_COUNT, then one MISSION_ITEM_INT per request, until MISSION_ACK), to the
embedded autopilot and to a real PX4 SITL build, and the two answers are put side by side. The corpus spans
frames × commands, parameter edge cases (vertex counts, empty and oversized plans, jumps) and whole missions
with and without takeoff and landing. What a variant is called and what it holds is data; its answer is only
ever what an autopilot said.
"""

from __future__ import annotations

import json
import math
import os
import re
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")  # mavutil picks its dialect's protocol version from this, at import
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as m

from harness.flight.sitl import MAVSDK_BASE_PORT
from planner.geodesy import THESIS_AIRFIELD, GeodeticOrigin

MISSION, FENCE, RALLY = m.MAV_MISSION_TYPE_MISSION, m.MAV_MISSION_TYPE_FENCE, m.MAV_MISSION_TYPE_RALLY
GLOBAL_REL = m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
PX4_ANSWERS = Path(__file__).resolve().parent.parent / "docs" / "px4-upload-parity.json"
"""PX4's answers to the corpus, recorded by `harness upload-parity --autopilot px4 --record`."""
_REQUEST_TIMEOUT_S = 3.0
_METRE_DEG = 1.0 / 111_320.0


@dataclass(frozen=True)
class Item:
    """One plan item: command and frame, params 1–4, a position as metres north/east of home and an altitude."""

    command: int
    frame: int = GLOBAL_REL
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, math.nan)
    north_m: float = 0.0
    east_m: float = 0.0
    alt_m: float = 60.0


@dataclass(frozen=True)
class Variant:
    name: str
    mission_type: int
    items: tuple[Item, ...]
    fence_first: tuple[Item, ...] = ()
    """A fence uploaded before the variant (its answer not recorded): the mission's feasibility is checked
    against it. It stays, so such variants come last in the corpus."""


@dataclass(frozen=True)
class Answer:
    """What the autopilot answered: the MISSION_ACK's result name and the last item it asked for before it
    (None when it asked for none); "no answer" when nothing came within the request timeout. For a mission it
    accepted, also its feasibility verdict: kept or dropped, and the check's STATUSTEXTs (`verdict_of`)."""

    result: str
    last_request: int | None
    verdict: str | None = None

    def __str__(self) -> str:
        text = self.result if self.last_request is None else f"{self.result} @{self.last_request}"
        return text if self.verdict is None else f"{text}; {self.verdict}"


FEASIBILITY_TEXTS = ("Mission rejected", "Warning: Waypoint", "Not yet ready for mission", "Geofence violation",
                     "Geofence requires", "Maximum distance from home", "Maximum altitude above home",
                     "First waypoint too far", "Distance between waypoint and gate", "Reduce the glide slope")
"""How the STATUSTEXTs of PX4's mission feasibility check begin (navigator: FeasibilityChecker.cpp,
mission_feasibility_checker.cpp, geofence.cpp); other notices in the same second are not the check's."""
VERDICT_WAIT_S = 1.5
"""Wall seconds after the ACK for the navigator's check: PX4 runs it in its next cycle, well within this (the
embedded autopilot answers in the same breath as the ACK, so its card waits less: `RawGcs.verdict_wait_s`)."""
FENCE_LOAD_S = 2.0
"""Wall seconds between a variant's fence and its mission: PX4's navigator loads a new fence from dataman over
several cycles and checks a mission against the fence it has loaded."""
_VEHICLE_DISTANCE = re.compile(r"^(First waypoint too far away: )\d+m")


def verdict_of(texts: Sequence[str], kept: int) -> str:
    """"kept N" or "dropped", with the check's texts. The distance from the vehicle to the first waypoint is
    written as "N m": it moves with the vehicle's position estimate (GPS noise), the rest of a text does not."""
    said = [_VEHICLE_DISTANCE.sub(r"\1N m", t) for t in texts if t.startswith(FEASIBILITY_TEXTS)]
    head = f"kept {kept}" if kept else "dropped"
    return f"{head}: {' / '.join(said)}" if said else head


def _wp(north: float, east: float = 0.0, alt: float = 60.0, command: int = m.MAV_CMD_NAV_WAYPOINT,
        frame: int = GLOBAL_REL, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0) -> Item:
    return Item(command, frame, (p1, p2, p3, math.nan), north, east, alt)


def _do(command: int, p1: float = 0.0, p2: float = 0.0, p3: float = 0.0, frame: int = m.MAV_FRAME_MISSION) -> Item:
    return Item(command, frame, (p1, p2, p3, 0.0), 0.0, 0.0, 0.0)


def _vertices(command: int, count: int, declared: int | None = None, frame: int = m.MAV_FRAME_GLOBAL,
              centre_north: float = 0.0, size_m: float = 400.0) -> tuple[Item, ...]:
    corners = [(-1, -1), (-1, 1), (1, 1), (1, -1), (0, -1.5)][:count]
    return tuple(Item(command, frame, (float(declared if declared is not None else count), 0.0, 0.0, 0.0),
                      centre_north + n * size_m / 2, e * size_m / 2, 0.0) for n, e in corners)


def _ring(count: int, radius_m: float = 1000.0) -> tuple[Item, ...]:
    """An inclusion polygon of `count` vertices on a circle about home."""
    step = 2.0 * math.pi / count
    return tuple(Item(m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, m.MAV_FRAME_GLOBAL, (float(count), 0.0, 0.0, 0.0),
                      radius_m * math.cos(k * step), radius_m * math.sin(k * step), 0.0) for k in range(count))


def corpus() -> tuple[Variant, ...]:
    """The upload variants: single items by frame and command, whole missions, fences, rally points."""
    single = []
    frames = {"GLOBAL": m.MAV_FRAME_GLOBAL, "GLOBAL_INT": m.MAV_FRAME_GLOBAL_INT,
              "GLOBAL_RELATIVE_ALT": m.MAV_FRAME_GLOBAL_RELATIVE_ALT,
              "GLOBAL_RELATIVE_ALT_INT": GLOBAL_REL, "GLOBAL_TERRAIN_ALT_INT": m.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
              "MISSION": m.MAV_FRAME_MISSION, "LOCAL_NED": m.MAV_FRAME_LOCAL_NED, "LOCAL_ENU": m.MAV_FRAME_LOCAL_ENU}
    commands = {"NAV_WAYPOINT": m.MAV_CMD_NAV_WAYPOINT, "NAV_TAKEOFF": m.MAV_CMD_NAV_TAKEOFF,
                "NAV_LOITER_UNLIM": m.MAV_CMD_NAV_LOITER_UNLIM, "NAV_LOITER_TIME": m.MAV_CMD_NAV_LOITER_TIME,
                "NAV_LOITER_TURNS": m.MAV_CMD_NAV_LOITER_TURNS, "NAV_LOITER_TO_ALT": m.MAV_CMD_NAV_LOITER_TO_ALT,
                "NAV_LAND": m.MAV_CMD_NAV_LAND, "NAV_RETURN_TO_LAUNCH": m.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                "NAV_DELAY": m.MAV_CMD_NAV_DELAY, "DO_CHANGE_SPEED": m.MAV_CMD_DO_CHANGE_SPEED,
                "DO_SET_CAM_TRIGG_DIST": m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, "DO_LAND_START": m.MAV_CMD_DO_LAND_START,
                "DO_JUMP": m.MAV_CMD_DO_JUMP, "DO_SET_SERVO": m.MAV_CMD_DO_SET_SERVO,
                "DO_DIGICAM_CONTROL": m.MAV_CMD_DO_DIGICAM_CONTROL, "CONDITION_DELAY": m.MAV_CMD_CONDITION_DELAY}
    for cname, command in commands.items():
        for fname in ("GLOBAL_RELATIVE_ALT_INT", "MISSION"):
            p1 = 1.0 if command == m.MAV_CMD_DO_JUMP else 0.0
            single.append(Variant(f"{cname} in {fname}", MISSION, (_wp(100, command=command, frame=frames[fname],
                                                                       p1=p1),)))
    for fname in ("GLOBAL", "GLOBAL_INT", "GLOBAL_RELATIVE_ALT", "GLOBAL_TERRAIN_ALT_INT", "LOCAL_NED", "LOCAL_ENU"):
        single.append(Variant(f"NAV_WAYPOINT in {fname}", MISSION, (_wp(100, frame=frames[fname]),)))
    single += [
        Variant("NAV_WAYPOINT at latitude 91°", MISSION, (_wp((91.0 - THESIS_AIRFIELD.lat_deg) / _METRE_DEG),)),
        Variant("NAV_WAYPOINT with a NaN altitude", MISSION, (_wp(100, alt=math.nan),)),
        Variant("DO_SET_ROI (mode ROI_LOCATION) in GLOBAL_RELATIVE_ALT_INT", MISSION,
                (_wp(100, command=m.MAV_CMD_DO_SET_ROI, p1=float(m.MAV_ROI_LOCATION)),)),
        Variant("DO_SET_ROI (mode ROI_WPNEXT) in GLOBAL_RELATIVE_ALT_INT", MISSION,
                (_wp(100, command=m.MAV_CMD_DO_SET_ROI, p1=float(m.MAV_ROI_WPNEXT)),)),
        Variant("NAV_VTOL_TAKEOFF in GLOBAL_RELATIVE_ALT_INT", MISSION, (_wp(0, command=m.MAV_CMD_NAV_VTOL_TAKEOFF),)),
        Variant("DO_SET_HOME in MISSION", MISSION, (_do(m.MAV_CMD_DO_SET_HOME, 1.0),)),
    ]

    takeoff = _wp(0, 300, 40, m.MAV_CMD_NAV_TAKEOFF, p1=15.0)
    legs = (_wp(0, 800), _wp(400, 800), _wp(400, 0))
    landing = (_do(m.MAV_CMD_DO_LAND_START), _wp(0, -400, 30), _wp(0, 0, 0, m.MAV_CMD_NAV_LAND))
    rtl = _do(m.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    missions = [
        Variant("takeoff, three legs, RTL", MISSION, (takeoff, *legs, rtl)),
        Variant("takeoff, three legs, landing pattern (DO_LAND_START, approach, NAV_LAND)", MISSION,
                (takeoff, *legs, *landing)),
        Variant("three legs, no takeoff", MISSION, legs),
        Variant("takeoff, survey settings (speed, camera), loiter to altitude, RTL", MISSION,
                (takeoff, _do(m.MAV_CMD_DO_CHANGE_SPEED, 0.0, 15.0, -1.0), _do(m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 20.0),
                 *legs, _wp(0, 0, 90, m.MAV_CMD_NAV_LOITER_TO_ALT, p2=80.0), rtl)),
        Variant("takeoff, legs, DO_JUMP back to item 1 twice, RTL", MISSION,
                (takeoff, *legs, _do(m.MAV_CMD_DO_JUMP, 1.0, 2.0), rtl)),
        Variant("DO_JUMP to an item beyond the mission", MISSION, (takeoff, *legs, _do(m.MAV_CMD_DO_JUMP, 40.0, 1.0))),
        Variant("a bad item in the middle (a waypoint in MAV_FRAME_MISSION)", MISSION,
                (takeoff, legs[0], _wp(400, 800, frame=m.MAV_FRAME_MISSION), legs[2], rtl)),
        Variant("landing entered from a waypoint 300 m out at 60 m: steeper than FW_LND_ANG", MISSION,
                (takeoff, _wp(0, -300, 60), _wp(0, 0, 0, m.MAV_CMD_NAV_LAND))),
        Variant("landing entered from a loiter to altitude whose orbit holds the landing point", MISSION,
                (takeoff, _wp(0, -150, 60, m.MAV_CMD_NAV_LOITER_TO_ALT, p2=200.0), _wp(0, 0, 0, m.MAV_CMD_NAV_LAND))),
        Variant("landing entered from the takeoff item", MISSION, (takeoff, _wp(0, 0, 0, m.MAV_CMD_NAV_LAND))),
        Variant("takeoff at 0 m above home", MISSION, (_wp(0, 300, 0, m.MAV_CMD_NAV_TAKEOFF), *legs)),
        Variant("takeoff after a waypoint", MISSION, (legs[0], takeoff, legs[1])),
        Variant("two DO_LAND_START", MISSION, (takeoff, landing[0], *legs, *landing)),
        Variant("RTL after DO_LAND_START", MISSION, (takeoff, landing[0], *legs, rtl)),
        Variant("DO_LAND_START without a landing after it", MISSION, (takeoff, *legs, landing[0])),
        Variant("takeoff 1200 m from the vehicle (MIS_DIST_1WP 900 m)", MISSION,
                (_wp(1200, 0, 40, m.MAV_CMD_NAV_TAKEOFF), *legs)),
        Variant("a waypoint 1600 m from home (GF_MAX_HOR_DIST 1500 m)", MISSION, (takeoff, legs[0], _wp(1600, 0))),
        Variant("a waypoint 10 m below home", MISSION, (takeoff, legs[0], _wp(400, 800, -10), rtl)),
        Variant("CONDITION_DELAY in a mission", MISSION, (takeoff, _do(m.MAV_CMD_CONDITION_DELAY, 5.0), *legs)),
        Variant("empty mission (count 0)", MISSION, ()),
        Variant("2001 waypoints", MISSION, tuple(_wp(10.0 * (k % 50), 10.0 * (k // 50)) for k in range(2001))),
    ]
    polygon = m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    exclusion = m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
    fences = [
        Variant("inclusion polygon, 4 vertices", FENCE, _vertices(polygon, 4, size_m=2000.0)),
        Variant("inclusion polygon, 3 vertices", FENCE, _vertices(polygon, 3, size_m=2000.0)),
        Variant("inclusion polygon, 4 vertices in GLOBAL_RELATIVE_ALT_INT", FENCE,
                _vertices(polygon, 4, frame=GLOBAL_REL, size_m=2000.0)),
        Variant("inclusion polygon in MAV_FRAME_MISSION", FENCE, _vertices(polygon, 4, frame=m.MAV_FRAME_MISSION)),
        Variant("inclusion polygon declaring 5 vertices, 4 sent", FENCE, _vertices(polygon, 4, declared=5)),
        Variant("inclusion polygon of 2 vertices", FENCE, _vertices(polygon, 2)),
        Variant("inclusion polygon + exclusion polygon inside it", FENCE,
                (*_vertices(polygon, 4, size_m=2000.0), *_vertices(exclusion, 4, centre_north=300.0, size_m=100.0))),
        Variant("exclusion polygon alone", FENCE, _vertices(exclusion, 4, centre_north=300.0, size_m=100.0)),
        Variant("inclusion circle r = 1000 m", FENCE,
                (Item(m.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, m.MAV_FRAME_GLOBAL, (1000.0, 0.0, 0.0, 0.0)),)),
        Variant("exclusion circle r = 50 m", FENCE,
                (Item(m.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, m.MAV_FRAME_GLOBAL, (50.0, 0.0, 0.0, 0.0), 300.0),)),
        Variant("fence return point + inclusion polygon", FENCE,
                (Item(m.MAV_CMD_NAV_FENCE_RETURN_POINT, m.MAV_FRAME_GLOBAL_RELATIVE_ALT, (0.0,) * 4, 100.0, 0.0,
                      60.0), *_vertices(polygon, 4, size_m=2000.0))),
        Variant("inclusion circle r = 0", FENCE,
                (Item(m.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, m.MAV_FRAME_GLOBAL, (0.0, 0.0, 0.0, 0.0)),)),
        Variant("inclusion polygon of 63 vertices", FENCE, _ring(63)),
        Variant("inclusion polygon of 64 vertices", FENCE, _ring(64)),
        Variant("a waypoint in a fence upload", FENCE, (_wp(100, frame=m.MAV_FRAME_GLOBAL),)),
        Variant("empty fence (count 0)", FENCE, ()),
    ]
    rally = [
        Variant("rally point", RALLY, (_wp(200, 200, 60, m.MAV_CMD_NAV_RALLY_POINT),)),
        Variant("two rally points, GLOBAL frame", RALLY,
                (_wp(200, 200, 360, m.MAV_CMD_NAV_RALLY_POINT, m.MAV_FRAME_GLOBAL),
                 _wp(-200, 200, 360, m.MAV_CMD_NAV_RALLY_POINT, m.MAV_FRAME_GLOBAL))),
        Variant("rally point in MAV_FRAME_MISSION", RALLY, (_wp(200, 200, 60, m.MAV_CMD_NAV_RALLY_POINT,
                                                               m.MAV_FRAME_MISSION),)),
        Variant("a waypoint in a rally upload", RALLY, (_wp(100),)),
        Variant("a fence vertex in a rally upload", RALLY, _vertices(polygon, 3)),
        Variant("7 rally points", RALLY, tuple(_wp(100.0 * k, 200, 60, m.MAV_CMD_NAV_RALLY_POINT) for k in range(7))),
        Variant("8 rally points", RALLY, tuple(_wp(100.0 * k, 200, 60, m.MAV_CMD_NAV_RALLY_POINT) for k in range(8))),
    ]
    square = _vertices(polygon, 4, size_m=2000.0)
    pond = _vertices(exclusion, 4, centre_north=300.0, size_m=100.0)
    against_fence = [
        Variant("a mission inside an inclusion square (fence first)", MISSION, (takeoff, *legs, rtl), square),
        Variant("a waypoint outside the inclusion square (fence first)", MISSION,
                (takeoff, legs[0], _wp(0, 1100), rtl), square),
        Variant("a waypoint inside an exclusion polygon (fence first)", MISSION,
                (takeoff, legs[0], _wp(300, 0), rtl), (*square, *pond)),
    ]
    return (*single, *missions, *fences, *rally, *against_fence)


@dataclass(frozen=True)
class Transfer:
    """One upload as it went: the autopilot's MISSION_ACK for this plan (None: none within the request timeout)
    and every item request it sent meanwhile (MISSION_REQUEST_INT or the legacy MISSION_REQUEST, of any plan)."""

    mission_type: int
    ack: m.MAVLink_mission_ack_message | None
    requests: tuple[m.MAVLink_message, ...]

    @property
    def last_request(self) -> int | None:
        """The last item of this plan asked for (None when none was)."""
        own = [r.seq for r in self.requests if r.mission_type == self.mission_type]
        return own[-1] if own else None


class RawGcs:
    """A raw pymavlink ground station on the MAVSDK port 14540+N (sysid 245, compid 190)."""

    def __init__(self, instance: int, home: GeodeticOrigin, verdict_wait_s: float = VERDICT_WAIT_S):
        self.verdict_wait_s = verdict_wait_s
        self.target = 1 + instance
        self.home = home
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{MAVSDK_BASE_PORT + instance}",
                                               source_system=245, source_component=190, dialect="common")
        self.mav = self.conn.mav

    def heartbeat(self) -> None:
        """A GCS heartbeat: PX4 sends its STATUSTEXTs only while a ground station is heard (is_gcs_connected)."""
        self.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def wait_heartbeat(self, timeout_s: float) -> bool:
        return self.conn.wait_heartbeat(timeout=timeout_s) is not None

    def wait_position(self, timeout_s: float, home: bool) -> bool:
        """Until the vehicle has a global position (GLOBAL_POSITION_INT) and, with `home`, a home (HOME_POSITION,
        which PX4 sets at its first position, before arming): the feasibility check needs both."""
        return self.recv("GLOBAL_POSITION_INT", timeout_s) is not None and (
            not home or self.recv("HOME_POSITION", timeout_s) is not None)

    def recv(self, kinds: str | list[str], timeout_s: float = _REQUEST_TIMEOUT_S,
             cond: Callable[[m.MAVLink_message], bool] | None = None) -> m.MAVLink_message | None:
        """The next message of these types (and meeting `cond`) within `timeout_s` wall seconds, else None."""
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            msg = self.conn.recv_match(type=kinds, blocking=True, timeout=left)
            if msg is not None and (cond is None or cond(msg)):
                return msg
        return None

    def drain(self) -> None:
        while self.conn.recv_match(blocking=False) is not None:
            pass

    def message(self, seq: int, item: Item, mission_type: int) -> m.MAVLink_message:
        lat0, lon0, alt0 = self.home.lat_deg, self.home.lon_deg, self.home.alt_amsl_m
        lat = lat0 + item.north_m * _METRE_DEG
        lon = lon0 + item.east_m * _METRE_DEG / math.cos(math.radians(lat0))
        alt = item.alt_m + (alt0 if item.frame in (m.MAV_FRAME_GLOBAL, m.MAV_FRAME_GLOBAL_INT) else 0.0)
        return m.MAVLink_mission_item_int_message(self.target, 1, seq, item.frame, item.command, 0, 1, *item.params,
                                                  round(lat * 1e7), round(lon * 1e7), alt, mission_type)

    def send_plan(self, items: Sequence[m.MAVLink_message], mission_type: int) -> Transfer:
        """Upload as a ground station does: MISSION_COUNT, then each item of this plan the autopilot asks for,
        until its MISSION_ACK."""
        self.drain()
        self.mav.mission_count_send(self.target, 1, len(items), mission_type)
        requests: list[m.MAVLink_message] = []
        while True:
            msg = self.recv(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"])
            if msg is None:
                return Transfer(mission_type, None, tuple(requests))
            if msg.get_type() != "MISSION_ACK":
                requests.append(msg)
            if msg.mission_type != mission_type:
                continue
            if msg.get_type() == "MISSION_ACK":
                return Transfer(mission_type, msg, tuple(requests))
            if 0 <= msg.seq < len(items):
                self.mav.send(items[msg.seq])

    def upload(self, variant: Variant) -> Answer:
        """The variant uploaded (`send_plan`) and the autopilot's answer; for an accepted mission, what the
        feasibility check said after the ACK and how many items a download then finds."""
        self.heartbeat()
        if variant.fence_first:
            self.send_plan([self.message(seq, item, FENCE) for seq, item in enumerate(variant.fence_first)], FENCE)
            self.statustexts(FENCE_LOAD_S)
        sent = self.send_plan([self.message(seq, item, variant.mission_type) for seq, item in enumerate(variant.items)],
                              variant.mission_type)
        result = "no answer" if sent.ack is None else m.enums["MAV_MISSION_RESULT"][sent.ack.type].name
        verdict = None
        if variant.mission_type == MISSION and variant.items and result == "MAV_MISSION_ACCEPTED":
            verdict = verdict_of(self.statustexts(self.verdict_wait_s), self.count(MISSION))
        return Answer(result, sent.last_request, verdict)

    def statustexts(self, window_s: float) -> list[str]:
        """The STATUSTEXTs of the next `window_s` wall seconds, chunks joined by their id (PX4 sends a text longer
        than 50 bytes in several), trailing whitespace (PX4's event marker, a tab) stripped."""
        texts: list[tuple[int, list[str]]] = []
        deadline = time.monotonic() + window_s
        while (left := deadline - time.monotonic()) > 0:
            self.heartbeat()
            msg = self.recv("STATUSTEXT", min(left, 0.5))
            if msg is None:
                continue
            if msg.chunk_seq > 0 and texts and texts[-1][0] == msg.id:
                texts[-1][1].append(msg.text)
            else:
                texts.append((msg.id, [msg.text]))
        return ["".join(chunks).rstrip() for _, chunks in texts]

    def count(self, mission_type: int) -> int:
        """How many items a download of this plan finds (MISSION_REQUEST_LIST → MISSION_COUNT), the download then
        ended with a MISSION_ACK as a ground station that wanted only the count (also for 0 items: PX4 waits for it
        and refuses the next upload meanwhile)."""
        self.drain()
        self.mav.mission_request_list_send(self.target, 1, mission_type)
        msg = self.recv("MISSION_COUNT", cond=lambda c: c.mission_type == mission_type)
        if msg is None:
            return -1
        self.mav.mission_ack_send(self.target, 1, m.MAV_MISSION_ACCEPTED, mission_type)
        return msg.count

    def close(self) -> None:
        self.conn.close()


def run_corpus(gcs: RawGcs, variants: Sequence[Variant],
               progress: Callable[[int, int], None] | None = None) -> dict[str, Answer]:
    answers = {}
    for k, v in enumerate(variants):
        answers[v.name] = gcs.upload(v)
        if progress is not None:
            progress(k + 1, len(variants))
        time.sleep(0.2)
    return answers


def save_answers(path: Path, autopilot: str, answers: dict[str, Answer], about: str) -> None:
    path.write_text(json.dumps({"autopilot": autopilot, "about": about,
                                "answers": {k: [a.result, a.last_request, a.verdict] for k, a in answers.items()}},
                               indent=1)
                    + "\n")


def load_answers(path: Path) -> dict[str, Answer]:
    return {k: Answer(*a) for k, a in json.loads(path.read_text())["answers"].items()}


def markdown_table(columns: dict[str, dict[str, Answer]], variants: Sequence[Variant]) -> str:
    names = list(columns)
    rows = [f"| variant | plan | {' | '.join(names)} | same |", "|---|---|" + "---|" * (len(names) + 1)]
    kinds = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}
    for v in variants:
        cells = [str(columns[n].get(v.name, "—")) for n in names]
        same = "yes" if len(set(cells)) == 1 else "**no**"
        rows.append(f"| {v.name} | {kinds[v.mission_type]} ({len(v.items)}) | {' | '.join(cells)} | {same} |")
    return "\n".join(rows)
