"""Protocol cards on the GCS link with raw pymavlink; the autopilot's simulator link is idle, so
everything here runs on its wall-clock fallback (heartbeats, missions, params, commands)."""

from __future__ import annotations

import math
import os
import struct
import time

from pymavlink import mavutil

m = mavutil.mavlink
HOME_LAT, HOME_LON = 50.432, 13.807


def item(
    g,
    seq: int,
    command: int = m.MAV_CMD_NAV_WAYPOINT,
    frame: int = m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    lat: float = HOME_LAT,
    lon: float = HOME_LON,
    alt: float = 100.0,
    mission_type: int = m.MAV_MISSION_TYPE_MISSION,
    param1: float = 0.0,
    param3: float = 0.0,
):
    return m.MAVLink_mission_item_int_message(
        g.target,
        1,
        seq,
        frame,
        command,
        0,
        1,
        param1,
        0.0,
        param3,
        math.nan,
        round((lat + 0.001 * seq) * 1e7),
        round(lon * 1e7),
        alt,
        mission_type,
    )


def command(g, cmd: int, *params: float):
    """Send COMMAND_LONG; return its COMMAND_ACK and the STATUSTEXTs that came with it."""
    g.drain()
    p = [*params, *([0.0] * (7 - len(params)))]
    g.mav.command_long_send(g.target, 1, cmd, 0, *p)
    texts = []
    while True:
        msg = g.recv(["COMMAND_ACK", "STATUSTEXT"])
        assert msg is not None, f"no COMMAND_ACK for {cmd}"
        if msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
        elif msg.command == cmd:
            return msg, texts


def upload(g, items, mission_type: int = m.MAV_MISSION_TYPE_MISSION):
    """Upload by answering the vehicle's requests (`RawGcs.send_plan`); returns the final MISSION_ACK."""
    sent = g.send_plan(items, mission_type)
    assert sent.ack is not None, "upload stalled"
    assert all(r.get_type() == "MISSION_REQUEST_INT" for r in sent.requests), "vehicle used the legacy MISSION_REQUEST"
    assert all(r.mission_type == mission_type for r in sent.requests)
    return sent.ack


def download(g, mission_type: int = m.MAV_MISSION_TYPE_MISSION):
    g.drain()
    g.mav.mission_request_list_send(g.target, 1, mission_type)
    count = g.recv("MISSION_COUNT")
    assert count is not None and count.mission_type == mission_type
    got = []
    for seq in range(count.count):
        g.mav.mission_request_int_send(g.target, 1, seq, mission_type)
        it = g.recv("MISSION_ITEM_INT", cond=lambda x, s=seq: x.seq == s)
        assert it is not None, f"no MISSION_ITEM_INT {seq}"
        got.append(it)
    g.mav.mission_ack_send(g.target, 1, m.MAV_MISSION_ACCEPTED, mission_type)
    return got


def test_card_heartbeat_is_px4_fixed_wing_in_hold_without_simulator(gcs):
    hb = gcs.recv("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert hb.type == m.MAV_TYPE_FIXED_WING
    assert hb.autopilot == m.MAV_AUTOPILOT_PX4
    assert hb.base_mode & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED
    assert (hb.custom_mode >> 16) & 0xFF == 4 and hb.custom_mode >> 24 == 3  # AUTO / LOITER = Hold
    assert hb.get_srcSystem() == gcs.target
    t0 = time.monotonic()
    assert gcs.recv("HEARTBEAT", timeout_s=1.5) is not None, "heartbeat slower than 1 Hz wall"
    assert time.monotonic() - t0 < 1.5


def test_card_first_ground_station_heartbeat_is_answered_by_sys_status_at_once(gcs):
    """The pre-arm check a ground station's heartbeat passes is reported at once, not at the next 1 Hz SYS_STATUS:
    just after one of those, the GCS says hello, and another SYS_STATUS follows well inside the second."""
    assert gcs.recv("SYS_STATUS", timeout_s=3.0) is not None, "no SYS_STATUS stream"
    gcs.heartbeat()
    t0 = time.monotonic()
    assert gcs.recv("SYS_STATUS", timeout_s=0.5) is not None, "SYS_STATUS only at the stream's own rate"
    assert time.monotonic() - t0 < 0.5


def test_card_mission_upload_then_download_returns_the_same_items(gcs):
    items = [item(gcs, 0, m.MAV_CMD_NAV_TAKEOFF)] + [item(gcs, i) for i in range(1, 5)]
    items.append(item(gcs, 5, m.MAV_CMD_NAV_LOITER_UNLIM, param3=80.0))
    ack = upload(gcs, items)
    assert ack.type == m.MAV_MISSION_ACCEPTED
    got = download(gcs)
    assert [(i.seq, i.command, i.x, i.y, i.z) for i in got] == [
        (i.seq, i.command, i.x, i.y, i.z) for i in items
    ]
    assert got[5].param3 == 80.0


def test_card_out_of_order_item_is_dropped_and_the_expected_one_rerequested(gcs):
    items = [item(gcs, i) for i in range(3)]
    gcs.drain()
    gcs.mav.mission_count_send(gcs.target, 1, 3, m.MAV_MISSION_TYPE_MISSION)
    assert gcs.recv("MISSION_REQUEST_INT").seq == 0
    gcs.mav.send(items[0])
    assert gcs.recv("MISSION_REQUEST_INT").seq == 1
    gcs.mav.send(items[2])  # skips seq 1
    again = gcs.recv(["MISSION_REQUEST_INT", "MISSION_ACK"])
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 1
    gcs.mav.send(items[1])
    assert gcs.recv("MISSION_REQUEST_INT").seq == 2
    gcs.mav.send(items[2])
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_ACCEPTED
    assert len(download(gcs)) == 3


def test_card_item_without_an_upload_gets_mission_error(gcs):
    gcs.drain()
    gcs.mav.send(item(gcs, 0))
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_ERROR


def test_card_malformed_items_get_their_specific_error_and_keep_the_old_mission(gcs):
    """The errors PX4's parser gives; like PX4 it does not range-check coordinates (latitude 91° is stored)."""
    good = [item(gcs, i) for i in range(2)]
    assert upload(gcs, good).type == m.MAV_MISSION_ACCEPTED
    cases = [
        (item(gcs, 0, command=31999), m.MAV_MISSION_UNSUPPORTED),
        (item(gcs, 0, frame=m.MAV_FRAME_LOCAL_NED), m.MAV_MISSION_UNSUPPORTED_FRAME),
        (item(gcs, 0, command=m.MAV_CMD_DO_SET_ROI, param1=float(m.MAV_ROI_WPNEXT)), m.MAV_MISSION_INVALID_PARAM1),
    ]
    for bad, expected in cases:
        assert upload(gcs, [bad, good[1]]).type == expected
    got = download(gcs)
    assert [(i.x, i.z) for i in got] == [(i.x, i.z) for i in good]


def test_card_more_items_than_px4_sitl_holds_get_no_space(gcs):
    gcs.drain()
    gcs.mav.mission_count_send(gcs.target, 1, 65535, m.MAV_MISSION_TYPE_MISSION)
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_NO_SPACE
    gcs.mav.mission_count_send(gcs.target, 1, 64, m.MAV_MISSION_TYPE_FENCE)
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_NO_SPACE


def test_card_fence_polygon_of_two_vertices_is_an_error_and_good_fence_round_trips(gcs):
    """PX4 stores a polygon whose declared vertex count disagrees with the vertices sent, and refuses one of
    fewer than three vertices with MAV_MISSION_ERROR (docs/px4-upload-parity.md)."""
    ft = m.MAV_MISSION_TYPE_FENCE
    inc = m.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    short = [item(gcs, i, inc, m.MAV_FRAME_GLOBAL, mission_type=ft, param1=4.0) for i in range(3)]
    assert upload(gcs, short, ft).type == m.MAV_MISSION_ACCEPTED
    two = [item(gcs, i, inc, m.MAV_FRAME_GLOBAL, mission_type=ft, param1=2.0) for i in range(2)]
    assert upload(gcs, two, ft).type == m.MAV_MISSION_ERROR
    fence = [item(gcs, i, inc, m.MAV_FRAME_GLOBAL, mission_type=ft, param1=4.0) for i in range(4)]
    fence.append(
        item(gcs, 4, m.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, m.MAV_FRAME_GLOBAL, mission_type=ft, param1=30.0)
    )
    assert upload(gcs, fence, ft).type == m.MAV_MISSION_ACCEPTED
    got = download(gcs, ft)
    assert [(i.command, i.param1, i.x) for i in got] == [(i.command, i.param1, i.x) for i in fence]
    assert download(gcs) == []  # the mission plan is separate from the fence plan


def test_card_item_of_another_mission_type_mid_upload_is_an_error(gcs):
    gcs.drain()
    gcs.mav.mission_count_send(gcs.target, 1, 2, m.MAV_MISSION_TYPE_MISSION)
    assert gcs.recv("MISSION_REQUEST_INT").seq == 0
    gcs.mav.send(item(gcs, 0, mission_type=m.MAV_MISSION_TYPE_RALLY))
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_ERROR


def test_card_stalled_upload_is_rerequested_then_cancelled(gcs):
    """PX4 (mavlink_mission.cpp): the item asked for again every 250 ms until nothing has come from the ground
    station for 5 s, then the transfer ends."""
    gcs.drain()
    t0 = time.monotonic()
    gcs.mav.mission_count_send(gcs.target, 1, 2, m.MAV_MISSION_TYPE_MISSION)
    requests = 0
    deadline = time.monotonic() + 8.0
    ack = None
    while time.monotonic() < deadline and ack is None:
        msg = gcs.recv(["MISSION_REQUEST_INT", "MISSION_ACK"], timeout_s=1.0)
        if msg is not None and msg.get_type() == "MISSION_REQUEST_INT":
            assert msg.seq == 0
            requests += 1
        elif msg is not None:
            ack = msg
    waited = time.monotonic() - t0
    assert ack is not None and ack.type == m.MAV_MISSION_OPERATION_CANCELLED
    assert 4.9 < waited < 6.5
    assert 15 <= requests <= 21  # the first request and one every 250 ms


def test_card_clear_all_empties_every_plan(gcs):
    assert upload(gcs, [item(gcs, 0)]).type == m.MAV_MISSION_ACCEPTED
    gcs.drain()
    gcs.mav.mission_clear_all_send(gcs.target, 1, m.MAV_MISSION_TYPE_ALL)
    assert gcs.recv("MISSION_ACK").type == m.MAV_MISSION_ACCEPTED
    assert download(gcs) == []


def test_card_params_list_get_and_set(gcs):
    gcs.drain()
    gcs.mav.param_request_list_send(gcs.target, 1)
    first = gcs.recv("PARAM_VALUE")
    values = {first.param_id: first}
    while len(values) < first.param_count:
        pv = gcs.recv("PARAM_VALUE", timeout_s=2.0)
        assert pv is not None, f"only {len(values)} of {first.param_count} parameters listed"
        values[pv.param_id] = pv
    assert {
        "FW_AIRSPD_TRIM",
        "FW_R_LIM",
        "FW_P_LIM_MAX",
        "NAV_ACC_RAD",
        "NAV_LOITER_RAD",
        "GF_ACTION",
    } <= set(values)
    assert values["FW_R_LIM"].param_type == m.MAV_PARAM_TYPE_REAL32 and values["FW_R_LIM"].param_value == 30.0

    gcs.mav.param_request_read_send(gcs.target, 1, b"FW_AIRSPD_TRIM", -1)
    assert gcs.recv("PARAM_VALUE", cond=lambda p: p.param_id == "FW_AIRSPD_TRIM").param_value == 15.0

    gcs.mav.param_set_send(gcs.target, 1, b"FW_R_LIM", 25.0, m.MAV_PARAM_TYPE_REAL32)
    assert gcs.recv("PARAM_VALUE", cond=lambda p: p.param_id == "FW_R_LIM").param_value == 25.0

    wire = struct.unpack("<f", struct.pack("<i", 2))[0]  # PX4 sends int32 params byte-wise
    gcs.mav.param_set_send(gcs.target, 1, b"GF_ACTION", wire, m.MAV_PARAM_TYPE_INT32)
    pv = gcs.recv("PARAM_VALUE", cond=lambda p: p.param_id == "GF_ACTION")
    assert pv.param_type == m.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", pv.param_value))[0] == 2

    gcs.mav.param_set_send(gcs.target, 1, b"NO_SUCH_PARAM", 1.0, m.MAV_PARAM_TYPE_REAL32)
    assert gcs.recv("STATUSTEXT", cond=lambda s: "NO_SUCH_PARAM" in s.text) is not None


def test_card_commands_are_acked_and_arming_needs_a_simulator_and_a_gcs(gcs):
    ack, _ = command(gcs, m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    ver = gcs.recv("AUTOPILOT_VERSION")
    for cap in (
        m.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
        m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT,
        m.MAV_PROTOCOL_CAPABILITY_MAVLINK2,
        m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
        m.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
        m.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
    ):
        assert ver.capabilities & cap

    ack, texts = command(gcs, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)  # PX4: TEMPORARILY_REJECTED, no text
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED and not any("Arming" in t for t in texts)
    sys_status = gcs.recv("SYS_STATUS")
    assert not sys_status.onboard_control_sensors_health & m.MAV_SYS_STATUS_PREARM_CHECK
    gcs.heartbeat()
    ack, texts = command(gcs, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)  # still no simulator
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED and not any("Arming" in t for t in texts)

    custom = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # PX4's answers to a mode it cannot enter yet (Commander.cpp):
    ack, texts = command(gcs, m.MAV_CMD_DO_SET_MODE, custom, 4, 4)  # no mission
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED
    assert "".join(texts) == "Switching to AUTO_MISSION is currently not available"  # two chunks, as PX4 sends 52
    ack, texts = command(gcs, m.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == m.MAV_RESULT_DENIED and texts == ["Mission start denied! No valid mission"]
    assert upload(gcs, [item(gcs, 0)]).type == m.MAV_MISSION_ACCEPTED
    ack, _ = command(gcs, m.MAV_CMD_DO_SET_MODE, custom, 4, 4)  # no global position, as PX4 without GPS
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED
    ack, _ = command(gcs, m.MAV_CMD_DO_SET_MODE, custom, 8, 0)
    assert ack.result == m.MAV_RESULT_UNSUPPORTED

    assert command(gcs, m.MAV_CMD_DO_CHANGE_SPEED, 0, 14.0)[0].result == m.MAV_RESULT_ACCEPTED
    assert command(gcs, m.MAV_CMD_DO_SET_CAM_TRIGG_DIST, 75.0)[0].result == m.MAV_RESULT_ACCEPTED
    ack, _ = command(gcs, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 100000)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    assert command(gcs, 31000)[0].result == m.MAV_RESULT_UNSUPPORTED


def test_card_garbage_on_the_gcs_port_does_not_stop_the_vehicle(gcs):
    gcs.conn.write(os.urandom(2000))
    gcs.conn.write(b"\xfd\x09\x00\x00" + os.urandom(40))
    gcs.drain()
    gcs.mav.param_request_read_send(gcs.target, 1, b"NAV_ACC_RAD", -1)
    assert gcs.recv("PARAM_VALUE", cond=lambda p: p.param_id == "NAV_ACC_RAD") is not None
    assert gcs.recv("HEARTBEAT", timeout_s=1.5) is not None


def test_card_legacy_set_mode_and_manual_mode_are_refused_without_rc_or_position(gcs):
    gcs.drain()
    gcs.mav.set_mode_send(gcs.target, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1 << 16)  # MANUAL
    text = "Switching to MANUAL is currently not available"
    assert gcs.recv("STATUSTEXT", cond=lambda s: s.text == text) is not None
    ack, _ = command(gcs, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 400.0)
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED  # its text waits a second after the last (PX4's limit)
    hb = gcs.recv("HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert hb.custom_mode >> 24 == 3  # still Hold


def test_card_a_mission_px4_finds_infeasible_is_acknowledged_then_dropped(gcs):
    """PX4's navigator checks a stored mission after the ACK (MissionFeasibility/FeasibilityChecker.cpp): with
    MIS_TKO_LAND_REQ 2 a mission without a landing fails and is dropped (MissionBase::resetMission): the download
    has no items and Mission mode cannot start. The reason goes to the console only, as in PX4."""
    wire = struct.unpack("<f", struct.pack("<i", 2))[0]
    gcs.mav.param_set_send(gcs.target, 1, b"MIS_TKO_LAND_REQ", wire, m.MAV_PARAM_TYPE_INT32)
    assert gcs.recv("PARAM_VALUE", cond=lambda pv: pv.param_id == "MIS_TKO_LAND_REQ") is not None
    items = [item(gcs, 0, m.MAV_CMD_NAV_TAKEOFF), item(gcs, 1), item(gcs, 2)]
    assert upload(gcs, items).type == m.MAV_MISSION_ACCEPTED
    assert download(gcs) == []
    ack, _ = command(gcs, m.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == m.MAV_RESULT_DENIED


def test_card_a_statustext_longer_than_50_bytes_goes_out_in_px4s_chunks():
    """PX4's STATUSTEXT stream (mavlink/streams/STATUSTEXT.hpp) cuts a text into 50-byte chunks of one id."""
    from harness.autopilot.vehicle import statustext_chunks

    text = "Mission rejected: Landing waypoint/pattern required."
    chunks = statustext_chunks(m.MAV_SEVERITY_CRITICAL, text, 7)
    assert [(c.id, c.chunk_seq) for c in chunks] == [(7, 0), (7, 1)]
    decoded = [m.MAVLink(None).decode(bytearray(c.pack(m.MAVLink(None)))) for c in chunks]
    assert "".join(d.text for d in decoded) == text and len(decoded[0].text) == 50
    assert [(c.id, c.chunk_seq) for c in statustext_chunks(m.MAV_SEVERITY_INFO, "Armed", 8)] == [(8, 0)]
