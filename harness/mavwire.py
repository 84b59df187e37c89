"""MAVLink 2 frames of the simulator link's per-step messages packed with one `struct` call: byte for byte what
pymavlink's `MAVLink_message.pack` gives (unsigned, CRC extra, the payload's trailing zero bytes cut), without the
message object, header object and CRC object it builds per frame. Both sides of the wire use it (the simulator
for HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION, the embedded autopilot for HIL_ACTUATOR_CONTROLS), as they both
use pymavlink: the layout, field order and CRC extra are pymavlink's own (the message class's)."""

from __future__ import annotations

import operator
import struct

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")
_MCRF4XX = mavlink.mcrf4xx
"""pymavlink's CRC function (fastcrc's CRC-16/MCRF4XX) called directly, without the x25crc object it wraps it in;
None where fastcrc is missing (then the x25crc object, pure Python)."""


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
        crc_input = frame[1:] + self._crc_extra
        return frame + _CRC.pack(_MCRF4XX(crc_input, 0xFFFF) if _MCRF4XX is not None else mavlink.x25crc(crc_input).crc)
