"""A ground-station session: one link, reconnecting on its own, logging every
message to a .tlog and feeding a Telemetry. Used by `aerohook gcs`."""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Callable

from ..mavlink.tlog import TlogWriter
from .telemetry import Telemetry

__all__ = ["GcsSession"]


class GcsSession:
    """Owns the connection; call ``poll()`` in a loop."""

    def __init__(self, url: str, baud: int = 57600, log_path: Path | None = None,
                 link_timeout_s: float = 5.0, source_system: int = 255,
                 connect: Callable[..., Any] | None = None):
        from ..mavlink.dialect import connect as default_connect

        self.url, self.baud = url, baud
        self.telemetry = Telemetry()
        self.log = TlogWriter(log_path) if log_path else None
        self.link_timeout_s = link_timeout_s
        self.source_system = source_system
        self._connect = connect or default_connect
        self.conn: Any = None
        self.reconnects = 0
        self._opened_at = 0.0
        self._last_hb_sent = 0.0
        self.last_error = ""
        # every frame the vehicle sent, whole and unchanged (aerohook gcs --serve: the router)
        self.forward: Callable[[bytes], None] | None = None

    def _open(self) -> None:
        self.conn = self._connect(self.url, baud=self.baud, source_system=self.source_system,
                                  robust_parsing=True, autoreconnect=True)
        self._opened_at = time.monotonic()

    def close(self) -> None:
        if self.conn is not None:
            try:
                self.conn.close()
            except OSError:
                pass
            self.conn = None
        if self.log is not None:
            self.log.close()

    def poll(self, timeout: float = 0.1) -> int:
        """Receive what is waiting (up to ``timeout``); returns messages handled."""
        now = time.monotonic()
        if self.conn is None:
            try:
                self._open()
            except (OSError, ValueError) as exc:
                self.last_error = f"cannot open {self.url}: {exc}"
                time.sleep(min(timeout, 1.0))
                return 0
        n = 0
        try:
            if now - self._last_hb_sent >= 1.0:   # the vehicle's GCS-lost failsafe watches this
                self.conn.mav.heartbeat_send(6, 8, 0, 0, 0)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
                self._last_hb_sent = now
            end = now + timeout
            while True:
                msg = self.conn.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
                if msg is None:
                    break
                if msg.get_type() == "BAD_DATA":
                    continue
                t = time.monotonic()
                if self.forward is not None:
                    self.forward(bytes(msg.get_msgbuf()))
                self.telemetry.update(msg, t)
                if self.log is not None:
                    self.log.write(msg.get_msgbuf())
                n += 1
                if time.monotonic() >= end:
                    break
        except (OSError, ValueError) as exc:
            self.last_error = f"link error: {exc}"
            self._drop()
            return n
        # a link that delivered nothing for link_timeout_s is reopened (radio out of
        # range, USB re-enumerated); the telemetry keeps its history
        last = self.telemetry.last_message or self._opened_at
        if time.monotonic() - max(last, self._opened_at) > self.link_timeout_s:
            self.last_error = f"no data for {self.link_timeout_s:g} s: reconnecting to {self.url}"
            self._drop()
        return n

    def write(self, frame: bytes) -> bool:
        """A ground station's frame to the vehicle (False: the link is down)."""
        if self.conn is None:
            return False
        try:
            self.conn.write(frame)
        except (OSError, ValueError):
            return False
        return True

    def _drop(self) -> None:
        try:
            if self.conn is not None:
                self.conn.close()
        except OSError:
            pass
        self.conn = None
        self.reconnects += 1
        print(f"aerohook gcs: {self.last_error}", file=sys.stderr)
