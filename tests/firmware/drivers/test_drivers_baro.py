"""BMP180 and BMP388 drivers: datasheet / published test vectors, truth tracking
within one LSB, and conversions that never block (state machines over calls)."""
from __future__ import annotations

import pytest

import struct

from aerohook.fw.sensors import Kind
from helpers.baro_datasheet import BMP180_EXAMPLE, BMP388_NVM, bmp180_compensate, bmp388_compensate
from helpers.drivers_sim import fw, run  # noqa: F401  (fixture)

# BMP180 datasheet worked example (calculating pressure and temperature)
DS_UT, DS_UP = 27898, 23843
# BMP388 third-party vector (elixir-sensors/bmp3xx calibration test): data bytes 0x04..0x09 = 97 9F 6D 73 D8 85
BMP388_DATA = bytes.fromhex("979F6D73D885")
BMP388_UP = BMP388_DATA[0] | BMP388_DATA[1] << 8 | BMP388_DATA[2] << 16
BMP388_UT = BMP388_DATA[3] | BMP388_DATA[4] << 8 | BMP388_DATA[5] << 16


def _until_sample(fw, drv, limit_us=200_000):
    calls = run(fw, drv, limit_us)
    assert any(f for _, _, f in calls), "no sample"
    return calls


def test_bmp180_compensation_reproduces_the_datasheet_example(fw):
    eeprom = struct.pack(">hhhHHHhhhhh", *BMP180_EXAMPLE.values())  # 11 words, MSB first, from 0xAA
    t, p = fw.bmp180_compensate(eeprom, DS_UT, DS_UP, 0)
    assert (t, p) == (150, 69964)


def test_bmp180_driver_reproduces_the_datasheet_example(fw):
    chip = fw.buses[0].attach(fw.chips.bmp180)
    chip.raw_override(DS_UT, DS_UP)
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
    chip = fw.buses[0].attach(fw.chips.bmp180)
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
        # one LSB: 1 Pa / 0.1 degC of the output, or one raw code where that is coarser (the
        # datasheet compensation's step at the last pressure code the chip gave)
        r = chip.regs
        up = (r[0xF6] << 16 | r[0xF7] << 8 | r[0xF8]) >> (8 - oss)
        ut = max(range(20000, 40000, 16), key=lambda u: -abs(bmp180_compensate(BMP180_EXAMPLE, u, up, oss)[0]
                                                             - 10 * t_true))
        p_lsb = max(1.0, abs(bmp180_compensate(BMP180_EXAMPLE, ut, up + 1, oss)[1]
                             - bmp180_compensate(BMP180_EXAMPLE, ut, up, oss)[1]))
        t_lsb = 0.1
        assert abs(s["pressure_pa"] - p_true) <= p_lsb
        assert abs(s["temp_c"] - t_true) <= t_lsb
    assert {v for _, reg, v in chip.write_log if reg == 0xF4} == {0x2E, 0x34 + (oss << 6)}


def test_bmp388_compensation_reproduces_the_test_vector(fw):
    t, p = fw.bmp388_compensate(BMP388_NVM, BMP388_UT, BMP388_UP)
    assert t == pytest.approx(30.499314453874284, abs=1e-4)
    assert p == pytest.approx(100876.00634692, abs=1e-3)


def test_bmp388_driver_reproduces_the_test_vector(fw):
    chip = fw.buses[0].attach(fw.chips.bmp388)  # calibrated with the test vector's NVM
    assert chip.regs[0x31:0x46] == BMP388_NVM
    chip.set_truth(pressure_pa=100876.00634692, temp_c=30.499314453874284)  # the vector's results
    drv = fw.driver(Kind.BMP388, 0, 0x76)
    assert drv.begin()
    _until_sample(fw, drv)
    s = drv.sample()
    d = chip.regs[0x04:0x0A]  # the codes the chip converted the truth to: the vector's, to one code
    up, ut = d[0] | d[1] << 8 | d[2] << 16, d[3] | d[4] << 8 | d[5] << 16
    assert abs(up - BMP388_UP) <= 1 and abs(ut - BMP388_UT) <= 1
    t, p = bmp388_compensate(BMP388_NVM, ut, up)  # the driver's compensation is the datasheet's
    assert s["temp_c"] == pytest.approx(t, abs=1e-6) and s["pressure_pa"] == pytest.approx(p, abs=1e-3)
    assert s["temp_c"] == pytest.approx(30.4993, abs=1e-3)
    assert s["pressure_pa"] == pytest.approx(100876.006, abs=0.05)


@pytest.mark.parametrize("osr_p,osr_t,iir", [(3, 0, 0), (5, 1, 2), (0, 0, 0)])
def test_bmp388_configures_and_tracks_truth_within_one_lsb(fw, osr_p, osr_t, iir):
    chip = fw.buses[0].attach(fw.chips.bmp388)
    drv = fw.driver(Kind.BMP388, 0, 0x76, osr_p=osr_p, osr_t=osr_t, iir=iir)
    assert drv.begin()
    assert chip.regs[0x1C] == (osr_t << 3 | osr_p)
    assert chip.regs[0x1F] == iir << 1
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
        d = chip.regs[0x04:0x0A]
        up, ut = d[0] | d[1] << 8 | d[2] << 16, d[3] | d[4] << 8 | d[5] << 16
        t_lsb = abs(bmp388_compensate(BMP388_NVM, ut + 1, up)[0] - bmp388_compensate(BMP388_NVM, ut, up)[0])
        p_lsb = abs(bmp388_compensate(BMP388_NVM, ut, up + 1)[1] - bmp388_compensate(BMP388_NVM, ut, up)[1])
        assert abs(s["temp_c"] - t_true) <= t_lsb
        assert abs(s["pressure_pa"] - p_true) <= p_lsb


def test_bmp388_rejects_a_wrong_chip_id(fw):
    chip = fw.buses[0].attach(fw.chips.bmp388)
    chip.poke(0x00, bytes([0x58]))  # a BMP280
    assert not fw.driver(Kind.BMP388, 0, 0x76).begin()
