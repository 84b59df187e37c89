"""MAVLink 2 frames of the simulator link's per-step messages packed with one `struct` call: byte for byte what
pymavlink's `MAVLink_message.pack` gives (unsigned, CRC extra, the payload's trailing zero bytes cut), without the
message object, header object and CRC object it builds per frame. Both sides of the wire use it (the simulator
for HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION, the embedded autopilot for HIL_ACTUATOR_CONTROLS), as they both
use pymavlink: the layout, field order and CRC extra are pymavlink's own (the message class's). The simulator
reads the answers (HIL_ACTUATOR_CONTROLS) back the same way (`FrameReader`)."""

from __future__ import annotations

import operator
import struct

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")
_MCRF4XX = mavlink.mcrf4xx


class FramePacker:
    """Packs one message type for one sender (`mav`: its system, component and sequence number, read per frame as
    pymavlink does)."""

    def __init__(self, message_class: type[mavlink.MAVLink_message], mav: mavlink.MAVLink) -> None:
        if mav.signing.sign_outgoing:
            raise ValueError("FramePacker packs unsigned frames only")
        self._mav = mav
        self._payload = message_class.unpacker
        self._msg_id = message_class.id
        self._crc_extra = bytes([message_class.crc_extra])
        n = len(message_class.orders)
        orders, lengths = message_class.orders, message_class.lengths
        """Wire position of each declared field; values of each wire field."""
        self._arrays = tuple(i for i in reversed(range(n)) if message_class.array_lengths[orders[i]])
        """Declaration indices of the array fields, last first: spliced into the fields in place, in that order."""
        flat = [0]
        for i in range(n):
            flat.append(flat[-1] + lengths[orders[i]])
        self._wire_order = operator.itemgetter(*(flat[orders.index(w)] + k for w in range(n)
                                                 for k in range(lengths[w])))
        """The flat declaration-order values (arrays spliced) in wire order: pymavlink sends the fields sorted by
        size; one C call instead of a loop per frame."""

    def pack(self, *fields) -> bytes:
        """One frame of the fields in the order the message declares them (`<name>_encode`'s arguments), arrays
        as sequences."""
        if self._arrays:
            fields = list(fields)
            for i in self._arrays:
                fields[i : i + 1] = fields[i]
        payload = self._payload.pack(*self._wire_order(fields))
        n = max(1, len(payload.rstrip(b"\0")))
        mav = self._mav
        frame = _HEADER.pack(253, n, 0, 0, mav.seq, mav.srcSystem, mav.srcComponent, self._msg_id & 0xFFFF,
                             self._msg_id >> 16) + payload[:n]
        return frame + _CRC.pack(_crc16(frame[1:] + self._crc_extra))


class PayloadDecoder:
    """One message type's payload decoded with one `struct` call: its fields in declaration order (arrays as
    tuples), the payload's cut trailing zeros put back, as pymavlink's parser gives them; but for a char[] field,
    which comes as the raw bytes (pymavlink makes it a str), so use it for messages without text."""

    def __init__(self, message_class: type[mavlink.MAVLink_message]) -> None:
        self._unpacker = message_class.unpacker
        orders, lengths = message_class.orders, message_class.lengths
        starts = [sum(lengths[:w]) for w in range(len(orders))]
        self._fields = tuple((starts[w], lengths[w]) for w in orders)
        """(start, values) of each declared field in the unpacked wire-order tuple."""

    def fields(self, payload: bytes) -> tuple:
        values = self._unpacker.unpack(payload.ljust(self._unpacker.size, b"\0")[:self._unpacker.size])
        return tuple(values[s] if k == 1 else values[s : s + k] for s, k in self._fields)


class FrameReader:
    """The frames of one message type cut out of a MAVLink byte stream (the TCP link) and decoded with one `struct`
    call each: the values pymavlink's parser gives (the payload's cut trailing zeros put back), without the parser's
    per-byte state machine, header and message objects. MAVLink 2 (signed or not) and 1 frames are cut by magic byte
    and length and kept only with a good CRC (pymavlink's CRC extra of their type); frames of other types are passed
    over, and bytes that are no good frame are skipped to the next magic byte, as pymavlink's robust parsing does."""

    def __init__(self, message_class: type[mavlink.MAVLink_message]) -> None:
        self._payload = PayloadDecoder(message_class)
        self._msg_id = message_class.id
        self._pending = b""

    def feed(self, data: bytes) -> list[tuple]:
        """The fields (in declaration order, arrays as tuples) of each complete frame of the type in `data` and what
        was left over from the last call; an unfinished frame is kept for the next."""
        buf = self._pending + data if self._pending else data
        out: list[tuple] = []
        i, n = 0, len(buf)
        while i < n:
            magic = buf[i]
            if magic not in (253, 254):
                i = _next_magic(buf, i + 1, n)
                continue
            header = 10 if magic == 253 else 6
            if n - i < header:
                break
            end = i + header + buf[i + 1]
            length = end - i + 2 + (13 if magic == 253 and buf[i + 2] & 1 else 0)
            if n - i < length:
                break
            msg_id = buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16 if magic == 253 else buf[i + 5]
            known = mavlink.mavlink_map.get(msg_id)
            if known is None or _crc16(buf[i + 1 : end] + bytes([known.crc_extra])) != buf[end] | buf[end + 1] << 8:
                i = _next_magic(buf, i + 1, n)  # not a frame after all: resynchronise
                continue
            if msg_id == self._msg_id:
                out.append(self._payload.fields(buf[i + header : end]))
            i += length
        self._pending = buf[i:]
        return out


def _crc16(data: bytes) -> int:
    """MAVLink's CRC-16/MCRF4XX: pymavlink's function (fastcrc's) called directly, without the x25crc object it
    wraps it in; the x25crc object (pure Python) where fastcrc is missing."""
    return _MCRF4XX(data, 0xFFFF) if _MCRF4XX is not None else mavlink.x25crc(data).crc


def _next_magic(buf: bytes, start: int, n: int) -> int:
    """Where the next MAVLink 2 or 1 frame may start at or after `start` (`n`: none)."""
    found = [j for j in (buf.find(253, start), buf.find(254, start)) if j >= 0]
    return min(found) if found else n
