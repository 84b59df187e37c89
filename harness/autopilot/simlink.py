"""The simulator side of PX4's simulator MAVLink protocol, as a TCP client (PX4 connects out too).

Lockstep: every HIL_SENSOR is answered by exactly one HIL_ACTUATOR_CONTROLS carrying its time_usec;
HIL_STATE_QUATERNION (ground truth) plus the last HIL_GPS fix's error is the state estimate.

The messages of every step (and HIL_GPS, at 10 Hz) are decoded with one `struct` call each instead
of pymavlink's generic parser (about half the autopilot's per-step cost went there): MAVLink 2 frames
are cut out by magic byte and length (a frame must be followed by the next magic byte, else the
reader resynchronises), their truncated payloads re-padded; TCP already guarantees the bytes, so their
CRC is not recomputed. Every other message goes through pymavlink's checked decoder.
"""

from __future__ import annotations

import math
import socket
import struct
from collections import namedtuple

from pymavlink.dialects.v20 import common as mavlink

from harness.autopilot.control import State
from harness.autopilot.navigator import Outputs
from harness.mavwire import FramePacker, PayloadDecoder
from planner.geodesy import GeodeticOrigin

BASE_PORT = 4560

# The one actuator table: HIL_ACTUATOR_CONTROLS index, the JSBSim property the simulator drives
# with it, the scale the simulator applies (property = scale * control, as px4-jsbsim-bridge for
# airframe 1033_jsbsim_rascal), our demand axis, and the sign from demand to the property given the
# Maja model's conventions (aircraft/maja/maja.xml: aileron + rolls right, elevator + pitches nose
# down, rudder + yaws nose left; demand axes are + roll right, + pitch up, + yaw right).
ACTUATOR_MAP: tuple[tuple[int, str, float, str, float], ...] = (
    (5, "fcs/aileron-cmd-norm", -1.0, "roll", 1.0),
    (7, "fcs/elevator-cmd-norm", -1.0, "pitch", -1.0),
    (2, "fcs/rudder-cmd-norm", -1.0, "yaw", -1.0),
    (4, "fcs/throttle-cmd-norm", 1.0, "throttle", 1.0),
)
_CHANNELS = tuple((idx, axis, sign / scale) for idx, _prop, scale, axis, sign in ACTUATOR_MAP)
MODE_CUSTOM = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
MODE_ARMED = mavlink.MAV_MODE_FLAG_SAFETY_ARMED
FLAG_LOCKSTEP = mavlink.HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP
MAGIC_V2 = 0xFD
HIL_SENSOR_ID = mavlink.MAVLINK_MSG_ID_HIL_SENSOR
HIL_STATE_ID = mavlink.MAVLINK_MSG_ID_HIL_STATE_QUATERNION
HIL_GPS_ID = mavlink.MAVLINK_MSG_ID_HIL_GPS
HilGps = namedtuple("HilGps", mavlink.MAVLink_hil_gps_message.fieldnames)
"""A HIL_GPS's fields under pymavlink's names (what the autopilot reads of the message object)."""
_GPS = PayloadDecoder(mavlink.MAVLink_hil_gps_message)
_STATE = struct.Struct("<Q4f3f3i3h2H3h")  # HIL_STATE_QUATERNION's wire layout (64 bytes)
_U64 = struct.Struct("<Q")


def controls_for(out: Outputs) -> list[float]:
    """The 16 HIL_ACTUATOR_CONTROLS values for a demand, through ACTUATOR_MAP."""
    controls = [0.0] * 16
    for idx, axis, gain in _CHANNELS:
        controls[idx] = gain * getattr(out, axis)
    return controls


def state_from_hil(fields: tuple, origin: GeodeticOrigin, s: State,
                   position_error: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    """Fill s (ENU, radians, SI) from HIL_STATE_QUATERNION's unpacked fields (NED, cm/s, degE7, mm), its
    position shifted by `position_error` (lat_deg, lon_deg, alt_m: the navigation error to fly with)."""
    _t, w, x, y, z, p, q, r, lat, lon, alt, vx, vy, vz, ias, tas, _ax, _ay, _az = fields
    s.roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s.pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw_ned = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    s.heading = 0.5 * math.pi - yaw_ned
    s.p, s.q, s.r = p, q, r
    d_lat, d_lon, d_alt = position_error
    s.lat_deg, s.lon_deg, s.alt_m = lat * 1e-7 + d_lat, lon * 1e-7 + d_lon, alt * 1e-3 + d_alt
    s.x, s.y, s.z = origin.point_to_enu(s.lat_deg, s.lon_deg, s.alt_m)
    s.vn, s.ve, s.vu = vx * 0.01, vy * 0.01, -vz * 0.01
    s.airspeed = tas * 0.01
    s.airspeed_cas = ias * 0.01
    s.valid = True


class SimLink:
    """TCP client to the simulator on 127.0.0.1:4560+instance."""

    def __init__(self, instance: int, system_id: int, host: str = "127.0.0.1") -> None:
        self.addr = (host, BASE_PORT + instance)
        self.sock: socket.socket | None = None
        self.connected = False
        self._pending = b""
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=mavlink.MAV_COMP_ID_AUTOPILOT1)
        self._mav.robust_parsing = True
        self._controls = FramePacker(mavlink.MAVLink_hil_actuator_controls_message, self._mav)

    def try_connect(self) -> None:
        """One short connect attempt; a refused one is simply retried later by the caller."""
        sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        sock.settimeout(0.2)
        try:
            sock.connect(self.addr)
        except OSError:
            sock.close()
            return
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        sock.settimeout(None)
        self.sock = sock
        self.connected = True

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()
        self.sock = None
        self.connected = False
        self._pending = b""

    def receive(self) -> list[tuple]:
        """The complete messages of one read (call when readable) as (type, payload) pairs:
        ("HIL_SENSOR", time_usec), ("HIL_STATE_QUATERNION", unpacked fields), ("HIL_GPS", HilGps),
        (type, pymavlink message) for anything else; [] and closed if the simulator left."""
        try:
            data = self.sock.recv(65536)
        except OSError:
            self.close()
            return []
        if not data:
            self.close()
            return []
        buf = self._pending + data if self._pending else data
        out: list[tuple] = []
        i, n = 0, len(buf)
        while n - i >= 12:
            if buf[i] != MAGIC_V2:  # not at a MAVLink 2 frame: resynchronise on the next magic byte
                j = buf.find(MAGIC_V2, i + 1)
                i = n if j < 0 else j
                continue
            plen, incompat = buf[i + 1], buf[i + 2]
            flen = 12 + plen + (13 if incompat & 1 else 0)
            if incompat & ~1 or (n - i > flen and buf[i + flen] != MAGIC_V2):
                j = buf.find(MAGIC_V2, i + 1)  # not a frame after all (junk): resynchronise
                i = n if j < 0 else j
                continue
            if n - i < flen:
                break
            msgid = buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16
            if msgid == HIL_SENSOR_ID:
                out.append(("HIL_SENSOR", _U64.unpack(buf[i + 10 : i + 10 + plen].ljust(8, b"\0")[:8])[0]))
            elif msgid == HIL_STATE_ID:
                out.append(
                    ("HIL_STATE_QUATERNION", _STATE.unpack(buf[i + 10 : i + 10 + plen].ljust(64, b"\0")[:64]))
                )
            elif msgid == HIL_GPS_ID:
                out.append(("HIL_GPS", HilGps(*_GPS.fields(buf[i + 10 : i + 10 + plen]))))
            else:
                try:
                    msg = self._mav.decode(bytearray(buf[i : i + flen]))
                except mavlink.MAVError:
                    msg = None
                if msg is not None:
                    out.append((msg.get_type(), msg))
            i += flen
        self._pending = buf[i:]
        return out

    def send_controls(self, time_usec: int, out: Outputs, armed: bool) -> None:
        mode = MODE_CUSTOM | (MODE_ARMED if armed else 0)
        frame = self._controls.pack(time_usec, controls_for(out), mode, FLAG_LOCKSTEP)
        try:
            self.sock.sendall(frame)
        except OSError:
            self.close()
