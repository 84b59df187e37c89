"""Where a lockstep exchange's CPU goes in `harness fly` (run this file with python; arguments as harness fly's,
default `scenario3 --wind 5`).

Wraps the parts of an exchange on both sides of the link in thread-CPU timers (`time.thread_time_ns`, so waiting
does not count): the simulator's in this process, which flies the flight as `harness fly` does, and the
autopilot's in its own process, through a `sitecustomize` put on the PYTHONPATH it inherits. Prints each part's
CPU per exchange (µs, a part includes what it calls) and how often it ran per exchange. Each timed call costs
about a microsecond of its own (two clock reads that are system calls), so the parts read a little high."""

from __future__ import annotations

import atexit
import collections
import importlib
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

TOTAL_NS: collections.Counter = collections.Counter()
CALLS: collections.Counter = collections.Counter()


def timed(owner, name: str, part: str) -> None:
    """Replace `owner.name` by a wrapper that adds its thread CPU time to `part`."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t0 = time.thread_time_ns()
        try:
            return inner(*args, **kwargs)
        finally:
            TOTAL_NS[part] += time.thread_time_ns() - t0
            CALLS[part] += 1

    setattr(owner, name, wrapper)


SIMULATOR_PARTS = (
    ("harness.sim.server:Simulator", "_send_sensors", "sensor models, frames packed, send"),
    ("harness.sim.sensors:SensorModel", "imu", "  of which the IMU model"),
    ("harness.sim.sensors:SensorModel", "gps", "  of which the GPS model"),
    ("harness.sim.server:Simulator", "_send", "  of which the send"),
    ("harness.sim.server:Simulator", "_wait_controls", "wait for the answer (select, receive, decode)"),
    ("harness.sim.server:Simulator", "_apply_controls", "actuator map"),
    ("harness.sim.server:Simulator", "_step_physics", "physics: controls in, JSBSim, wind, state"),
    ("harness.sim.fdm:MajaFdm", "step", "  of which JSBSim's sub-steps"),
    ("harness.sim.fdm:MajaFdm", "state", "  of which the state read"),
    ("harness.sim.server:Simulator", "_publish_pending", "publish: fence, truth log (while the autopilot computes)"),
)
AUTOPILOT_PARTS = (
    ("harness.autopilot.vehicle:Vehicle", "_receive_step", "receive + decode"),
    ("harness.autopilot.vehicle:Vehicle", "_on_sim", "the step (all below)"),
    ("harness.autopilot.vehicle", "state_from_hil", "  state from HIL_STATE_QUATERNION"),
    ("harness.autopilot.failsafe:Failsafe", "update", "  failsafe"),
    ("harness.autopilot.navigator:Navigator", "step", "  navigator (NPFG, TECS, attitude and rate loops)"),
    ("harness.autopilot.simlink:SimLink", "send_controls", "  HIL_ACTUATOR_CONTROLS packed and sent"),
    ("harness.autopilot.battery:SitlBattery", "update", "  battery (after the send)"),
    ("harness.autopilot.vehicle:Vehicle", "_streams", "  telemetry (after the send)"),
)


def install(parts: tuple) -> None:
    for where, name, part in parts:
        module, _, attr = where.partition(":")
        owner = importlib.import_module(module)
        timed(getattr(owner, attr) if attr else owner, name, part)


def install_autopilot() -> None:
    install(AUTOPILOT_PARTS)
    out = Path(os.environ["HARNESS_BENCH_EXCHANGE"]) / f"autopilot-{os.getpid()}.json"
    atexit.register(lambda: out.write_text(json.dumps({"total_ns": TOTAL_NS, "calls": CALLS})))


SITECUSTOMIZE = f"""import os, sys
if os.environ.get("HARNESS_BENCH_EXCHANGE"):
    sys.path.insert(0, {str(Path(__file__).resolve().parent)!r})
    import bench_exchange
    bench_exchange.install_autopilot()
"""


def table(side: str, total_ns: dict, calls: dict, exchanges: int, parts: tuple) -> list[str]:
    return [f"| {side} | {p} | {total_ns.get(p, 0) / exchanges / 1e3:.1f} | {calls.get(p, 0) / exchanges:.2f} |"
            for _, _, p in parts]


def main(argv: list[str]) -> None:
    from harness.cli import main as harness

    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "sitecustomize.py").write_text(SITECUSTOMIZE)
        os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [tmp, os.environ.get("PYTHONPATH")]))
        os.environ["HARNESS_BENCH_EXCHANGE"] = tmp
        install(SIMULATOR_PARTS)
        code = harness(["fly", *(argv or ["scenario3", "--wind", "5"]), "--out", str(Path(tmp, "flight"))])
        autopilots = [json.loads(p.read_text()) for p in Path(tmp).glob("autopilot-*.json")]
    if code != 0 or len(autopilots) != 1:
        raise SystemExit(f"the flight ended with {code} and {len(autopilots)} autopilot profiles (need 0 and 1)")
    exchanges = CALLS[SIMULATOR_PARTS[0][2]]
    ap = autopilots[0]
    print(f"\n{exchanges} exchanges; thread CPU per exchange\n")
    print("| side | part | µs | calls per exchange |\n|---|---|---|---|")
    print("\n".join(table("simulator", TOTAL_NS, CALLS, exchanges, SIMULATOR_PARTS)
                    + table("autopilot", ap["total_ns"], ap["calls"], exchanges, AUTOPILOT_PARTS)))


if __name__ == "__main__":
    main(sys.argv[1:])
