"""Telemetry logs in the .tlog format that QGroundControl and MAVProxy write.

A .tlog is a plain sequence of records: an 8-byte big-endian timestamp (microseconds
since the Unix epoch) followed by one raw MAVLink packet. pymavlink reads it back
(``mavutil.mavlink_connection("x.tlog")``, ``mavlogdump.py``). The writer flushes
every record to the operating system at once, so a killed process loses nothing
that it had received, and asks the disk to sync at most once a second, so a power
cut loses at most the last second.
"""
from __future__ import annotations

import errno
import os
import struct
import time
from pathlib import Path
from typing import Any, Iterator

__all__ = ["TlogWriter", "read_messages", "count_messages"]

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append-only .tlog writer; use as a context manager."""

    def __init__(self, path: str | Path, sync_interval_s: float = 1.0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # unbuffered: each write() is one system call, nothing waits in a user buffer
        self._fh = open(self.path, "ab", buffering=0)
        self._sync_interval = sync_interval_s
        self._last_sync = time.monotonic()
        self.records = 0
        self.bytes = 0

    def write(self, packet: bytes, t_us: int | None = None) -> None:
        """One raw MAVLink packet (e.g. ``msg.get_msgbuf()``) with its receive time."""
        if not packet:
            return
        stamp = int(time.time() * 1e6) if t_us is None else int(t_us)
        self._fh.write(_STAMP.pack(stamp) + bytes(packet))
        self.records += 1
        self.bytes += 8 + len(packet)
        now = time.monotonic()
        if now - self._last_sync >= self._sync_interval:
            self._sync()
            self._last_sync = now

    def _sync(self) -> None:
        try:
            os.fsync(self._fh.fileno())
        except OSError as e:
            if e.errno not in (errno.EINVAL, errno.ENOTSUP):  # a pipe or a device that cannot sync
                raise

    def close(self) -> None:
        if not self._fh.closed:
            try:
                self._sync()
            finally:
                self._fh.close()

    def __enter__(self) -> "TlogWriter":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def read_messages(path: str | Path, types: list[str] | None = None) -> Iterator[Any]:
    """Every decodable message of a tlog (pymavlink, project dialect), in order.

    Each message carries ``_timestamp`` (seconds, from the record header)."""
    from .dialect import connect

    conn = connect(str(path), robust_parsing=True)
    try:
        while True:
            msg = conn.recv_match(type=types, blocking=False)
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                continue
            yield msg
    finally:
        conn.close()


def count_messages(path: str | Path) -> dict[str, int]:
    """Messages per type in a tlog."""
    counts: dict[str, int] = {}
    for m in read_messages(path):
        counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
    return counts


def frame_size(buf: bytes | bytearray, i: int) -> int | None:
    """Length in bytes of the MAVLink frame whose start marker is buf[i], from its header:
    MAVLink 2 (0xFD): header 10 + payload + checksum 2, + a 13-byte signature when
    incompatibility flag bit 0 is set; MAVLink 1 (0xFE): header 6 + payload + checksum 2.
    None while the length bytes have not arrived; ValueError for a byte that starts no frame."""
    b = buf[i]
    if b == 0xFD:
        return 12 + buf[i + 1] + (13 if buf[i + 2] & 0x01 else 0) if len(buf) - i >= 3 else None
    if b == 0xFE:
        return 8 + buf[i + 1] if len(buf) - i >= 2 else None
    raise ValueError(f"0x{b:02x} starts no MAVLink frame")


class FrameSplitter:
    """Cuts a byte stream from a trusted MAVLink sender (our own firmware) into whole
    frames by their length fields, without decoding them: what a tlog needs, at a
    fraction of a full parse. Bytes before a start marker are skipped; a partial
    frame waits for the next ``feed``."""

    _STARTS = (0xFD, 0xFE)  # MAVLink 2, MAVLink 1

    def __init__(self) -> None:
        self._buf = bytearray()
        self.skipped = 0

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        out: list[bytes] = []
        i, n = 0, len(buf)
        while i < n:
            if buf[i] not in self._STARTS:
                i += 1
                self.skipped += 1
                continue
            size = frame_size(buf, i)
            if size is None or n - i < size:
                break
            out.append(bytes(buf[i:i + size]))
            i += size
        del buf[:i]
        return out
