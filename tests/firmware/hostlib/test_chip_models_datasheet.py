"""The C++ register models of the chips (firmware/hostlib/chips) against the datasheets'
register behaviour: identity registers, power-on values, auto-increment rules, data
ready, and output scaling. Every expected value below is written out from the chip's
datasheet / register map (section named beside it), never taken from the models.

Each test runs on a simulation instance of its own (capi/instance_api.h), so nothing
here touches another test's board."""
from __future__ import annotations

import math

import pytest

from aerohook.fw import fwlib

G0 = 9.80665

# identity registers (LSM6DSOX datasheet 9.13 WHO_AM_I; MPU-6000/6050 register map 4.32 WHO_AM_I;
# LIS3MDL datasheet 7.1 WHO_AM_I; HMC5883L datasheet, Identification Registers A/B/C;
# BMP388 datasheet 4.3.1 CHIP_ID; BMP180 datasheet 5.4, chip-id register 0xD0)
LSM_WHO_AM_I, LSM_ID = 0x0F, 0x6C
MPU_WHO_AM_I, MPU_ID = 0x75, 0x68
LIS_WHO_AM_I, LIS_ID = 0x0F, 0x3D
HMC_ID_A, HMC_ID = 0x0A, b"H43"
BMP388_CHIP_ID, BMP388_ID = 0x00, 0x50
BMP180_CHIP_ID, BMP180_ID = 0xD0, 0x55
# MPU-6050 register map 4.28: PWR_MGMT_1 resets to 0x40 (SLEEP set: the chip starts asleep)
MPU_PWR_MGMT_1, MPU_PWR_RESET = 0x6B, 0x40
# LSM6DSOX datasheet 9.15/9.16: CTRL1_XL (0x10), CTRL2_G (0x11): ODR code 0100 = 104 Hz in bits 7:4,
# FS_XL 00 = +-2 g (0.061 mg/LSB, table 2), FS_G 000 = +-250 dps (8.75 mdps/LSB); STATUS_REG (0x1E)
# bit 0 XLDA, bit 1 GDA; outputs OUTX_L_G (0x22) .. OUTZ_H_A (0x2D), little-endian two's complement
LSM_CTRL1_XL, LSM_CTRL2_G, LSM_CTRL3_C, LSM_STATUS, LSM_OUTX_L_G = 0x10, 0x11, 0x12, 0x1E, 0x22
LSM_ODR_104 = 0x40
LSM_XL_MG_PER_LSB_2G, LSM_G_MDPS_PER_LSB_250 = 0.061, 8.75
# LIS3MDL datasheet 7.3-7.5: CTRL_REG2 (0x21) FS 00 = +-4 gauss (6842 LSB/gauss, table 2),
# CTRL_REG3 (0x22) MD 00 = continuous conversion; OUT_X_L (0x28); a multi-byte read auto-increments only
# with bit 7 of the sub-address set (datasheet 6.1.1)
LIS_CTRL_REG1, LIS_CTRL_REG3, LIS_OUT_X_L = 0x20, 0x22, 0x28
LIS_LSB_PER_GAUSS_4 = 6842.0


@pytest.fixture()
def chips():
    ffi, lib = fwlib.load(fwlib.header_cdef("instance_api.h") + fwlib.header_cdef("sim_fast_chips.h")
                          + fwlib.header_cdef("sim_fast_baro.h"))
    h = lib.ah_sim_instance_new()
    prev = lib.ah_sim_instance_select(h)
    lib.ah_fast_chips_enable(0x6A, 0x68)
    lib.ah_fast_mags_enable(0x1C, 0x1E)
    lib.ah_fast_baros_enable(0x76, 0x77)
    yield ffi, lib
    lib.ah_sim_instance_select(prev)
    lib.ah_sim_instance_free(h)


def _imu(chips, which: int, now_us: int, tx: bytes, nrx: int = 0) -> bytes:
    ffi, lib = chips
    rx = ffi.new("uint8_t[]", max(nrx, 1))
    assert lib.ah_fast_chip_transfer(which, now_us, tx, len(tx), rx, nrx) == 0
    return bytes(ffi.buffer(rx, nrx))


def _mag(chips, which: int, now_us: int, tx: bytes, nrx: int = 0) -> bytes:
    ffi, lib = chips
    rx = ffi.new("uint8_t[]", max(nrx, 1))
    assert lib.ah_fast_mag_transfer(which, now_us, tx, len(tx), rx, nrx) == 0
    return bytes(ffi.buffer(rx, nrx))


def _baro(chips, which: int, tx: bytes, nrx: int) -> bytes:
    ffi, lib = chips
    rx = ffi.new("uint8_t[]", max(nrx, 1))
    assert lib.ah_fast_baro_transfer(which, 0, tx, len(tx), rx, nrx) == 0
    return bytes(ffi.buffer(rx, nrx))


def _i16(lo: int, hi: int) -> int:
    v = lo | hi << 8
    return v - 65536 if v & 0x8000 else v


def test_identity_registers(chips):
    assert _imu(chips, 0, 0, bytes([LSM_WHO_AM_I]), 1)[0] == LSM_ID
    assert _imu(chips, 1, 0, bytes([MPU_WHO_AM_I]), 1)[0] == MPU_ID
    assert _mag(chips, 2, 0, bytes([LIS_WHO_AM_I]), 1)[0] == LIS_ID
    assert _mag(chips, 3, 0, bytes([HMC_ID_A]), 3) == HMC_ID  # A, B, C read in one auto-incrementing burst
    assert _baro(chips, 0, bytes([BMP388_CHIP_ID]), 1)[0] == BMP388_ID
    assert _baro(chips, 1, bytes([BMP180_CHIP_ID]), 1)[0] == BMP180_ID


def test_mpu6050_powers_up_asleep(chips):
    assert _imu(chips, 1, 0, bytes([MPU_PWR_MGMT_1]), 1)[0] == MPU_PWR_RESET


def test_lsm6dsox_data_ready_and_scaling(chips):
    ffi, lib = chips
    f, w = (0.0, 0.0, G0), (0.5, -0.25, 1.0)  # 1 g on z; rad/s
    assert lib.ah_fast_chip_set_truth(0, f, w, 25.0) == 0
    _imu(chips, 0, 0, bytes([LSM_CTRL3_C, 0x44]))           # BDU + IF_INC (datasheet 9.17)
    _imu(chips, 0, 0, bytes([LSM_CTRL1_XL, LSM_ODR_104]))  # 104 Hz, +-2 g
    _imu(chips, 0, 0, bytes([LSM_CTRL2_G, LSM_ODR_104]))   # 104 Hz, +-250 dps
    t = 50_000  # several output periods later
    status = _imu(chips, 0, t, bytes([LSM_STATUS]), 1)[0]
    assert status & 0x03 == 0x03  # XLDA and GDA
    out = _imu(chips, 0, t, bytes([LSM_OUTX_L_G]), 12)
    gyro = [_i16(out[2 * i], out[2 * i + 1]) for i in range(3)]
    acc = [_i16(out[6 + 2 * i], out[7 + 2 * i]) for i in range(3)]
    for raw, want in zip(gyro, w):
        assert raw * LSM_G_MDPS_PER_LSB_250 * 1e-3 == pytest.approx(math.degrees(want), abs=0.02)
    for raw, want in zip(acc, f):
        assert raw * LSM_XL_MG_PER_LSB_2G * 1e-3 * G0 == pytest.approx(want, abs=0.01)


def test_lis3mdl_auto_increment_needs_bit_7_and_scales(chips):
    ffi, lib = chips
    field_T = (20e-6, -5e-6, -43e-6)  # 0.2, -0.05, -0.43 gauss
    assert lib.ah_fast_mag_set_truth(2, *field_T, 25.0) == 0
    _mag(chips, 2, 0, bytes([LIS_CTRL_REG1, 0x7C]))  # ultra-high performance, 80 Hz
    _mag(chips, 2, 0, bytes([LIS_CTRL_REG3, 0x00]))  # continuous conversion from here on
    _mag(chips, 2, 1_000, bytes([LIS_WHO_AM_I]), 1)   # the chip's clock runs: conversions every 12.5 ms
    t = 100_000
    burst = _mag(chips, 2, t, bytes([LIS_OUT_X_L | 0x80]), 6)
    raw = [_i16(burst[2 * i], burst[2 * i + 1]) for i in range(3)]
    for r, want in zip(raw, field_T):
        assert r / LIS_LSB_PER_GAUSS_4 * 1e-4 == pytest.approx(want, abs=2e-7)
    # without bit 7 the sub-address does not advance: the same register twice
    same = _mag(chips, 2, t, bytes([LIS_WHO_AM_I]), 2)
    assert same == bytes([LIS_ID, LIS_ID])


def test_instances_hold_their_own_chips(chips):
    """A chip's state belongs to its instance: another instance's chips are at power-on."""
    ffi, lib = chips
    _imu(chips, 0, 0, bytes([LSM_CTRL1_XL, LSM_ODR_104]))
    other = lib.ah_sim_instance_new()
    mine = lib.ah_sim_instance_select(other)
    lib.ah_fast_chips_enable(0x6A, 0x68)
    assert _imu(chips, 0, 0, bytes([LSM_CTRL1_XL]), 1)[0] == 0x00  # CTRL1_XL resets to 0 (power-down)
    lib.ah_sim_instance_select(mine)
    assert _imu(chips, 0, 0, bytes([LSM_CTRL1_XL]), 1)[0] == LSM_ODR_104
    lib.ah_sim_instance_free(other)
