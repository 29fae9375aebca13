"""The C++ LIS3MDL and HMC5883L register models (firmware/hostlib/chips/sim_fast_chips.cpp)
against the datasheets' register behaviour, and against the firmware's own drivers. Every
expected register value and sensitivity is written out from the datasheet tables (sections
named beside them), never taken from a model's output."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.fw.sensors import FwSensors, Kind
from aerohook.sim.devices.fast_chips import FastImuChips
from helpers.chip_board import board, i16_be, i16_le  # noqa: F401  (fixture)

GAUSS = 1e-4  # [T]
# LIS3MDL datasheet 7.1 WHO_AM_I (0x3D), 7.2-7.6 CTRL_REG1..5, 7.8 STATUS_REG, table 3 (LSB/gauss per FS code)
LIS_FS = {4: (0b00, 6842.0), 8: (0b01, 3421.0), 12: (0b10, 2281.0), 16: (0b11, 1711.0)}
CTRL_REG1, CTRL_REG2, CTRL_REG3, STATUS_REG, OUT_X_L, TEMP_OUT_L = 0x20, 0x21, 0x22, 0x27, 0x28, 0x2E
AUTO_INC = 0x80  # 6.1.1: a multi-byte access increments the sub-address only with its bit 7 set
# HMC5883L datasheet: Configuration Register B gain table (LSB/gauss), Mode Register, Data Output X, Z, Y
# (MSB first), Status Register bit 0 RDY, Identification Registers A/B/C = "H43"; overflow reads -4096
HMC_GAIN = {0: 1370.0, 1: 1090.0, 2: 820.0, 3: 660.0, 4: 440.0, 5: 390.0, 6: 330.0, 7: 230.0}
CONFIG_A, CONFIG_B, MODE, DATA_X_H, STATUS = 0x00, 0x01, 0x02, 0x03, 0x09


@pytest.fixture()
def mags(board) -> FastImuChips:
    c = FastImuChips()
    c.enable(0x6A, 0x68)
    c.enable_mags(0x1C, 0x1E)
    return c


def _lis_continuous(lis, fs_code: int, t: int = 0) -> None:
    # TEMP_EN, UHP X/Y, FAST_ODR (155 Hz); FS; continuous conversion (MD 00)
    lis.transfer(bytes([CTRL_REG1 | AUTO_INC, 0x80 | 0b11 << 5 | 0x02, fs_code << 5, 0x00]), 0, t)
    lis.transfer(bytes([STATUS_REG]), 1, t + 1)  # the sample clock runs from the first access converting


# ------------------------------------------------------------------ LIS3MDL
def test_lis3mdl_identity_and_reset_values(mags):
    lis = mags.lis
    assert lis.transfer(b"\x0f", 1, 0) == b"\x3d"
    # 7.2-7.4 reset values: CTRL_REG1 0x10 (DO 100 = 10 Hz), CTRL_REG2 0x00 (+-4 gauss), CTRL_REG3 0x03 (power-down)
    assert lis.transfer(bytes([CTRL_REG1 | AUTO_INC]), 3, 0) == b"\x10\x00\x03"
    assert lis.transfer(bytes([STATUS_REG]), 1, 200_000) == b"\x00"  # powered down: no conversions
    lis.transfer(bytes([CTRL_REG2, 0b01 << 5]), 0, 200_010)
    lis.transfer(bytes([CTRL_REG2, 0x04]), 0, 200_020)  # SOFT_RST: the registers back to their reset values
    assert lis.transfer(bytes([CTRL_REG1 | AUTO_INC]), 3, 200_030) == b"\x10\x00\x03"


@pytest.mark.parametrize("fs_gauss", [4, 8, 12, 16])
def test_lis3mdl_outputs_follow_the_sensitivity_table(mags, fs_gauss):
    lis = mags.lis
    code, lsb_per_gauss = LIS_FS[fs_gauss]
    b = np.array([0.37, -0.81, 0.55]) * fs_gauss * GAUSS
    lis.set_truth(field=b, temp_c=40.0)
    _lis_continuous(lis, code)
    assert lis.transfer(bytes([STATUS_REG]), 1, 20_000)[0] & 0x08  # ZYXDA
    out = lis.transfer(bytes([OUT_X_L | AUTO_INC]), 6, 20_010)
    for k in range(3):
        assert abs(i16_le(out, 2 * k) - b[k] / GAUSS * lsb_per_gauss) <= 0.5 + 1e-9
    t = lis.transfer(bytes([TEMP_OUT_L | AUTO_INC]), 2, 20_020)
    assert i16_le(t, 0) == round((40.0 - 25.0) * 8)  # 8 LSB/degC, 0 = 25 degC
    assert lis.transfer(bytes([STATUS_REG]), 1, 20_030)[0] & 0x08 == 0  # cleared by reading the outputs


def test_lis3mdl_multi_byte_reads_increment_only_with_bit_7(mags):
    lis = mags.lis
    lis.set_truth(field=[0.1 * GAUSS, 0.2 * GAUSS, 0.3 * GAUSS])
    _lis_continuous(lis, 0)
    single = b"".join(lis.transfer(bytes([r]), 1, 20_000 + r) for r in range(OUT_X_L, OUT_X_L + 6))
    assert lis.transfer(bytes([OUT_X_L | AUTO_INC]), 6, 20_100) == single
    assert lis.transfer(bytes([OUT_X_L]), 3, 20_200) == bytes([single[0]]) * 3  # no increment without bit 7


# ------------------------------------------------------------------ HMC5883L
def _open_bypass(mags) -> None:
    mags.mpu.transfer(bytes([0x37, 0x02]), 0, 0)  # MPU6050 INT_PIN_CFG.I2C_BYPASS_EN (GY-87)


def test_hmc5883l_identity_and_reset_values(mags):
    hmc = mags.hmc
    assert hmc.transfer(b"\x0a", 3, 0) == b"H43"
    # reset values: Config A 0x10 (15 Hz, 1 sample), Config B 0x20 (gain 1, 1090 LSB/gauss), Mode 0x01 (single)
    assert hmc.transfer(bytes([CONFIG_A]), 3, 0) == b"\x10\x20\x01"


@pytest.mark.parametrize("gain", [0, 1, 5, 7])
def test_hmc5883l_outputs_in_x_z_y_order_follow_the_gain_table(mags, gain):
    hmc = mags.hmc
    lsb_per_gauss = HMC_GAIN[gain]
    b = np.array([0.3, -0.55, 0.8]) * (2047 / lsb_per_gauss) * GAUSS  # within the 12-bit output range
    hmc.set_truth(field=b)
    hmc.transfer(bytes([CONFIG_A, 6 << 2, gain << 5, 0x00]), 0, 0)  # 75 Hz, gain, continuous
    hmc.transfer(bytes([STATUS]), 1, 1)
    assert hmc.transfer(bytes([STATUS]), 1, 30_000)[0] & 0x01  # RDY
    out = hmc.transfer(bytes([DATA_X_H]), 6, 30_010)
    x, z, y = i16_be(out, 0), i16_be(out, 2), i16_be(out, 4)
    for got, want in ((x, b[0]), (y, b[1]), (z, b[2])):
        assert abs(got - want / GAUSS * lsb_per_gauss) <= 0.5 + 1e-9
    assert hmc.transfer(bytes([STATUS]), 1, 30_020)[0] & 0x01 == 0  # RDY cleared by reading the outputs


def test_hmc5883l_overflow_reads_minus_4096_and_single_mode_returns_to_idle(mags):
    hmc = mags.hmc
    hmc.set_truth(field=[3 * GAUSS, 0.0, 0.1 * GAUSS])  # beyond +-0.88 gauss at gain 0
    hmc.transfer(bytes([CONFIG_B, 0x00]), 0, 0)
    hmc.transfer(bytes([MODE, 0x01]), 0, 10)  # single measurement
    out = hmc.transfer(bytes([DATA_X_H]), 6, 10_000)
    assert i16_be(out, 0) == -4096 and i16_be(out, 2) == round(0.1 * 1370)
    assert hmc.transfer(bytes([MODE]), 1, 10_010)[0] & 0x03 == 0x02  # idle after the single measurement


@pytest.mark.parametrize("kind", [Kind.LIS3MDL, Kind.HMC5883L])
def test_the_firmware_driver_reads_the_model_within_one_lsb(mags, kind):
    fw = FwSensors()
    mags.enable(0x6A, 0x68)
    mags.enable_mags(0x1C, 0x1E)
    if kind == Kind.HMC5883L:
        _open_bypass(mags)
        drv, view, lsb = fw.driver(kind, 0, 0x1E, gain_code=1), mags.hmc, GAUSS / 1090
    else:
        drv, view, lsb = fw.driver(kind, 0, 0x1C, range_gauss=4), mags.lis, GAUSS / 6842
    assert drv.probe() and drv.begin()
    rng = np.random.default_rng(int(kind))
    for _ in range(4):
        b = rng.uniform(-0.9, 0.9, 3) * GAUSS
        view.set_truth(field=b)
        for _ in range(40):  # the slowest (HMC5883L at 75 Hz) latches a sample within 14 ms
            fw.advance_us(1000)
            drv.update()
        np.testing.assert_array_less(np.abs(drv.sample()["field"] - b), lsb)
