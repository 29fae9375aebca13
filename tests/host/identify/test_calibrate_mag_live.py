"""`aerohook calibrate mag --live LINK` against the firmware: the lockstep SITL (turned
through every orientation, its magnetometer carrying a hard-iron offset) bridged to
UDP, the ground-station command in its own process. The on-board collection runs,
the ground station fits the ellipsoid and sets CAL_MAG_* on the vehicle."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

from aerohook.sim.sitl import SitlConfig
from sitl_udp import UdpSitl, hold_turning

AEROHOOK = str(Path(sys.executable).parent / "aerohook")
HARD = (15e-6, -9e-6, 4e-6)


def test_live_collection_fit_and_push(make_target, tmp_path):
    make_target("fwlib")
    with UdpSitl(SitlConfig(mag_hard_iron=HARD, start_on_ground=False), each=hold_turning, speed=2.0) as v:
        out = subprocess.run([AEROHOOK, "calibrate", "mag", "--live", v.link, "--json", "--duration", "40",
                              "--rate", "50", "--write-vehicle", str(tmp_path / "v.toml")],
                             capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout)
    assert any(n.startswith("Mag calibration done") for n in d["vehicle_notes"]), d["vehicle_notes"]
    assert np.max(np.abs(np.asarray(d["offset"]) - HARD)) < 0.5e-6
    assert d["spread_after"] < 0.01 and d["samples"] > 100
    assert d["pushed"]["CAL_MAG_XOFF"] == np.float32(d["offset"][0]) and len(d["pushed"]) == 9
    assert "mag_offset" in (tmp_path / "v.toml").read_text()
