"""The flying SITL (`aerohook sim`: the whole firmware in lockstep with the simulated
world) serving ground stations, for the real-client tests: `--idle` (no scripted
flight: the clients fly it), paced to the wall clock, on free loopback ports."""
from __future__ import annotations

import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

from helpers.net import free_port

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
PACE = 2.0  # simulated seconds per wall second: MAVSDK's and MAVProxy's timeouts are wall-clock, all far above


@contextmanager
def flying_sitl(out: Path, duration: float = 120.0, gcs: tuple[str, ...] | None = None, pace: float = PACE):
    """Yields the UDP port of ``--gcs udpin:127.0.0.1:PORT`` (or the given endpoints' first)."""
    port = free_port()
    endpoints = gcs or (f"udpin:127.0.0.1:{port}",)
    args = [AEROHOOK, "--debug", "sim", "--idle", "--realtime", str(pace), "--duration", str(duration), "--no-progress",
            "--out", str(out)]
    for ep in endpoints:
        args += ["--gcs", ep]
    log_path = out.parent / f"{out.name}-sim.log"
    log = open(log_path, "w")
    proc = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
    try:
        yield port
    except AssertionError as e:  # a failed check shows what the simulator printed (a crash, its end)
        log.flush()
        raise AssertionError(f"{e}\n--- simulator (exit {proc.poll()}) ---\n{log_path.read_text()[-3000:]}") from None
    finally:
        proc.kill()
        proc.wait(timeout=10)
        log.close()
