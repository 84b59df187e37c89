"""A raw-pymavlink stand-in for the autopilot on the simulator's TCP link, for the simulator-side tests (its own
module, not conftest: a test importing `conftest` by name gets whichever directory's conftest was imported first
when several test folders run in one pytest)."""

from __future__ import annotations

import socket
import time

from pymavlink.dialects.v20 import common as mavlink2


class RawAutopilot:
    """The autopilot side of the link, by hand: a TCP client speaking MAVLink 2 with pymavlink."""

    def __init__(self, port: int, connect_timeout_s: float = 5.0) -> None:
        deadline = time.monotonic() + connect_timeout_s
        while True:
            try:
                self.sock = socket.create_connection(("127.0.0.1", port), timeout=2.0)
                break
            except ConnectionRefusedError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
        self._queue: list = []

    def recv(self, wall_timeout_s: float = 5.0):
        """Next message from the simulator, or None if none arrives within the wall timeout."""
        deadline = time.monotonic() + wall_timeout_s
        while not self._queue:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return None
            self.sock.settimeout(remaining)
            try:
                data = self.sock.recv(65536)
            except TimeoutError:
                return None
            if not data:
                raise ConnectionError("simulator closed the link")
            self._queue.extend(self.mav.parse_buffer(data) or ())
        return self._queue.pop(0)

    def recv_type(self, msg_type: str, wall_timeout_s: float = 5.0):
        deadline = time.monotonic() + wall_timeout_s
        while (remaining := deadline - time.monotonic()) > 0:
            m = self.recv(remaining)
            if m is None:
                return None
            if m.get_type() == msg_type:
                return m
        return None

    def send_controls(self, controls: list[float] | None = None, mode: int = 1, flags: int = 1,
                      time_usec: int = 0) -> None:
        c = list(controls) if controls is not None else [0.0] * 16
        self.sock.sendall(self.mav.hil_actuator_controls_encode(time_usec, c, mode, flags).pack(self.mav))

    def fly_steps(self, n: int, controls: list[float] | None = None, mode: int = 1) -> list:
        """Answer `n` HIL_SENSORs with the given controls; returns every message received."""
        got = []
        answered = 0
        while answered < n:
            m = self.recv()
            assert m is not None, "simulator stopped sending"
            got.append(m)
            if m.get_type() == "HIL_SENSOR":
                self.send_controls(controls, mode, time_usec=m.time_usec)
                answered += 1
        return got

    def close(self) -> None:
        self.sock.close()
