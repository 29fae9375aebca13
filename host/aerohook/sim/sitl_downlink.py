"""The frames of a firmware link a reader wants, picked out of the byte stream by their
MAVLink 2 header before pymavlink decodes them.

The USB link carries the whole telemetry stream (about 900 messages per simulated
second); a mission's ground station reads three kinds of them, and decoding every frame
in pymavlink cost more than the simulation step itself. The header says each frame's
length (``0xFD``, payload length, incompatibility flags (bit 0: a 13-byte signature
follows), compatibility flags, sequence, system, component, 24-bit message id, then the
payload and a 2-byte checksum), so whole frames pass on and the others are skipped
unread. Anything that is not a MAVLink 2 frame start (a MAVLink 1 frame, stray bytes)
sends the stream to the parser unfiltered from there on, as before.
"""
from __future__ import annotations

from ..mavlink.tlog import frame_size

__all__ = ["FrameFilter"]

_STX2 = 0xFD
_HEADER = 10      # magic .. msgid: what must have arrived to read the message id


class FrameFilter:
    """Feed it link bytes in order; it returns the bytes of the wanted frames, whole."""

    def __init__(self, wanted: set[int]) -> None:
        self.wanted = frozenset(wanted)
        self._rest = b""
        self.passthrough = False  # a byte that is no frame start was seen: everything passes

    def feed(self, data: bytes) -> bytes:
        if self.passthrough:
            return data
        buf = self._rest + data if self._rest else data
        out: list[bytes] = []
        i, n = 0, len(buf)
        while i < n:
            if buf[i] != _STX2:
                self.passthrough = True
                out.append(buf[i:])
                self._rest = b""
                return b"".join(out)
            if n - i < _HEADER:
                break
            size = frame_size(buf, i)
            if n - i < size:
                break
            if (buf[i + 7] | buf[i + 8] << 8 | buf[i + 9] << 16) in self.wanted:
                out.append(buf[i:i + size])
            i += size
        self._rest = buf[i:]
        return b"".join(out)
