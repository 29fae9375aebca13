"""Sensor hub: source selection (LSM6DSOX -> MPU6050, LIS3MDL -> GY-87 magnetometer,
BMP388 -> BMP180), failover within 10 ms and its report, GY-87 magnetometer
detection, and the chip -> body rotations (checked against scipy)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from aerohook.fw.sensors import Fault, Kind
from helpers.drivers_sim import fw  # noqa: F401  (fixture)

G0 = 9.80665
PRIMARY, FALLBACK = 1, 2
R_LSM = Rotation.from_euler("z", 90, degrees=True)          # chip x -> body y
R_MPU = Rotation.from_euler("xyz", [180, 0, -90], degrees=True)


def _rig(fw, gy87_mag: str = "hmc"):
    """The address plan of docs/sensors.md, everything on Wire."""
    bus = fw.buses[0]
    chips = {"lsm": bus.attach(fw.chips.lsm), "mpu": bus.attach(fw.chips.mpu), "lis": bus.attach(fw.chips.lis),
             "bmp388": bus.attach(fw.chips.bmp388), "bmp180": bus.attach(fw.chips.bmp180)}
    mpu = chips["mpu"]
    chips["mag"] = bus.attach(getattr(fw.chips, gy87_mag), gate=lambda: mpu.bypass)
    fw.hub_setup(R_lsm=R_LSM.as_matrix(), R_mpu=R_MPU.as_matrix(), return_hold_us=50_000)
    return chips


def _spin(fw, us, period=1000) -> int:
    """hub_update() every period of sim time; returns the longest pass [us]."""
    end = fw.now_us + us
    longest = 0
    while fw.now_us < end:
        t0 = fw.now_us
        fw.hub_update()
        spent = fw.now_us - t0
        longest = max(longest, spent)
        if spent < period:
            fw.advance_us(period - spent)
    return longest


def _truth(chips, f_body, w_body):
    chips["lsm"].set_truth(specific_force=R_LSM.inv().apply(f_body), rate=R_LSM.inv().apply(w_body))
    chips["mpu"].set_truth(specific_force=R_MPU.inv().apply(f_body), rate=R_MPU.inv().apply(w_body))


def test_hub_reads_the_primary_imu_in_the_body_frame(fw):
    chips = _rig(fw)
    f_body, w_body = np.array([0.3, -1.2, G0]), np.array([0.2, 0.1, -0.4])
    _truth(chips, f_body, w_body)
    _spin(fw, 30_000)
    out = fw.hub_output()
    assert out["imu_sel"]["active"] == PRIMARY and out["imu_sel"]["failovers"] == 0
    np.testing.assert_allclose(out["accel"], f_body, atol=0.488e-3 * G0)
    np.testing.assert_allclose(out["gyro"], w_body, atol=70e-3 * np.pi / 180)
    assert out["gy87_mag"] == 1  # HMC5883L found behind the bypass
    for kind in (Kind.LSM6DSOX, Kind.MPU6050, Kind.LIS3MDL, Kind.HMC5883L, Kind.BMP388, Kind.BMP180):
        assert fw.hub_health(kind).healthy, kind


@pytest.mark.parametrize("fault", [Fault.NAK, Fault.TIMEOUT])
def test_imu_failover_within_10ms_is_reported_and_undone(fw, fault):
    chips = _rig(fw)
    f_body, w_body = np.array([1.0, 0.5, G0]), np.array([-0.3, 0.6, 0.05])
    _truth(chips, f_body, w_body)
    _spin(fw, 30_000)
    t_fault = fw.now_us
    fw.inject(0, 0x6A, fault)
    longest = 0
    while fw.hub_output()["imu_sel"]["active"] != FALLBACK:
        longest = max(longest, _spin(fw, 1))
        assert fw.now_us - t_fault < 10_000
    # a pass is the active IMU + one slow device, each transfer bounded by its 1 ms timeout
    assert longest <= 2 * 1000 + 100
    sel = fw.hub_output()["imu_sel"]
    assert sel["failovers"] == 1 and sel["last_switch_us"] - t_fault < 10_000
    assert _spin(fw, 50_000) <= 2 * 1000 + 100
    out = fw.hub_output()
    np.testing.assert_allclose(out["accel"], f_body, atol=G0 / 2048)        # MPU6050 +-16 g LSB
    np.testing.assert_allclose(out["gyro"], w_body, atol=np.pi / 180 / 16.4)
    fw.clear_faults()
    _spin(fw, 150_000)  # retry period, then the 50 ms hold before switching back
    sel = fw.hub_output()["imu_sel"]
    assert sel["active"] == PRIMARY and sel["failbacks"] == 1 and sel["failovers"] == 1


def test_qmc_clone_is_detected_and_backs_up_the_lis3mdl(fw):
    chips = _rig(fw, gy87_mag="qmc")
    b = np.array([2.1e-5, -0.4e-5, -4.3e-5])
    chips["lis"].set_truth(field=b)
    chips["mag"].set_truth(field=b)
    _spin(fw, 60_000)
    out = fw.hub_output()
    assert out["gy87_mag"] == 2 and out["mag_sel"]["active"] == PRIMARY
    np.testing.assert_allclose(out["field"], b, atol=1e-4 / 6842)
    fw.buses[0].detach(0x1C)
    _spin(fw, 150_000)
    out = fw.hub_output()
    assert out["mag_sel"]["active"] == FALLBACK and out["mag_sel"]["failovers"] == 1
    np.testing.assert_allclose(out["field"], b, atol=1e-4 / 12000)


def test_barometer_failover_to_the_bmp180(fw):
    chips = _rig(fw)
    for c in (chips["bmp388"], chips["bmp180"]):
        c.set_truth(pressure_pa=98765.0, temp_c=18.0)
    _spin(fw, 300_000)
    assert fw.hub_output()["baro_sel"]["active"] == PRIMARY
    fw.inject(0, 0x76, Fault.VANISH)
    _spin(fw, 400_000)
    out = fw.hub_output()
    assert out["baro_sel"]["active"] == FALLBACK and out["baro_sel"]["failovers"] == 1
    assert abs(out["pressure_pa"] - 98765.0) <= 2.0


def test_hub_rejects_a_non_rotation(fw):
    with pytest.raises(ValueError):
        fw.hub_setup(R_lsm=np.diag([1.0, 1.0, 2.0]))
