"""The SITL binary flies: FlightApp (the Teensy's application) on the host HAL in HIL
lockstep with the simulated world of ``aerohook hil`` over a pty pair. A ground
station's take-off (MAV_CMD_NAV_TAKEOFF, MAVLink common.xml) over the HIL link lifts
the vehicle off its legs to the commanded height; in the hover that follows the
rotors carry the weight (sum of k_t w_i^2 = m g, eq 3.24) and the attitude stays
level. Constants from params.toml by tomllib; the truth is the world's, not the
firmware's."""
from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from aerohook.mavlink import dialect as mavlink_dialect
from aerohook.sim.hil import HilBridge, HilConfig
from helpers.sitl_pty import SitlOnPty

D = mavlink_dialect.load()
ROOT = Path(__file__).resolve().parents[3]
with open(ROOT / "host" / "aerohook" / "data" / "params.toml", "rb") as _fh:
    PRM = tomllib.load(_fh)
G = PRM["gravity"]
MASS = sum(b["mass"] for b in PRM["bodies"])
K_T = PRM["rotors"]["k_t"]
TAKEOFF_M = 1.0


def test_takeoff_and_hover_over_hil(sitl_bin, tmp_path):
    sitl = SitlOnPty(sitl_bin)
    n, arm_k, takeoff_k = 9_000, 1_500, 2_000
    z, tilt, weight_share = [], [], []
    try:
        b = HilBridge(HilConfig(port=sitl.path, rate_hz=1000.0, out=tmp_path, seed=5, step_timeout_s=1.0))
        b.connect()

        def on_step(br: HilBridge, k: int) -> None:
            if k == arm_k:
                br.arm()
            if k == takeoff_k:
                br.command_long(D.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, TAKEOFF_M)
            tr = br.truth
            z.append(float(tr.xi[2]))
            w, x, y, q3 = (float(v) for v in tr.xi[3:7])
            tilt.append(math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * (x * x + y * y))))))
            weight_share.append(K_T * float(np.sum(tr.rotor_w ** 2)) / (MASS * G))

        s = b.run(steps=n, on_step=on_step)
        acks = list(b.acks)
        b.close()
    finally:
        out = sitl.stop()
    assert "HIL lockstep" in out and "set-up ok" in out, out
    assert s["missed_steps"] <= 3, s
    results = {a.command: a.result for a in acks}
    assert results.get(D.MAV_CMD_COMPONENT_ARM_DISARM) == D.MAV_RESULT_ACCEPTED, results
    assert results.get(D.MAV_CMD_NAV_TAKEOFF) == D.MAV_RESULT_ACCEPTED, results
    z = np.array(z)
    ground = float(np.median(z[:arm_k]))
    # climbed to the commanded height above where it stood (within 15 %) and holds it
    hover = z[-2000:] - ground
    assert abs(float(np.mean(hover)) - TAKEOFF_M) < 0.15 * TAKEOFF_M, (ground, float(np.mean(hover)))
    assert float(np.ptp(hover)) < 0.1
    # hovering, the rotors' thrust carries the weight (the arm hangs still: no other force)
    assert float(np.mean(weight_share[-2000:])) == pytest.approx(1.0, abs=0.05)
    assert max(tilt[takeoff_k:]) < 10.0
