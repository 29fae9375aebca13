"""Bus faults: the sim HAL's error codes and timing, and the drivers' health policy —
unhealthy within 10 ms of simulated time, no call longer than its transfer timeout
(plus one bus recovery), recovery once the device is back."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook.fw.sensors import Fault, I2cStatus, Kind
from helpers.drivers_sim import fw, run  # noqa: F401  (fixture)

TIMEOUT_US = 800
RECOVERY_US = 25  # 9 clocks + STOP at 400 kHz
G0 = 9.80665


def test_hal_error_codes_and_their_cost(fw):
    fw.buses[0].attach(fw.chips.lsm)
    t0 = fw.now_us
    assert fw.transfer(0, 0x55, b"\x0f", 1)[0] == I2cStatus.NAK  # nobody there
    assert fw.now_us - t0 < 50
    st, who = fw.transfer(0, 0x6A, b"\x0f", 1)
    assert (st, who) == (I2cStatus.OK, b"\x6c")
    fw.inject(0, 0x6A, Fault.TIMEOUT)
    t0 = fw.now_us
    assert fw.transfer(0, 0x6A, b"\x0f", 1, timeout_us=TIMEOUT_US)[0] == I2cStatus.TIMEOUT
    assert fw.now_us - t0 == TIMEOUT_US
    fw.inject(0, 0x6A, Fault.STUCK_SDA)
    assert fw.transfer(0, 0x6A, b"\x0f", 1, timeout_us=TIMEOUT_US)[0] == I2cStatus.BUS_STUCK
    assert fw.recover(0) == I2cStatus.OK
    assert fw.transfer(0, 0x6A, b"\x0f", 1)[0] == I2cStatus.TIMEOUT  # the device fault is still there
    fw.inject(0, 0x6A, Fault.NONE)
    assert fw.transfer(0, 0x6A, b"\x0f", 1)[0] == I2cStatus.OK
    fw.inject(0, 0x6A, Fault.STUCK_SDA_HARD)
    assert fw.recover(0) == I2cStatus.BUS_STUCK
    assert fw.transfer(0, 0x6A, bytes(33), 0)[0] == I2cStatus.BAD_ARG


@pytest.mark.parametrize("fault", [Fault.NAK, Fault.VANISH, Fault.TIMEOUT, Fault.STUCK_SDA_HARD])
def test_imu_driver_unhealthy_within_10ms_and_recovers(fw, fault):
    chip = fw.buses[0].attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, timeout_us=TIMEOUT_US, retry_us=20_000)
    assert drv.begin()
    chip.set_truth(specific_force=[0.5, -0.25, G0])
    run(fw, drv, 20_000)
    assert drv.health().healthy
    fw.inject(0, 0x6A, fault)
    t_fault = fw.now_us
    longest = 0
    while drv.health().healthy:
        longest = max(longest, run(fw, drv, 1)[0][1])
        assert fw.now_us - t_fault < 10_000
    assert drv.health().errors > 0
    calls = run(fw, drv, 60_000)  # offline: re-probing every retry period
    longest = max([longest] + [dt for _, dt, _ in calls])
    assert longest <= TIMEOUT_US + RECOVERY_US  # never blocks longer than its timeout
    assert not drv.health().healthy
    if fault == Fault.STUCK_SDA_HARD:
        assert drv.health().recoveries >= 1
    fw.clear_faults()
    t_back = fw.now_us
    while not drv.health().healthy:
        assert run(fw, drv, 1)[0][1] <= TIMEOUT_US
        assert fw.now_us - t_back < 30_000  # retry period 20 ms + one step per call
    chip.set_truth(specific_force=[-1.0, 2.0, 3.0])
    run(fw, drv, 3000)
    np.testing.assert_allclose(drv.sample()["accel"], [-1.0, 2.0, 3.0], atol=0.488e-3 * G0)
    assert drv.health().reinits >= 2


def test_stuck_sda_is_clocked_free_by_the_driver(fw):
    chip = fw.buses[0].attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, timeout_us=TIMEOUT_US)
    assert drv.begin()
    run(fw, drv, 5000)
    before = fw.bus_stats(0)["recoveries"]
    fw.inject(0, 0, Fault.STUCK_SDA)  # a slave stopped mid-byte holding SDA low
    calls = run(fw, drv, 5000)
    assert max(dt for _, dt, _ in calls) <= TIMEOUT_US + RECOVERY_US
    h = drv.health()
    assert h.recoveries == 1 and h.healthy  # one failed read, recovery, then data again
    assert fw.bus_stats(0)["recoveries"] == before + 1
    chip.set_truth(rate=[0.0, 0.0, 1.0])
    run(fw, drv, 2000)
    assert drv.sample()["gyro"][2] == pytest.approx(1.0, abs=70e-3 * np.pi / 180)


def test_device_power_cycled_away_and_back_is_reconfigured(fw):
    bus = fw.buses[0]
    bus.attach(fw.chips.lsm)
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A, odr_code=10, accel_range_g=4)
    assert drv.begin()
    run(fw, drv, 5000)
    bus.detach(0x6A)  # gone mid-flight (connector)
    t0 = fw.now_us
    while drv.health().healthy:
        run(fw, drv, 1)
    assert fw.now_us - t0 < 10_000
    fresh = bus.attach(fw.chips.lsm)  # back with power-on defaults
    fresh.power_on()
    assert fresh.regs[0x10] == 0
    run(fw, drv, 30_000)
    assert drv.health().healthy
    assert fresh.regs[0x10] == (10 << 4 | 0b10 << 2)


def test_barometer_vanishing_mid_conversion(fw):
    chip = fw.buses[0].attach(fw.chips.bmp180)
    drv = fw.driver(Kind.BMP180, 0, 0x77, oss=3, timeout_us=TIMEOUT_US, retry_us=20_000)
    assert drv.begin()
    run(fw, drv, 12_000)  # inside the first pressure conversion
    fw.inject(0, 0x77, Fault.VANISH)
    t0 = fw.now_us
    while drv.health().healthy:
        run(fw, drv, 1)
    assert fw.now_us - t0 < 10_000
    fw.inject(0, 0x77, Fault.NONE)
    chip.set_truth(pressure_pa=95000.0, temp_c=12.0)
    run(fw, drv, 120_000)
    assert drv.health().healthy
    assert abs(drv.sample()["pressure_pa"] - 95000.0) <= 2.0


SIMS = {
    Kind.LSM6DSOX: ("lsm", 0x6A), Kind.MPU6050: ("mpu", 0x68), Kind.LIS3MDL: ("lis", 0x1C),
    Kind.HMC5883L: ("hmc", 0x1E), Kind.QMC5883L: ("qmc", 0x0D), Kind.BMP388: ("bmp388", 0x76),
    Kind.BMP180: ("bmp180", 0x77),
}


@pytest.mark.parametrize("kind", sorted(SIMS))
@pytest.mark.parametrize("fault", [Fault.VANISH, Fault.NAK])
def test_every_driver_reports_a_lost_device_within_10ms_and_recovers(fw, kind, fault):
    name, addr = SIMS[kind]
    fw.buses[0].attach(getattr(fw.chips, name))
    drv = fw.driver(kind, 0, addr, timeout_us=TIMEOUT_US, retry_us=20_000)
    assert drv.begin()
    run(fw, drv, 100_000)  # the slowest (BMP180 oss 3) completes samples
    assert drv.health().healthy and drv.health().last_sample_us > 0
    fw.inject(0, addr, fault)
    t0 = fw.now_us
    calls = []
    while drv.health().healthy:
        calls += run(fw, drv, 1)
        assert fw.now_us - t0 < 10_000
    assert max(dt for _, dt, _ in calls) <= TIMEOUT_US
    fw.inject(0, addr, Fault.NONE)
    t_back = fw.now_us
    samples_before = drv.health().last_sample_us
    back = run(fw, drv, 150_000)
    # re-configuration runs one step (<= 3 register transfers) per call
    assert max(dt for _, dt, _ in back) <= TIMEOUT_US
    h = drv.health()
    assert h.healthy and h.reinits >= 1 and h.last_sample_us > max(samples_before, t_back)


def test_bad_truth_is_refused_and_simulator_errors_surface(fw):
    chip = fw.buses[0].attach(fw.chips.lsm)
    with pytest.raises(ValueError):
        chip.set_truth(specific_force=[0.0, float("nan"), 9.8])
    with pytest.raises(ValueError):
        chip.set_truth(rate=[1.0, 2.0])
    drv = fw.driver(Kind.LSM6DSOX, 0, 0x6A)
    assert drv.begin()

    def broken(tx, nrx, now_us):
        raise RuntimeError("simulator bug")
    chip.transfer = broken
    fw.advance_us(1000)
    with pytest.raises(RuntimeError, match="simulator bug"):
        drv.update()
    assert drv.health().errors == 1  # the firmware saw a NAK, nothing worse
