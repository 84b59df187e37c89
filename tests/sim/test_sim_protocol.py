"""Flight-test cards for the simulator side of PX4's simulator protocol, with a raw pymavlink
autopilot on TCP 4560+N (real JSBSim, real sockets, no mocks)."""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from harness.mavwire import FramePacker, FrameReader
from harness.sim.actuators import surfaces_from_controls
from harness.sim.server import BASE_PORT, SimulatorTimeout


def test_autopilot_connects_to_4560_plus_instance_and_gets_hil_sensor_id0_with_rising_sim_time(
        make_sim, autopilot_for, instance):
    sim = make_sim()
    assert sim.port == BASE_PORT + instance
    ap = autopilot_for(sim)
    msgs = ap.fly_steps(50)
    sensors = [m for m in msgs if m.get_type() == "HIL_SENSOR"]
    assert len(sensors) == 50
    assert all(m.id == 0 for m in sensors)
    assert all(m.fields_updated == 0x1FFF for m in sensors)
    times = [m.time_usec for m in sensors]
    steps = {b - a for a, b in itertools.pairwise(times)}
    assert steps == {4000}, "one HIL_SENSOR per 4 ms of sim time at the default 250 Hz"
    s = sensors[-1]
    assert s.zacc == pytest.approx(-9.81, abs=0.3), "at rest on the gear the accelerometer reads -1 g"
    assert 950 < s.abs_pressure < 1000, "hPa at 300 m AMSL"
    assert s.diff_pressure == pytest.approx(0.0, abs=0.05), "no airspeed on the ground (hPa)"
    assert 0.15 < math.hypot(s.xmag, s.ymag, s.zmag) < 0.65, "earth field in gauss"
    types = [m.get_type() for m in msgs]
    assert types.count("HIL_STATE_QUATERNION") == 49, "one truth message follows each HIL_SENSOR"
    assert types[types.index("HIL_SENSOR", 1) - 1] == "HIL_STATE_QUATERNION"


def test_hil_gps_arrives_at_10_hz_of_sim_time_with_px4_units(make_sim, autopilot_for):
    sim = make_sim()
    ap = autopilot_for(sim)
    msgs = ap.fly_steps(500)  # 2 s of sim time
    gps = [m for m in msgs if m.get_type() == "HIL_GPS"]
    assert len(gps) in (20, 21)
    gaps = {b.time_usec - a.time_usec for a, b in itertools.pairwise(gps)}
    assert gaps == {100_000}
    g = gps[-1]
    assert g.fix_type == 3 and g.satellites_visible >= 6 and g.id == 0
    assert g.lat == pytest.approx(50.432e7, abs=200) and g.lon == pytest.approx(13.807e7, abs=300)
    assert g.alt == pytest.approx(300_150, abs=3_000), "mm AMSL"
    assert g.eph == 100 and g.epv == 150, "cm"
    assert g.cog == 65535, "course unknown when standing still"


def test_sensor_noise_makes_consecutive_samples_differ(make_sim, autopilot_for):
    sim = make_sim()
    ap = autopilot_for(sim)
    sensors = [m for m in ap.fly_steps(20) if m.get_type() == "HIL_SENSOR"]
    for field in ("xacc", "yacc", "zacc", "xgyro", "ygyro", "zgyro", "xmag", "ymag", "zmag",
                  "abs_pressure", "diff_pressure", "temperature"):
        values = [getattr(m, field) for m in sensors]
        assert all(a != b for a, b in itertools.pairwise(values)), f"{field} repeats"


def test_simulator_does_not_advance_until_actuator_controls_arrive(make_sim, autopilot_for):
    sim = make_sim()
    ap = autopilot_for(sim)
    ap.fly_steps(3)  # the first answer puts the link into lockstep
    assert sim.wait_for_event("lockstep", 2.0) is not None
    # Sensors sent while free-running before lockstep may still be in flight and we answered
    # some of them; read until the simulator goes quiet: it then waits for us.
    last = None
    while (m := ap.recv_type("HIL_SENSOR", wall_timeout_s=0.5)) is not None:
        last = m
    assert last is not None
    t_before = sim.sim_time_s
    assert ap.recv_type("HIL_SENSOR", wall_timeout_s=0.5) is None, "no new step without controls"
    assert sim.sim_time_s == t_before
    first = last
    ap.send_controls(time_usec=first.time_usec)
    nxt = ap.recv_type("HIL_SENSOR", wall_timeout_s=2.0)
    assert nxt is not None and nxt.time_usec == first.time_usec + 4000
    assert sim.lockstep


def test_silent_autopilot_is_reported_as_a_timeout_not_a_hang(make_sim, autopilot_for):
    sim = make_sim(first_controls_timeout_s=0.5)
    ap = autopilot_for(sim)
    assert ap.recv_type("HIL_SENSOR") is not None, "sensors stream before the autopilot answers"
    ev = sim.wait_for_event("timeout", wall_guard_s=5.0)
    assert ev is not None and "HIL_ACTUATOR_CONTROLS" in ev.message
    assert isinstance(sim.error, SimulatorTimeout)
    time.sleep(0.1)
    assert not sim.running


def test_autopilot_that_stops_answering_in_lockstep_is_reported(make_sim, autopilot_for):
    sim = make_sim(controls_timeout_s=0.3)
    ap = autopilot_for(sim)
    ap.fly_steps(10)
    ev = sim.wait_for_event("timeout", wall_guard_s=5.0)
    assert ev is not None
    assert "within 0.3 s" in ev.message and "sim time" in ev.message
    assert isinstance(sim.error, SimulatorTimeout)


def test_a_second_simulator_on_a_taken_port_is_refused_cleanly(make_sim, instance):
    make_sim()
    from harness.sim.server import SimConfig, Simulator
    from planner.errors import InputError

    with pytest.raises(InputError, match=f"instance {instance}"):
        Simulator(SimConfig(instance=instance)).start()


@pytest.mark.parametrize(("message", "fields"), [
    (mavlink2.MAVLink_hil_sensor_message, lambda r: [int(r.integers(2**40)), *r.normal(0, 5, 13), 8191, 0]),
    (mavlink2.MAVLink_hil_gps_message, lambda r: [int(r.integers(2**40)), 3, *r.integers(-2**31, 2**31, 3),
                                                  *r.integers(0, 2**16, 3), *r.integers(-2**15, 2**15, 3),
                                                  int(r.integers(0, 36000)), 12, 0, 0]),
    (mavlink2.MAVLink_hil_state_quaternion_message, lambda r: [
        int(r.integers(2**40)), list(r.normal(0, 1, 4)), *r.normal(0, 1, 3), *r.integers(-2**31, 2**31, 3),
        *r.integers(-2**15, 2**15, 3), *r.integers(0, 2**16, 2), *r.integers(-2**15, 2**15, 3)]),
    (mavlink2.MAVLink_hil_actuator_controls_message, lambda r: [int(r.integers(2**40)), list(r.uniform(-1, 1, 16)),
                                                                int(r.choice([1, 129])), 1]),
], ids=["HIL_SENSOR", "HIL_GPS", "HIL_STATE_QUATERNION", "HIL_ACTUATOR_CONTROLS"])
def test_the_links_frames_are_byte_for_byte_pymavlinks(message, fields):
    """The per-step messages of both sides are packed by harness.mavwire: the same bytes as pymavlink's pack, for
    random field values, zeros (the payload's trailing zero bytes are cut) and another sender's sequence number."""
    rng = np.random.default_rng(7)
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=200)
    packer = FramePacker(message, mav)
    for k in range(200):
        values = fields(rng)
        if k % 10 == 0:
            values = [[0.0] * len(v) if isinstance(v, list) else type(v)(0) for v in values]
        mav.seq = k % 256
        values = [[float(x) for x in v] if isinstance(v, list) else v.item() if hasattr(v, "item") else v
                  for v in values]
        assert packer.pack(*values) == message(*values).pack(mav), (k, values)


def test_the_simulator_reads_the_answers_as_pymavlink_does_from_a_stream_cut_anywhere():
    """HIL_ACTUATOR_CONTROLS in MAVLink 2 (also signed) and 1, among a HEARTBEAT, junk bytes, a frame with a bad CRC
    and a zeroed one (payload cut to one byte), arriving in pieces split at random: the reader gives exactly the
    frames pymavlink's robust parser accepts, with its values."""
    rng = np.random.default_rng(11)
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    frames = []
    for k in range(120):
        controls = [0.0] * 16 if k % 17 == 0 else [float(np.float32(x)) for x in rng.uniform(-1, 1, 16)]
        msg = mavlink2.MAVLink_hil_actuator_controls_message(int(rng.integers(2**40)), controls, 129, 1)
        frame = bytearray(msg.pack(mav, force_mavlink1=k % 9 == 4))
        if k % 11 == 3:
            frame[-1] ^= 0xFF  # bad CRC: dropped by both
        if k % 13 == 5:
            frame[2] |= 1  # a signed frame: 13 signature bytes after the CRC (the CRC does not cover the flags)
            frame[-2:] = mavlink2.x25crc(bytes(frame[1:-2]) + bytes([msg.crc_extra])).crc.to_bytes(2, "little")
            frame += bytes(13)
        frames.append(bytes(frame))
        if k % 7 == 0:
            frames.append(mavlink2.MAVLink_heartbeat_message(1, 12, 0, 0, 0, 3).pack(mav))
        if k % 10 == 6:
            frames.append(bytes(rng.integers(0, 256, 7, dtype=np.uint8)).replace(b"\xfd", b"").replace(b"\xfe", b""))
    stream = b"".join(frames)
    parser = mavlink2.MAVLink(None)
    parser.robust_parsing = True
    expected = [(m.time_usec, tuple(m.controls), m.mode, m.flags) for m in parser.parse_buffer(stream) or ()
                if m.get_msgId() == mavlink2.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS]
    reader = FrameReader(mavlink2.MAVLink_hil_actuator_controls_message)
    cuts = sorted(rng.integers(0, len(stream), 300).tolist())
    got = [f for a, b in itertools.pairwise([0, *cuts, len(stream)]) for f in reader.feed(stream[a:b])]
    assert len(expected) > 100 and got == expected


def test_actuator_map_follows_px4_rascal_indices_and_bridge_signs():
    controls = [0.0] * 16
    controls[2], controls[4], controls[5], controls[7] = 0.2, 0.7, -0.5, 0.3
    cmd = surfaces_from_controls(controls, mode=1 | 128)
    assert (cmd.rudder, cmd.throttle, cmd.aileron, cmd.elevator) == (-0.2, 0.7, 0.5, -0.3)
    assert cmd.armed
    disarmed = surfaces_from_controls(controls, mode=1)
    assert disarmed.throttle == 0.0 and not disarmed.armed
    controls[4] = 1.7
    assert surfaces_from_controls(controls, mode=129).throttle == 1.0


def test_disarmed_aircraft_stays_on_its_gear_and_armed_full_throttle_rolls_it_forward(
        make_sim, autopilot_for):
    sim = make_sim()
    ap = autopilot_for(sim)
    full = [0.0] * 16
    full[4] = 1.0
    ap.fly_steps(250, full, mode=1)  # 1 s disarmed: the ESC ignores the throttle
    assert sim.state.ground_speed_m_s < 0.05 and sim.state.on_ground
    ap.fly_steps(500, full, mode=1 | 128)  # 2 s armed at full throttle
    assert sim.wait_for_event("armed", 1.0) is not None
    assert sim.state.ground_speed_m_s > 4.0
    heading = math.degrees(math.atan2(sim.state.vel_ned_m_s[1], sim.state.vel_ned_m_s[0])) % 360
    assert heading == pytest.approx(68.0, abs=3.0), "rolls along the initial heading"


def test_aileron_index_5_negative_rolls_the_flying_maja_right(make_sim, autopilot_for):
    sim = make_sim(start_alt_agl_m=100.0, start_airspeed_m_s=15.0)
    ap = autopilot_for(sim)
    controls = [0.0] * 16
    controls[4], controls[5] = 0.2, -0.3  # PX4 left-aileron output for a right roll
    ap.fly_steps(125, controls, mode=129)
    assert sim.state.roll_rad > math.radians(10)


def test_truth_stream_delivers_every_exchange_to_subscribers(make_sim, autopilot_for):
    sim = make_sim(exchange_rate_hz=50)
    q = sim.truth_queue()
    ap = autopilot_for(sim)
    msgs = ap.fly_steps(100)
    times = [m.time_usec for m in msgs if m.get_type() == "HIL_SENSOR"]
    assert {b - a for a, b in itertools.pairwise(times)} == {20_000}, "50 Hz exchange"
    assert sim.wait_for_sim_time(sim.sim_time_s)
    samples = []
    while not q.empty():
        samples.append(q.get_nowait())
    assert len(samples) >= 99
    t = [s.state.time_s for s in samples]
    assert all(b - a == pytest.approx(0.02) for a, b in itertools.pairwise(t))
    assert samples[-1].enu_m[2] == pytest.approx(0.16, abs=0.05), "CG height above home on the gear"


def test_every_step_is_logged_up_to_the_last_one_before_the_stop(make_sim, autopilot_for):
    """The simulator logs a step while the autopilot computes its answer (after the step's HIL_SENSOR is sent):
    a sim-time waiter still finds the step's sample logged, and the step before a stop is not lost."""
    sim = make_sim(exchange_rate_hz=50)
    logged = []
    sim.subscribe(logged.append)
    ap = autopilot_for(sim)
    ap.fly_steps(50)
    assert sim.wait_for_sim_time(1.5)
    assert logged[-1].state.time_s >= 1.5 - 1e-9
    ap.fly_steps(10)
    sim.stop()
    assert logged[-1].state.time_s == sim.sim_time_s
    t = [s.state.time_s for s in logged]
    assert all(b - a == pytest.approx(0.02) for a, b in itertools.pairwise(t)), "one sample a step, none twice"


def test_speed_factor_paces_sim_time_against_wall_time(make_sim, autopilot_for):
    sim = make_sim(exchange_rate_hz=50, speed_factor=4.0)
    ap = autopilot_for(sim)
    ap.fly_steps(5)
    t0_sim, t0_wall = sim.sim_time_s, time.monotonic()
    ap.fly_steps(200)  # 4 s of sim time
    wall = time.monotonic() - t0_wall
    sim_s = sim.sim_time_s - t0_sim
    assert sim_s == pytest.approx(4.0, abs=0.1)
    assert 0.9 < wall < 1.6, f"4 s of sim at 4x should take about 1 s of wall time, took {wall:.2f} s"


def test_no_autopilot_connecting_is_reported_as_a_timeout(make_sim):
    sim = make_sim(accept_timeout_s=0.3)
    ev = sim.wait_for_event("timeout", wall_guard_s=5.0)
    assert ev is not None and "no autopilot connected" in ev.message
    assert isinstance(sim.error, SimulatorTimeout)


def test_with_lockstep_from_start_even_the_first_hil_sensor_waits_for_its_answer(make_sim, autopilot_for):
    sim = make_sim(lockstep_from_start=True)
    ap = autopilot_for(sim)
    first = ap.recv_type("HIL_SENSOR")
    assert first is not None
    assert ap.recv_type("HIL_SENSOR", wall_timeout_s=0.5) is None, "no boot stream: the clock waits from step one"
    assert sim.wait_for_event("lockstep", wall_guard_s=0.1) is None, "lockstep is announced with the first answer"
    ap.send_controls(time_usec=first.time_usec)
    nxt = ap.recv_type("HIL_SENSOR", wall_timeout_s=2.0)
    assert nxt is not None and nxt.time_usec == first.time_usec + 4000
    assert sim.wait_for_event("lockstep", wall_guard_s=2.0) is not None


class Responder:
    """Answers every HIL_SENSOR at once on its own thread and records their sim times (µs)."""

    def __init__(self, ap) -> None:
        import threading

        self.ap, self.times, self._stop = ap, [], threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            m = self.ap.recv(wall_timeout_s=0.05)
            if m is not None and m.get_type() == "HIL_SENSOR":
                self.times.append(m.time_usec)
                self.ap.send_controls(time_usec=m.time_usec)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)


def test_a_held_clock_stops_before_the_step_of_its_hold_time_and_runs_on_when_moved(make_sim, autopilot_for):
    sim = make_sim(lockstep_from_start=True)
    sim.hold_at(1.2)
    responder = Responder(autopilot_for(sim))
    try:
        assert sim.advance_to(1.2, stall_guard_s=10.0)
        assert sim.held_at == pytest.approx(1.2)
        assert responder.times[-1] == 1_196_000, "the autopilot answered every step before the hold, not the next"
        count = len(responder.times)
        time.sleep(0.3)
        assert len(responder.times) == count and sim.sim_time_s == pytest.approx(1.2), "held: no step"
        assert sim.advance_to(1.5, stall_guard_s=10.0)
        assert responder.times[-1] == 1_496_000 and sim.held_at == pytest.approx(1.5)
        sim.release()
        assert sim.wait_for_sim_time(2.0, wall_guard_s=10.0) and sim.held_at is None
    finally:
        responder.stop()
    steps = {b - a for a, b in itertools.pairwise(responder.times)}
    assert steps == {4000}, "holding skips no step and repeats none"
