"""The C++ BMP180 and BMP388 register models (firmware/hostlib/chips/sim_fast_baro.cpp) against
the datasheets: identity, calibration memory, conversion control and timing, data-ready bits,
and the compensation checked on the worked examples (BMP180 datasheet 3.5 example: T = 150,
p = 69964 Pa; the BMP388 calibration test vector with Bosch's floating-point formulas, BMP3
API compensate_temperature / compensate_pressure). The compensation is written out in
helpers/baro_datasheet.py from the datasheet formulas, independently of the models and the
firmware drivers."""
from __future__ import annotations

import struct

import pytest

from aerohook.fw.sensors import FwSensors, Kind
from aerohook.sim.devices.fast_baro import FastBaros
from helpers.baro_datasheet import (BMP180_EXAMPLE, BMP180_P, BMP180_T, BMP180_UP, BMP180_UT, BMP388_NVM, BMP388_P,
                                    BMP388_T, BMP388_UP, BMP388_UT, bmp180_compensate, bmp388_compensate)
from helpers.chip_board import board  # noqa: F401  (fixture)

def test_the_compensation_written_here_gives_the_datasheet_results():
    assert bmp180_compensate(BMP180_EXAMPLE, BMP180_UT, BMP180_UP, 0) == (BMP180_T, BMP180_P)
    t, p = bmp388_compensate(BMP388_NVM, BMP388_UT, BMP388_UP)
    assert t == pytest.approx(BMP388_T, abs=1e-9) and p == pytest.approx(BMP388_P, abs=1e-4)


@pytest.fixture()
def baros(board) -> FastBaros:
    b = FastBaros()
    b.enable(0x76, 0x77)
    return b


# ------------------------------------------------------------------ BMP180
def test_bmp180_identity_and_calibration_eeprom(baros):
    bmp = baros.bmp180
    assert bmp.transfer(b"\xd0", 1, 0) == b"\x55"  # chip id
    words = struct.unpack(">hhhHHHhhhhh", bmp.transfer(b"\xaa", 22, 0))  # 11 words, MSB first
    assert dict(zip(BMP180_EXAMPLE, words)) == BMP180_EXAMPLE


@pytest.mark.parametrize("oss", [0, 1, 2, 3])
def test_bmp180_conversions_compensate_back_to_the_truth(baros, oss):
    bmp = baros.bmp180
    bmp.set_truth(pressure_pa=BMP180_P, temp_c=BMP180_T / 10)  # the datasheet example's results
    bmp.transfer(bytes([0xF4, 0x2E]), 0, 0)  # temperature conversion, 4.5 ms
    ut = int.from_bytes(bmp.transfer(b"\xf6", 2, 5000), "big")
    bmp.transfer(bytes([0xF4, 0x34 + (oss << 6)]), 0, 6000)  # pressure at oss, at most 25.5 ms
    b = bmp.transfer(b"\xf6", 3, 32_000)
    up = (b[0] << 16 | b[1] << 8 | b[2]) >> (8 - oss)
    t, p = bmp180_compensate(BMP180_EXAMPLE, ut, up, oss)
    assert t == BMP180_T and abs(p - BMP180_P) <= 1  # (T holds 0.1 degC: several UT codes give it)


def test_bmp180_start_of_conversion_bit_and_conversion_time(baros):
    bmp = baros.bmp180
    bmp.transfer(bytes([0xF4, 0xB4]), 0, 0)  # pressure, oss 2: 13.5 ms
    assert bmp.transfer(b"\xf4", 1, 13_499) == b"\xb4"  # SCO (bit 5) set while converting
    assert bmp.transfer(b"\xf6", 3, 13_499) == b"\x00\x00\x00"  # no result yet
    assert bmp.transfer(b"\xf4", 1, 13_500) == b"\x94"  # SCO cleared at the end
    assert bmp.transfer(b"\xf6", 3, 13_501) != b"\x00\x00\x00"
    bmp.transfer(bytes([0xE0, 0xB6]), 0, 14_000)  # soft reset
    assert bmp.transfer(b"\xf4", 1, 14_100) == b"\x00" and bmp.transfer(b"\xd0", 1, 14_100) == b"\x55"


# ------------------------------------------------------------------ BMP388
def test_bmp388_identity_reset_values_and_nvm(baros):
    bmp = baros.bmp388
    assert bmp.transfer(b"\x00", 1, 0) == b"\x50"  # CHIP_ID
    assert bmp.transfer(b"\x31", 21, 0) == BMP388_NVM
    assert bmp.transfer(b"\x1b", 3, 0) == b"\x00\x02\x00"  # PWR_CTRL sleep, OSR x1/x1, ODR 0 (200 Hz)
    bmp.transfer(bytes([0x7E, 0x42]), 0, 10)  # an unknown command: ERR_REG.CMD_ERR
    assert bmp.transfer(b"\x02", 1, 20)[0] & 0x02


def test_bmp388_forced_conversion_gives_the_test_vector_codes(baros):
    bmp = baros.bmp388
    bmp.set_truth(pressure_pa=BMP388_P, temp_c=BMP388_T)
    bmp.transfer(bytes([0x1B, 0x13]), 0, 0)  # PRESS_EN | TEMP_EN, forced mode
    d = bmp.transfer(b"\x04", 6, 20_000)
    up, ut = d[0] | d[1] << 8 | d[2] << 16, d[3] | d[4] << 8 | d[5] << 16
    assert abs(ut - BMP388_UT) <= 1 and abs(up - BMP388_UP) <= 1
    t, p = bmp388_compensate(BMP388_NVM, ut, up)
    assert t == pytest.approx(BMP388_T, abs=0.01) and p == pytest.approx(BMP388_P, abs=0.1)


def test_bmp388_data_ready_bits_at_the_end_of_the_measurement_time(baros):
    bmp = baros.bmp388
    conv_us = 234 + 392 + 2000 + 313 + 2000  # BMP3 API measurement time, OSR x1 for both
    bmp.transfer(bytes([0x1C, 0x00]), 0, 0)
    bmp.transfer(bytes([0x1B, 0x13]), 0, 100)
    assert bmp.transfer(b"\x03", 1, 100 + conv_us - 1) == b"\x10"  # CMD_RDY only
    assert bmp.transfer(b"\x03", 1, 100 + conv_us) == b"\x70"  # + DRDY_PRESS, DRDY_TEMP
    bmp.transfer(b"\x04", 3, 100 + conv_us + 1)
    assert bmp.transfer(b"\x03", 1, 100 + conv_us + 2) == b"\x50"  # reading the pressure clears its bit
    bmp.transfer(b"\x07", 3, 100 + conv_us + 3)
    assert bmp.transfer(b"\x1b", 1, 100 + conv_us + 4) == b"\x03"  # forced mode fell back to sleep
    assert bmp.transfer(b"\x03", 1, 100 + conv_us + 5) == b"\x10"
    bmp.transfer(bytes([0x1C, 0x05, 0x00]), 0, 20_000)  # x32 pressure at 200 Hz does not fit 5 ms
    bmp.transfer(bytes([0x1B, 0x33]), 0, 20_010)  # normal mode
    assert bmp.transfer(b"\x02", 1, 20_020)[0] & 0x04  # ERR_REG.CONF_ERR


def test_bad_truth_is_refused_and_changes_nothing(baros):
    baros.set_truth(90000.0, 15.0)
    for bad in (float("nan"), float("inf"), -float("inf")):
        with pytest.raises(ValueError):
            baros.set_truth(bad, 15.0)
        with pytest.raises(ValueError):
            baros.set_truth(90000.0, bad)
        for view in (baros.bmp388, baros.bmp180):
            with pytest.raises(ValueError):
                view.set_truth(pressure_pa=bad)
            with pytest.raises(ValueError):
                view.set_truth(pressure_pa=1.0, temp_c=bad)
        assert baros.set_truth_raw(bad, 15.0) != 0 and baros.set_truth_raw(90000.0, bad) != 0
    with pytest.raises(ValueError):
        baros.set_truth("abc", 15.0)
    for view in (baros.bmp388, baros.bmp180):
        assert (view.pressure_pa, view.temp_c) == (90000.0, 15.0)
    bmp = baros.bmp388  # the truth kept is the last good one
    bmp.transfer(bytes([0x1B, 0x13]), 0, 0)
    d = bmp.transfer(b"\x04", 6, 20_000)
    t, p = bmp388_compensate(BMP388_NVM, d[3] | d[4] << 8 | d[5] << 16, d[0] | d[1] << 8 | d[2] << 16)
    assert t == pytest.approx(15.0, abs=0.01) and p == pytest.approx(90000.0, abs=0.1)
    with pytest.raises(ValueError):
        baros.enable(0x76, 0x76)
    with pytest.raises(ValueError):
        baros.enable(0x80, 0x77)
    with pytest.raises(ValueError):
        baros.bmp388.transfer(b"", 1, -1)


def test_the_bus_dispatch_and_the_i2c_callback_handing_the_addresses_back(baros):
    fw = FwSensors()
    assert fw.transfer(0, 0x76, b"\x00", 1)[0] != 0  # the new callback took every address back
    baros.enable(0x76, 0x77)
    assert fw.transfer(0, 0x76, b"\x00", 1) == (0, b"\x50")
    assert fw.transfer(0, 0x77, b"\xd0", 2) == (0, b"\x55\x02")  # BMP180 chip id, version
    assert fw.transfer(1, 0x76, b"\x00", 1)[0] != 0  # Wire1: the callback's (nothing there)
    # a truth the compensation cannot invert: the conversion's end NAKs the transfer and counts a refusal
    baros.set_truth(1e300, 25.0)
    assert fw.transfer(0, 0x76, bytes([0x1B, 0x13]), 0)[0] == 0
    fw.advance_us(20000)
    before = baros.refusals()
    assert fw.transfer(0, 0x76, b"\x03", 1)[0] != 0 and baros.refusals() == before + 1
    baros.enable(None, 0x77)  # the BMP388 off the bus
    assert fw.transfer(0, 0x76, b"\x00", 1)[0] != 0 and fw.transfer(0, 0x77, b"\xd0", 1) == (0, b"\x55")


@pytest.mark.parametrize("kind", [Kind.BMP388, Kind.BMP180])
def test_the_firmware_driver_reads_the_model(baros, kind):
    fw = FwSensors()
    baros.enable(0x76, 0x77)
    addr, view = (0x76, baros.bmp388) if kind == Kind.BMP388 else (0x77, baros.bmp180)
    drv = fw.driver(kind, 0, addr)
    assert drv.probe() and drv.begin()
    for p_true, t_true in ((101325.0, 20.0), (95000.0, 5.0), (88000.0, 35.0)):
        view.set_truth(pressure_pa=p_true, temp_c=t_true)
        for _ in range(150):
            fw.advance_us(1000)
            drv.update()
        s = drv.sample()
        assert abs(s["pressure_pa"] - p_true) <= 2.0 and abs(s["temp_c"] - t_true) <= 0.1
