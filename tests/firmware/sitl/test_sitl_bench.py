"""The SITL binary without a simulator: FlightApp's own drivers read the chip models of
a vehicle standing level and still on the bench, facing east (docs/sitl.md), and its
telemetry says so in MAVLink's conventions (common.xml): HIGHRES_IMU in FRD, so the
accelerometer's z reads -g at rest; standard sea-level pressure; ATTITUDE_QUATERNION
level with the heading of east (+90 deg from north, the magnetometer's field and the
camera agree); the disarmed ESC pins at the minimum pulse of params.toml."""
from __future__ import annotations

import math
import subprocess
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest

from helpers.net import free_port

from aerohook.mavlink import dialect as mavlink_dialect

D = mavlink_dialect.load()
ROOT = Path(__file__).resolve().parents[3]
with open(ROOT / "host" / "aerohook" / "data" / "params.toml", "rb") as _fh:
    PRM = tomllib.load(_fh)
G = PRM["gravity"]
PULSE_MIN = PRM["rotors"]["esc_pulse_min_us"]
P0_HPA = 1013.25  # ISA sea level


def test_the_bench_vehicle_in_mavlink_conventions(sitl_bin):
    port = free_port()
    proc = subprocess.Popen([str(sitl_bin), "--port", str(port), "--link", "usb", "--duration", "30", "--speed", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    got: dict[str, list] = {"HIGHRES_IMU": [], "SCALED_PRESSURE": [], "ATTITUDE_QUATERNION": [], "SERVO_OUTPUT_RAW": []}
    try:
        m = mavlink_dialect.connect(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190)
        end = time.time() + 15
        while time.time() < end and m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.3) is None:
            m.mav.heartbeat_send(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        time.sleep(1.5)  # 3 simulated s: the estimator has converged on the camera and the field
        end = time.time() + 3
        while time.time() < end:
            m.mav.heartbeat_send(D.MAV_TYPE_GCS, D.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            x = m.recv_match(type=list(got), blocking=True, timeout=0.2)
            if x is not None:
                got[x.get_type()].append(x)
    finally:
        proc.terminate()
        out, err = proc.communicate(timeout=20)
    assert "set-up ok" in out and "bench" in out, out + err
    assert all(len(v) >= 3 for v in got.values()), {k: len(v) for k, v in got.items()}
    imu = got["HIGHRES_IMU"]
    assert np.median([x.zacc for x in imu]) == pytest.approx(-G, rel=5e-3)
    assert max(abs(x.xacc) for x in imu) < 0.2 and max(abs(x.yacc) for x in imu) < 0.2
    assert max(max(abs(x.xgyro), abs(x.ygyro), abs(x.zgyro)) for x in imu) < 0.02
    assert np.median([x.press_abs for x in got["SCALED_PRESSURE"]]) == pytest.approx(P0_HPA, abs=0.5)
    q = got["ATTITUDE_QUATERNION"][-1]
    w, x, y, z = q.q1, q.q2, q.q3, q.q4  # FRD -> NED
    tilt = math.degrees(math.acos(min(1.0, abs(1.0 - 2.0 * (x * x + y * y)))))
    yaw = math.degrees(math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))
    assert tilt < 1.0 and yaw == pytest.approx(90.0, abs=3.0)
    assert all(s.servo1_raw == PULSE_MIN for s in got["SERVO_OUTPUT_RAW"])
