"""Faults injected into a flight (`harness fly --fault KIND@T[+S]`): what fails, when, and for how long.

T is sim time in seconds (the flight's clock, never wall time), `farthest` (when the aircraft reaches the
mission item farthest from home) or `item=N` (when it reaches mission item N). `+S` ends the fault after S
seconds of sim time; without it the fault lasts to the end of the flight. `packet-loss=P` and `sim-stall=S`
carry their own value: the fraction of ground-station packets dropped, the wall seconds the simulator stops.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from planner.errors import InputError

SENSOR_FAILURES = {
    "gps-off": (mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OFF),
    "gps-stuck": (mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_STUCK),
    "airspeed-off": (mavlink.FAILURE_UNIT_SENSOR_AIRSPEED, mavlink.FAILURE_TYPE_OFF),
    "baro-off": (mavlink.FAILURE_UNIT_SENSOR_BARO, mavlink.FAILURE_TYPE_OFF),
    "mag-off": (mavlink.FAILURE_UNIT_SENSOR_MAG, mavlink.FAILURE_TYPE_OFF),
}
"""Sensor kind → (FAILURE_UNIT, FAILURE_TYPE) of the MAV_CMD_INJECT_FAILURE that MAVSDK's Failure plugin sends
(instance 0: every instance); its end sends FAILURE_TYPE_OK for the same unit."""
SENSOR_KINDS = tuple(SENSOR_FAILURES)
LINK_KINDS = ("datalink-loss", "packet-loss")
BATTERY_KINDS = ("battery-low", "battery-critical")
KINDS = (*SENSOR_KINDS, *LINK_KINDS, *BATTERY_KINDS, "sim-stall")
VALUED = {"packet-loss": "P", "sim-stall": "S"}
"""Kinds that take `=VALUE`, and the value's name."""
SIM_STALL_MAX_S = 50.0
"""Longest stall: the orchestrator gives a simulator whose clock stands still 60 s of wall time up."""
_SPEC = re.compile(r"^(?P<kind>[a-z-]+)(?:=(?P<value>[^@]*))?@(?P<at>[^+]+)(?:\+(?P<dur>.+))?$")


@dataclass(frozen=True)
class Fault:
    kind: str
    at_s: float | None = None
    """Sim time of the fault, or None when it waits for `at_item`."""
    at_item: int | None = None
    """The mission item whose arrival starts the fault (`farthest` resolves to one)."""
    duration_s: float | None = None
    """Sim seconds the fault lasts; None: to the end of the flight."""
    value: float | None = None
    """P of packet-loss, S (wall seconds) of sim-stall."""
    text: str = ""
    """As the user wrote it."""


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"--fault {spec}: {what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"--fault {spec}: {what} must be finite, got {text!r}")
    return value


def parse_fault(spec: str) -> Fault:
    """One `KIND[=V]@T[+S]`, checked on its own (T against the mission in `resolve_faults`)."""
    m = _SPEC.match(spec.strip())
    if m is None:
        raise InputError(f"--fault takes KIND@T[+S] (e.g. datalink-loss@farthest, packet-loss=0.2@0), got {spec!r}")
    kind, value_text, at, dur = m["kind"], m["value"], m["at"], m["dur"]
    if kind not in KINDS:
        raise InputError(f"--fault {spec}: unknown fault kind {kind!r}; known: {', '.join(KINDS)}")
    if kind in VALUED and value_text is None:
        raise InputError(f"--fault {spec}: {kind} needs a value, {kind}={VALUED[kind]}@T")
    if kind not in VALUED and value_text is not None:
        raise InputError(f"--fault {spec}: {kind} takes no value")
    value = _number(value_text, VALUED[kind], spec) if value_text is not None else None
    if kind == "packet-loss" and not 0.0 <= value < 1.0:
        raise InputError(f"--fault {spec}: packet-loss P must be in [0, 1), got {value:g}")
    if kind == "sim-stall" and not 0.0 < value <= SIM_STALL_MAX_S:
        raise InputError(f"--fault {spec}: sim-stall S must be in (0, {SIM_STALL_MAX_S:g}] wall seconds, "
                         f"got {value:g}")
    if kind == "sim-stall" and dur is not None:
        raise InputError(f"--fault {spec}: sim-stall lasts its own S wall seconds; it takes no +S")
    duration = _number(dur, "the duration S", spec) if dur is not None else None
    if duration is not None and not duration > 0.0:
        raise InputError(f"--fault {spec}: the duration must be > 0 s, got {duration:g}")
    at_s = at_item = None
    if at == "farthest":
        at_item = -1
    elif at.startswith("item="):
        n = _number(at[5:], "item=N", spec)
        if n != int(n) or n < 0:
            raise InputError(f"--fault {spec}: item=N needs a mission item number >= 0, got {at[5:]!r}")
        at_item = int(n)
    else:
        at_s = _number(at, "T (sim seconds, farthest or item=N)", spec)
        if at_s < 0.0:
            raise InputError(f"--fault {spec}: T must be >= 0 s of sim time, got {at_s:g}")
    return Fault(kind, at_s, at_item, duration, value, spec.strip())


def farthest_item(items_enu: list[tuple[int, float, float]], home_xy: tuple[float, float]) -> int:
    """The seq of the mission item with a position farthest (horizontally) from home."""
    seqs = [seq for seq, _, _ in items_enu]
    d = np.hypot([x - home_xy[0] for _, x, _ in items_enu], [y - home_xy[1] for _, _, y in items_enu])
    return seqs[int(np.argmax(d))]


def resolve_faults(faults: list[Fault], items_enu: list[tuple[int, float, float]], item_count: int,
                   home_xy: tuple[float, float], flight_end_s: float) -> list[Fault]:
    """Faults with `farthest` turned into its item, refused (InputError) where T or N lies beyond the flight:
    `items_enu` are (seq, x, y) of the positional items, `flight_end_s` the sim time the mission should end."""
    out = []
    for f in faults:
        if f.at_item == -1:
            f = Fault(f.kind, None, farthest_item(items_enu, home_xy), f.duration_s, f.value, f.text)
        elif f.at_item is not None and f.at_item >= item_count:
            raise InputError(f"--fault {f.text}: item {f.at_item} is beyond the flight: the mission has "
                             f"{item_count} items (0..{item_count - 1})")
        if f.at_s is not None and f.at_s > flight_end_s:
            raise InputError(f"--fault {f.text}: T = {f.at_s:g} s is beyond the flight, which should end at "
                             f"about {flight_end_s:.0f} s of sim time")
        out.append(f)
    return out
