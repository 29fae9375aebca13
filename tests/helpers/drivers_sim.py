"""Helpers shared by the tests/firmware/drivers/test_drivers_*.py suites: the firmware host library
on a simulation board of its own, its chips (the C++ register models of firmware/hostlib/chips)
reached through the Python buses of the sim I2C HAL (``fw.buses[port].attach(fw.chips.lsm)``),
where a test can unplug, gate or break them."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

from aerohook.fw import fwlib
from aerohook.fw.sensors import FwSensors
from aerohook.sim.devices.fast_baro import FastBaros, FastBaroView
from aerohook.sim.devices.fast_chips import FastChipView, FastImuChips, FastMagView
from aerohook.sim.devices.fast_qmc import FastQmc


@dataclass
class Chips:
    """One of each chip at power-on (default addresses), on no bus until a test attaches it."""
    lsm: FastChipView
    mpu: FastChipView
    lis: FastMagView
    hmc: FastMagView
    qmc: FastQmc
    bmp388: FastBaroView
    bmp180: FastBaroView


@pytest.fixture
def fw(make_target) -> FwSensors:
    make_target("fwlib")
    _, lib = fwlib.load(fwlib.header_cdef("instance_api.h"))
    h = lib.ah_sim_instance_new()
    prev = lib.ah_sim_instance_select(h)
    imu, baros = FastImuChips(), FastBaros()
    imu.enable(0x6A, 0x68)
    imu.enable_mags(0x1C, 0x1E)
    baros.enable(0x76, 0x77)
    chips = Chips(imu.lsm, imu.mpu, imu.lis, imu.hmc, FastQmc(0x0D), baros.bmp388, baros.bmp180)
    f = FwSensors()  # its callback takes every address back: the chips answer through fw.buses only
    f.chips = chips
    yield f
    lib.ah_sim_instance_select(prev)
    lib.ah_sim_instance_free(h)


def run(fw: FwSensors, drv, duration_us: int, period_us: int = 1000) -> list[tuple[int, int, bool]]:
    """Call drv.update() every period_us of sim time; returns (start, elapsed, fresh) per call."""
    out = []
    end = fw.now_us + duration_us
    while fw.now_us < end:
        t0 = fw.now_us
        fresh = drv.update()
        out.append((t0, fw.now_us - t0, fresh))
        spent = fw.now_us - t0
        if spent < period_us:
            fw.advance_us(period_us - spent)
    return out
