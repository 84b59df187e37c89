"""Runs a simulator checkout's `harness.sim` (the peer across the wire, not imported by the autopilot)
as a separate process and records ground truth for the flight cards.

Usage: python sim_peer.py CHECKOUT INSTANCE RATE_HZ OUT.jsonl [WIND_MPS FROM_DEG TURBULENCE]; the environment's
HARNESS_SIM_SPEED_FACTOR paces the simulator (unset: as fast as the autopilot answers).
Writes one JSON line per 0.1 s of sim time, [t, east, north, up, roll, pitch, yaw_ned, tas,
throttle, on_ground], plus {"event": kind, "t": ..., "message": ...} lines for the simulator's
events. Stops on SIGINT/SIGTERM.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time


def main() -> int:
    checkout, instance, rate, out_path = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    sys.path.insert(0, checkout)
    from harness.sim.server import SimConfig, Simulator
    from harness.sim.wind import WindSettings

    wind = WindSettings()
    if len(sys.argv) > 5:
        wind = WindSettings(float(sys.argv[5]), float(sys.argv[6]), turbulence=sys.argv[7], seed=1)
    factor = os.environ.get("HARNESS_SIM_SPEED_FACTOR")
    sim = Simulator(SimConfig(instance=instance, exchange_rate_hz=rate, wind=wind,
                              speed_factor=float(factor) if factor else None))
    with open(out_path, "w", buffering=1) as out:
        return _serve(sim, out)


def _serve(sim, out) -> int:
    last = [-1.0]

    def record(sample) -> None:
        s = sample.state
        if s.time_s - last[0] >= 0.1 - 1e-9:
            last[0] = s.time_s
            row = [
                s.time_s,
                *sample.enu_m,
                s.roll_rad,
                s.pitch_rad,
                s.heading_rad,
                s.airspeed_tas_m_s,
                s.throttle,
                s.on_ground,
            ]
            out.write(json.dumps(row) + "\n")

    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    sim.subscribe(record)
    sim.start()
    seen = 0
    while not stop:
        time.sleep(0.05)
        for ev in sim.events[seen:]:
            out.write(json.dumps({"event": ev.kind, "t": ev.time_s, "message": ev.message}) + "\n")
        seen = len(sim.events)
        if not sim.running:
            break
    sim.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
