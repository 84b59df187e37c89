"""MAVLink 2 frames of the simulator link's per-step messages packed with one `struct` call: byte for byte what
pymavlink's `MAVLink_message.pack` gives (unsigned, CRC extra, the payload's trailing zero bytes cut), without the
message object, header object and CRC object it builds per frame. Both sides of the wire use it (the simulator
for HIL_SENSOR / HIL_GPS / HIL_STATE_QUATERNION, the embedded autopilot for HIL_ACTUATOR_CONTROLS), as they both
use pymavlink: the layout, field order and CRC extra are pymavlink's own (the message class's)."""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink

_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")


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
        self._wire = tuple((message_class.orders.index(w), message_class.lengths[w]) for w in range(n))
        """(declaration index, values) of each wire field: pymavlink sends the fields sorted by size."""

    def pack(self, *fields) -> bytes:
        """One frame of the fields in the order the message declares them (`<name>_encode`'s arguments), arrays
        as sequences."""
        flat: list = []
        for index, count in self._wire:
            if count == 1:
                flat.append(fields[index])
            else:
                flat.extend(fields[index])
        payload = self._payload.pack(*flat)
        n = len(payload)
        while n > 1 and payload[n - 1] == 0:
            n -= 1
        mav = self._mav
        frame = _HEADER.pack(253, n, 0, 0, mav.seq, mav.srcSystem, mav.srcComponent, self._msg_id & 0xFFFF,
                             self._msg_id >> 16) + payload[:n]
        return frame + _CRC.pack(mavlink.x25crc(frame[1:] + self._crc_extra).crc)
