"""PX4 ULogs as flown tracks, so that a PX4 flight — SITL or a real Maja's — is scored exactly like an
MCAP: the thesis's computed-vs-flown comparison for real flights.

The track is PX4's own estimate (vehicle_global_position, vehicle_local_position velocities,
vehicle_attitude), sampled at the global position's timestamps. Optional topics fill what a log may
lack: airspeed_validated (else NaN); battery_status (power and energy, NaN where PX4 measured no
current, as in its SITL battery); vehicle_thrust_setpoint (throttle, else NaN). mission_result gives
the "item_reached" events the score reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from harness.log.reader import Track
from harness.log.writer import live_event
from planner.errors import InputError
from planner.geodesy import GeodeticOrigin

REQUIRED_TOPICS = ("vehicle_global_position", "vehicle_local_position", "vehicle_attitude")
OPTIONAL_TOPICS = ("airspeed_validated", "battery_status", "vehicle_thrust_setpoint", "mission_result")


@dataclass
class UlogFlight:
    path: Path
    track: Track
    events: list[dict[str, Any]]
    """"item_reached" events (data.seq, t in the track's seconds), from mission_result."""
    items_total: int | None
    """mission_result.seq_total of the last mission flown (None: no mission in the log)."""


def quat_wxyz_to_euler(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roll, pitch, yaw (rad; yaw 0 = north, clockwise) of (n, 4) body FRD → NED quaternions."""
    w, x, y, z = q.T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def read_ulog(path: str | Path, origin: GeodeticOrigin) -> UlogFlight:
    """The flown track of a ULog about the plan's `origin`; a clear InputError if it cannot be one."""
    from pyulog import ULog

    path = Path(path)
    if not path.is_file():
        raise InputError(f"ULog not found: {path}")
    try:
        ulog = ULog(str(path), list(REQUIRED_TOPICS + OPTIONAL_TOPICS))
    except Exception as exc:  # pyulog raises bare Exceptions and struct errors for malformed files
        raise InputError(f"{path}: not a readable ULog ({exc})") from exc
    topics = {d.name: d.data for d in ulog.data_list if d.multi_id == 0}
    missing = [t for t in REQUIRED_TOPICS if t not in topics or not len(topics[t]["timestamp"])]
    if missing:
        raise InputError(f"{path}: the ULog has no {', '.join(missing)}: nothing to score")
    gpos = topics["vehicle_global_position"]
    t_us = gpos["timestamp"].astype(float)

    def at(topic: str, field: str, default: float = np.nan) -> np.ndarray:
        data = topics.get(topic)
        if data is None or field not in data or not len(data["timestamp"]):
            return np.full(t_us.shape, default)
        return np.interp(t_us, data["timestamp"].astype(float), data[field].astype(float))

    enu = origin.to_enu(gpos["lat"], gpos["lon"], gpos["alt"]).reshape(-1, 3)
    vel = np.column_stack([at("vehicle_local_position", k) for k in ("vx", "vy", "vz")])
    q = np.column_stack([at("vehicle_attitude", f"q[{k}]") for k in range(4)])
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    roll, pitch, yaw = quat_wxyz_to_euler(q)
    current = at("battery_status", "current_a")
    power = np.where(current >= 0.0, at("battery_status", "voltage_v") * current, np.nan)  # PX4: -1 A = unmeasured
    t_s = t_us / 1e6
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1]) * np.diff(t_s))])
    track = Track(t_s, enu, vel, q, roll, pitch, yaw, at("airspeed_validated", "true_airspeed_m_s"),
                  np.hypot(vel[:, 0], vel[:, 1]), at("vehicle_thrust_setpoint", "xyz[0]"), power, energy,
                  -at("vehicle_local_position", "z"))
    events, total = _mission_events(topics.get("mission_result"))
    return UlogFlight(path, track, events, total)


def _mission_events(result: dict[str, np.ndarray] | None) -> tuple[list[dict[str, Any]], int | None]:
    """One "item_reached" per item, as MAVSDK's mission progress gives them: PX4 publishes mission_result
    on change, and items without a position (camera commands) pass in the same step as the next one."""
    if result is None or not len(result["timestamp"]):
        return [], None
    events, last = [], -1
    for t_us, seq in zip(result["timestamp"], result["seq_reached"], strict=True):
        if seq < last:  # a new mission was uploaded and started
            events, last = [], -1
        for k in range(last + 1, int(seq) + 1):
            events.append(live_event(float(t_us) / 1e6, "item_reached", f"mission item {k} reached", seq=k))
        last = max(last, int(seq))
    return events, int(result["seq_total"][-1])
