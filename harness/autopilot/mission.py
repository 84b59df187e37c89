"""The MAVLink mission protocol (mission, fence and rally plans) on the vehicle side.

Follows the protocol as mavlink.io specifies it and PX4 implements it: uploads are pulled with
MISSION_REQUEST_INT (never the legacy MISSION_REQUEST, which MAVSDK rejects), out-of-sequence items
are dropped and the expected one re-requested, every error ends the transfer with a MISSION_ACK
carrying the specific MAV_MISSION_RESULT and leaves the stored plan untouched, and a stalled upload
is re-requested every 250 ms (wall clock: it is a link timeout, not a flight timeout) and cancelled once
nothing has come from the ground station for 5 s (PX4's MAVLINK_MISSION_PROTOCOL_TIMEOUT_DEFAULT; a fixed
number of retries would give up on a lossy link that still delivers).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

MISSION = mavlink.MAV_MISSION_TYPE_MISSION
FENCE = mavlink.MAV_MISSION_TYPE_FENCE
RALLY = mavlink.MAV_MISSION_TYPE_RALLY
ALL_TYPES = mavlink.MAV_MISSION_TYPE_ALL
MAX_ITEMS = {MISSION: 65534, FENCE: 63, RALLY: 7}
"""PX4 SITL's capacities (mavlink_mission.h MAX_COUNT: dataman's NUM_MISSIONS_SUPPORTED on POSIX, UINT16_MAX − 1;
DM_KEY_FENCE_POINTS_MAX − 1; DM_KEY_SAFE_POINTS_MAX − 1)."""
FLIGHT_CONTROLLER_MISSION_ITEMS = 500
"""What a flight controller's NuttX build of PX4 holds (navigation.h NUM_MISSIONS_SUPPORTED), not SITL's 65534."""
ITEM_TIMEOUT_S = 0.25
PROTOCOL_TIMEOUT_S = 5.0

GLOBAL_FRAMES = frozenset(
    {
        mavlink.MAV_FRAME_GLOBAL,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    }
)
RELATIVE_FRAMES = frozenset(
    {mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}
)
NAV_POSITION_COMMANDS = frozenset(
    {
        mavlink.MAV_CMD_NAV_WAYPOINT,
        mavlink.MAV_CMD_NAV_LOITER_UNLIM,
        mavlink.MAV_CMD_NAV_LOITER_TIME,
        mavlink.MAV_CMD_NAV_LAND,
        mavlink.MAV_CMD_NAV_TAKEOFF,
        mavlink.MAV_CMD_NAV_LOITER_TO_ALT,
    }
)
"""Mission commands with a position that this autopilot flies."""
POLYGON_COMMANDS = frozenset(
    {mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION}
)
CIRCLE_COMMANDS = frozenset(
    {mavlink.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, mavlink.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION}
)
FENCE_COMMANDS = POLYGON_COMMANDS | CIRCLE_COMMANDS | {mavlink.MAV_CMD_NAV_FENCE_RETURN_POINT}
RALLY_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_RALLY_POINT})
ROI_COMMANDS = frozenset({mavlink.MAV_CMD_NAV_ROI, mavlink.MAV_CMD_DO_SET_ROI})
IN_GLOBAL_FRAME = NAV_POSITION_COMMANDS | FENCE_COMMANDS | RALLY_COMMANDS | ROI_COMMANDS | {
    mavlink.MAV_CMD_DO_SET_ROI_LOCATION, mavlink.MAV_CMD_NAV_VTOL_TAKEOFF, mavlink.MAV_CMD_NAV_VTOL_LAND,
    mavlink.MAV_CMD_CONDITION_GATE,
}
IN_MISSION_FRAME = ROI_COMMANDS | {
    mavlink.MAV_CMD_DO_JUMP, mavlink.MAV_CMD_DO_WINCH, mavlink.MAV_CMD_DO_GRIPPER, mavlink.MAV_CMD_DO_CHANGE_SPEED,
    mavlink.MAV_CMD_DO_SET_HOME, mavlink.MAV_CMD_DO_LAND_START, mavlink.MAV_CMD_DO_TRIGGER_CONTROL,
    mavlink.MAV_CMD_DO_DIGICAM_CONTROL, mavlink.MAV_CMD_DO_MOUNT_CONFIGURE, mavlink.MAV_CMD_DO_MOUNT_CONTROL,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_PITCHYAW, mavlink.MAV_CMD_SET_CAMERA_FOCUS,
    mavlink.MAV_CMD_DO_GIMBAL_MANAGER_CONFIGURE, mavlink.MAV_CMD_IMAGE_START_CAPTURE,
    mavlink.MAV_CMD_IMAGE_STOP_CAPTURE, mavlink.MAV_CMD_VIDEO_START_CAPTURE, mavlink.MAV_CMD_VIDEO_STOP_CAPTURE,
    mavlink.MAV_CMD_DO_CONTROL_VIDEO, mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST, mavlink.MAV_CMD_OBLIQUE_SURVEY,
    mavlink.MAV_CMD_DO_SET_CAM_TRIGG_INTERVAL, mavlink.MAV_CMD_SET_CAMERA_MODE, mavlink.MAV_CMD_DO_VTOL_TRANSITION,
    mavlink.MAV_CMD_NAV_DELAY, mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_DO_SET_ROI_WPNEXT_OFFSET,
    mavlink.MAV_CMD_DO_SET_ROI_NONE, mavlink.MAV_CMD_CONDITION_DELAY, mavlink.MAV_CMD_CONDITION_DISTANCE,
    mavlink.MAV_CMD_DO_SET_ACTUATOR,
}
"""What PX4's `parse_mavlink_mission_item` (mavlink_mission.cpp, 476b5d5594) takes in a global frame and in
MAV_FRAME_MISSION. It checks neither the plan type (a waypoint in a fence upload is stored) nor coordinates; the
ROI commands are taken only with an ROI mode it knows, NAV_LOITER_TURNS not at all. This autopilot flies a subset
(`FLOWN_COMMANDS`); the navigator skips the others with a warning."""
FLOWN_COMMANDS = NAV_POSITION_COMMANDS | {
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH, mavlink.MAV_CMD_DO_CHANGE_SPEED, mavlink.MAV_CMD_DO_SET_CAM_TRIGG_DIST,
    mavlink.MAV_CMD_DO_LAND_START, mavlink.MAV_CMD_DO_JUMP,
}


@dataclass(frozen=True)
class Item:
    """One stored plan item exactly as MISSION_ITEM_INT carries it (x, y: degE7 in global frames)."""

    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float
    mission_type: int

    @property
    def lat_deg(self) -> float:
        return self.x * 1e-7

    @property
    def lon_deg(self) -> float:
        return self.y * 1e-7


def item_from_msg(msg) -> Item:
    """MISSION_ITEM_INT, or legacy MISSION_ITEM (float degrees in global frames), as an `Item`."""
    if msg.get_type() == "MISSION_ITEM":
        scale = 1e7 if msg.frame in GLOBAL_FRAMES else 1e4
        x = round(msg.x * scale) if math.isfinite(msg.x) else 2**31 - 1
        y = round(msg.y * scale) if math.isfinite(msg.y) else 2**31 - 1
    else:
        x, y = msg.x, msg.y
    return Item(
        msg.seq,
        msg.frame,
        msg.command,
        msg.current,
        msg.autocontinue,
        msg.param1,
        msg.param2,
        msg.param3,
        msg.param4,
        x,
        y,
        msg.z,
        msg.mission_type,
    )


def validate_item(item: Item, mission_type: int) -> int:
    """MAV_MISSION_ACCEPTED, or the MAV_MISSION_RESULT error that names what is wrong with the item.

    The frame decides first, as in PX4's `parse_mavlink_mission_item`: a global frame takes `IN_GLOBAL_FRAME`,
    MAV_FRAME_MISSION `IN_MISSION_FRAME`, anything else is MAV_MISSION_UNSUPPORTED_FRAME; a command the frame
    does not take is MAV_MISSION_UNSUPPORTED (so an RTL or a speed change sent in a global frame is refused, as
    PX4 refuses it). Like PX4, no coordinate is range-checked here and a polygon's vertex count is only checked
    to be at least three (docs/px4-upload-parity.md has PX4's own answers)."""
    if item.frame == mavlink.MAV_FRAME_MISSION:
        if item.command not in IN_MISSION_FRAME:
            return mavlink.MAV_MISSION_UNSUPPORTED
        roi_modes = (mavlink.MAV_ROI_NONE, mavlink.MAV_ROI_WPNEXT, mavlink.MAV_ROI_WPINDEX)
    elif item.frame in GLOBAL_FRAMES:
        if item.command not in IN_GLOBAL_FRAME:
            return mavlink.MAV_MISSION_UNSUPPORTED
        roi_modes = (mavlink.MAV_ROI_LOCATION, mavlink.MAV_ROI_NONE)
    else:
        return mavlink.MAV_MISSION_UNSUPPORTED_FRAME
    if item.command in ROI_COMMANDS and int(item.param1) not in roi_modes:
        return mavlink.MAV_MISSION_INVALID_PARAM1
    if mission_type == FENCE and item.command in POLYGON_COMMANDS and int(item.param1 + 0.5) < 3:
        return mavlink.MAV_MISSION_ERROR  # PX4's "Fence: too few vertices", found when it stores the vertex
    return mavlink.MAV_MISSION_ACCEPTED


@dataclass
class _Upload:
    mission_type: int
    count: int
    partner: tuple[int, int]
    items: list[Item]
    last_request_s: float
    last_heard_s: float
    """Wall time of the partner's last message in this transfer."""


class MissionServer:
    """Stores the three plans and runs uploads/downloads with one ground station at a time."""

    def __init__(
        self,
        send: Callable[[object], None],
        on_accepted: Callable[[int, list[Item]], None],
        wall_clock: Callable[[], float],
    ) -> None:
        self._send = send
        self._on_accepted = on_accepted
        self._clock = wall_clock
        self.plans: dict[int, list[Item]] = {MISSION: [], FENCE: [], RALLY: []}
        self._upload: _Upload | None = None
        self._last_completed: tuple[int, int, tuple[int, int]] | None = None

    def _ack(self, partner: tuple[int, int], result: int, mission_type: int) -> None:
        self._send(mavlink.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type))

    def _request(self, up: _Upload) -> None:
        up.last_request_s = self._clock()
        self._send(
            mavlink.MAVLink_mission_request_int_message(
                up.partner[0], up.partner[1], len(up.items), up.mission_type
            )
        )

    def handle(self, msg) -> None:
        """Dispatch one mission-protocol message from a ground station."""
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = msg.get_type()
        if kind == "MISSION_COUNT":
            self._count(msg, partner)
        elif kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            self._item(msg, partner)
        elif kind == "MISSION_REQUEST_LIST":
            self._request_list(msg, partner)
        elif kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            self._send_item(msg, partner)
        elif kind == "MISSION_CLEAR_ALL":
            self._clear(msg, partner)
        elif kind == "MISSION_ACK":
            up = self._upload
            if up is not None and up.partner == partner and msg.mission_type == up.mission_type:
                self._upload = None

    def _count(self, msg, partner: tuple[int, int]) -> None:
        mtype = msg.mission_type
        if mtype not in MAX_ITEMS:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        if self._upload is not None and self._upload.partner != partner:
            self._ack(partner, mavlink.MAV_MISSION_DENIED, mtype)
            return
        if msg.count > MAX_ITEMS[mtype]:
            self._upload = None
            self._ack(partner, mavlink.MAV_MISSION_NO_SPACE, mtype)
            return
        if msg.count == 0:
            self._upload = None
            self._accept(mtype, [], partner)
            return
        self._upload = _Upload(mtype, msg.count, partner, [], 0.0, self._clock())
        self._request(self._upload)

    def _item(self, msg, partner: tuple[int, int]) -> None:
        up = self._upload
        if up is None or up.partner != partner:
            done = self._last_completed
            if done is not None and done == (msg.mission_type, msg.seq + 1, partner):
                self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, msg.mission_type)
            else:
                self._ack(partner, mavlink.MAV_MISSION_ERROR, msg.mission_type)
            return
        up.last_heard_s = self._clock()
        if msg.mission_type != up.mission_type:
            self._upload = None
            self._ack(partner, mavlink.MAV_MISSION_ERROR, msg.mission_type)
            return
        if msg.seq != len(up.items):
            self._request(up)
            return
        item = item_from_msg(msg)
        result = validate_item(item, up.mission_type)
        if result != mavlink.MAV_MISSION_ACCEPTED:
            self._upload = None
            self._ack(partner, result, up.mission_type)
            return
        up.items.append(item)
        if len(up.items) < up.count:
            self._request(up)
            return
        self._upload = None
        self._accept(up.mission_type, up.items, partner)

    def _accept(self, mission_type: int, items: list[Item], partner: tuple[int, int]) -> None:
        """Store and ACK, then tell the vehicle: PX4's navigator sees a new mission (and checks it) after the ACK."""
        self.plans[mission_type] = items
        self._last_completed = (mission_type, len(items), partner)
        self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mission_type)
        self._on_accepted(mission_type, items)

    def _request_list(self, msg, partner: tuple[int, int]) -> None:
        mtype = msg.mission_type
        if mtype not in MAX_ITEMS:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        self._send(
            mavlink.MAVLink_mission_count_message(partner[0], partner[1], len(self.plans[mtype]), mtype)
        )

    def _send_item(self, msg, partner: tuple[int, int]) -> None:
        mtype = msg.mission_type
        plan = self.plans.get(mtype)
        if plan is None:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        if not 0 <= msg.seq < len(plan):
            self._ack(partner, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype)
            return
        it = plan[msg.seq]
        self._send(
            mavlink.MAVLink_mission_item_int_message(
                partner[0],
                partner[1],
                it.seq,
                it.frame,
                it.command,
                it.current,
                it.autocontinue,
                it.param1,
                it.param2,
                it.param3,
                it.param4,
                it.x,
                it.y,
                it.z,
                mtype,
            )
        )

    def _clear(self, msg, partner: tuple[int, int]) -> None:
        mtype = msg.mission_type
        if mtype != ALL_TYPES and mtype not in MAX_ITEMS:
            self._ack(partner, mavlink.MAV_MISSION_UNSUPPORTED, mtype)
            return
        self._upload = None
        for t in MAX_ITEMS if mtype == ALL_TYPES else (mtype,):
            self.plans[t] = []
            self._on_accepted(t, [])
        self._ack(partner, mavlink.MAV_MISSION_ACCEPTED, mtype)

    def poll(self) -> None:
        """Re-request a stalled upload item; cancel the upload after PROTOCOL_TIMEOUT_S without a word from the
        ground station."""
        up = self._upload
        if up is None or self._clock() - up.last_request_s < ITEM_TIMEOUT_S:
            return
        if self._clock() - up.last_heard_s >= PROTOCOL_TIMEOUT_S:
            self._upload = None
            self._ack(up.partner, mavlink.MAV_MISSION_OPERATION_CANCELLED, up.mission_type)
            return
        self._request(up)


def check_upload(items: list[Item], mission_type: int) -> tuple[int, int | None]:
    """What the vehicle answers to an upload of `items`: MAV_MISSION_ACCEPTED, or the MAV_MISSION_RESULT error
    and the sequence number of the item it names (None for the plan's size): the checks `MissionServer`
    applies during a transfer (size, then each item), without a transfer."""
    if len(items) > MAX_ITEMS[mission_type]:
        return mavlink.MAV_MISSION_NO_SPACE, None
    for item in items:
        result = validate_item(item, mission_type)
        if result != mavlink.MAV_MISSION_ACCEPTED:
            return result, item.seq
    return mavlink.MAV_MISSION_ACCEPTED, None
