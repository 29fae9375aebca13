"""The Teensy's Dynamixel bus from the ground: MAVLink SERIAL_CONTROL (common message
126), the way ArduPilot's GPS pass-through works. Each instruction packet goes to
device SERIAL_CONTROL_SERIAL1 with EXCLUSIVE (the firmware stops its servo chain and
hands the UART over), RESPOND + MULTI (what the bus answers within ``timeout`` ms comes
back in 70-byte replies, the last one shorter, possibly empty) and the bus rate in
``baudrate``. Closing sends one message without EXCLUSIVE: the bus goes back to the
chain. The firmware refuses while armed, and refuses to arm meanwhile."""
from __future__ import annotations

import math
import time

from .transport import TransportError

DEVICE = 101  # SERIAL_CONTROL_SERIAL1: the Dynamixel UART in the firmware's port plan
FLAG_REPLY, FLAG_RESPOND, FLAG_EXCLUSIVE, FLAG_MULTI = 1, 2, 4, 16
CHUNK = 70


class MavSerialTransport:
    """Same calls as SerialTransport; ``conn`` is an open pymavlink connection (tests),
    otherwise ``port`` is opened at ``link_baud`` (the Teensy's USB serial ignores it)."""

    def __init__(self, port: str, baud: int = 57600, link_baud: int = 115200, conn=None,
                 heartbeat_timeout_s: float = 5.0) -> None:
        from ..mavlink import dialect as mavlink_dialect

        self.port = port
        self.baud = baud
        self.notes: list[str] = []  # the firmware's STATUSTEXT about the pass-through
        if conn is None:
            try:
                conn = mavlink_dialect.connect(port, baud=link_baud, source_system=255, source_component=190)
            except Exception as exc:  # pymavlink raises whatever the OS / pyserial raised
                from .transport import _reason

                raise TransportError(f"cannot open {port}: {_reason(exc)}") from None
        self.conn = conn
        self._rx = bytearray()
        self._window_open = False
        self._owned = False
        self.grace_s = 2.0
        hb = self._wait_heartbeat(heartbeat_timeout_s)
        if hb is None:
            self.close()
            raise TransportError(f"no MAVLink HEARTBEAT on {port} within {heartbeat_timeout_s:g} s: "
                                 "is it the Teensy running aerohook?")
        self.target = hb.get_srcSystem()

    def _wait_heartbeat(self, timeout_s: float):
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.conn.mav.heartbeat_send(6, 8, 0, 0, 0)  # MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID
            m = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.2)
            if m is not None and m.get_srcSystem() != 255:
                return m
        return None

    def set_baud(self, baud: int) -> None:
        self.baud = baud  # carried by every request

    def _request(self, data: bytes, flags: int, window_ms: int) -> None:
        payload = bytes(data).ljust(CHUNK, b"\0")
        try:
            self.conn.mav.serial_control_send(DEVICE, flags, window_ms, self.baud, len(data), list(payload))
        except OSError as exc:
            raise TransportError(f"{self.port}: write failed ({exc}): unplugged?") from None

    def write(self, data: bytes, reply_window_s: float = 0.0) -> None:
        window_ms = min(65535, int(math.ceil(max(0.0, reply_window_s) * 1000.0)) + 2)
        chunks = [data[k:k + CHUNK] for k in range(0, len(data), CHUNK)] or [b""]
        for k, c in enumerate(chunks):
            last = k == len(chunks) - 1
            self._request(c, FLAG_EXCLUSIVE | (FLAG_RESPOND | FLAG_MULTI if last else 0), window_ms if last else 0)
        self._owned = True
        self._window_open = True

    def read(self, deadline: float) -> bytes:
        # the firmware always closes a reply window with a short (maybe empty) reply: while
        # one is open, wait for it a little past the bus-time deadline (a busy USB host,
        # a vehicle loop slower than real time in SITL) rather than lose the reply
        deadline += self.grace_s
        while True:
            if self._rx:
                out = bytes(self._rx)
                self._rx.clear()
                return out
            if not self._window_open:
                return b""  # the firmware closed the reply window: nothing more will come
            left = deadline - time.monotonic()
            if left <= 0:
                return b""
            try:
                m = self.conn.recv_match(type=["SERIAL_CONTROL", "STATUSTEXT"], blocking=True, timeout=min(left, 0.05))
            except OSError as exc:
                raise TransportError(f"{self.port}: read failed ({exc}): unplugged?") from None
            if m is None:
                continue
            if m.get_type() == "STATUSTEXT":
                text = m.text
                if "pass-through" in text:
                    self.notes.append(text)
                if "refused" in text:
                    self._window_open = False
                    raise TransportError(f"the vehicle says: {text} (disarm first)")
                continue
            if m.device != DEVICE or not (m.flags & FLAG_REPLY):
                continue
            self._rx += bytes(m.data[:m.count])
            if m.count < CHUNK:
                self._window_open = False

    def discard_input(self) -> None:
        self._rx.clear()

    def close(self) -> None:
        try:
            if self._owned:
                self._request(b"", 0, 0)  # without EXCLUSIVE: the bus goes back to the servo chain
                self._owned = False
            self.conn.close()
        except Exception:  # a vanished port must not hide the real error
            pass
