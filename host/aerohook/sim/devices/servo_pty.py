"""The C++ XH430 servo chain (fast_xh430.py) behind a pseudo-terminal, for the host servo
tools' tests: the master opens ``.port`` with pyserial at any baud; a thread reads the baud
the master set back from the pty (TCGETS2, so 3 M / 4.5 M custom rates work too) and the
servos answer only at their own Baud Rate (8N1 UARTs tolerate about 3 %), replies that
overlap merged as on the wire (the chain's line mode, ah_fast_dxl_transmit_line)."""
from __future__ import annotations

import fcntl
import os
import select
import struct
import threading
import tty
from typing import Callable, Iterable

from .fast_xh430 import FastServoView

__all__ = ["PtyServoLine", "pty_baud"]

_TCGETS2 = 0x802C542A  # Linux asm-generic ioctl: struct termios2 (c_ispeed / c_ospeed at 36 / 40)


def pty_baud(fd: int) -> int:
    """The output baud rate set on a pty (by either end), custom rates included."""
    buf = bytearray(44)
    fcntl.ioctl(fd, _TCGETS2, buf)
    return struct.unpack_from("<I", buf, 40)[0]


class PtyServoLine:
    """``with PtyServoLine(FastServos((1, 1)).servos) as line:`` then open ``line.port`` with pyserial.

    ``on_bytes(data, baud)`` (optional) sees every chunk the master sent, for tests that
    compare packets with an independent encoder. ``dead=True`` models a cable that is
    plugged in but no servo ever answers (power off)."""

    def __init__(self, servos: Iterable[FastServoView], on_bytes: Callable[[bytes, int], None] | None = None) -> None:
        self._servos = list(servos)
        if not self._servos:
            raise ValueError("a servo line needs the servos of one chain")
        self._chain = self._servos[0].chain
        if self._servos != self._chain.servos:
            raise ValueError("the line carries the whole chain (every servo of one FastServos)")
        self._lock = threading.Lock()
        self.on_bytes = on_bytes
        self.dead = False
        self.unplug_after: int | None = None  # pull the adapter out after this many chunks
        self.chunks: list[tuple[int, bytes]] = []
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, name="xh430-pty", daemon=True)

    @property
    def servos(self) -> list[FastServoView]:
        return self._servos

    def __enter__(self) -> "PtyServoLine":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        for fd in (self._master, self._slave):
            if fd >= 0:
                os.close(fd)
        self._master = self._slave = -1

    def _serve(self) -> None:
        while not self._stop.is_set():
            r, _, _ = select.select([self._master], [], [], 0.05)
            if not r:
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:
                return
            baud = pty_baud(self._master)
            self.chunks.append((baud, data))
            if self.on_bytes is not None:
                self.on_bytes(data, baud)
            if self.dead:
                continue
            if self.unplug_after is not None and len(self.chunks) >= self.unplug_after:
                self._stop.set()
                os.close(self._master)
                self._master = -1  # never closed twice (the number may belong to someone else by then)
                return
            with self._lock:
                replies = self._chain.transmit_line(data, baud)
            for _start, reply in replies:
                os.write(self._master, reply)
