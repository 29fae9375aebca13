"""XH430 simulators on a real serial line: baud rates, ID collisions, a pty.

``Rs485Bus`` (xh430.py) assumes every servo listens at the master's rate and has a
unique ID. Bring-up starts from neither: servos ship at 57,600 bps with ID 1 (ROBOTIS
e-manual, XH430-W210 control table, Baud Rate (8) and ID (7)). This module adds:

- **Baud rate**: a servo hears an instruction only when the line runs at its Baud
  Rate register's rate within 3 % (8N1 UARTs tolerate about that); otherwise it sees
  framing garbage and never answers. The rate is taken when the instruction arrives,
  so a WRITE to Baud Rate is answered at the old rate and the new one applies from
  the next instruction ("the changed baud takes effect after the status packet").
- **Collisions**: replies that overlap in time are merged byte slot by byte slot
  (bitwise AND, a wired-AND stand-in for two RS485 drivers fighting). Two identical
  replies sent at the same instant therefore pass intact (two factory servos answer
  a PING with the same bytes), differing ones (Present Position of two horns) end up
  with a bad CRC, as on a real bus.
- ``PtyServoLine``: the servos behind a pseudo-terminal, served by a thread. The
  master opens ``.port`` with pyserial at any baud; the thread reads the baud the
  master set back from the pty (TCGETS2, so 3 M / 4.5 M custom rates work too) and
  answers only at a matching rate.
"""
from __future__ import annotations

import fcntl
import os
import select
import struct
import threading
import tty
from typing import Callable, Iterable

from .xh430 import XH430

__all__ = ["BAUD_BY_CODE", "servo_baud", "rates_match", "Xh430Line", "PtyServoLine"]

#: Baud Rate register (8) codes of the X series (ROBOTIS e-manual, control_table_baudrate_2)
BAUD_BY_CODE = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000,
                7: 4_500_000}


def servo_baud(servo: XH430) -> int:
    """The rate the servo's UART runs at (Baud Rate register)."""
    return BAUD_BY_CODE[servo.get("baud_rate")]


def rates_match(a: float, b: float, tolerance: float = 0.03) -> bool:
    return a > 0 and b > 0 and abs(a - b) <= tolerance * max(a, b)


def _merge(replies: list[tuple[float, bytes]], byte_time_us: float) -> list[tuple[float, bytes]]:
    """Overlapping transmissions -> what the line carries, in time order.

    Replies that overlap nobody pass unchanged; a cluster of overlapping ones becomes one
    transmission from the cluster's first start, byte slots (rounded to whole byte times
    from that start) ANDed together."""
    if len(replies) < 2:
        return replies
    order = sorted(range(len(replies)), key=lambda k: replies[k][0])  # stable
    out: list[tuple[float, bytes]] = []
    i = 0
    while i < len(order):
        start0, data0 = replies[order[i]]
        end = start0 + len(data0) * byte_time_us
        j = i + 1
        while j < len(order) and replies[order[j]][0] < end:
            s, d = replies[order[j]]
            end = max(end, s + len(d) * byte_time_us)
            j += 1
        if j == i + 1:
            out.append((start0, data0))
        else:
            slots = bytearray()
            for k in order[i:j]:
                s, d = replies[k]
                first = round((s - start0) / byte_time_us)
                if len(slots) < first + len(d):
                    slots += b"\xff" * (first + len(d) - len(slots))
                for m, b in enumerate(d):
                    slots[first + m] &= b
            out.append((start0, bytes(slots)))
        i = j
    return out


class Xh430Line:
    """Servos on one half-duplex line, seen from a master running at ``baud``."""

    def __init__(self, servos: Iterable[XH430]) -> None:
        self.servos = list(servos)
        self.lock = threading.Lock()  # the pty thread and a test both touch the servos

    def transmit(self, data: bytes, baud: float) -> list[tuple[float, bytes]]:
        """Instruction bytes at ``baud`` -> [(start after the instruction [us], bytes on the line)]."""
        bt = 1e7 / baud
        with self.lock:
            listeners = [s for s in self.servos if rates_match(servo_baud(s), baud)]
            replies = [r for s in listeners for r in s.receive(data)]
        # a SYNC/BULK READ's replies follow one another in request order; replies with the
        # same order (unicast to one ID) all start after their own return delay: they collide
        out, t = [], 0.0
        for order in sorted({r.order for r in replies}):
            end = t
            for r in (r for r in replies if r.order == order):
                start = t + r.delay_us
                out.append((start, r.data))
                end = max(end, start + len(r.data) * bt)
            t = end
        return _merge(out, bt)


_TCGETS2 = 0x802C542A  # Linux asm-generic ioctl: struct termios2 (c_ispeed / c_ospeed at 36 / 40)


def pty_baud(fd: int) -> int:
    """The output baud rate set on a pty (by either end), custom rates included."""
    buf = bytearray(44)
    fcntl.ioctl(fd, _TCGETS2, buf)
    return struct.unpack_from("<I", buf, 40)[0]


class PtyServoLine:
    """``with PtyServoLine([XH430(1), ...]) as line:`` then open ``line.port`` with pyserial.

    ``on_bytes(data, baud)`` (optional) sees every chunk the master sent, for tests that
    compare packets with an independent encoder. ``dead=True`` models a cable that is
    plugged in but no servo ever answers (power off)."""

    def __init__(self, servos: Iterable[XH430], on_bytes: Callable[[bytes, int], None] | None = None) -> None:
        self.line = Xh430Line(servos)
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
    def servos(self) -> list[XH430]:
        return self.line.servos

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
            for _start, reply in self.line.transmit(data, baud):
                os.write(self._master, reply)
