"""The flying SITL (`aerohook sim`: the whole firmware in lockstep with the simulated
world) serving ground stations, for the real-client tests: `--idle` (no scripted
flight: the clients fly it), paced to the wall clock, on free loopback ports.

Waits count simulated seconds (``FlyingSitl.wait``): a loaded machine slows the
simulator below its pace, and a wall-clock budget alone would then run out while the
vehicle is still on its way (a wait also lasts at least as many wall seconds, for a
client the load slows). The simulated time is the firmware's own stamp
(time_boot_ms) on its telemetry, read by a listening station on the same port. A
simulator that stops stamping for ``STALL_S`` wall seconds ends every wait. A failed
test shows the end of the log of every simulator that ran during it (conftest.py)."""
from __future__ import annotations

import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from aerohook.gcs.router import frame_ids
from helpers.net import free_port

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
PACE = 2.0  # simulated seconds per wall second: MAVSDK's and MAVProxy's own timeouts are wall-clock, all far above
STALL_S = 60.0  # [s wall] without a new time stamp: the simulator is gone or hung
RUN: list["FlyingSitl"] = []  # every simulator this process started, for the failure report


class SimClock:
    """The simulator's time [s]: the latest ATTITUDE.time_boot_ms a listening station on
    the port hears. Frames are cut by their length fields and only ATTITUDE's first
    field is read (common.xml: uint32 time_boot_ms at offset 0), not a full decode of
    the whole USB stream, so the listener costs little CPU beside the clients."""

    _ATTITUDE = 30

    def __init__(self, port: int):
        import socket

        from aerohook.mavlink import dialect as mavlink_dialect
        from aerohook.mavlink.tlog import FrameSplitter

        D = mavlink_dialect.load()
        self.t: float | None = None
        self.stamped_at = time.time()  # wall time of the last new stamp
        mav = D.MAVLink(None, srcSystem=249, srcComponent=190)
        self._beat = mav.heartbeat_encode(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(mav)
        self._frames = FrameSplitter()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.settimeout(0.2)
        self._addr = ("127.0.0.1", port)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._listen, daemon=True)
        self._thread.start()

    def _listen(self) -> None:
        beat = 0.0
        while not self._stop.is_set():
            now = time.time()
            if now - beat >= 1.0:  # the simulator's router serves whoever sent within its peer timeout
                self._sock.sendto(self._beat, self._addr)
                beat = now
            try:
                data = self._sock.recv(65536)
            except OSError:  # timeout; or refused: the simulator is not listening yet
                continue
            for f in self._frames.feed(data):
                # MAVLink 2 only: its payload (the time stamp first) starts at byte 10
                if len(f) >= 14 and f[0] == 0xFD and frame_ids(f)[:2] == (self._ATTITUDE, 1):
                    t = int.from_bytes(f[10:14].ljust(4, b"\0"), "little") * 1e-3
                    if self.t is None or t > self.t:
                        self.t, self.stamped_at = t, time.time()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._sock.close()


class FlyingSitl:
    def __init__(self, port: int, proc: subprocess.Popen, log_path: Path):
        self.port, self.proc, self.log_path = port, proc, log_path
        self.started, self.stopped = time.time(), None
        self._clock: SimClock | None = None

    @property
    def clock(self) -> SimClock:
        """Started on first use (it is one more station on the port)."""
        if self._clock is None:
            self._clock = SimClock(self.port)
        return self._clock

    def now(self) -> float | None:
        return self.clock.t

    def wait(self, fn, sim_s: float, step: float = 0.05, wall_s: float | None = None):
        """fn() once it is truthy, else its last value once ``sim_s`` simulated seconds
        (counted from the first stamp heard) and ``wall_s`` wall seconds (default: as many
        as ``sim_s``) have both passed, or when the simulator stopped stamping. The later
        of the two: a slow simulator (simulated time lags) and a slow client (MAVProxy
        stalled while the simulator runs on at its pace) both get their time."""
        clock = self.clock
        t0, w0 = clock.t, time.time()
        wall_s = sim_s if wall_s is None else wall_s
        while True:
            v = fn()
            if v:
                return v
            t = clock.t
            if t0 is None:
                t0 = t
            elif t is not None and t - t0 >= sim_s and time.time() - w0 >= wall_s:
                return fn()
            if time.time() - clock.stamped_at > STALL_S or self.proc.poll() is not None:
                return fn()
            time.sleep(step)

    def log_tail(self, n: int = 3000) -> str:
        try:
            text = self.log_path.read_text(errors="replace")
        except OSError as e:
            return f"(no log: {e})"
        return f"--- simulator {self.log_path.name} (exit {self.proc.poll()}) ---\n{text[-n:]}"

    def stop(self) -> None:
        if self._clock is not None:
            self._clock.close()
        self.proc.kill()
        self.proc.wait(timeout=10)
        self.stopped = time.time()


@contextmanager
def flying_sitl(out: Path, duration: float = 120.0, gcs: tuple[str, ...] | None = None, pace: float = PACE):
    """Yields a FlyingSitl; its port is the UDP port of ``--gcs udpin:127.0.0.1:PORT`` (or
    a fresh one when the endpoints are given)."""
    port = free_port()
    endpoints = gcs or (f"udpin:127.0.0.1:{port}",)
    args = [AEROHOOK, "--debug", "sim", "--idle", "--realtime", str(pace), "--duration", str(duration), "--no-progress",
            "--out", str(out)]
    for ep in endpoints:
        args += ["--gcs", ep]
    log_path = out.parent / f"{out.name}-sim.log"
    with open(log_path, "w") as log:
        sim = FlyingSitl(port, subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT), log_path)
    RUN.append(sim)
    try:
        yield sim
    finally:
        sim.stop()
