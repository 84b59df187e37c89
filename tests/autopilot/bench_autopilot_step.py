"""Per-step cost of the embedded autopilot without a simulator (run this file with python).

Feeds one Vehicle real MAVLink 2 step frames (HIL_SENSOR, HIL_GPS at 10 Hz, HIL_STATE_QUATERNION)
through a socketpair at 50 Hz of sim time while it flies Hold at 100 m, and times the whole step
(decode, state, guidance/control, HIL_ACTUATOR_CONTROLS, telemetry) and its parts.
"""

from __future__ import annotations

import math
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pymavlink.dialects.v20 import common as m

from harness.autopilot.modes import NavMode
from harness.autopilot.params import ParamStore
from harness.autopilot.simlink import SimLink, controls_for, state_from_hil
from harness.autopilot.vehicle import Vehicle

N = 20000
DT_US = 20000
LAT, LON = 504320000, 138070000


def frames() -> list[bytes]:
    tx = m.MAVLink(None, 1, 200)
    q = [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]
    out = []
    for i in range(N + 1):
        t_us = i * DT_US
        lon = LON + 2 * i
        f = tx.hil_sensor_encode(
            t_us, 0, 0, -9.8, 0.01, 0, 0, 0.2, 0, 0.4, 1000.0, 1.4, 100.0, 20.0, 8191, 0
        ).pack(tx)
        if t_us % 100000 == 0:
            f += tx.hil_gps_encode(
                t_us, 3, LAT, lon, 400000, 100, 100, 1500, 0, 1500, 0, 9000, 10, 0, 0
            ).pack(tx)
        f += tx.hil_state_quaternion_encode(
            t_us, q, 0, 0, 0, LAT, lon, 400000, 0, 1500, 0, 1500, 1500, 0, 0, -1000
        ).pack(tx)
        out.append(f)
    return out


class _Bytes:
    def __init__(self) -> None:
        self.data = b""

    def recv(self, _n: int) -> bytes:
        data, self.data = self.data, b""
        return data


def timed(label: str, fn) -> None:
    t0 = time.perf_counter()
    for i in range(N):
        fn(i)
    print(f"{label:58s} {(time.perf_counter() - t0) / N * 1e6:6.1f} us")


def main() -> None:
    steps = frames()
    v = Vehicle(95, ParamStore())
    ours, theirs = socket.socketpair()
    v.sim.sock, v.sim.connected = ours, True
    theirs.sendall(steps[0])
    v._on_sim(v._receive_step())
    theirs.recv(65536)
    v.nav.armed, v.nav.landed, v.nav.ground_z = True, False, -100.0
    v.nav.set_mode(NavMode.HOLD)

    def whole(i: int) -> None:
        theirs.sendall(steps[i + 1])
        v._on_sim(v._receive_step())
        theirs.recv(65536)

    timed("whole step (incl. this driver's socketpair send/recv)", whole)
    link, src = SimLink(0, 1), _Bytes()
    link.sock = src

    def decode(i: int) -> None:
        src.data = steps[i + 1]
        link.receive()

    timed("  decode one step's frames (struct fast path)", decode)
    rx = m.MAVLink(None)
    timed("  (pymavlink parse_buffer of the same, for comparison)", lambda i: rx.parse_buffer(steps[i + 1]))
    src.data = steps[5]
    fields = next(val for kind, val in link.receive() if kind == "HIL_STATE_QUATERNION")
    st = v.nav.state
    timed(
        "  state from HIL_STATE_QUATERNION (pymap3d ENU)", lambda i: state_from_hil(fields, v.nav.origin, st)
    )

    def nav(i: int) -> None:
        st.t += 0.02
        v.nav.step(st)

    timed("  navigator + TECS + attitude/rate loops", nav)
    timed(
        "  encode HIL_ACTUATOR_CONTROLS",
        lambda i: m.MAVLink_hil_actuator_controls_message(0, controls_for(v.nav.out), 129, 1).pack(
            v.sim._mav
        ),
    )
    timed("  telemetry (default rates, 2 UDP peers)", lambda i: v._streams(10000.0 + i * 0.02))
    v.close()
    theirs.close()


if __name__ == "__main__":
    main()
