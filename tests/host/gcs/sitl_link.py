"""The SITL process (build/sitl/aerohook_sitl: the flight application on the bench,
in real time) on a free UDP port, and a pymavlink ground station talking to it."""
from __future__ import annotations

import socket
import subprocess
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from aerohook.mavlink import dialect as mavlink_dialect

ROOT = Path(__file__).resolve().parents[3]
SITL = ROOT / "build" / "sitl" / "aerohook_sitl"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def sitl(duration: float = 60.0, link: str = "usb", extra: tuple[str, ...] = ()):
    port = free_port()
    proc = subprocess.Popen([str(SITL), "--port", str(port), "--link", link, "--duration", str(duration),
                             "--speed", "1", *extra], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        yield port
    finally:
        proc.kill()
        proc.wait(timeout=10)


class Station:
    """pymavlink GCS (sysid 255) with helpers that wait for one answer."""

    def __init__(self, port: int):
        self.D = mavlink_dialect.load()
        self.m = mavlink_dialect.connect(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
        # the SITL answers whoever sent last: repeat until it has bound its port and heard us
        end = time.time() + 15
        while True:
            self.m.mav.heartbeat_send(6, 8, 0, 0, 0)
            if self.m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5) is not None:
                break
            assert time.time() < end, "no HEARTBEAT"
        # a GCS heartbeat at 1 Hz, or the vehicle's GCS-loss failsafe takes over
        self._stop = threading.Event()
        threading.Thread(target=self._beat, daemon=True).start()

    def _beat(self) -> None:
        while not self._stop.wait(1.0):
            self.m.mav.heartbeat_send(6, 8, 0, 0, 0)

    def close(self) -> None:
        self._stop.set()

    def command(self, cmd: int, *p: float) -> int:
        pp = list(p) + [0.0] * (7 - len(p))
        self.m.mav.command_long_send(1, 1, cmd, 0, *pp)
        return self.ack(cmd)

    def ack(self, cmd: int, timeout: float = 3.0) -> int:
        end = time.time() + timeout
        while time.time() < end:
            a = self.m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
            if a is not None and a.command == cmd:
                return a.result
        raise AssertionError(f"no COMMAND_ACK for {cmd}")

    def wait(self, kind: str | list[str], timeout: float = 3.0, cond=lambda m: True):
        end = time.time() + timeout
        while time.time() < end:
            msg = self.m.recv_match(type=kind, blocking=True, timeout=0.2)
            if msg is not None and cond(msg):
                return msg
        return None
