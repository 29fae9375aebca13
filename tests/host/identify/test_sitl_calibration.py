"""On-board calibration in the SITL (the real firmware in lockstep, aerohook.sim.sitl):
the power-on gyro bias (thesis 4.4) and MAV_CMD_PREFLIGHT_CALIBRATION (gyro, level
accelerometer, magnetometer collection) against sensor errors the simulated chips carry."""
from __future__ import annotations

import re

import numpy as np
import pytest

from aerohook.sim.sitl import LINK_USB, Sitl, SitlConfig
from sitl_udp import hold_turning

BG = (0.012, -0.007, 0.004)       # rad/s
BA = (0.08, -0.05, 0.12)          # m/s^2
HARD = (20e-6, -12e-6, 6e-6)      # T


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def texts(s: Sitl) -> list[str]:
    return [m.text for m in s.received if m.get_type() == "STATUSTEXT"]


def acks(s: Sitl, cmd: int) -> list[int]:
    return [m.result for m in s.received if m.get_type() == "COMMAND_ACK" and m.command == cmd]


def param_values(s: Sitl) -> dict[str, float]:
    return {m.param_id.rstrip("\x00"): m.param_value for m in s.received if m.get_type() == "PARAM_VALUE"}


def command(s: Sitl, cmd: int, *p: float) -> None:
    p = list(p) + [0.0] * (7 - len(p))
    s.send(LINK_USB, s.gcs.command_long_encode(1, 1, cmd, 0, *p).pack(s.gcs))


def new_sitl(**kw) -> Sitl:
    s = Sitl(SitlConfig(**kw))
    assert s.setup_ok
    s.keep_messages = True
    return s


def power_on_bias(s: Sitl) -> np.ndarray | None:
    for t in texts(s):
        m = re.match(r"Gyro bias mrad/s: (\S+) (\S+) (\S+)", t)
        if m:
            return np.array([float(v) for v in m.groups()]) * 1e-3
    return None


def test_power_on_gyro_bias_then_arming():
    s = new_sitl(gyro_bias=BG, gyro_sigma=0.0005)
    s.run_for(0.3)
    s.arm(True)                       # inside the window: refused
    s.run_for(0.4)
    assert acks(s, 400) == [2] and any("gyro bias: keep the vehicle still" in t for t in texts(s))
    b = power_on_bias(s)
    assert b is not None and np.max(np.abs(b - BG)) < 1e-4   # the STATUSTEXT rounds to 0.01 mrad/s
    s.run_for(0.5)
    s.arm(True)
    s.run_for(0.05)
    assert acks(s, 400)[-1] == 0 and s.diag()["armed"]


def test_moving_at_power_on_refuses_to_arm():
    """Spinning at 0.8 rad/s in the air at power-on: no window is accepted, arming is refused."""
    s = new_sitl(start_on_ground=False, hover_z=3.0, gyro_sigma=0.0005)
    s.world.set_state([0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0], nu=[0, 0, 0, 0.3, 0.0, 0.8, 0, 0])
    s.truth = s.world.truth()
    s.run_for(0.6)
    s.arm(True)
    s.run_for(0.05)
    assert acks(s, 400) == [2]
    assert "Gyro bias: vehicle moving, keep it still" in texts(s) and power_on_bias(s) is None


def test_preflight_gyro_calibration_stores_the_offsets_and_they_persist():
    s = new_sitl(gyro_bias=BG, gyro_sigma=0.002)
    s.run_for(0.6)
    command(s, 241, 1.0)              # MAV_CMD_PREFLIGHT_CALIBRATION, gyro
    s.run_for(1.2)
    assert acks(s, 241) == [0]
    assert any(re.match(r"Gyro calibration: \d+%", t) for t in texts(s))
    s.arm(True)                       # a calibration runs: refused
    s.run_for(1.0)
    assert acks(s, 400) == [2] and "Arming denied: calibration running" in texts(s)
    assert any(t.startswith("Gyro calibration done") for t in texts(s))
    pv = param_values(s)
    got = np.array([pv[f"CAL_GYR_{a}OFF"] for a in "XYZ"])
    assert np.max(np.abs(got - BG)) < 1e-4          # 2 s at 1 kHz of sigma 2 mrad/s: 4.5e-5 standard error
    # after a reboot the stored offsets are subtracted: the power-on residual is ~0
    s2 = new_sitl(gyro_bias=BG, gyro_sigma=0.0005, keep_params=True)
    s2.run_for(0.6)
    b = power_on_bias(s2)
    assert b is not None and np.max(np.abs(b)) < 1e-4


def test_level_accelerometer_calibration():
    s = new_sitl(accel_bias=BA)
    s.run_for(0.6)
    command(s, 241, 0, 0, 0, 0, 2.0)  # param5 = 2: board level
    s.run_for(2.2)
    assert acks(s, 241) == [0] and any(t.startswith("Level calibration done") for t in texts(s))
    pv = param_values(s)
    got = np.array([pv[f"CAL_ACC_{a}OFF"] for a in "XYZ"])
    assert np.max(np.abs(got - BA)) < 3e-3
    command(s, 241, 0, 0, 0, 0, 1.0)  # the 6-position accelerometer calibration is not offered
    command(s, 241, 1.0, 1.0)         # two at once
    s.run_for(0.05)
    assert acks(s, 241)[-2:] == [3, 2]  # UNSUPPORTED, DENIED


def test_magnetometer_collection_finds_the_hard_iron():
    """The vehicle is turned through every orientation (attitude set each step); the
    firmware's sphere fit of the raw field finds the chip's hard-iron offset."""
    s = new_sitl(mag_hard_iron=HARD, start_on_ground=False)
    s.run_for(0.6)
    command(s, 241, 0, 1.0)
    k = [0]

    def turn(sitl: Sitl) -> None:
        hold_turning(sitl, k[0] * 1e-3)
        k[0] += 1

    for _ in range(60):
        s.run_for(0.5, each=turn)
        if any(t.startswith("Mag calibration done") or "FAILED" in t for t in texts(s)):
            break
    assert acks(s, 241) == [0]
    assert any(t.startswith("Mag calibration: ") for t in texts(s))
    assert any(t.startswith("Mag calibration done") for t in texts(s)), texts(s)[-5:]
    pv = param_values(s)
    got = np.array([pv[f"CAL_MAG_{a}OFF"] for a in "XYZ"])
    assert np.max(np.abs(got - HARD)) < 0.5e-6
    assert k[0] * 1e-3 < 20.0        # simulated seconds of turning until the coverage sufficed
