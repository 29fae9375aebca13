"""Byte pipes to a Dynamixel bus: a serial port (U2D2 / any USB-RS485 adapter, or a pty
in the tests) through pyserial. The pass-through pipe through the Teensy is
``passthrough.MavSerialTransport``; both offer the same five calls."""
from __future__ import annotations

import time
from typing import Protocol


class TransportError(Exception):
    """The port cannot be opened or has gone away (one line, for the user)."""


class Transport(Protocol):
    baud: int

    def set_baud(self, baud: int) -> None: ...
    # reply_window_s: how long the replies take on the bus (a pass-through collects that long)
    def write(self, data: bytes, reply_window_s: float = 0.0) -> None: ...
    def read(self, deadline: float) -> bytes: ...  # what arrives before time.monotonic() > deadline
    def discard_input(self) -> None: ...
    def close(self) -> None: ...


class SerialTransport:
    """pyserial port (``serial_for_url``: device paths and URLs such as ``loop://``)."""

    def __init__(self, port: str, baud: int = 57600) -> None:
        import serial  # pyserial; imported here so the CLI stays cheap to start

        self._errors: tuple[type[BaseException], ...] = (serial.SerialException, OSError, ValueError)
        try:
            import termios  # tcdrain on a vanished tty raises termios.error, not OSError

            self._errors += (termios.error,)
        except ImportError:  # not POSIX
            pass
        try:
            self._s = serial.serial_for_url(port, baudrate=baud, timeout=0, write_timeout=1.0)
        except self._errors as exc:
            raise TransportError(f"cannot open {port}: {_reason(exc)}") from None
        self.port = port
        self.baud = baud

    def set_baud(self, baud: int) -> None:
        try:
            self._s.flush()  # the bytes already queued leave at the old rate
            self._s.baudrate = baud
        except self._errors as exc:
            raise TransportError(f"{self.port}: cannot set {baud} bps: {_reason(exc)}") from None
        self.baud = baud

    def write(self, data: bytes, reply_window_s: float = 0.0) -> None:
        try:
            self._s.write(data)
            self._s.flush()
        except self._errors as exc:
            raise TransportError(f"{self.port}: write failed ({_reason(exc)}): unplugged?") from None

    def read(self, deadline: float) -> bytes:
        out = bytearray()
        try:
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    return bytes(out)
                self._s.timeout = min(left, 0.005)
                chunk = self._s.read(max(1, self._s.in_waiting))
                if chunk:
                    out += chunk
                    return bytes(out) + self._drain()
        except self._errors as exc:
            raise TransportError(f"{self.port}: read failed ({_reason(exc)}): unplugged?") from None

    def _drain(self) -> bytes:
        self._s.timeout = 0
        return self._s.read(self._s.in_waiting) if self._s.in_waiting else b""

    def discard_input(self) -> None:
        try:
            self._s.reset_input_buffer()
        except self._errors as exc:
            raise TransportError(f"{self.port}: {_reason(exc)}: unplugged?") from None

    def close(self) -> None:
        try:
            self._s.close()
        except Exception:  # closing a port that vanished must not hide the real error
            pass


_ERRNO = {2: "no such device (unplugged?)", 13: "permission denied (on Linux: add yourself to the dialout group)",
          16: "busy (another program has it open)", 5: "input/output error (unplugged?)",
          6: "no such device or address (unplugged?)", 19: "no such device (unplugged?)"}


def _reason(exc: BaseException) -> str:
    code = getattr(exc, "errno", None)
    if code is None and exc.args and isinstance(exc.args[0], int):
        code = exc.args[0]
    if code in _ERRNO:
        return _ERRNO[code]
    text = str(exc).strip().splitlines()
    return text[-1] if text else type(exc).__name__
