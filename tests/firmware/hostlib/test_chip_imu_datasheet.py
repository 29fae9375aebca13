"""The C++ LSM6DSOX and MPU6050 register models (firmware/hostlib/chips/sim_fast_chips.cpp)
against the datasheets' register behaviour, and against the firmware's own drivers. Every
expected register value, scale and rate below is written out from the datasheet tables
(sections named beside them), never taken from a model's output."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aerohook.fw.sensors import FwSensors, Kind
from aerohook.sim.devices.fast_chips import LSM, MPU, FastImuChips
from helpers.chip_board import board, i16_be, i16_le  # noqa: F401  (fixture)

G0 = 9.80665
DPS = math.pi / 180
# LSM6DSOX datasheet 9.15 CTRL1_XL (FS_XL code), table 2 (mg/LSB); 9.16 CTRL2_G (FS bits 3:1), mdps/LSB
LSM_XL = {2: (0b00, 0.061), 4: (0b10, 0.122), 8: (0b11, 0.244), 16: (0b01, 0.488)}
LSM_G = {125: (0b001, 4.375), 250: (0b000, 8.75), 500: (0b010, 17.5), 1000: (0b100, 35.0), 2000: (0b110, 70.0)}
LSM_ODR_104, LSM_ODR_1666, LSM_ODR_416 = 0b0100, 0b1000, 0b0110
CTRL1_XL, CTRL2_G, CTRL3_C, STATUS_REG, OUT_TEMP_L, OUTX_L_G, OUTX_L_A = 0x10, 0x11, 0x12, 0x1E, 0x20, 0x22, 0x28
BDU, IF_INC, SW_RESET = 0x40, 0x04, 0x01
# MPU-6000/6050 register map 4.4 SMPLRT_DIV, 4.5 CONFIG, 4.6 GYRO_CONFIG, 4.7 ACCEL_CONFIG, 4.17 INT_STATUS,
# 4.18-4.20 outputs (big-endian), 4.28 PWR_MGMT_1 (reset 0x40), 4.32 WHO_AM_I (0x68)
MPU_XL = {2: (0, 16384.0), 4: (1, 8192.0), 8: (2, 4096.0), 16: (3, 2048.0)}
MPU_G = {250: (0, 131.0), 500: (1, 65.5), 1000: (2, 32.8), 2000: (3, 16.4)}
SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG, INT_ENABLE, INT_STATUS = 0x19, 0x1A, 0x1B, 0x1C, 0x38, 0x3A
ACCEL_XOUT_H, PWR_MGMT_1, WHO_AM_I = 0x3B, 0x6B, 0x75


@pytest.fixture()
def chips(board) -> FastImuChips:
    c = FastImuChips()
    c.enable(0x6A, 0x68)
    return c


def _lsm_setup(lsm, odr: int, fs_xl: int, fs_g: int, t: int = 0) -> None:
    lsm.transfer(bytes([CTRL1_XL, odr << 4 | fs_xl << 2, odr << 4 | fs_g << 1, BDU | IF_INC]), 0, t)
    lsm.transfer(bytes([STATUS_REG]), 1, t + 1)  # the sample clock runs from the first access at the new ODR


# ------------------------------------------------------------------ LSM6DSOX
def test_lsm6dsox_identity_reset_values_and_software_reset(chips):
    lsm = chips.lsm
    assert lsm.transfer(b"\x0f", 1, 0) == b"\x6c"  # 9.13 WHO_AM_I
    assert lsm.transfer(bytes([CTRL1_XL]), 2, 0) == b"\x00\x00"  # 9.15/9.16: both sensors powered down
    _lsm_setup(lsm, LSM_ODR_104, 0b10, 0b010, 10)
    assert lsm.transfer(bytes([CTRL1_XL]), 1, 20) == bytes([LSM_ODR_104 << 4 | 0b10 << 2])
    lsm.transfer(bytes([CTRL3_C, SW_RESET]), 0, 30)  # 9.17 CTRL3_C.SW_RESET: registers to their defaults
    assert lsm.transfer(bytes([CTRL3_C]), 1, 35)[0] & SW_RESET  # reads back set while the reset runs
    assert lsm.transfer(bytes([CTRL3_C]), 1, 1000)[0] & SW_RESET == 0  # then clears itself
    assert lsm.transfer(bytes([CTRL1_XL]), 1, 1010) == b"\x00"
    assert lsm.transfer(b"\x0f", 1, 1020) == b"\x6c"


@pytest.mark.parametrize("accel_g,gyro_dps", [(2, 125), (4, 250), (8, 500), (16, 1000), (16, 2000)])
def test_lsm6dsox_output_codes_follow_the_sensitivity_tables(chips, accel_g, gyro_dps):
    lsm = chips.lsm
    fs_xl, mg = LSM_XL[accel_g]
    fs_g, mdps = LSM_G[gyro_dps]
    a_lsb, g_lsb = mg * 1e-3 * G0, mdps * 1e-3 * DPS
    f = np.array([0.31, -0.62, 0.9]) * accel_g * G0
    w = np.array([-0.8, 0.45, 0.1]) * gyro_dps * DPS
    lsm.set_truth(specific_force=f, rate=w, temp_c=31.5)
    _lsm_setup(lsm, LSM_ODR_104, fs_xl, fs_g)
    out = lsm.transfer(bytes([OUT_TEMP_L]), 14, 30_000)  # 14-byte burst: TEMP, G xyz, A xyz (IF_INC)
    assert i16_le(out, 0) == pytest.approx((31.5 - 25.0) * 256, abs=1)  # 256 LSB/degC, 0 = 25 degC
    for k in range(3):
        assert abs(i16_le(out, 2 + 2 * k) - w[k] / g_lsb) <= 0.5 + 1e-9
        assert abs(i16_le(out, 8 + 2 * k) - f[k] / a_lsb) <= 0.5 + 1e-9


def test_lsm6dsox_saturates_at_the_16_bit_limits(chips):
    lsm = chips.lsm
    lsm.set_truth(specific_force=[5 * G0, -5 * G0, 0.0], rate=[0.0, 0.0, 10.0])
    _lsm_setup(lsm, LSM_ODR_104, 0b00, 0b001)  # +-2 g, +-125 dps
    out = lsm.transfer(bytes([OUTX_L_G]), 12, 30_000)
    assert (i16_le(out, 4), i16_le(out, 6), i16_le(out, 8)) == (32767, 32767, -32768)


def test_lsm6dsox_auto_increment_follows_if_inc(chips):
    lsm = chips.lsm
    lsm.set_truth(specific_force=[1.0, 2.0, 3.0], rate=[0.1, 0.2, 0.3])
    _lsm_setup(lsm, LSM_ODR_104, 0b00, 0b000)
    one_by_one = b"".join(lsm.transfer(bytes([r]), 1, 30_000 + r) for r in range(OUTX_L_A, OUTX_L_A + 6))
    assert lsm.transfer(bytes([OUTX_L_A]), 6, 30_100) == one_by_one  # IF_INC = 1: consecutive registers
    lsm.transfer(bytes([CTRL3_C, BDU]), 0, 30_200)  # IF_INC = 0: the address stays put
    assert lsm.transfer(bytes([OUTX_L_A]), 3, 30_300) == bytes([one_by_one[0]]) * 3


def test_lsm6dsox_data_ready_bits_follow_each_odr_and_clear_on_reading(chips):
    lsm = chips.lsm
    _lsm_setup(lsm, 0, 0, 0)
    # 9.15/9.16: accelerometer at 1.66 kHz (600 us), gyroscope at 416 Hz (2404 us); 9.26 STATUS_REG
    # bit 0 XLDA, bit 1 GDA, bit 2 TDA (temperature with the accelerometer)
    lsm.transfer(bytes([CTRL1_XL, LSM_ODR_1666 << 4, LSM_ODR_416 << 4]), 0, 0)
    assert lsm.transfer(bytes([STATUS_REG]), 1, 1)[0] & 0x07 == 0
    assert lsm.transfer(bytes([STATUS_REG]), 1, 700)[0] & 0x07 == 0x05  # an accel sample, no gyro yet
    lsm.transfer(bytes([OUTX_L_A]), 6, 710)
    assert lsm.transfer(bytes([STATUS_REG]), 1, 720)[0] & 0x07 == 0x04  # XLDA cleared by reading the outputs
    lsm.transfer(bytes([OUT_TEMP_L]), 2, 730)
    assert lsm.transfer(bytes([STATUS_REG]), 1, 740)[0] & 0x07 == 0x00
    assert lsm.transfer(bytes([STATUS_REG]), 1, 2500)[0] & 0x07 == 0x07  # the gyro's first sample too
    lsm.transfer(bytes([OUTX_L_G]), 6, 2510)
    assert lsm.transfer(bytes([STATUS_REG]), 1, 2520)[0] & 0x07 == 0x05


# ------------------------------------------------------------------ MPU6050
def test_mpu6050_identity_powers_up_asleep_and_device_reset(chips):
    mpu = chips.mpu
    assert mpu.transfer(bytes([WHO_AM_I]), 1, 0) == b"\x68"
    assert mpu.transfer(bytes([PWR_MGMT_1]), 1, 0) == b"\x40"  # SLEEP set at power-up
    mpu.set_truth(specific_force=[1.0, 2.0, 3.0], rate=[0.1, 0.2, 0.3])
    assert mpu.transfer(bytes([ACCEL_XOUT_H]), 6, 5000) == bytes(6)  # asleep: no samples
    mpu.transfer(bytes([PWR_MGMT_1, 0x01]), 0, 6000)  # awake, PLL with X gyro
    mpu.transfer(bytes([GYRO_CONFIG, 0x18]), 0, 6010)
    mpu.transfer(bytes([PWR_MGMT_1, 0x80]), 0, 9000)  # DEVICE_RESET: every register to its reset value
    assert mpu.transfer(bytes([PWR_MGMT_1]), 1, 9100) == b"\x40"
    assert mpu.transfer(bytes([GYRO_CONFIG]), 1, 9100) == b"\x00"


@pytest.mark.parametrize("accel_g,gyro_dps", [(2, 250), (4, 500), (8, 1000), (16, 2000)])
def test_mpu6050_big_endian_outputs_follow_the_scale_tables(chips, accel_g, gyro_dps):
    mpu = chips.mpu
    afs, lsb_g = MPU_XL[accel_g]
    fs, lsb_dps = MPU_G[gyro_dps]
    f = np.array([-0.7, 0.2, 0.95]) * accel_g * G0
    w = np.array([0.5, -0.9, 0.05]) * gyro_dps * DPS
    mpu.set_truth(specific_force=f, rate=w, temp_c=28.0)
    mpu.transfer(bytes([PWR_MGMT_1, 0x01]), 0, 0)
    mpu.transfer(bytes([GYRO_CONFIG, fs << 3, afs << 3]), 0, 10)
    out = mpu.transfer(bytes([ACCEL_XOUT_H]), 14, 5000)  # AX AY AZ TEMP GX GY GZ, H then L
    assert i16_be(out, 6) == pytest.approx((28.0 - 36.53) * 340, abs=1)  # T = raw/340 + 36.53
    for k in range(3):
        assert abs(i16_be(out, 2 * k) - f[k] / G0 * lsb_g) <= 0.5 + 1e-9
        assert abs(i16_be(out, 8 + 2 * k) - w[k] / DPS * lsb_dps) <= 0.5 + 1e-9


@pytest.mark.parametrize("dlpf,div,rate_hz", [(1, 0, 1000), (1, 4, 200), (3, 9, 100), (0, 7, 1000)])
def test_mpu6050_data_ready_at_the_sample_rate(chips, dlpf, div, rate_hz):
    """Register map 4.4: sample rate = gyro output rate / (1 + SMPLRT_DIV), the gyro output rate
    8 kHz with DLPF_CFG 0 (or 7), 1 kHz otherwise; INT_STATUS.DATA_RDY_INT clears on reading."""
    mpu = chips.mpu
    mpu.transfer(bytes([PWR_MGMT_1, 0x01]), 0, 0)
    mpu.transfer(bytes([SMPLRT_DIV, div, dlpf]), 0, 1)
    mpu.transfer(bytes([INT_ENABLE, 0x01]), 0, 2)
    ready = sum(mpu.transfer(bytes([INT_STATUS]), 1, t)[0] & 0x01 for t in range(100, 200_100, 100))
    assert abs(ready - rate_hz * 0.2) <= 2


def test_mpu6050_bypass_puts_the_hmc5883l_on_the_host_bus(chips):
    fw = FwSensors()
    chips.enable(0x6A, 0x68)
    chips.enable_mags(0x1C, 0x1E)
    assert fw.transfer(0, 0x1E, b"\x0a", 3)[0] != 0  # bypass off at power-up: not acknowledged
    assert fw.transfer(0, 0x68, bytes([0x37, 0x02]), 0)[0] == 0  # INT_PIN_CFG.I2C_BYPASS_EN
    assert fw.transfer(0, 0x1E, b"\x0a", 3) == (0, b"H43")  # HMC5883L identification A/B/C
    assert fw.transfer(0, 0x1C, b"\x0f", 1) == (0, b"\x3d")  # the LIS3MDL beside it
    assert fw.transfer(0, 0x68, bytes([0x6A, 0x20]), 0)[0] == 0  # USER_CTRL.I2C_MST_EN: the bypass closes
    assert fw.transfer(0, 0x1E, b"\x0a", 3)[0] != 0
    chips.enable(0x6A, 0x68)  # the IMUs again: the magnetometers off the bus until enable_mags
    assert fw.transfer(0, 0x1C, b"\x0f", 1)[0] != 0
    with pytest.raises(ValueError):
        chips.enable_mags(0x68, 0x1E)  # taken by the MPU6050
    with pytest.raises(ValueError):
        chips.set_field((0.0, float("nan"), 0.0))


def test_bad_truth_is_refused_and_changes_nothing(chips):
    chips.set_truth((1.0, 2.0, 3.0), (0.1, 0.2, 0.3))
    for bad in ((float("nan"), 0.0, 0.0), (0.0, float("inf"), 0.0), (1.0, 2.0), "abc"):
        with pytest.raises(ValueError):
            chips.set_truth(bad, (0.0, 0.0, 0.0))
        with pytest.raises(ValueError):
            chips.lsm.set_truth((0.0, 0.0, 0.0), bad)
    assert chips.set_truth_raw(0.0, 0.0, float("nan"), 0.0, 0.0, 0.0) == -1
    mpu = chips.mpu  # the truth kept is the last good one: (1, 2, 3) m/s^2 at +-2 g (16384 LSB/g)
    mpu.transfer(bytes([PWR_MGMT_1, 0x01]), 0, 0)
    mpu.transfer(bytes([INT_STATUS]), 1, 1)  # the sample clock runs from the first access awake
    out = mpu.transfer(bytes([ACCEL_XOUT_H]), 6, 4000)
    assert [i16_be(out, 2 * k) for k in range(3)] == [round(v / G0 * 16384) for v in (1.0, 2.0, 3.0)]
    with pytest.raises(ValueError):
        chips.enable(0x6A, 0x6A)
    with pytest.raises(ValueError):
        chips.enable(0x80, 0x68)


def test_setting_the_i2c_callback_hands_the_addresses_back(chips):
    fw = FwSensors()
    assert fw.transfer(0, 0x6A, b"\x0f", 1)[0] != 0  # the new callback took every address back
    chips.enable(0x6A, 0x68)
    assert fw.transfer(0, 0x6A, b"\x0f", 1) == (0, b"\x6c")  # the C++ LSM6DSOX on Wire
    assert fw.transfer(0, 0x68, bytes([WHO_AM_I]), 1) == (0, b"\x68")
    assert fw.transfer(1, 0x6A, b"\x0f", 1)[0] != 0  # Wire1: the callback's (nothing there)


@pytest.mark.parametrize("kind", [Kind.LSM6DSOX, Kind.MPU6050])
def test_the_firmware_driver_reads_the_model_within_one_lsb(chips, kind):
    fw = FwSensors()
    chips.enable(0x6A, 0x68)
    addr, view = (0x6A, chips.lsm) if kind == Kind.LSM6DSOX else (0x68, chips.mpu)
    drv = fw.driver(kind, 0, addr, accel_range_g=16, gyro_range_dps=2000)
    assert drv.probe() and drv.begin()
    a_lsb, g_lsb = (0.488e-3 * G0, 70e-3 * DPS) if kind == Kind.LSM6DSOX else (G0 / 2048, DPS / 16.4)
    rng = np.random.default_rng(int(kind))
    for _ in range(4):
        f, w = rng.uniform(-15, 15, 3) * G0, rng.uniform(-1900, 1900, 3) * DPS
        view.set_truth(specific_force=f, rate=w, temp_c=30.0)
        fw.advance_us(3000)
        assert drv.update()
        s = drv.sample()
        np.testing.assert_array_less(np.abs(s["accel"] - f), a_lsb)
        np.testing.assert_array_less(np.abs(s["gyro"] - w), g_lsb)
