"""A small UDP proxy on the ground-station link (MAVSDK ↔ autopilot) that can fall silent or lose packets.

The autopilot (embedded or PX4) sends its ground-station traffic to UDP 14540+N; the proxy listens there
in MAVSDK's place and MAVSDK connects to the proxy instead (`udpout://127.0.0.1:PORT`). It forwards every
datagram both ways unless the link is `silent` (datalink loss: nothing passes) or a seeded draw drops it
(`loss`, each direction on its own). It also listens, like a receiver on the aircraft's side of the radio,
to what the vehicle transmitted: its mode changes and status texts, stamped with the vehicle's time (on the sim
clock), are kept in
`heard` whether the ground station got them or not — that is how a flight records a failsafe's reaction
while its ground station hears nothing.
"""

from __future__ import annotations

import contextlib
import random
import select
import socket
import threading
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink

from planner.errors import InputError

VEHICLE_CLOCK_WINDOW_S = 5.0
"""A datagram's vehicle time (its messages' time_boot_ms) is taken as its time stamp when it is this close to the
simulator's clock: in lockstep both autopilots' boot clocks are the sim clock, while the proxy thread may read a
datagram late on a loaded machine."""


@dataclass(frozen=True)
class Heard:
    t_s: float
    """The vehicle's time when it sent this (its datagram's time_boot_ms), else the sim time when it was read."""
    kind: str
    """"mode" (HEARTBEAT custom_mode changed) or "text" (STATUSTEXT)."""
    value: int | str


class GcsLinkProxy:
    """Forwarder between the autopilot's port `autopilot_port` and MAVSDK (`mavsdk_address`), on a thread."""

    def __init__(self, autopilot_port: int, sim_time: Callable[[], float], seed: int = 0) -> None:
        self.sim_time = sim_time
        self.silent = False
        self.loss = 0.0
        self._rng = random.Random(seed)
        self.forwarded = {"up": 0, "down": 0}
        """Datagrams passed: up = ground station → autopilot, down = autopilot → ground station."""
        self.dropped = {"up": 0, "down": 0}
        self.offered: Counter[tuple[str, str]] = Counter()
        """MAVLink messages offered to the link, by (direction, message type), whether they got through or not:
        what shows a protocol retrying (the same MISSION_ITEM_INT sent again after a loss)."""
        self.heard: list[Heard] = []
        self.command_acks: list[tuple[float, int, int]] = []
        """(sim time, command, MAV_RESULT) of each COMMAND_ACK the vehicle transmitted: a command's answer as sent,
        also where MAVSDK reports it differently or not at all."""
        self.battery_pct: float | None = None
        """The vehicle's last BATTERY_STATUS battery_remaining, percent."""
        self.battery_charge_state = mavlink.MAV_BATTERY_CHARGE_STATE_UNDEFINED
        """The vehicle's last BATTERY_STATUS charge_state: its battery warning."""
        self._mode: int | None = None
        self._parsers = {"up": mavlink.MAVLink(None), "down": mavlink.MAVLink(None)}
        for parser in self._parsers.values():
            parser.robust_parsing = True
        self._air = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._air.bind(("0.0.0.0", autopilot_port))
        except OSError as exc:
            self._air.close()
            raise InputError(f"cannot listen on UDP {autopilot_port} for the ground-station link proxy: "
                             f"{exc.strerror}") from exc
        self._ground = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._ground.bind(("127.0.0.1", 0))
        self._autopilot_addr: tuple[str, int] | None = None
        self._gcs_addr: tuple[str, int] | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="gcs-link-proxy", daemon=True)

    @property
    def mavsdk_address(self) -> str:
        return f"udpout://127.0.0.1:{self._ground.getsockname()[1]}"

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)
        self._air.close()
        self._ground.close()

    def __enter__(self) -> GcsLinkProxy:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _passes(self, direction: str) -> bool:
        """Whether this datagram gets through: never while silent; else drawn against `loss` (one draw each,
        so the same seed and traffic drop the same packets)."""
        lost = self.silent or (self.loss > 0.0 and self._rng.random() < self.loss)
        (self.dropped if lost else self.forwarded)[direction] += 1
        return not lost

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                ready = select.select([self._air, self._ground], [], [], 0.1)[0]
            except (OSError, ValueError):
                return
            for sock in ready:
                try:
                    data, addr = sock.recvfrom(65536)
                except OSError:
                    continue
                if sock is self._air:
                    self._autopilot_addr = addr
                    self._listen(self._parse("down", data))
                    if self._gcs_addr is not None and self._passes("down"):
                        with contextlib.suppress(OSError):
                            self._ground.sendto(data, self._gcs_addr)
                else:
                    self._gcs_addr = addr
                    self._parse("up", data)
                    if self._autopilot_addr is not None and self._passes("up"):
                        with contextlib.suppress(OSError):
                            self._air.sendto(data, self._autopilot_addr)

    def _parse(self, direction: str, data: bytes) -> list:
        """The datagram's MAVLink messages, counted in `offered`."""
        try:
            msgs = self._parsers[direction].parse_buffer(data) or []
        except Exception:  # a garbled datagram is not the proxy's business
            return []
        for msg in msgs:
            self.offered[direction, msg.get_type()] += 1
        return msgs

    def _sent_at(self, msgs: list) -> float:
        """When the vehicle sent this datagram: the latest time_boot_ms in it if that is on the sim clock (what
        makes a mode change's time the same however late the proxy reads it), else the sim time now."""
        now = self.sim_time()
        boot_ms = [t for m in msgs if (t := getattr(m, "time_boot_ms", None)) is not None]
        if boot_ms and abs(max(boot_ms) * 1e-3 - now) <= VEHICLE_CLOCK_WINDOW_S:
            return max(boot_ms) * 1e-3
        return now

    def _listen(self, msgs: list) -> None:
        t = None
        for msg in msgs:
            kind = msg.get_type()
            if kind in ("HEARTBEAT", "STATUSTEXT", "COMMAND_ACK") and t is None:
                t = self._sent_at(msgs)
            if kind == "HEARTBEAT" and msg.type != mavlink.MAV_TYPE_GCS and msg.custom_mode != self._mode:
                self._mode = msg.custom_mode
                self.heard.append(Heard(t, "mode", msg.custom_mode))
            elif kind == "STATUSTEXT":
                self.heard.append(Heard(t, "text", msg.text))
            elif kind == "COMMAND_ACK":
                self.command_acks.append((t, msg.command, msg.result))
            elif kind == "BATTERY_STATUS":
                self.battery_charge_state = msg.charge_state
                if msg.battery_remaining >= 0:
                    self.battery_pct = float(msg.battery_remaining)
