"""Flight log: channel set and schemas, monotonic sim-time stamps, counts vs duration × rate, crash safety."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import MCAP0_MAGIC, Writer

from harness.log import CHANNELS, FlightLogWriter, Telemetry, read_log
from harness.log.writer import DECIMATION, quat_frd_ned_to_flu_enu
from harness.mission import Home, build_mission, default_fence
from harness.score import score_log
from planner.errors import InputError
from tests.handmade_plans import two_strip_plan
from tests.synthetic_truth import truth_samples

RATE_HZ = 250
DURATION_S = 20.0
REPO = Path(__file__).resolve().parents[2]


def straight_track(duration_s: float = DURATION_S, rate_hz: int = RATE_HZ):
    t = np.arange(round(duration_s * rate_hz)) / rate_hz
    enu = np.column_stack([15.0 * t, np.full_like(t, 37.5), np.full_like(t, 100.0)])
    return t, enu


@pytest.fixture(scope="module")
def flight_log(tmp_path_factory):
    plan = two_strip_plan()
    fence = default_fence(plan)
    mission = build_mission(plan, Home(plan.end.x, plan.end.y, plan.end.heading), fence)
    path = tmp_path_factory.mktemp("log") / "flight.mcap"
    t, enu = straight_track()
    with FlightLogWriter(path) as log:
        log.write_plan(0.0, plan, mission, fence)
        log.write_wind(0.0, (0.0, -5.0, 0.0), {"speed_m_s": 5.0, "from_deg": 90.0})
        log.write_event(0.0, "mode", "AUTO.MISSION", mode="AUTO.MISSION")
        for i, sample in enumerate(truth_samples(plan.origin, t, enu)):
            log.write_truth(sample)
            if i % 25 == 0:
                log.write_telemetry(sample.state.time_s, Telemetry(lat_deg=sample.state.lat_deg, flight_mode="MISSION",
                                                                   mission_current=3, mission_total=10))
        log.write_event(t[-1], "item_reached", "item 9 reached", seq=9)
        log.write_score(t[-1], {"completed": True})
    return plan, mission, fence, read_log(path)


def test_log_has_every_channel_with_foxglove_schemas_where_they_exist(flight_log):
    *_, log = flight_log
    assert set(log.channels) == set(CHANNELS)
    assert log.channels["/sim/location"] == "foxglove.LocationFix"
    assert log.channels["/sim/pose"] == "foxglove.PoseInFrame"
    assert log.channels["/plan/path"] == "foxglove.GeoJSON" and log.channels["/plan/fence"] == "foxglove.GeoJSON"
    assert log.channels["/events"] == "foxglove.Log"
    assert log.channels["/sim/truth"] == "coverage_harness.Truth"
    fix = log.messages["/sim/location"][0]
    assert set(fix) >= {"timestamp", "frame_id", "latitude", "longitude", "altitude", "position_covariance",
                        "position_covariance_type"}
    assert set(log.messages["/sim/pose"][0]["pose"]) == {"position", "orientation"}
    assert not log.truncated


def test_log_times_are_sim_time_and_monotonic(flight_log):
    *_, log = flight_log
    assert np.all(np.diff(log.log_times_ns) >= 0)
    assert log.log_times_ns[-1] == round((DURATION_S - 1 / RATE_HZ) * 1e9)
    assert np.allclose(log.truth.t_s, np.arange(len(log.truth)) / RATE_HZ)


def test_message_counts_match_duration_times_rate(flight_log):
    *_, log = flight_log
    n = round(DURATION_S * RATE_HZ)
    assert log.count("/sim/truth") == n
    assert log.count("/sim/location") == log.count("/sim/pose") == math.ceil(n / DECIMATION)
    assert log.count("/sim/wind") == math.ceil(n / DECIMATION) + 1
    assert log.count("/gcs/telemetry") == math.ceil(n / 25)
    assert log.count("/events") == 2 and log.count("/score") == 1


def test_plan_mission_and_fence_come_back_from_the_log(flight_log):
    plan, mission, fence, log = flight_log
    back = log.plan
    assert back.total_length_m == pytest.approx(plan.total_length_m)
    assert back.segments == plan.segments
    assert log.mission == mission and log.mission.roles == mission.roles
    assert np.allclose(log.fence.polygon_enu, fence.polygon_enu, atol=0.01)
    assert log.fence.max_altitude_m == fence.max_altitude_m
    assert log.score == {"completed": True}
    assert log.events[1]["name"] == "item_reached" and log.events[1]["data"] == {"seq": 9}
    assert score_log(log).mission_items_reached == 1


def test_truth_track_arrays_are_typed_and_shaped(flight_log):
    *_, log = flight_log
    tr = log.truth
    n = len(tr)
    assert tr.enu_m.shape == (n, 3) and tr.quat_wxyz.shape == (n, 4)
    assert tr.enu_m[-1, 0] == pytest.approx(15.0 * (DURATION_S - 1 / RATE_HZ))
    assert tr.energy_used_j[-1] == pytest.approx(60.0 * tr.t_s[-1])
    assert np.allclose(tr.heading_rad, math.pi / 2)


def test_truth_positions_are_about_the_plan_origin_even_when_the_simulator_home_is_elsewhere(tmp_path):
    plan = two_strip_plan()
    t, enu = straight_track(duration_s=1.0)
    path = tmp_path / "home.mcap"
    with FlightLogWriter(path) as log:
        log.write_plan(0.0, plan)
        for s in truth_samples(plan.origin, t, enu, home_enu_m=(120.0, -80.0, 0.0)):
            log.write_truth(s)
    back = read_log(path)
    assert np.allclose(back.truth.enu_m, enu, atol=1e-6)
    assert back.messages["/sim/truth"][0]["enu_home_m"] == pytest.approx([-120.0, 80.0 + 37.5, 100.0])


def test_a_finished_log_also_reads_through_mcap_summary(flight_log):
    *_, log = flight_log
    with open(log.path, "rb") as f:
        reader = make_reader(f)
        stats = reader.get_summary().statistics
        assert stats.message_count == len(log.log_times_ns)
        assert sum(1 for _ in reader.iter_messages(topics=["/sim/truth"])) == log.count("/sim/truth")


def test_events_of_unknown_kinds_are_refused(tmp_path):
    with FlightLogWriter(tmp_path / "e.mcap") as log, pytest.raises(ValueError, match="unknown event kind"):
        log.write_event(0.0, "itemreached", "typo")


def test_pose_quaternion_is_flu_in_enu():
    # nose north (heading 0), wings level: FLU x (forward) points ENU north → a +90° yaw about ENU z
    x, y, z, w = quat_frd_ned_to_flu_enu((1.0, 0.0, 0.0, 0.0))
    assert (x, y) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert math.remainder(2 * math.atan2(z, w), 2 * math.pi) == pytest.approx(math.pi / 2)


def test_pose_quaternion_is_scipys_composition_of_the_frame_changes():
    """The written-out product against scipy's Rotation: NED→ENU ∘ attitude ∘ FLU→FRD, the same quaternion (sign
    included) for any attitude, unnormalised inputs too."""
    from scipy.spatial.transform import Rotation

    ned_to_enu = Rotation.from_matrix([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    flu_to_frd = Rotation.from_matrix(np.diag([1.0, -1.0, -1.0]))
    for w, x, y, z in np.random.default_rng(7).normal(size=(500, 4)):
        expected = (ned_to_enu * Rotation.from_quat([x, y, z, w]) * flu_to_frd).as_quat()
        assert quat_frd_ned_to_flu_enu((w, x, y, z)) == pytest.approx(tuple(expected), abs=1e-12)


WRITER = """
import sys
sys.path.insert(0, {repo!r})
import numpy as np
from tests.handmade_plans import two_strip_plan
from tests.synthetic_truth import truth_samples
from harness.log import FlightLogWriter
plan = two_strip_plan()
t = np.arange(250 * 600) / 250.0
enu = np.column_stack([15.0 * t, np.zeros_like(t), np.full_like(t, 100.0)])
log = FlightLogWriter({path!r})
log.write_plan(0.0, plan)
for i, s in enumerate(truth_samples(plan.origin, t, enu)):
    log.write_truth(s)
    if i == 20000:
        print("ready", flush=True)
"""


def test_a_writer_killed_mid_flight_leaves_a_readable_log(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen([sys.executable, "-c", WRITER.format(repo=str(REPO), path=str(path))],
                            stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        deadline = time.monotonic() + 120
        line = proc.stdout.readline()
        assert line.strip() == "ready" and time.monotonic() < deadline
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)
    log = read_log(path)
    print(f"killed writer: {log.count('/sim/truth')} truth samples recovered, {path.stat().st_size} bytes")
    assert log.truncated
    assert log.plan is not None and len(log.plan.segments) == 2
    n = log.count("/sim/truth")
    assert 20000 - 32 * 1024 // 300 <= n < 250 * 600   # all but (at most) the last unfinished chunk
    assert np.allclose(log.truth.t_s, np.arange(n) / 250.0)
    assert np.all(np.diff(log.log_times_ns) >= 0)
    score = score_log(log)  # a cut-off log still scores: here it never reached the start pose
    assert not score.completed and score.notes
    with open(path, "rb") as f, pytest.raises(Exception):  # noqa: B017 — the summary-based reader cannot
        list(make_reader(f).iter_messages())


def test_reading_a_non_log_is_an_input_error(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_text(json.dumps({"not": "mcap"}))
    with pytest.raises(InputError, match="not a readable MCAP log"):
        read_log(bad)
    with pytest.raises(InputError, match="no such log"):
        read_log(tmp_path / "missing.mcap")
    for tail in (b"", b"\x00" * 64, bytes(range(256)) * 4):  # the magic, then nothing a record could be
        bad.write_bytes(MCAP0_MAGIC + tail)
        with pytest.raises(InputError, match="not a readable MCAP log"):
            read_log(bad)


def test_a_log_with_a_nan_literal_still_reads(tmp_path):
    """Logs written before the writer used orjson hold NaN as a JSON literal, which orjson refuses."""
    path = tmp_path / "old.mcap"
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        channel = w.register_channel("/events", "json", w.register_schema("event", "jsonschema", b"{}"))
        w.add_message(channel, log_time=5, data=b'{"t": NaN, "name": "x"}', publish_time=5)
        w.finish()
    log = read_log(path)
    assert not log.truncated and math.isnan(log.messages["/events"][0]["t"])
