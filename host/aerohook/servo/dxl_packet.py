"""DYNAMIXEL Protocol 2.0 framing on the host (the servo tools of this package, and tests):
CRC-16, byte stuffing, packet building and a streaming packet parser (Dynamixel Protocol
2.0: packet, instruction, status, CRC).

Written from the protocol description, independently of the firmware's C++ framing and of
the C++ servo model's, so that each checks the other.
"""
from __future__ import annotations

from dataclasses import dataclass

HEADER = b"\xff\xff\xfd\x00"
BROADCAST_ID = 0xFE
STATUS = 0x55


def _crc_table() -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
        table.append(crc)
    return tuple(table)


#: CRC-16/UMTS of each byte value from a zero register (the bitwise definition, run once)
CRC_TABLE = _crc_table()


def crc16(data: bytes, crc: int = 0) -> int:
    """CRC-16/UMTS: polynomial 0x8005, init 0, MSB first, no reflection, no final XOR
    (table-driven: one lookup per byte)."""
    table = CRC_TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFF00) ^ table[(crc >> 8) ^ byte]
    return crc


def stuff(body: bytes, before: bytes = b"\x00\x00") -> bytes:
    """Inserts 0xFD after every FF FF FD in body (instruction + parameters).

    ``before`` are the two unstuffed bytes preceding body (the length field): the
    pattern test looks at the original byte sequence, as ROBOTIS's addStuffing does.
    """
    if 0xFD not in body:  # nothing to stuff (the common case): FF FF FD needs an FD
        return bytes(body)
    out = bytearray()
    seq = bytearray(before)
    for b in body:
        out.append(b)
        seq.append(b)
        if b == 0xFD and seq[-2] == 0xFF and seq[-3] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    """Removes the 0xFD inserted after FF FF FD."""
    if b"\xff\xff\xfd" not in body:  # nothing was stuffed (the common case)
        return bytes(body)
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if body[i] == 0xFD and len(out) >= 3 and out[-2] == 0xFF and out[-3] == 0xFF \
                and i + 1 < len(body) and body[i + 1] == 0xFD:
            i += 1  # skip the stuffed copy
        i += 1
    return bytes(out)


def packet(dxl_id: int, inst: int, params: bytes = b"") -> bytes:
    """A complete packet: header, id, stuffed length, stuffed inst + params, CRC."""
    n = len(params) + 3
    body = stuff(bytes([inst]) + bytes(params), bytes([n & 0xFF, n >> 8]))
    length = len(body) + 2
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    crc = crc16(head + body)
    return head + body + bytes([crc & 0xFF, crc >> 8])


def status_packet(dxl_id: int, error: int, params: bytes = b"") -> bytes:
    return packet(dxl_id, STATUS, bytes([error & 0xFF]) + bytes(params))


@dataclass
class Frame:
    dxl_id: int
    inst: int
    params: bytes
    crc_ok: bool


class FrameParser:
    """Streaming parser: feed bytes, get complete frames (with a CRC verdict).

    A candidate whose length is implausible is dropped one byte at a time and the
    remainder rescanned, so garbage never hides a following packet.
    """

    def __init__(self, max_length: int = 1024) -> None:
        self._buf = bytearray()
        self._max = max_length

    def same_state(self, other: "FrameParser") -> bool:
        """True when this parser would frame any input exactly as ``other`` does."""
        return self._max == other._max and self._buf == other._buf

    def copy_state(self, other: "FrameParser") -> None:
        self._buf[:] = other._buf

    def feed(self, data: bytes) -> list[Frame]:
        self._buf += data
        frames: list[Frame] = []
        buf = self._buf
        while True:
            start = buf.find(HEADER)
            if start < 0:
                # keep a possible partial header at the end
                keep = 0
                for k in (3, 2, 1):
                    if len(buf) >= k and HEADER.startswith(bytes(buf[-k:])):
                        keep = k
                        break
                del buf[: len(buf) - keep]
                break
            del buf[:start]
            if len(buf) < 7:
                break
            length = buf[5] | (buf[6] << 8)
            if length < 3 or length > self._max:
                del buf[:1]
                continue
            total = 7 + length
            if len(buf) < total:
                break
            raw = bytes(buf[:total])
            crc_ok = crc16(raw[:-2]) == (raw[-2] | (raw[-1] << 8))
            if not crc_ok:
                # report it (a servo answers a CRC error) but rescan from the next byte
                frames.append(Frame(raw[4], raw[7], b"", False))
                del buf[:1]
                continue
            body = unstuff(raw[7:-2])
            frames.append(Frame(raw[4], body[0], body[1:], True))
            del buf[:total]
        return frames
