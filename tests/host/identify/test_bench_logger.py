"""`aerohook identify rotor --live`: the bench logger steps one ESC through the
firmware's motor test (lockstep SITL bridged to UDP) while a scale on a serial port
(a pty fed from the simulated rotor: speed and thrust) is read; the stand CSV it
writes gives back the simulated rotor's constants."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from aerohook import params
from aerohook.sim.sitl import SitlConfig
from sitl_udp import UdpSitl

AEROHOOK = str(Path(sys.executable).parent / "aerohook")


def test_logger_records_the_simulated_rotor(make_target, tmp_path):
    make_target("fwlib")
    rot = params.default()["rotors"]
    master, slave = os.openpty()
    os.set_blocking(master, False)
    rng = np.random.default_rng(5)
    spun = [0.0]

    def scale(sitl, t: float) -> None:
        """The stand: a tachometer and a load cell on rotor 1, printing at 50 Hz."""
        w = sitl.truth.rotor_w
        spun[0] = max(spun[0], float(np.max(w[1:])))      # the other rotors stay still
        if round(t * 1e3) % 20 == 0:
            rpm = w[0] * 60 / (2 * np.pi) + rng.normal(0, 10)
            grams = rot["k_t"] * w[0] ** 2 / 9.80665e-3 + rng.normal(0, 2)
            try:
                os.write(master, f"{rpm:.1f},{grams:.2f}\n".encode())
            except BlockingIOError:
                pass

    out_csv = tmp_path / "stand.csv"
    try:
        with UdpSitl(SitlConfig(), each=scale) as v:   # the logger times its steps on the wall clock
            time.sleep(1.0)                             # past the power-on gyro window
            out = subprocess.run([AEROHOOK, "identify", "rotor", "--live", v.link, "--motor", "1",
                                  "--schedule", "20:50:6", "--settle", "0.6", "--dwell", "0.6", "--readings",
                                  os.ttyname(slave), "--columns", "rpm,thrust_g", "--out", str(out_csv), "--yes",
                                  "--json"], capture_output=True, text=True, timeout=120)
            s = v.sitl
    finally:
        os.close(master)
        os.close(slave)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert d["points"] == 6 and out_csv.read_text().splitlines()[0] == "throttle_pct,rpm,thrust_g"
    assert d["k_r"] == pytest.approx(rot["k_r"], rel=0.01)
    assert d["k_t"] == pytest.approx(rot["k_t"], rel=0.02)
    assert spun[0] == 0.0 and s.truth.rotor_w[0] < 50.0   # stopped at the end
    assert not s.diag()["armed"]


def test_live_needs_confirmation_and_its_files(tmp_path, capsys):
    from aerohook.cli import main

    rc = main(["identify", "rotor", "--live", "udpin:127.0.0.1:9", "--readings", "loop://", "--out",
               str(tmp_path / "s.csv")])
    assert rc == 2 and "--yes" in capsys.readouterr().err
    rc = main(["identify", "rotor", "--live", "udpin:127.0.0.1:9", "--yes"])
    assert rc == 2 and "--readings" in capsys.readouterr().err
    rc = main(["identify", "rotor", "--live", "udpin:127.0.0.1:9", "--yes", "--readings", "loop://", "--out",
               str(tmp_path / "s.csv"), "--schedule", "10:5:0"])
    assert rc == 2 and "--schedule" in capsys.readouterr().err and not (tmp_path / "s.csv").exists()
