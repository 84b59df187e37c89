"""Protocol cards on the simulator link with raw pymavlink playing the simulator (TCP server on
4560+N): lockstep answers, time echo, the mode/flags bits, and PX4-style behaviour without
ground truth."""

from __future__ import annotations

import math
import socket
import time

import pytest
from pymavlink.dialects.v20 import common as m

from tests.autopilot.sitl import SIM_BASE_PORT, Gcs, start_autopilot, stop_process

LAT, LON, ALT_MM = 504320000, 138070000, 300000


@pytest.fixture
def sim_server(instance):
    srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", SIM_BASE_PORT + instance))
    srv.listen(1)
    srv.settimeout(10.0)
    proc = start_autopilot(instance)
    conn, _ = srv.accept()
    conn.settimeout(5.0)
    yield conn
    conn.close()
    srv.close()
    stop_process(proc)


class SimSide:
    def __init__(self, conn: socket.socket) -> None:
        self.conn = conn
        self.tx = m.MAVLink(None, srcSystem=1, srcComponent=200)
        self.rx = m.MAVLink(None)
        self.pending: list = []

    def send_step(self, t_us: int, with_state: bool = True) -> None:
        data = self.tx.hil_sensor_encode(
            t_us,
            0.0,
            0.0,
            -9.81,
            0.001,
            -0.001,
            0.0,
            0.2,
            0.0,
            0.4,
            978.0,
            0.0,
            300.0,
            15.0,
            (1 << 13) - 1,
            0,
        ).pack(self.tx)
        if with_state:
            q = [math.cos(math.radians(34)), 0.0, 0.0, math.sin(math.radians(34))]  # yaw 68 deg
            data += self.tx.hil_state_quaternion_encode(
                t_us, q, 0.0, 0.0, 0.0, LAT, LON, ALT_MM, 0, 0, 0, 0, 0, 0, 0, -1000
            ).pack(self.tx)
        self.conn.sendall(data)

    def controls(self):
        while not self.pending:
            chunk = self.conn.recv(4096)
            assert chunk, "autopilot closed the simulator link"
            self.pending += [
                x for x in self.rx.parse_buffer(chunk) or [] if x.get_type() == "HIL_ACTUATOR_CONTROLS"
            ]
        return self.pending.pop(0)


def test_card_every_hil_sensor_gets_exactly_one_actuator_message_with_its_time(sim_server):
    sim = SimSide(sim_server)
    for k in range(1, 201):
        t_us = k * 20_000
        sim.send_step(t_us)
        ctl = sim.controls()
        assert ctl.time_usec == t_us
        assert ctl.mode == m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED  # disarmed: no SAFETY_ARMED bit
        assert ctl.flags & 1  # lockstep
        assert list(ctl.controls) == [0.0] * 16  # disarmed: neutral surfaces, motor off
    sim_server.settimeout(0.3)
    with pytest.raises(TimeoutError):
        sim.controls()  # no extra answers


def test_card_without_ground_truth_it_still_answers_in_lockstep(sim_server):
    sim = SimSide(sim_server)
    for k in range(1, 51):
        sim.send_step(k * 4000, with_state=False)  # 250 Hz, HIL_SENSOR only
        assert sim.controls().time_usec == k * 4000


def test_card_with_the_simulator_stepping_the_vehicle_is_armable_and_telemetry_runs_on_sim_time(
    instance, sim_server
):
    sim = SimSide(sim_server)
    gcs = Gcs(instance)
    try:
        assert gcs.wait_heartbeat(10.0), "no HEARTBEAT from the autopilot"
        t_us = 0
        deadline = time.monotonic() + 10.0
        status = None
        while time.monotonic() < deadline:
            gcs.heartbeat()
            for _ in range(50):
                t_us += 20_000
                sim.send_step(t_us)
                sim.controls()
            status = gcs.recv("SYS_STATUS", timeout_s=0.2)
            if status is not None and status.onboard_control_sensors_health & m.MAV_SYS_STATUS_PREARM_CHECK:
                break
        assert status is not None and status.onboard_control_sensors_health & m.MAV_SYS_STATUS_PREARM_CHECK
        wall0 = time.monotonic()
        for _ in range(250):  # 5 s of sim time (few enough datagrams for the test's receive buffer)
            t_us += 20_000
            sim.send_step(t_us)
            sim.controls()
        wall_s = time.monotonic() - wall0
        times = []
        while (pos := gcs.recv("GLOBAL_POSITION_INT", timeout_s=0.3)) is not None:
            times.append(pos.time_boot_ms)
            assert (pos.lat, pos.lon) == (LAT, LON)
        assert wall_s < 5.0 and abs(max(times) - t_us / 1000) < 300  # stamped with the sim clock
        last_5_s = [t for t in times if t > t_us / 1000 - 5000]
        assert 23 <= len(last_5_s) <= 27  # GLOBAL_POSITION_INT at 5 Hz of sim time
    finally:
        gcs.close()


def test_card_garbage_on_the_simulator_link_is_skipped_and_the_next_step_answered(sim_server):
    sim = SimSide(sim_server)
    sim.send_step(20_000)
    assert sim.controls().time_usec == 20_000
    sim_server.sendall(b"\x00\x01garbage\xfd\x02")  # junk, and a truncated frame header
    sim.send_step(40_000)
    assert sim.controls().time_usec == 40_000
    sim.send_step(60_000)
    assert sim.controls().time_usec == 60_000


def test_card_the_autopilot_reconnects_when_the_simulator_comes_back(instance):
    proc = start_autopilot(instance)
    try:
        for round_ in range(2):
            srv = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
            srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            srv.bind(("127.0.0.1", SIM_BASE_PORT + instance))
            srv.listen(1)
            srv.settimeout(10.0)
            conn, _ = srv.accept()
            conn.settimeout(5.0)
            sim = SimSide(conn)
            for k in range(1, 11):
                sim.send_step((round_ * 100 + k) * 20_000)
                assert sim.controls().time_usec == (round_ * 100 + k) * 20_000
            conn.close()
            srv.close()
        assert proc.poll() is None
    finally:
        stop_process(proc)


def test_card_sigterm_and_sigint_stop_the_autopilot_cleanly(instance):
    for sig in (15, 2):
        proc = start_autopilot(instance)
        try:
            gcs = Gcs(instance)
            assert gcs.wait_heartbeat(10.0), "no HEARTBEAT from the autopilot"
            gcs.close()
            proc.send_signal(sig)
            out, _ = proc.communicate(timeout=5.0)
            assert proc.returncode == 0 and "stopped after" in out
        finally:
            stop_process(proc)
