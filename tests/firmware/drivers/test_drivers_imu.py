"""LSM6DSOX and MPU6050 drivers (firmware C++) against their register-level simulators.

Expected register values and sensitivities are the datasheet tables quoted in
the LSM6DSOX and MPU6050 datasheets' register tables, written out here independently of the driver code."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.fw.sensors import Kind
from helpers.drivers_sim import fw, run  # noqa: F401  (fixture)

G0 = 9.80665
DPS = math.pi / 180
# datasheet: FS_XL code and mg/LSB; gyro FS bits 3:1 and mdps/LSB
LSM_ACCEL = {2: (0b00, 0.061), 4: (0b10, 0.122), 8: (0b11, 0.244), 16: (0b01, 0.488)}
LSM_GYRO = {125: (0b001, 4.375), 250: (0b000, 8.75), 500: (0b010, 17.5), 1000: (0b100, 35.0), 2000: (0b110, 70.0)}
ODR_HZ = {4: 104.0, 8: 1666.0, 9: 3333.0, 10: 6666.0}
MPU_ACCEL = {2: (0, 16384), 4: (1, 8192), 8: (2, 4096), 16: (3, 2048)}
MPU_GYRO = {250: (0, 131), 500: (1, 65.5), 1000: (2, 32.8), 2000: (3, 16.4)}


def _truths(rng, accel_range_g, gyro_range_dps, n=5):
    for _ in range(n):
        yield (rng.uniform(-0.95, 0.95, 3) * accel_range_g * G0, rng.uniform(-0.95, 0.95, 3) * gyro_range_dps * DPS)


@pytest.mark.parametrize("odr_code,accel_g,gyro_dps", [(10, 16, 2000), (8, 2, 125), (9, 4, 250), (4, 8, 1000),
                                                       (10, 16, 500)])
def test_lsm6dsox_configures_and_reads_within_one_lsb(fw, odr_code, accel_g, gyro_dps):
    chip = fw.buses[0].attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, odr_code=odr_code, accel_range_g=accel_g, gyro_range_dps=gyro_dps)
    assert drv.probe()
    assert drv.begin()
    fs_xl, mg = LSM_ACCEL[accel_g]
    fs_g, mdps = LSM_GYRO[gyro_dps]
    assert chip.regs[0x10] == (odr_code << 4 | fs_xl << 2)      # CTRL1_XL
    assert chip.regs[0x11] == (odr_code << 4 | fs_g << 1)       # CTRL2_G
    assert chip.regs[0x12] & 0x44 == 0x44                        # BDU + IF_INC
    assert chip.regs[0x18] & 0x02                                # I3C_DISABLE
    assert any(reg == 0x12 and v & 0x01 for _, reg, v in chip.write_log)  # SW_RESET issued
    a_lsb, g_lsb = mg * 1e-3 * G0, mdps * 1e-3 * DPS
    rng = np.random.default_rng(odr_code * 1000 + accel_g)
    for f, w in _truths(rng, accel_g, gyro_dps):
        chip.set_truth(specific_force=f, rate=w, temp_c=31.5)
        fw.advance_us(int(3e6 / ODR_HZ[odr_code]))  # let the chip latch a sample at its ODR
        assert drv.update()
        s = drv.sample()
        np.testing.assert_array_less(np.abs(s["accel"] - f), a_lsb)
        np.testing.assert_array_less(np.abs(s["gyro"] - w), g_lsb)
        assert abs(s["temp_c"] - 31.5) <= 1 / 256
        assert not s["saturated"]


def test_lsm6dsox_saturates_and_flags_it(fw):
    chip = fw.buses[0].attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, accel_range_g=2, gyro_range_dps=125)
    assert drv.begin()
    chip.set_truth(specific_force=[5 * G0, -5 * G0, 0.0], rate=[0.0, 0.0, 10.0])
    fw.advance_us(2000)
    drv.update()
    s = drv.sample()
    assert s["saturated"]
    assert s["accel"][0] == pytest.approx(32767 * 0.061e-3 * G0)
    assert s["accel"][1] == pytest.approx(-32768 * 0.061e-3 * G0)
    assert s["gyro"][2] == pytest.approx(32767 * 4.375e-3 * DPS)


def test_lsm6dsox_data_ready_follows_the_odr(fw):
    chip = fw.buses[0].attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, odr_code=4, stale_us=50_000)  # 104 Hz
    assert drv.begin()
    calls = run(fw, drv, 500_000)
    fresh = sum(f for _, _, f in calls)
    assert abs(fresh - 52) <= 2  # 104 Hz for 0.5 s, polled at 1 kHz
    assert chip.regs[0x10] >> 4 == 4


def test_lsm6dsox_rejects_a_wrong_who_am_i_and_bad_config(fw):
    chip = fw.buses[0].attach(fw.chips.lsm)
    chip.poke(0x0F, bytes([0x6B]))
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A)
    assert not drv.probe()
    assert not drv.begin()
    assert not drv.health().healthy
    with pytest.raises(ValueError):
        fw.driver(Kind.LSM6DSOX, 0, 0x6A, accel_range_g=3)
    with pytest.raises(ValueError):
        fw.driver(Kind.LSM6DSOX, 0, 0x6A, odr_code=11)


@pytest.mark.parametrize("accel_g,gyro_dps", [(2, 250), (4, 500), (8, 1000), (16, 2000)])
def test_mpu6050_configures_and_reads_within_one_lsb(fw, accel_g, gyro_dps):
    chip = fw.buses[0].attach(fw.chips.mpu)
    drv = fw.driver(Kind.MPU6050, 0, 0x68, accel_range_g=accel_g, gyro_range_dps=gyro_dps, dlpf_cfg=1)
    assert drv.begin()
    afs, lsb_g = MPU_ACCEL[accel_g]
    fs, lsb_dps = MPU_GYRO[gyro_dps]
    assert chip.regs[0x6B] == 0x01          # PWR_MGMT_1: awake, PLL with X gyro
    assert chip.regs[0x1B] == fs << 3       # GYRO_CONFIG
    assert chip.regs[0x1C] == afs << 3      # ACCEL_CONFIG
    assert chip.regs[0x1A] & 7 == 1         # DLPF_CFG
    assert chip.regs[0x19] == 0             # SMPLRT_DIV -> 1 kHz
    assert chip.regs[0x37] & 0x02 and not chip.regs[0x6A] & 0x20  # bypass on, I2C master off
    rng = np.random.default_rng(accel_g)
    for f, w in _truths(rng, accel_g, gyro_dps):
        chip.set_truth(specific_force=f, rate=w, temp_c=28.0)
        fw.advance_us(2000)
        assert drv.update()
        s = drv.sample()
        np.testing.assert_array_less(np.abs(s["accel"] - f), G0 / lsb_g)
        np.testing.assert_array_less(np.abs(s["gyro"] - w), DPS / lsb_dps)
        assert abs(s["temp_c"] - 28.0) <= 1 / 340


def test_mpu6050_bypass_exposes_the_gy87_magnetometer(fw):
    bus = fw.buses[0]
    mpu = bus.attach(fw.chips.mpu)
    bus.attach(fw.chips.hmc, gate=lambda: mpu.bypass)
    st, _ = fw.transfer(0, 0x1E, bytes([0x0A]), 3)
    assert st == 1  # behind the MPU6050's aux bus: not acknowledged yet
    drv = fw.driver(Kind.MPU6050, 0, 0x68)
    assert drv.begin()
    st, ident = fw.transfer(0, 0x1E, bytes([0x0A]), 3)
    assert st == 0 and ident == b"H43"
    drv_off = fw.driver(Kind.MPU6050, 0, 0x68, bypass=0)
    assert drv_off.begin()
    assert fw.transfer(0, 0x1E, bytes([0x0A]), 3)[0] == 1


@pytest.mark.parametrize("smplrt_div,rate_hz", [(0, 1000), (4, 200), (9, 100)])
def test_mpu6050_data_ready_follows_the_sample_rate_divider(fw, smplrt_div, rate_hz):
    chip = fw.buses[0].attach(fw.chips.mpu)
    drv = fw.driver(Kind.MPU6050, 0, 0x68, smplrt_div=smplrt_div, dlpf_cfg=3)
    assert drv.begin()
    assert chip.regs[0x19] == smplrt_div and chip.regs[0x1A] & 7 == 3
    calls = run(fw, drv, 200_000, period_us=500)
    fresh = sum(f for _, _, f in calls)
    assert abs(fresh - rate_hz * 0.2) <= 2
    assert drv.health().healthy
