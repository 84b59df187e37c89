"""Upload rules card: every frame/command pair gets the answer PX4 gives it.

The expected answers are PX4's `MavlinkMissionManager::parse_mavlink_mission_item`
(src/modules/mavlink/mavlink_mission.cpp, PX4 476b5d5594, the build docs/PX4.md flies): a global frame takes
the commands with a position, MAV_FRAME_MISSION the ones without, any other frame is refused whole; a command
the frame does not take is MAV_MISSION_UNSUPPORTED. `check_upload` is what the embedded autopilot answers
during a transfer and what `harness preflight` checks a mission file with."""

import pytest
from pymavlink.dialects.v20 import common as m

from harness.autopilot.mission import FENCE, MISSION, Item, check_upload

GLOBAL_REL = m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
LAT, LON = 504_320_000, 138_070_000


def item(frame: int, command: int, p1: float = 0.0, seq: int = 0, mission_type: int = MISSION) -> Item:
    return Item(seq, frame, command, 0, 1, p1, 0.0, 0.0, 0.0, LAT, LON, 60.0, mission_type)


@pytest.mark.parametrize(("frame", "command", "answer"), [
    (GLOBAL_REL, m.MAV_CMD_NAV_WAYPOINT, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_GLOBAL, m.MAV_CMD_NAV_TAKEOFF, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_GLOBAL_INT, m.MAV_CMD_NAV_LOITER_TIME, m.MAV_MISSION_ACCEPTED),
    (GLOBAL_REL, m.MAV_CMD_NAV_LOITER_TO_ALT, m.MAV_MISSION_ACCEPTED),
    (GLOBAL_REL, m.MAV_CMD_NAV_LAND, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_MISSION, m.MAV_CMD_DO_CHANGE_SPEED, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_MISSION, m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_MISSION, m.MAV_CMD_NAV_RETURN_TO_LAUNCH, m.MAV_MISSION_ACCEPTED),
    (m.MAV_FRAME_MISSION, m.MAV_CMD_DO_LAND_START, m.MAV_MISSION_ACCEPTED),
    # PX4 has no NAV_LOITER_TURNS in a mission, in any frame
    (GLOBAL_REL, m.MAV_CMD_NAV_LOITER_TURNS, m.MAV_MISSION_UNSUPPORTED),
    # a command without a position sent in a global frame, and one with a position in the mission frame
    (GLOBAL_REL, m.MAV_CMD_DO_CHANGE_SPEED, m.MAV_MISSION_UNSUPPORTED),
    (GLOBAL_REL, m.MAV_CMD_NAV_RETURN_TO_LAUNCH, m.MAV_MISSION_UNSUPPORTED),
    (m.MAV_FRAME_MISSION, m.MAV_CMD_NAV_WAYPOINT, m.MAV_MISSION_UNSUPPORTED),
    # frames PX4 does not parse at all
    (m.MAV_FRAME_LOCAL_NED, m.MAV_CMD_NAV_WAYPOINT, m.MAV_MISSION_UNSUPPORTED_FRAME),
    (m.MAV_FRAME_LOCAL_ENU, m.MAV_CMD_DO_CHANGE_SPEED, m.MAV_MISSION_UNSUPPORTED_FRAME),
    (m.MAV_FRAME_BODY_FRD, m.MAV_CMD_NAV_LAND, m.MAV_MISSION_UNSUPPORTED_FRAME),
])
def test_card_a_one_item_mission_gets_px4s_answer(frame, command, answer):
    assert check_upload([item(frame, command)], MISSION) == (answer, None if answer == m.MAV_MISSION_ACCEPTED else 0)


def test_card_the_refused_item_is_named_by_its_sequence_number():
    items = [item(GLOBAL_REL, m.MAV_CMD_NAV_TAKEOFF, seq=0),
             item(m.MAV_FRAME_MISSION, m.MAV_CMD_DO_CHANGE_SPEED, seq=1),
             item(GLOBAL_REL, m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, seq=2),
             item(GLOBAL_REL, m.MAV_CMD_NAV_LAND, seq=3)]
    assert check_upload(items, MISSION) == (m.MAV_MISSION_UNSUPPORTED, 2)


def test_card_fence_vertices_need_a_global_frame():
    vertex = m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    fence = [item(m.MAV_FRAME_GLOBAL, vertex, p1=3.0, seq=k, mission_type=FENCE) for k in range(3)]
    assert check_upload(fence, FENCE) == (m.MAV_MISSION_ACCEPTED, None)
    in_mission_frame = [item(m.MAV_FRAME_MISSION, vertex, p1=3.0, seq=k, mission_type=FENCE) for k in range(3)]
    assert check_upload(in_mission_frame, FENCE) == (m.MAV_MISSION_UNSUPPORTED, 0)
