"""Benchmark the simulator side: JSBSim step cost, per-exchange protocol cost, loop throughput.

Run: harness bench sim (or python -m harness.bench.sim); prints a markdown table for docs/BENCHMARKS.md.
The TCP loop is measured against a minimal pymavlink responder in a separate process (no GIL
sharing), i.e. the best case for a real autopilot that answers instantly.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import platform
import socket
import time

from pymavlink.dialects.v20 import common as mavlink2

from harness.sim.fdm import FDM_DT_S, MajaFdm
from harness.sim.server import SimConfig, Simulator
from planner.geodesy import THESIS_AIRFIELD


def jsbsim_step_us(steps: int = 20_000) -> float:
    fdm = MajaFdm()
    fdm.reset(THESIS_AIRFIELD, 68.0, airspeed_m_s=15.0, alt_agl_m=100.0)
    fdm.set_controls(0.0, 0.0, 0.0, 0.2)
    t0 = time.perf_counter()
    fdm.step(steps)
    return (time.perf_counter() - t0) / steps * 1e6


def state_read_us(n: int = 5_000) -> float:
    fdm = MajaFdm()
    fdm.reset(THESIS_AIRFIELD, 68.0, airspeed_m_s=15.0, alt_agl_m=100.0)
    t0 = time.perf_counter()
    for _ in range(n):
        fdm.state()
    return (time.perf_counter() - t0) / n * 1e6


def enu_us(n: int = 5_000) -> float:
    """Truth position about home as the loop computes it every exchange (`GeodeticOrigin.point_to_enu`)."""
    home = THESIS_AIRFIELD
    t0 = time.perf_counter()
    for _ in range(n):
        home.point_to_enu(home.lat_deg + 1e-4, home.lon_deg + 1e-4, home.alt_amsl_m + 100.0)
    return (time.perf_counter() - t0) / n * 1e6


def protocol_us(n: int = 5_000) -> dict[str, float]:
    """Sensor models + encode of one exchange's messages, and decode of one HIL_ACTUATOR_CONTROLS."""
    sim = Simulator(SimConfig(instance=999, start_alt_agl_m=100.0, start_airspeed_m_s=15.0))
    sent = []

    class Sink:
        def send(self, data):
            sent.append(len(data))
            return len(data)

    sim._conn = Sink()  # measure encoding without a socket
    state = sim.fdm.state()
    t0 = time.perf_counter()
    for _ in range(n):
        sim._send_sensors(state)
    encode = (time.perf_counter() - t0) / n * 1e6
    ap = mavlink2.MAVLink(None, 1, 1)
    raw = ap.hil_actuator_controls_encode(0, [0.1] * 16, 129, 1).pack(ap)
    t0 = time.perf_counter()
    for _ in range(n):
        for m in sim._rx.feed(raw):
            sim._apply_controls(m)
    decode = (time.perf_counter() - t0) / n * 1e6
    sim._conn = None
    return {"encode_us": encode, "decode_us": decode}


def _responder(port: int, exchanges: int) -> None:
    sock = socket.create_connection(("127.0.0.1", port))
    sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    mav = mavlink2.MAVLink(None, 1, 1)
    reply = mav.hil_actuator_controls_encode(0, [0.0] * 4 + [0.2] + [0.0] * 11, 129, 1).pack(mav)
    answered = 0
    with sock, contextlib.suppress(ConnectionError):
        while answered < exchanges:
            data = sock.recv(65536)
            if not data:
                break
            for m in mav.parse_buffer(data) or ():
                if m.get_msgId() == mavlink2.MAVLINK_MSG_ID_HIL_SENSOR:
                    sock.sendall(reply)
                    answered += 1


def loop_exchanges_per_s(rate_hz: int, exchanges: int, instance: int = 998) -> tuple[float, float]:
    """(exchanges per wall second, real-time factor) over TCP against an instant responder."""
    sim = Simulator(SimConfig(instance=instance, exchange_rate_hz=rate_hz, start_alt_agl_m=100.0,
                              start_airspeed_m_s=15.0))
    sim.start()
    proc = mp.get_context("spawn").Process(target=_responder, args=(sim.port, exchanges + 50))
    proc.start()
    try:
        assert sim.wait_for_event("lockstep", 30.0) is not None, "responder never answered"
        t_sim0, n0, t0 = sim.sim_time_s, sim.steps, time.perf_counter()
        target = n0 + exchanges
        while sim.steps < target and sim.running:
            time.sleep(0.01)
        wall = time.perf_counter() - t0
        return (sim.steps - n0) / wall, (sim.sim_time_s - t_sim0) / wall
    finally:
        sim.stop()
        proc.join(10)
        if proc.is_alive():
            proc.terminate()


def main() -> None:
    step = jsbsim_step_us()
    st = state_read_us()
    proto = protocol_us()
    enu = enu_us()
    rows = [
        ("JSBSim step (4 ms, Maja in flight)", f"{step:.1f} µs"),
        ("FdmState read (SI conversion)", f"{st:.1f} µs"),
        ("sensor models + encode HIL_SENSOR + HIL_STATE_QUATERNION (+ HIL_GPS at 10 Hz)",
         f"{proto['encode_us']:.1f} µs"),
        ("decode HIL_ACTUATOR_CONTROLS + actuator map", f"{proto['decode_us']:.1f} µs"),
        ("truth ENU about home (GeodeticOrigin.point_to_enu)", f"{enu:.1f} µs"),
    ]
    for rate in (250, 50, 25):
        sub = round(1 / FDM_DT_S) // rate
        per_ex = sub * step + st + proto["encode_us"] + proto["decode_us"] + enu
        rows.append((f"simulator-side budget per exchange at {rate} Hz ({sub} JSBSim substeps)",
                     f"{per_ex:.0f} µs → ≤ {1e6 / per_ex / rate:.0f}× real time"))
    for rate, n in ((250, 5000), (50, 2000), (25, 1000)):
        eps, rtf = loop_exchanges_per_s(rate, n)
        rows.append((f"whole TCP lockstep loop at {rate} Hz vs instant responder process",
                     f"{eps:.0f} exchanges/s = {rtf:.0f}× real time"))
    print(f"machine: {platform.processor() or platform.machine()}, {mp.cpu_count()} cores, "
          f"Python {platform.python_version()}")
    print("| measurement | result |\n|---|---|")
    for k, v in rows:
        print(f"| {k} | {v} |")


if __name__ == "__main__":
    main()
