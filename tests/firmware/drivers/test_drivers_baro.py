"""BMP180 and BMP388 drivers: datasheet / published test vectors, truth tracking
within one LSB, and conversions that never block (state machines over calls)."""
from __future__ import annotations

import pytest

from aerohook.fw.sensors import Kind
from aerohook.sim.devices.bmp180 import Bmp180, Bmp180Calib
from aerohook.sim.devices.bmp388 import Bmp388, Bmp388Calib, TEST_VECTOR_NVM
from helpers.drivers_sim import fw, run  # noqa: F401  (fixture)

# BMP180 datasheet worked example (HARDWARE.md §3.4)
DS_UT, DS_UP = 27898, 23843
# BMP388 third-party vector (HARDWARE.md §4): data bytes 0x04..0x09 = 97 9F 6D 73 D8 85
BMP388_DATA = bytes.fromhex("979F6D73D885")
BMP388_UP = BMP388_DATA[0] | BMP388_DATA[1] << 8 | BMP388_DATA[2] << 16
BMP388_UT = BMP388_DATA[3] | BMP388_DATA[4] << 8 | BMP388_DATA[5] << 16


def _until_sample(fw, drv, limit_us=200_000):
    calls = run(fw, drv, limit_us)
    assert any(f for _, _, f in calls), "no sample"
    return calls


def test_bmp180_compensation_reproduces_the_datasheet_example(fw):
    t, p = fw.bmp180_compensate(Bmp180Calib.datasheet().eeprom(), DS_UT, DS_UP, 0)
    assert (t, p) == (150, 69964)


def test_bmp180_driver_reproduces_the_datasheet_example(fw):
    chip = fw.buses[0].attach(Bmp180(0x77))
    chip.raw_override = (DS_UT, DS_UP)
    drv = fw.driver(Kind.BMP180, 0, 0x77, oss=0)
    assert drv.begin()
    _until_sample(fw, drv)
    s = drv.sample()
    assert s["temp_c"] == pytest.approx(15.0)
    assert s["pressure_pa"] == 69964
    cmds = [v for _, reg, v in chip.write_log if reg == 0xF4]
    assert cmds[:2] == [0x2E, 0x34]  # temperature, then pressure with oss 0


@pytest.mark.parametrize("oss", [0, 3])
def test_bmp180_tracks_truth_without_blocking(fw, oss):
    chip = fw.buses[0].attach(Bmp180(0x77))
    drv = fw.driver(Kind.BMP180, 0, 0x77, oss=oss)
    assert drv.begin()
    for p_true, t_true in ((101325.0, 21.37), (89874.6, -5.2), (70012.0, 33.0)):
        chip.set_truth(pressure_pa=p_true, temp_c=t_true)
        calls = run(fw, drv, 80_000)
        done = [t for t, _, f in calls if f]
        assert len(done) >= 2
        # each sample is a temperature then a pressure conversion: >= 4.5 ms + the oss time
        assert min(b - a for a, b in zip(done, done[1:])) >= 4500 + (4500, 7500, 13500, 25500)[oss]
        assert max(dt for _, dt, _ in calls) < 1000  # no call waits for a conversion
        s = drv.sample()
        # one LSB: 1 Pa / 0.1 degC of the output, or one raw code where that is coarser
        cal, ut, up = chip.calib, chip.raw_ut(), chip.raw_up(oss)
        p_lsb = max(1.0, abs(cal.pressure_pa(ut, up + 1, oss) - cal.pressure_pa(ut, up, oss)))
        t_lsb = max(0.1, abs(cal.temperature_01c(ut + 1) - cal.temperature_01c(ut)) / 10)
        assert abs(s["pressure_pa"] - p_true) <= p_lsb
        assert abs(s["temp_c"] - t_true) <= t_lsb
    assert {v for _, reg, v in chip.write_log if reg == 0xF4} == {0x2E, 0x34 + (oss << 6)}


def test_bmp388_compensation_reproduces_the_test_vector(fw):
    t, p = fw.bmp388_compensate(TEST_VECTOR_NVM, BMP388_UT, BMP388_UP)
    assert t == pytest.approx(30.499314453874284, abs=1e-4)
    assert p == pytest.approx(100876.00634692, abs=1e-3)


def test_bmp388_driver_reproduces_the_test_vector(fw):
    chip = fw.buses[0].attach(Bmp388(0x76, nvm=TEST_VECTOR_NVM))
    chip.raw_override = (BMP388_UP, BMP388_UT)
    drv = fw.driver(Kind.BMP388, 0, 0x76)
    assert drv.begin()
    _until_sample(fw, drv)
    s = drv.sample()
    assert s["temp_c"] == pytest.approx(30.4993, abs=1e-4)
    assert s["pressure_pa"] == pytest.approx(100876.006, abs=1e-3)
    assert chip.regs[0x03:0x0A][1:] == BMP388_DATA


@pytest.mark.parametrize("osr_p,osr_t,iir", [(3, 0, 0), (5, 1, 2), (0, 0, 0)])
def test_bmp388_configures_and_tracks_truth_within_one_lsb(fw, osr_p, osr_t, iir):
    chip = fw.buses[0].attach(Bmp388(0x76))
    drv = fw.driver(Kind.BMP388, 0, 0x76, osr_p=osr_p, osr_t=osr_t, iir=iir)
    assert drv.begin()
    assert chip.regs[0x1C] == (osr_t << 3 | osr_p)
    assert chip.regs[0x1F] == iir << 1
    cal = Bmp388Calib.from_nvm(TEST_VECTOR_NVM)
    conv_us = 234 + 392 + 2**osr_p * 2000 + 313 + 2**osr_t * 2000  # Bosch measurement-time formula
    for p_true, t_true in ((101325.0, 21.0), (95012.25, 2.5), (80500.0, 40.0)):
        chip.set_truth(pressure_pa=p_true, temp_c=t_true)
        calls = run(fw, drv, 3 * conv_us + 5000)
        done = [t for t, _, f in calls if f]
        assert len(done) >= 2 and min(b - a for a, b in zip(done, done[1:])) >= conv_us
        assert max(dt for _, dt, _ in calls) < 1000
        # forced mode: every conversion was started with PWR_CTRL = press + temp enabled, forced
        assert {v for _, reg, v in chip.write_log if reg == 0x1B} <= {0x00, 0x13}
        s = drv.sample()
        up, ut = chip.raw_codes()
        t_lsb = abs(cal.temperature(ut + 1) - cal.temperature(ut))
        p_lsb = abs(cal.pressure(up + 1, s["temp_c"]) - cal.pressure(up, s["temp_c"]))
        assert abs(s["temp_c"] - t_true) <= t_lsb
        assert abs(s["pressure_pa"] - p_true) <= p_lsb


def test_bmp388_rejects_a_wrong_chip_id(fw):
    chip = fw.buses[0].attach(Bmp388(0x76))
    chip.regs[0x00] = 0x58  # a BMP280
    assert not fw.driver(Kind.BMP388, 0, 0x76).begin()
