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


def _spin_noisy(fw, chips, us, f_body, w_body, rng, frozen=()):
    """hub_update() every 1 ms with live MEMS noise on each chip's truth (0.01 m/s^2,
    0.001 rad/s: several LSBs), except the chips in ``frozen``, whose output registers stop."""
    end = fw.now_us + us
    while fw.now_us < end:
        for name, R in (("lsm", R_LSM), ("mpu", R_MPU)):
            if name not in frozen:
                chips[name].set_truth(specific_force=R.inv().apply(f_body + rng.normal(0, 0.01, 3)),
                                      rate=R.inv().apply(w_body + rng.normal(0, 0.001, 3)))
        t0 = fw.now_us
        fw.hub_update()
        spent = fw.now_us - t0
        if spent < 1000:
            fw.advance_us(1000 - spent)


def _freeze(chips, name):
    """The chip's output registers stop updating: its truth stays where it is (no noise)."""
    chips[name].set_truth(specific_force=[0.0, 0.0, G0], rate=[0.0, 0.0, 0.0])


def test_a_stuck_primary_fails_over_to_the_live_fallback_within_30ms(fw):
    """The LSM6DSOX repeating one sample bit for bit (a latched-up chip) while the MPU6050's
    noise flips LSBs: after StuckWatch's 20 identical samples the hub flies on the MPU6050
    (within 30 ms at 1 kHz); the output is the MPU6050's, body frame; the frozen chip stays
    failed while it repeats itself."""
    chips = _rig(fw)
    rng = np.random.default_rng(7)
    f_body, w_body = np.array([0.4, -0.2, G0]), np.array([0.1, -0.2, 0.3])
    _spin_noisy(fw, chips, 60_000, f_body, w_body, rng)
    out = fw.hub_output()
    assert out["imu_sel"]["active"] == PRIMARY and out["lsm_ok"] and out["mpu_ok"]
    t_fault = fw.now_us
    _freeze(chips, "lsm")
    _spin_noisy(fw, chips, 30_000, f_body, w_body, rng, frozen=("lsm",))
    out = fw.hub_output()
    assert out["lsm_stuck"] and not out["lsm_ok"] and out["mpu_ok"]
    assert out["imu_sel"]["active"] == FALLBACK and out["imu_sel"]["last_switch_us"] - t_fault <= 30_000
    _spin_noisy(fw, chips, 200_000, f_body, w_body, rng, frozen=("lsm",))
    out = fw.hub_output()
    assert out["imu_sel"]["active"] == FALLBACK and out["imu_sel"]["failovers"] == 1
    np.testing.assert_allclose(out["accel"], f_body, atol=0.05 + G0 / 2048)  # noise + MPU6050 LSB
    np.testing.assert_allclose(out["gyro"], w_body, atol=0.005 + np.pi / 180 / 16.4)


def test_a_stuck_standby_is_marked_not_switched_to_and_both_stuck_keep_the_selection(fw):
    """The MPU6050 frozen while the LSM6DSOX flies: no switch, the standby marked failed
    (SYS_STATUS's second IMU). Both frozen: neither is "live", so the selection stays where
    it is and the failsafe's stuck monitor takes over (no ping-pong between dead chips)."""
    chips = _rig(fw)
    rng = np.random.default_rng(8)
    f_body, w_body = np.array([0.0, 0.3, G0]), np.array([0.0, 0.1, -0.1])
    _spin_noisy(fw, chips, 60_000, f_body, w_body, rng)
    _freeze(chips, "mpu")
    _spin_noisy(fw, chips, 150_000, f_body, w_body, rng, frozen=("mpu",))  # standby: 1 read in 4 passes
    out = fw.hub_output()
    assert out["mpu_stuck"] and not out["mpu_ok"] and out["lsm_ok"]
    assert out["imu_sel"]["active"] == PRIMARY and out["imu_sel"]["switches"] == 1  # none -> primary only
    _freeze(chips, "lsm")
    _spin_noisy(fw, chips, 150_000, f_body, w_body, rng, frozen=("lsm", "mpu"))
    out = fw.hub_output()
    assert out["lsm_stuck"] and out["mpu_stuck"]
    assert out["imu_sel"]["active"] == PRIMARY and out["imu_sel"]["switches"] == 1
