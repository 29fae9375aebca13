"""LIS3MDL, HMC5883L and QMC5883L drivers against their register-level simulators.
Register codes and sensitivities: the LIS3MDL, HMC5883L and QMC5883L datasheets' register tables."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.fw.sensors import Kind
from helpers.drivers_sim import fw  # noqa: F401  (fixture)

GAUSS = 1e-4  # T
LIS_FS = {4: (0b00, 6842), 8: (0b01, 3421), 12: (0b10, 2281), 16: (0b11, 1711)}
HMC_GAIN = (1370, 1090, 820, 660, 440, 390, 330, 230)
QMC_RANGE = {2: (0b00, 12000), 8: (0b01, 3000)}


def _fields(rng, range_gauss, n=6):
    for _ in range(n):
        yield rng.uniform(-0.9, 0.9, 3) * range_gauss * GAUSS


@pytest.mark.parametrize("range_gauss,perf", [(4, 3), (8, 2), (12, 1), (16, 0)])
def test_lis3mdl_configures_and_reads_within_one_lsb(fw, range_gauss, perf):
    chip = fw.buses[0].attach(fw.chips.lis)
    drv = fw.driver(Kind.LIS3MDL, 0, 0x1C, range_gauss=range_gauss, perf_mode=perf)
    assert drv.begin()
    fs, lsb_per_gauss = LIS_FS[range_gauss]
    assert chip.regs[0x20] == (0x80 | perf << 5 | 0x02)  # TEMP_EN, OM, FAST_ODR
    assert chip.regs[0x21] == fs << 5
    assert chip.regs[0x22] & 0x03 == 0                  # continuous conversion
    assert chip.regs[0x23] == perf << 2                 # OMZ
    assert chip.regs[0x24] & 0x40                       # BDU
    period_us = 1e6 / (1000, 560, 300, 155)[perf]
    lsb = GAUSS / lsb_per_gauss
    rng = np.random.default_rng(range_gauss)
    for b in _fields(rng, range_gauss):
        chip.set_truth(field=b, temp_c=40.0)
        fw.advance_us(int(2 * period_us))
        assert drv.update()
        s = drv.sample()
        np.testing.assert_array_less(np.abs(s["field"] - b), lsb)
        assert abs(s["temp_c"] - 40.0) <= 1 / 8


def test_lis3mdl_needs_subaddress_bit7_to_auto_increment(fw):
    chip = fw.buses[0].attach(fw.chips.lis)
    chip.poke(0x20, bytes([0x11, 0x22, 0x33]))
    assert fw.transfer(0, 0x1C, bytes([0x20]), 3)[1] == bytes([0x11] * 3)
    assert fw.transfer(0, 0x1C, bytes([0xA0]), 3)[1] == bytes([0x11, 0x22, 0x33])


@pytest.mark.parametrize("gain", [0, 1, 5, 7])
def test_hmc5883l_configures_and_reads_within_one_lsb(fw, gain):
    chip = fw.buses[0].attach(fw.chips.hmc)
    drv = fw.driver(Kind.HMC5883L, 0, 0x1E, gain_code=gain, rate_code=6)
    assert drv.probe()
    assert drv.begin()
    assert chip.regs[0x00] == 6 << 2       # 1 sample, 75 Hz, normal bias
    assert chip.regs[0x01] == gain << 5
    assert chip.regs[0x02] == 0x00         # continuous
    lsb = GAUSS / HMC_GAIN[gain]
    rng = np.random.default_rng(gain)
    for b in rng.uniform(-0.9, 0.9, (5, 3)) * 2047 * lsb:  # inside the 12-bit ADC
        chip.set_truth(field=b)
        fw.advance_us(30_000)
        assert drv.update()
        np.testing.assert_array_less(np.abs(drv.sample()["field"] - b), lsb)


def test_hmc5883l_overflow_reads_minus_4096_and_is_flagged(fw):
    chip = fw.buses[0].attach(fw.chips.hmc)
    drv = fw.driver(Kind.HMC5883L, 0, 0x1E, gain_code=0)
    assert drv.begin()
    chip.set_truth(field=[3 * GAUSS, 0.0, 0.1 * GAUSS])  # beyond +-0.88 Ga
    fw.advance_us(30_000)
    assert drv.update()
    s = drv.sample()
    assert s["saturated"]
    assert s["field"][0] == pytest.approx(-4096 * GAUSS / 1370)


@pytest.mark.parametrize("range_gauss", [2, 8])
def test_qmc5883l_configures_and_reads_within_one_lsb(fw, range_gauss):
    chip = fw.buses[0].attach(fw.chips.qmc)
    drv = fw.driver(Kind.QMC5883L, 0, 0x0D, range_gauss=range_gauss, odr_code=3)
    assert drv.begin()
    rng_code, lsb_per_gauss = QMC_RANGE[range_gauss]
    assert chip.regs[0x09] == (0 << 6 | rng_code << 4 | 3 << 2 | 0x01)  # OSR 512, RNG, 200 Hz, continuous
    assert chip.regs[0x0B] == 0x01
    assert any(reg == 0x0A and v == 0x80 for _, reg, v in chip.write_log)  # soft reset first
    lsb = GAUSS / lsb_per_gauss
    rng = np.random.default_rng(range_gauss)
    for b in _fields(rng, range_gauss):
        chip.set_truth(field=b)
        fw.advance_us(10_000)
        assert drv.update()
        np.testing.assert_array_less(np.abs(drv.sample()["field"] - b), lsb)


def test_mag_probes_tell_hmc_from_qmc(fw):
    fw.buses[0].attach(fw.chips.qmc)
    assert not fw.driver(Kind.HMC5883L, 0, 0x1E).probe()
    assert fw.driver(Kind.QMC5883L, 0, 0x0D).probe()
    fw.buses[1].attach(fw.chips.hmc)
    assert fw.driver(Kind.HMC5883L, 1, 0x1E).probe()
    assert not fw.driver(Kind.QMC5883L, 1, 0x0D).probe()
