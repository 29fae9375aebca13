"""`aerohook calibrate mag --live LINK` against the firmware: the lockstep SITL (turned
through every orientation, its magnetometer carrying hard and soft iron) bridged to
UDP, the ground-station command in its own process. The on-board collection runs,
the ground station fits the ellipsoid and sets CAL_MAG_* on the vehicle."""
from __future__ import annotations

import json
import math
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
HARD = (15e-6, -9e-6, 4e-6)


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_live_collection_fit_and_push(make_target, tmp_path):
    make_target("fwlib")
    port = free_port()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setblocking(False)
    dest = ("127.0.0.1", port)

    def on_tx(link: int, data: bytes, t_us: int) -> None:
        if link == LINK_USB:
            for k in range(0, len(data), 1024):
                sock.sendto(data[k:k + 1024], dest)

    s = Sitl(SitlConfig(mag_hard_iron=HARD, start_on_ground=False), on_tx=on_tx)
    stop = threading.Event()
    steps = [0]

    def run() -> None:
        t0 = time.monotonic()
        while not stop.is_set():
            t = steps[0] * 1e-3
            steps[0] += 1
            yaw, pitch, roll = 3.9 * t, 1.4 * math.sin(1.1 * t), 2.4 * t
            cy, sy, cp, sp, cr, sr = (math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2),
                                      math.cos(roll / 2), math.sin(roll / 2))
            q = [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                 cr * cp * sy - sr * sp * cy]
            s.world.set_state([0.0, 0.0, 1.0, *q, 0.0, 0.0])
            s.truth = s.world.truth()
            try:
                while True:
                    data = sock.recv(4096)
                    s.lib.ah_app_link_feed(LINK_USB, data, len(data))
            except (BlockingIOError, InterruptedError):
                pass
            s.step()
            lag = t / 2.0 - (time.monotonic() - t0)   # at most twice the wall clock
            if lag > 0:
                time.sleep(lag)

    th = threading.Thread(target=run, daemon=True)
    th.start()
    try:
        out = subprocess.run([AEROHOOK, "calibrate", "mag", "--live", f"udpin:127.0.0.1:{port}", "--json",
                              "--duration", "40", "--rate", "50", "--write-vehicle", str(tmp_path / "v.toml")],
                             capture_output=True, text=True, timeout=120)
    finally:
        stop.set()
        th.join(timeout=10)
        sock.close()
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert any(n.startswith("Mag calibration done") for n in d["vehicle_notes"]), d["vehicle_notes"]
    assert np.max(np.abs(np.asarray(d["offset"]) - HARD)) < 0.5e-6
    assert d["spread_after"] < 0.01 and d["samples"] > 100
    assert d["pushed"]["CAL_MAG_XOFF"] == np.float32(d["offset"][0]) and len(d["pushed"]) == 9
    assert "mag_offset" in (tmp_path / "v.toml").read_text()
