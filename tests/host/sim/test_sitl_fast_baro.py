"""The C++ BMP388 and BMP180 models (firmware/hostlib/chips/sim_fast_baro.cpp), the SITL's fast path
for the barometers, against the Python simulators, which are the reference: the same truth
and the same register traffic (the firmware drivers' own transactions, then random reads and
writes: power modes, forced / normal conversions read before and after they end, oversampling,
soft resets, command errors, pointer wrap, truth beyond what the compensation can invert) must
give every byte read back, the whole register file and the pointer; where the reference raises
the C++ chip refuses the transfer. The driver reads the same pressure from either, and a SITL
flight is the same with the C++ barometers in place of the Python ones."""
from __future__ import annotations

import random

import numpy as np
import pytest

from aerohook.fw.sensors import FwSensors, Kind
from aerohook.sim.devices.bmp180 import Bmp180
from aerohook.sim.devices.bmp388 import Bmp388
from aerohook.sim.devices.fast_baro import BMP180, BMP388, FastBaros
from helpers.fast_chip_compare import bus_stats_since, driver_on, recorded_driver, replay, same_transfer

# what the reference raises for truth its compensation cannot invert
_REF_ERRORS = (ZeroDivisionError, OverflowError, ValueError)


@pytest.fixture(scope="module")
def baros(make_target) -> FastBaros:
    make_target("fwlib")
    return FastBaros()


def _reference(which: int):
    return Bmp388(0x76) if which == BMP388 else Bmp180(0x77)


def _view(baros: FastBaros, which: int):
    return baros.bmp388 if which == BMP388 else baros.bmp180


def _same_transfer(ref, fast, tx: bytes, nrx: int, now_us: int, what: str) -> bytes | None:
    """One transfer on both; the reference raising must be the C++ chip refusing (None)."""
    return same_transfer(ref, fast, tx, nrx, now_us, what, _REF_ERRORS, None)


# ------------------------------------------------------------ the drivers' traffic
def _truth_of(chip) -> tuple[float, float]:
    return chip.pressure_pa, chip.temp_c


_DRIVER_CONFIGS = {
    Kind.BMP388: (BMP388, 0x76, [dict(), dict(osr_p=0, osr_t=0, iir=0), dict(osr_p=5, osr_t=1, iir=2),
                                 dict(osr_p=2, osr_t=3, iir=7)]),
    Kind.BMP180: (BMP180, 0x77, [dict(oss=0), dict(oss=1), dict(oss=2), dict(oss=3)]),
}


def _truth(rng: np.random.Generator, k: int) -> tuple[float, float]:
    """Altitudes from below sea level to 9 km, now and then beyond the chips' ranges."""
    if k % 10 == 9:
        return float(rng.uniform(-2e4, 2.5e5)), float(rng.uniform(-80.0, 150.0))
    return float(rng.uniform(30000.0, 110000.0)), float(rng.uniform(-40.0, 85.0))


@pytest.mark.parametrize("kind", [Kind.BMP388, Kind.BMP180])
def test_driver_transactions_replayed_on_the_cpp_chip_read_the_same_bytes(baros, kind):
    which, addr, configs = _DRIVER_CONFIGS[kind]
    rng = np.random.default_rng(kind)
    for cfg_i, cfg in enumerate(configs):
        fw, ref, drv, events = recorded_driver(_reference(which), kind, addr, cfg, _truth_of)
        fresh = 0
        for k in range(80):
            ref.set_truth(*_truth(rng, k))
            fw.advance_us(int(rng.integers(200, 12000)))
            fresh += drv.update()
        assert fresh > 5 and sum(e[0] == "x" for e in events) > 80  # conversions started, polled, read
        baros.enable(0x76, 0x77)
        replay(_reference(which), ref, _view(baros, which), events, f"config {cfg_i}")


@pytest.mark.parametrize("kind", [Kind.BMP388, Kind.BMP180])
def test_the_driver_reads_the_same_pressure_from_the_cpp_chip(baros, kind):
    which, addr, configs = _DRIVER_CONFIGS[kind]
    out = {}
    for fast_on in (False, True):
        fw, ref, drv, stats0 = driver_on(_reference(which), kind, addr, configs[-1],
                                         (lambda: baros.enable(0x76, 0x77)) if fast_on else None)
        rng = np.random.default_rng(7)
        samples = []
        for k in range(150):
            p, t = _truth(rng, k)
            (_view(baros, which) if fast_on else ref).set_truth(pressure_pa=p, temp_c=t)
            fw.advance_us(int(rng.integers(500, 15000)))
            if drv.update():
                s = drv.sample()
                samples.append((s["pressure_pa"], s["temp_c"], s["t_us"]))
        out[fast_on] = samples, bus_stats_since(fw, stats0)
    assert out[True] == out[False]
    # (the reference is right, too: the in-range samples sit near plausible air pressures)
    assert len(out[True][0]) > 20 and any(30000.0 < s[0] < 110000.0 for s in out[True][0])


# ------------------------------------------------------------ random register traffic
_REGS = {
    BMP388: [0x00, 0x02, 0x03, 0x04, 0x06, 0x07, 0x09, 0x1B, 0x1C, 0x1D, 0x1F, 0x31, 0x45, 0x7E, 0xFE, 0xFF],
    BMP180: [0xAA, 0xBE, 0xD0, 0xD1, 0xE0, 0xF4, 0xF6, 0xF7, 0xF8, 0xFF, 0x00],
}

_CONTROL = {BMP388: 0x1B, BMP180: 0xF4}  # PWR_CTRL, CTRL_MEAS: where conversions start


def _config_value(rng: random.Random, which: int, reg: int) -> int:
    if which == BMP388 and reg == 0x1B:  # PWR_CTRL: forced (both codes), normal, sleep, one sensor, none
        return rng.choice((0x13, 0x13, 0x23, 0x33, 0x33, 0x31, 0x32, 0x11, 0x12, 0x10, 0x30, 0x00, 0x03,
                           rng.randrange(256)))
    if which == BMP388 and reg == 0x1C:  # OSR: pressure x1..x32, temperature x1..x32, reserved codes
        return rng.choice((rng.randrange(0x40), rng.randrange(256), 0x00, 0x02))
    if which == BMP388 and reg == 0x1D:  # ODR: 200 Hz .. 1/655 s; a fast ODR makes normal mode a CONF_ERR
        return rng.choice((0x00, 0x01, 0x02, 0x03, 0x04, rng.randrange(0x20), rng.randrange(256)))
    if which == BMP388 and reg == 0x7E:  # CMD: soft reset, FIFO flush, anything else is CMD_ERR
        return rng.choice((0xB6, 0xB0, 0x34, rng.randrange(256)))
    if which == BMP180 and reg == 0xF4:  # temperature, pressure at each oss, SCO set by hand, anything
        return rng.choice((0x2E, 0x2E, 0x34, 0x74, 0xB4, 0xF4, 0x14, 0x00, 0x20, 0x6E, rng.randrange(256)))
    if which == BMP180 and reg == 0xE0:
        return rng.choice((0xB6, 0xB6, 0x00, rng.randrange(256)))
    return rng.randrange(256)


def _random_truth(rng: random.Random) -> tuple[float, float]:
    r = rng.random()
    if r < 0.7:  # air
        return rng.uniform(30000.0, 110000.0), rng.uniform(-40.0, 85.0)
    if r < 0.9:  # beyond the ranges: the codes saturate
        return (rng.choice((rng.uniform(-1e6, 0.0), rng.uniform(1.1e5, 1e7), 0.0, -0.0)),
                rng.choice((rng.uniform(-300.0, -40.0), rng.uniform(85.0, 3000.0), 1e30, -1e30)))
    # truth the BMP388 reference cannot invert (a division by zero, an overflow, round(nan))
    return rng.choice((1e20, 1e100, 1e300, 101325.0)), rng.choice((25.0, 1e300, -1e300))


@pytest.mark.parametrize("which", [BMP388, BMP180])
def test_random_traffic_gives_the_same_bytes(baros, which):
    rng = random.Random(300 + which)
    baros.enable(0x76, 0x77)
    fast, ref = _view(baros, which), _reference(which)
    now = 0
    refusals = reads = 0
    data = slice(0x04, 0x0A) if which == BMP388 else slice(0xF6, 0xF9)
    latched = set()  # the data registers' contents seen: conversions ended with many truths
    for k in range(2500):
        now += rng.choice((0, 1, 30, 234, 1000, 2000, 4499, 4500, 6000, 9000, 20000, 70000))
        op = rng.randrange(10)
        what = f"op {k} at {now} us"
        if op <= 1:
            p, t = _random_truth(rng)
            keep = rng.random()
            kw = dict(pressure_pa=p) if keep < 0.1 else dict(temp_c=t) if keep < 0.2 else dict(pressure_pa=p, temp_c=t)
            ref.set_truth(**kw)
            fast.set_truth(**kw)
            assert (fast.pressure_pa, fast.temp_c) == (ref.pressure_pa, ref.temp_c)
        elif op <= 4:  # configuration writes, sometimes several registers in one burst; one byte read back
            reg = _CONTROL[which] if rng.random() < 0.5 else rng.choice(_REGS[which])
            n = 1 if rng.random() < 0.8 else rng.randrange(2, 5)
            tx = bytes([reg] + [_config_value(rng, which, (reg + i) & 0xFF) for i in range(n)])
            refusals += _same_transfer(ref, fast, tx, rng.choice((0, 1)), now, what) is None
        elif op <= 8:  # reads of any length from a register of interest or anywhere (wrapping past 0xFF)
            start = rng.choice(_REGS[which]) if rng.random() < 0.7 else rng.randrange(256)
            n = rng.choice((1, 2, 3, 6, 7, 22, rng.randrange(1, 300)))
            got = _same_transfer(ref, fast, bytes([start]), n, now, what)
            refusals += got is None
            reads += got is not None
        else:  # from the current pointer, or a bare address probe
            refusals += _same_transfer(ref, fast, b"", rng.choice((0, 1, 3)), now, what) is None
        latched.add(bytes(ref.regs[data]))
    assert reads > 800 and len(latched) > 30
    if which == BMP388:  # the truth the reference cannot invert came up, and the C++ chip refused with it
        assert refusals > 0


def test_data_ready_and_conversion_flags_at_the_end_of_a_conversion(baros):
    baros.enable(0x76, 0x77)
    fast, ref = baros.bmp388, Bmp388(0x76)
    conv_us = 234 + 392 + 2000 + 313 + 2000  # OSR 0: Bosch's measurement time, x1 both
    steps = [(bytes([0x1C, 0x00]), 0, 0), (bytes([0x1B, 0x13]), 0, 100), (b"\x03", 1, 100 + conv_us - 1),
             (b"\x03", 1, 100 + conv_us), (b"\x04", 3, 100 + conv_us + 1), (b"\x03", 1, 100 + conv_us + 2),
             (b"\x07", 3, 100 + conv_us + 3), (b"\x1b", 1, 100 + conv_us + 4), (b"\x03", 1, 100 + conv_us + 5)]
    got = [_same_transfer(ref, fast, tx, n, t, f"bmp388 step {i}") for i, (tx, n, t) in enumerate(steps)]
    # CMD_RDY always; drdy_press / drdy_temp only once the conversion is over, each cleared by reading
    # its data; forced mode falls back to sleep
    assert [got[i][0] for i in (2, 3, 5, 8)] == [0x10, 0x70, 0x50, 0x10] and got[7] == b"\x03"
    fast, ref = baros.bmp180, Bmp180(0x77)
    steps = [(bytes([0xF4, 0xB4]), 0, 0), (b"\xf4", 1, 13499), (b"\xf6", 3, 13499), (b"\xf4", 1, 13500),
             (b"\xf6", 3, 13501)]
    got = [_same_transfer(ref, fast, tx, n, t, f"bmp180 step {i}") for i, (tx, n, t) in enumerate(steps)]
    assert got[1] == b"\xb4" and got[2] == b"\x00\x00\x00" and got[3] == b"\x94" and got[4] != got[2]


def test_bad_truth_is_refused_and_changes_nothing(baros):
    baros.enable(0x76, 0x77)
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
    # the truth kept is the last good one: a forced conversion gives the reference's codes for it
    ref = Bmp388(0x76)
    ref.set_truth(pressure_pa=90000.0, temp_c=15.0)
    for tx, n, t in ((bytes([0x1B, 0x13]), 0, 0), (b"\x04", 6, 20000)):
        _same_transfer(ref, baros.bmp388, tx, n, t, "after bad truth")
    with pytest.raises(ValueError):
        baros.enable(0x76, 0x76)
    with pytest.raises(ValueError):
        baros.enable(0x80, 0x77)
    with pytest.raises(ValueError):
        baros.bmp388.transfer(b"", 1, -1)


def test_the_bus_dispatch_and_the_i2c_callback_handing_the_addresses_back(baros):
    fw = FwSensors()
    baros.enable(0x76, 0x77)
    assert fw.transfer(0, 0x76, b"\x00", 1) == (0, b"\x50")  # BMP388 CHIP_ID, no simulator on the Python bus
    assert fw.transfer(0, 0x77, b"\xd0", 2) == (0, b"\x55\x02")  # BMP180 chip id, version
    assert fw.transfer(1, 0x76, b"\x00", 1)[0] != 0  # other ports: the callback (nothing there)
    # a truth the compensation cannot invert: the conversion's end NAKs the transfer and counts a refusal
    baros.set_truth(1e300, 25.0)
    assert fw.transfer(0, 0x76, bytes([0x1B, 0x13]), 0)[0] == 0
    fw.advance_us(20000)
    before = baros.refusals()
    assert fw.transfer(0, 0x76, b"\x03", 1)[0] != 0 and baros.refusals() == before + 1
    baros.enable(None, 0x77)  # the BMP388 off the fast path
    assert fw.transfer(0, 0x76, b"\x00", 1)[0] != 0 and fw.transfer(0, 0x77, b"\xd0", 1) == (0, b"\x55")
    baros.enable(0x76, 0x77)
    fw2 = FwSensors()  # a new callback: the fast chips are off
    assert fw2.transfer(0, 0x76, b"\x00", 1)[0] != 0
    fw2.buses[0].attach(Bmp388(0x76))
    assert fw2.transfer(0, 0x76, b"\x00", 1) == (0, b"\x50")


# ------------------------------------------------------------ a whole flight
def test_sitl_flight_is_the_same_with_the_cpp_barometers(baros):
    """SitlConfig.fast_baro on and off: the same flight, and Python's bus is never asked for them."""
    from aerohook.sim import sitl as sitl_mod
    from aerohook.sim.sitl_flight import FlightPlan, fly

    out = {}
    for fast in (False, True):
        sitl = sitl_mod.Sitl(sitl_mod.SitlConfig(seed=5, fast_baro=fast))
        asked: set[int] = set()  # addresses the Python bus was asked for
        bus_transfer = sitl.bus.transfer
        sitl.bus.transfer = lambda addr, *a, _t=bus_transfer: asked.add(addr) or _t(addr, *a)
        s = fly(sitl, 3.0, FlightPlan())
        for k in ("wall_s", "realtime_factor"):
            s.pop(k)
        d = sitl.diag()
        out[fast] = (s, d["xi"].tolist(), d["baro_updates"], d["baro_source"], bytes(sitl.bmp388.regs),
                     bytes(sitl.bmp180.regs), sitl.bmp388.ptr, sitl.bmp180.ptr)
        assert ({0x76, 0x77} & asked) == (set() if fast else {0x76, 0x77})
    assert out[True] == out[False]
    assert out[True][2] > 10  # the estimator took barometer updates
    assert baros.refusals() == 0
