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


class FrameSplitter:
    """Cuts a byte stream from a trusted MAVLink sender (our own firmware) into whole
    frames by their length fields, without decoding them: what a tlog needs, at a
    fraction of a full parse. Bytes before a start marker are skipped; a partial
    frame waits for the next ``feed``."""

    _V2, _V1 = 0xFD, 0xFE

    def __init__(self) -> None:
        self._buf = bytearray()
        self.skipped = 0

    def feed(self, data: bytes) -> list[bytes]:
        buf = self._buf
        buf += data
        out: list[bytes] = []
        i, n = 0, len(buf)
        while i < n:
            b = buf[i]
            if b == self._V2:
                if n - i < 3:
                    break
                size = 12 + buf[i + 1] + (13 if buf[i + 2] & 0x01 else 0)  # header 10 + crc 2 (+ signature)
            elif b == self._V1:
                if n - i < 2:
                    break
                size = 8 + buf[i + 1]
            else:
                i += 1
                self.skipped += 1
                continue
            if n - i < size:
                break
            out.append(bytes(buf[i:i + size]))
            i += size
        del buf[:i]
        return out
