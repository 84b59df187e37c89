"""`harness sitl` as a user runs it: a PX4 fixed-wing appears on MAVSDK's port, becomes armable on
the simulator's sensors, and Ctrl-C stops both processes."""

import asyncio
import signal
import subprocess
import sys
import time

from harness.flight.gcs import ground_station
from tests.autopilot.sitl import GCS_BASE_PORT, free_instance, stop_process


def _autopilot_running(instance: int) -> bool:
    found = subprocess.run(["pgrep", "-f", f"harness.autopilot --instance {instance} "], capture_output=True)
    return found.returncode == 0


async def test_card_harness_sitl_serves_mavsdk_and_stops_cleanly_on_ctrl_c():
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync

    instance = free_instance()
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli", "sitl", "--instance", str(instance),
                             "--speed-factor", "4"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 30.0) as system:
            assert (await system.autopilot_type()).name == "PX4"
            assert (await system.vehicle_type()).name == "FIXED_WING"
            telemetry = TelemetryAsync(system)
            deadline = time.monotonic() + 30.0
            while not (await telemetry.health()).is_armable:
                assert time.monotonic() < deadline, "never armable on the simulator's sensors"
                await asyncio.sleep(0.2)
        assert _autopilot_running(instance)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        assert proc.returncode == 0, err
        assert f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}" in out and "SITL stopped." in out
        assert not _autopilot_running(instance)
    finally:
        stop_process(proc)


async def test_card_a_users_mavsdk_script_arms_starts_and_finishes_a_mission_at_speed_factor_max(tmp_path):
    """The ordinary PX4 SITL script — wait until armable, arm, start the mission, wait for it to finish — written
    with wall-clock waits as a user writes it, against `harness sitl --speed-factor max --rerun-save`: the
    vehicle must not disarm between arm and start (it did in 4 of 6 runs before the landed-state fix), the box
    mission (takeoff, four 400 m legs) must be reported finished, and the session's .rrd, written while it flew,
    must hold the flown box and the arming on the sim-time timeline."""
    import math

    from mavsdk.asyncio.plugins.action.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry.telemetry import TelemetryAsync
    from mavsdk.plugins.mission_raw import MissionItem

    from planner.geodesy import THESIS_AIRFIELD

    def item(seq: int, command: int, east: float, north: float, p1: float = 0.0) -> MissionItem:
        lat, lon, _ = THESIS_AIRFIELD.point_to_geodetic(east, north, 0.0)
        return MissionItem(seq, 6, command, int(seq == 0), 1, p1, 0, 0, math.nan, round(float(lat) * 1e7),
                           round(float(lon) * 1e7), 60.0, 0)

    heading = math.radians(68.0)
    box = [(300 * math.sin(heading) + de, 300 * math.cos(heading) + dn)
           for de, dn in ((0, 0), (400, 0), (400, 400), (0, 400), (0, 0))]
    items = [item(0, 22, *box[0], p1=15.0)] + [item(k + 1, 16, e, n) for k, (e, n) in enumerate(box[1:])]
    instance = free_instance()
    rrd = tmp_path / "session.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "harness.cli", "sitl", "--instance", str(instance),
                             "--speed-factor", "max", "--rerun-save", str(rrd)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        async with ground_station(f"udpin://0.0.0.0:{GCS_BASE_PORT + instance}", 30.0) as system:
            tel, act, mission = TelemetryAsync(system), ActionAsync(system), MissionRawAsync(system)
            await mission.upload_mission(items)
            deadline = time.monotonic() + 60.0
            while not (await tel.health()).is_armable:
                assert time.monotonic() < deadline, "never armable"
                await asyncio.sleep(0.2)
            await act.arm()
            deadline = time.monotonic() + 5.0
            while not await tel.armed():  # MAVSDK learns it from the next HEARTBEAT, as with PX4
                assert time.monotonic() < deadline, "arming acknowledged but never reported armed"
                await asyncio.sleep(0.1)
            await mission.start_mission()
            deadline = time.monotonic() + 240.0
            while not await mission.is_mission_finished():
                assert await tel.armed(), "disarmed before the mission finished"
                assert time.monotonic() < deadline, "mission not finished within 240 wall seconds"
                await asyncio.sleep(0.5)
            position = await tel.position()
            assert position.relative_altitude_m > 40.0, "finished, but not flying at the mission's altitude"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
    finally:
        stop_process(proc)
    _assert_session_recorded(rrd, f"/sitl-{instance}", [(e, n) for e, n in box])


def _assert_session_recorded(path, root: str, box_en: list[tuple[float, float]]) -> None:
    """The live recording of a SITL session: the aircraft over sim time, the flown track in 3D (no plan, so no
    cross-track error), the series, and the simulator's events."""
    import numpy as np

    from tests.replay.test_replay import Rrd

    rec = Rrd(path)
    for entity in ("map/aircraft", "world/aircraft", "plots/speed/airspeed", "plots/attitude/bank", "events"):
        assert f"{root}/{entity}" in rec.entities, entity
    assert not any("xte" in e or "planned_path" in e for e in rec.entities), "a session has no plan to match"
    assert any(e.startswith(f"{root}/world/track/live/") for e in rec.entities)
    t = rec.times_s(f"{root}/world/aircraft")
    assert len(t) > 1000 and np.all(np.diff(t) > 0), "the aircraft's pose on one increasing sim-time axis"
    origins = np.array(rec.values(f"{root}/world/aircraft", "Arrows3D:origins")).reshape(-1, 3)
    assert origins[:, 2].max() > 40.0, "the climb to the mission's 60 m is in the recording"
    for east, north in box_en[1:4]:  # each corner of the box was flown past (within a turn radius)
        assert np.hypot(origins[:, 0] - east, origins[:, 1] - north).min() < 150.0, (east, north)
    texts = [text for row in rec.values(f"{root}/events", "TextLog:text") for text in row]
    assert any(text.startswith("armed:") for text in texts), texts
