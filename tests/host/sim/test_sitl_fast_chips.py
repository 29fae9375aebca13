"""The C++ LSM6DSOX, MPU6050, LIS3MDL and HMC5883L models (firmware/hostlib/chips/sim_fast_chips.cpp)
and ESC decoders (sim_fast_esc.cpp), the SITL's fast paths, against the Python simulators,
which are the reference. For the chips: the
same truth and the same register traffic (the firmware drivers' own transactions, then
random reads and writes: configuration changes, software resets, data-ready bits,
saturation, quantisation, pointer wrap) must give every byte read back, the whole
register file and the pointer; for the ESCs every arming / rejection / throttle decision;
and a whole SITL flight gives the same summary with the fast paths on and off."""
from __future__ import annotations

import math
import random

import numpy as np
import pytest

from aerohook.fw.sensors import FwSensors, Kind
from aerohook.sim.devices.fast_chips import HMC, LIS, LSM, MPU, FastImuChips
from aerohook.sim.devices.hmc5883l import Hmc5883l
from aerohook.sim.devices.lis3mdl import Lis3mdl
from aerohook.sim.devices.lsm6dsox import Lsm6dsox
from aerohook.sim.devices.mpu6050 import Mpu6050
from helpers.fast_chip_compare import bus_stats_since, driver_on, recorded_driver, replay, same_transfer

G0 = 9.80665
DPS = math.pi / 180


@pytest.fixture(scope="module")
def chips() -> FastImuChips:
    return FastImuChips()


def _reference(which: int):
    return {LSM: Lsm6dsox, MPU: Mpu6050, LIS: Lis3mdl, HMC: Hmc5883l}[which]()


def _view(chips: FastImuChips, which: int):
    return {LSM: chips.lsm, MPU: chips.mpu, LIS: chips.lis, HMC: chips.hmc}[which]


def _enable_all(chips: FastImuChips) -> None:
    chips.enable(0x6A, 0x68)
    chips.enable_mags(0x1C, 0x1E)


def _same_transfer(ref, fast, tx: bytes, nrx: int, now_us: int, what: str) -> bytes:
    """One transfer on both; the reference raising (KeyError: a gyro full-scale code it has
    no scale for) must be the fast chip refusing (b"")."""
    return same_transfer(ref, fast, tx, nrx, now_us, what, (KeyError,), b"")


# ------------------------------------------------------------ the drivers' traffic
def _truth_of(c) -> tuple:
    """What a reference chip holds as truth, in the order the C++ chip's set_truth takes it."""
    if hasattr(c, "rate"):
        return c.specific_force, c.rate, c.temp_c
    return c.field, getattr(c, "temp_c", 25.0)


_DRIVER_CONFIGS = {
    Kind.LSM6DSOX: [dict(odr_code=10, accel_range_g=16, gyro_range_dps=2000), dict(odr_code=8, accel_range_g=2,
                    gyro_range_dps=125), dict(odr_code=4, accel_range_g=4, gyro_range_dps=250),
                    dict(odr_code=9, accel_range_g=8, gyro_range_dps=500)],
    Kind.MPU6050: [dict(accel_range_g=16, gyro_range_dps=2000), dict(accel_range_g=2, gyro_range_dps=250,
                   dlpf_cfg=6, smplrt_div=4), dict(accel_range_g=4, gyro_range_dps=500, dlpf_cfg=3, smplrt_div=1),
                   dict(accel_range_g=8, gyro_range_dps=1000, bypass=0)],
}


@pytest.mark.parametrize("kind", [Kind.LSM6DSOX, Kind.MPU6050])
def test_driver_transactions_replayed_on_the_cpp_chip_read_the_same_bytes(chips, kind):
    which, addr = (LSM, 0x6A) if kind == Kind.LSM6DSOX else (MPU, 0x68)
    rng = np.random.default_rng(kind)
    for cfg_i, cfg in enumerate(_DRIVER_CONFIGS[kind]):
        fw, ref, drv, events = recorded_driver(_reference(which), kind, addr, cfg, _truth_of)
        g, dps = cfg["accel_range_g"], cfg["gyro_range_dps"]
        for k in range(120):
            # in range, then now and then beyond full scale (saturation) and near code boundaries
            scale = 1.6 if k % 10 == 9 else 0.97
            f = rng.uniform(-scale, scale, 3) * g * G0
            w = rng.uniform(-scale, scale, 3) * dps * DPS
            ref.set_truth(specific_force=f, rate=w, temp_c=float(rng.uniform(-20.0, 70.0)))
            fw.advance_us(int(rng.integers(50, 3000)))
            drv.update()
        assert sum(e[0] == "x" for e in events) > 120  # probe, begin, one burst per update
        # the same truth and transactions into the C++ chip, from power-on
        chips.enable(0x6A, 0x68)
        replay(_reference(which), ref, _view(chips, which), events, f"config {cfg_i}")


@pytest.mark.parametrize("kind", [Kind.LSM6DSOX, Kind.MPU6050])
def test_the_driver_reads_the_same_samples_from_the_cpp_chip(chips, kind):
    which, addr = (LSM, 0x6A) if kind == Kind.LSM6DSOX else (MPU, 0x68)
    samples = {}
    for fast_on in (False, True):
        fw, ref, drv, stats0 = driver_on(_reference(which), kind, addr, {},
                                         (lambda: chips.enable(0x6A, 0x68)) if fast_on else None)
        rng = np.random.default_rng(3)
        out = []
        for _ in range(200):
            f, w = rng.uniform(-200.0, 200.0, 3), rng.uniform(-40.0, 40.0, 3)  # past +-16 g / 2000 dps too
            (_view(chips, which) if fast_on else ref).set_truth(f, w, 30.0)
            fw.advance_us(int(rng.integers(100, 2000)))
            drv.update()
            s = drv.sample()
            out.append((s["accel"].tolist(), s["gyro"].tolist(), s["temp_c"], s["t_us"], s["saturated"]))
        samples[fast_on] = (out, bus_stats_since(fw, stats0))
    assert samples[True] == samples[False]
    assert any(s[4] for s in samples[True][0]) and not all(s[4] for s in samples[True][0])


# ------------------------------------------------------------ random register traffic
_INTERESTING = {
    LSM: [0x0F, 0x10, 0x11, 0x12, 0x18, 0x1E, 0x20, 0x22, 0x28, 0x2C, 0x2D, 0xFE, 0xFF],
    MPU: [0x19, 0x1A, 0x1B, 0x1C, 0x37, 0x38, 0x3A, 0x3B, 0x41, 0x47, 0x6A, 0x6B, 0x75, 0xFF],
}


def _config_value(rng: random.Random, which: int, reg: int) -> int:
    if which == LSM and reg == 0x12:  # CTRL3_C: IF_INC mostly on, now and then a software reset
        return rng.choice((0x44, 0x44, 0x04, 0x40, 0x45, 0x05, rng.randrange(256)))
    if which == LSM and reg in (0x10, 0x11):  # ODR codes 0..15 (11..15: off), all full-scale codes
        return rng.randrange(256)
    if which == MPU and reg == 0x6B:  # PWR_MGMT_1: awake, asleep, DEVICE_RESET
        return rng.choice((0x00, 0x01, 0x00, 0x40, 0x80))
    if which == MPU and reg == 0x38:
        return rng.choice((0x00, 0x01, 0x01))
    return rng.randrange(256)


@pytest.mark.parametrize("which", [LSM, MPU])
def test_random_traffic_gives_the_same_bytes(chips, which):
    rng = random.Random(100 + which)
    chips.enable(0x6A, 0x68)
    fast, ref = _view(chips, which), _reference(which)
    if which == MPU:
        _same_transfer(ref, fast, bytes([0x6B, 0x00, 0x38, 0x01]), 0, 0, "wake")  # a sample clock to work with
    now = 0
    refusals = 0
    for k in range(6000):
        now += rng.choice((0, 1, 7, 50, 120, 600, 1000, 2500, 20000))
        op = rng.randrange(10)
        what = f"op {k} at {now} us"
        if op <= 1:  # new truth: in range, saturating, exactly on half-LSB boundaries, negative zero
            big = rng.random() < 0.2
            f = [rng.uniform(-400.0, 400.0) if big else rng.gauss(0.0, 15.0) for _ in range(3)]
            w = [rng.uniform(-80.0, 80.0) if big else rng.gauss(0.0, 3.0) for _ in range(3)]
            if rng.random() < 0.1:
                f[0] = (rng.randrange(-2000, 2000) + 0.5) * 0.061e-3 * G0
                w[1] = -0.0
            t = rng.uniform(-40.0, 85.0)
            ref.set_truth(specific_force=f, rate=w, temp_c=t)
            fast.set_truth(f, w, t)
        elif op <= 3:  # a configuration write (sometimes several registers in one burst)
            reg = rng.choice(_INTERESTING[which])
            n = 1 if rng.random() < 0.8 else rng.randrange(2, 5)
            tx = bytes([reg] + [_config_value(rng, which, (reg + i) & 0xFF) for i in range(n)])
            refused = not _same_transfer(ref, fast, tx, 1, now, what)  # (reads one byte back)
            refusals += refused
        elif op <= 8:  # a read from a register of interest or anywhere, of any length (wraps past 0xFF)
            start = rng.choice(_INTERESTING[which]) if rng.random() < 0.7 else rng.randrange(256)
            n = rng.choice((1, 2, 6, 12, 14, 15, rng.randrange(1, 300)))
            _same_transfer(ref, fast, bytes([start]), n, now, what)
        else:  # a read from the current pointer (no register byte) or a bare address probe
            _same_transfer(ref, fast, b"", rng.choice((0, 1, 4)), now, what)
    if which == LSM:  # the gyro full-scale codes the reference has no scale for came up, and matched
        assert refusals > 0


def test_data_ready_bits_set_by_the_sample_clock_and_cleared_by_reading(chips):
    chips.enable(0x6A, 0x68)
    lsm, ref = chips.lsm, Lsm6dsox(0x6A)
    # XL at 1666 Hz, G at 416 Hz (periods 600.2 / 2403.8 us) from the first transfer after the write (t = 1 us)
    steps = [(bytes([0x10, 0x80, 0x60]), 0, 0), (b"\x1e", 1, 1), (b"\x1e", 1, 700), (b"\x28", 6, 710),
             (b"\x1e", 1, 720), (b"\x20", 2, 730), (b"\x1e", 1, 740), (b"\x1e", 1, 2500), (b"\x22", 6, 2510),
             (b"\x1e", 1, 2520)]
    status = [_same_transfer(ref, lsm, tx, n, t, f"step {i}") for i, (tx, n, t) in enumerate(steps)]
    # XDA (bit 0) and TDA (bit 2) with the accel, GDA (bit 1) with the gyro; each cleared by reading its outputs
    assert [status[i][0] for i in (1, 2, 4, 6, 7, 9)] == [0x00, 0x05, 0x04, 0x00, 0x07, 0x05]
    chips.enable(0x6A, 0x68)
    mpu, mref = chips.mpu, Mpu6050(0x68)
    for i, (tx, n, t) in enumerate([(bytes([0x6B, 0x00]), 0, 0), (bytes([0x38, 0x01]), 0, 10), (b"\x3a", 1, 3000),
                                    (b"\x3a", 1, 3001), (b"\x3a", 15, 5000), (b"\x3a", 1, 5001)]):
        r = _same_transfer(mref, mpu, tx, n, t, f"mpu step {i}")
        if i in (2, 4):
            assert r[0] & 0x01
        if i in (3, 5):
            assert r[0] == 0


def test_bad_truth_is_refused_and_changes_nothing(chips):
    chips.enable(0x6A, 0x68)
    chips.set_truth((1.0, 2.0, 3.0), (0.1, 0.2, 0.3))
    before = chips.regs(LSM), chips.regs(MPU)
    for bad in ((float("nan"), 0.0, 0.0), (0.0, float("inf"), 0.0), (1.0, 2.0), "abc"):
        with pytest.raises(ValueError):
            chips.set_truth(bad, (0.0, 0.0, 0.0))
        with pytest.raises(ValueError):
            chips.lsm.set_truth((0.0, 0.0, 0.0), bad)
    assert chips.set_truth_raw(0.0, 0.0, float("nan"), 0.0, 0.0, 0.0) == -1
    # the truth kept is the last good one: an MPU sample latched now holds (1, 2, 3) m/s^2 at +-2 g
    mpu, ref = chips.mpu, Mpu6050(0x68)
    ref.set_truth(specific_force=(1.0, 2.0, 3.0), rate=(0.1, 0.2, 0.3))
    for tx, n, t in ((bytes([0x6B, 0x00]), 0, 0), (b"\x3b", 14, 2000), (b"\x3b", 14, 4000)):
        _same_transfer(ref, mpu, tx, n, t, "after bad truth")
    assert chips.regs(LSM)[0] == before[0][0]
    with pytest.raises(ValueError):
        chips.enable(0x6A, 0x6A)
    with pytest.raises(ValueError):
        chips.enable(0x80, 0x68)


def test_setting_the_i2c_callback_hands_the_addresses_back(chips):
    fw = FwSensors()
    chips.enable(0x6A, 0x68)
    st, data = fw.transfer(0, 0x6A, b"\x0f", 1)
    assert (st, data) == (0, b"\x6c")  # the C++ LSM6DSOX answers WHO_AM_I with no simulator on the Python bus
    assert fw.transfer(1, 0x6A, b"\x0f", 1)[0] != 0  # other ports: the callback (nothing there)
    fw2 = FwSensors()  # a new callback: the fast chips are off
    assert fw2.transfer(0, 0x6A, b"\x0f", 1)[0] != 0
    fw2.buses[0].attach(Lsm6dsox(0x6A))
    assert fw2.transfer(0, 0x6A, b"\x0f", 1) == (0, b"\x6c")


# ------------------------------------------------------------ a whole flight
def test_sitl_flight_is_the_same_with_the_fast_chips_on_and_off():
    from aerohook.sim.sitl import Sitl, SitlConfig
    from aerohook.sim.sitl_flight import FlightPlan, fly

    out = {}
    for fast in (False, True):
        sitl = Sitl(SitlConfig(seed=4, fast_chips=fast, fast_esc=fast))
        s = fly(sitl, 3.5, FlightPlan())
        for k in ("wall_s", "realtime_factor"):
            s.pop(k)
        out[fast] = (s, sitl.diag()["xi"].tolist(), sitl.lsm.regs[0x10], bytes(sitl.mpu.regs)[0x3B:0x49],
                    bytes(sitl.lis.regs)[0x20:0x30], bytes(sitl.hmc.regs)[0x00:0x0D])
        out[fast] += ([(e.armed, e.rejected, e.throttle()) for e in sitl.escs],)
        if fast:
            assert sitl.fast.refusals() == 0
    assert out[True] == out[False]
    assert out[True][0]["armed"] and out[True][2] >> 4  # it flew: armed, the IMU configured and latching


# ------------------------------------------------------------ the ESC decoders
@pytest.mark.parametrize("cfg", [dict(), dict(pulse_min_us=1100.0, pulse_max_us=1900.0, arm_time_s=0.2),
                                 dict(oneshot125=True), dict(signal_timeout_s=0.02, arm_below_pct=5.0)])
def test_cpp_esc_decoders_take_every_decision_of_the_python_ones(cfg):
    from aerohook.sim.devices.esc import EscSim
    from aerohook.sim.devices.fast_esc import FastEscs

    refs = [EscSim(**cfg) for _ in range(4)]
    fast = FastEscs([EscSim(**cfg) for _ in range(4)]).escs
    rng = random.Random(len(str(cfg)))
    scale = 1 / 8 if cfg.get("oneshot125") else 1.0
    t = 0.0
    armed_seen = 0
    for k in range(4000):
        ch = rng.randrange(4)
        t += rng.choice((0.0, 0.001, 0.0025, 0.02, 0.3)) if rng.random() < 0.97 else 0.15  # gaps: signal loss
        kind = rng.randrange(10)
        if kind < 4:  # low throttle (arming), exactly at the band edges too
            w = rng.choice((1000.0, 999.0, 1019.99, 1020.0, rng.uniform(980.0, 1030.0)))
        elif kind < 8:
            w = rng.uniform(900.0, 2100.0)
        elif kind == 8:  # noise: outside the accepted band, its exact edges
            w = rng.choice((799.9, 800.0, 2200.0, 2200.1, 50.0, 5000.0, -1.0))
        else:
            w = rng.choice((float("nan"), float("inf"), -float("inf")))
        w *= scale
        refs[ch].pulse(w, t)
        fast[ch].pulse(w, t)
        for r, f in zip(refs, fast):
            assert (r.armed, r.rejected, r.throttle()) == (f.armed, f.rejected, f.throttle()), f"pulse {k}: {w} at {t}"
        armed_seen += refs[ch].armed
    assert 100 < armed_seen < 3900 and sum(r.rejected for r in refs) > 100  # arming, running and rejections all came up
    with pytest.raises(ValueError):
        bad = EscSim()
        bad.pulse_max_us = float("nan")
        FastEscs([bad] * 4)


# ------------------------------------------------------------ the magnetometers
_MAG_DRIVERS = {
    Kind.LIS3MDL: (LIS, 0x1C, [dict(), dict(range_gauss=16, perf_mode=0), dict(range_gauss=8, perf_mode=2)]),
    Kind.HMC5883L: (HMC, 0x1E, [dict(), dict(gain_code=7, rate_code=4, avg_code=3), dict(gain_code=0, rate_code=6)]),
}


@pytest.mark.parametrize("kind", [Kind.LIS3MDL, Kind.HMC5883L])
def test_magnetometer_driver_transactions_replayed_on_the_cpp_chip(chips, kind):
    which, addr, configs = _MAG_DRIVERS[kind]
    rng = np.random.default_rng(kind)
    for cfg_i, cfg in enumerate(configs):
        # (no MPU6050 gate here: the HMC5883L straight on the bus)
        fw, ref, drv, events = recorded_driver(_reference(which), kind, addr, cfg, _truth_of)
        for k in range(120):
            b = rng.uniform(-1.0, 1.0, 3) * (1e-3 if k % 8 == 7 else 6e-5)  # now and then past full scale
            if which == LIS:
                ref.set_truth(field=b, temp_c=float(rng.uniform(-20.0, 70.0)))
            else:
                ref.set_truth(field=b)
            fw.advance_us(int(rng.integers(200, 20000)))
            drv.update()
        assert sum(e[0] == "x" for e in events) > 120
        _enable_all(chips)
        replay(_reference(which), ref, _view(chips, which), events, f"config {cfg_i}")


_MAG_REGS = {LIS: [0x0F, 0x20, 0x21, 0x22, 0x23, 0x24, 0x27, 0x28, 0x2E, 0xA0, 0xA7, 0xA8, 0xAE, 0x7F, 0xFF],
             HMC: [0x00, 0x01, 0x02, 0x03, 0x07, 0x08, 0x09, 0x0A, 0x0C, 0x0D, 0x50]}


@pytest.mark.parametrize("which", [LIS, HMC])
def test_magnetometer_random_traffic_gives_the_same_bytes(chips, which):
    rng = random.Random(200 + which)
    _enable_all(chips)
    fast, ref = _view(chips, which), _reference(which)
    now = 0
    for k in range(5000):
        now += rng.choice((0, 1, 100, 1000, 6000, 13000, 200000))
        op = rng.randrange(10)
        what = f"op {k} at {now} us"
        if op <= 1:
            big = rng.random() < 0.2
            b = [rng.uniform(-2e-3, 2e-3) if big else rng.gauss(0.0, 5e-5) for _ in range(3)]
            t = rng.uniform(-40.0, 85.0)
            if which == LIS:
                ref.set_truth(field=b, temp_c=t)
                fast.set_truth(b, t)
            else:
                ref.set_truth(field=b)
                fast.set_truth(b)
        elif op <= 3:  # configuration: modes, rates, gains, soft reset (LIS3MDL CTRL_REG2 bit 2), single shots
            reg = rng.choice(_MAG_REGS[which])
            if which == LIS and rng.random() < 0.6:
                reg |= 0x80  # auto-increment
            vals = [rng.choice((0x00, 0x01, 0x02, 0x04, 0x60, 0x80, 0xFE, rng.randrange(256)))
                    for _ in range(1 if rng.random() < 0.8 else rng.randrange(2, 5))]
            _same_transfer(ref, fast, bytes([reg] + vals), rng.choice((0, 0, 1)), now, what)
        elif op <= 8:
            start = rng.choice(_MAG_REGS[which]) if rng.random() < 0.7 else rng.randrange(256)
            _same_transfer(ref, fast, bytes([start]), rng.choice((1, 6, 7, 8, 13, rng.randrange(1, 300))), now, what)
        else:
            _same_transfer(ref, fast, b"", rng.choice((0, 1, 6)), now, what)


def test_the_cpp_hmc5883l_is_on_the_bus_only_through_the_mpu6050_bypass(chips):
    fw = FwSensors()
    _enable_all(chips)
    assert fw.transfer(0, 0x1E, b"\x0a", 3)[0] != 0  # MPU6050 asleep, bypass off: not acknowledged
    assert fw.transfer(0, 0x68, bytes([0x37, 0x02]), 0)[0] == 0  # INT_PIN_CFG.I2C_BYPASS_EN
    assert fw.transfer(0, 0x1E, b"\x0a", 3) == (0, b"H43")
    assert fw.transfer(0, 0x1C, b"\x0f", 1) == (0, b"\x3d")  # LIS3MDL WHO_AM_I
    assert fw.transfer(0, 0x68, bytes([0x6A, 0x20]), 0)[0] == 0  # USER_CTRL.I2C_MST_EN: the bypass closes
    assert fw.transfer(0, 0x1E, b"\x0a", 3)[0] != 0
    chips.enable(0x6A, 0x68)  # the IMUs again: the magnetometers off the bus until enable_mags
    assert fw.transfer(0, 0x1C, b"\x0f", 1)[0] != 0
    with pytest.raises(ValueError):
        chips.enable_mags(0x68, 0x1E)
    with pytest.raises(ValueError):
        chips.set_field((0.0, float("nan"), 0.0))
