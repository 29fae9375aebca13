"""Test helpers: the lockstep SITL's USB link bridged to a UDP port (a ground-station
command in another process listens there with pymavlink's udpin:), paced against the
wall clock, and an attitude that turns the vehicle through every orientation."""
from __future__ import annotations

import math
import socket
import threading
import time
from typing import Callable

from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def turning_q(t: float) -> list[float]:
    """[w, x, y, z] of a slow tumble whose body axes sweep every direction within ~6 s."""
    yaw, pitch, roll = 3.9 * t, 1.4 * math.sin(1.1 * t), 2.4 * t
    cy, sy, cp, sp, cr, sr = (math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2),
                              math.cos(roll / 2), math.sin(roll / 2))
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy]


def hold_turning(sitl: Sitl, t: float) -> None:
    """The vehicle held at 1 m in the attitude turning_q(t)."""
    sitl.world.set_state([0.0, 0.0, 1.0, *turning_q(t), 0.0, 0.0])
    sitl.truth = sitl.world.truth()


class UdpSitl:
    """A Sitl in a background thread, its USB link on UDP: the vehicle sends to
    127.0.0.1:``port`` and takes what comes back. ``each(sitl, t)`` runs before every
    step; the simulation runs at most ``speed`` times the wall clock."""

    def __init__(self, cfg: SitlConfig, each: Callable[[Sitl, float], None] | None = None, speed: float = 1.0):
        self.port = free_port()
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.sitl = Sitl(cfg, on_tx=self._tx)
        self.each, self.speed = each, speed
        self.steps = 0
        self._stop = threading.Event()
        self._th = threading.Thread(target=self._run, daemon=True)

    @property
    def link(self) -> str:
        return f"udpin:127.0.0.1:{self.port}"

    def _tx(self, link: int, data: bytes, t_us: int) -> None:
        if link == LINK_USB:
            for k in range(0, len(data), 1024):
                self.sock.sendto(data[k:k + 1024], ("127.0.0.1", self.port))

    def _run(self) -> None:
        t0 = time.monotonic()
        s = self.sitl
        while not self._stop.is_set():
            t = self.steps * s.cfg.dt_us * 1e-6
            if self.each is not None:
                self.each(s, t)
            try:
                while True:
                    data = self.sock.recv(4096)
                    s.lib.ah_app_link_feed(LINK_USB, data, len(data))
            except (BlockingIOError, InterruptedError):
                pass
            s.step()
            self.steps += 1
            lag = t / self.speed - (time.monotonic() - t0)
            if lag > 0:
                time.sleep(lag)

    def __enter__(self) -> "UdpSitl":
        self._th.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._th.join(timeout=10)
        self.sock.close()
