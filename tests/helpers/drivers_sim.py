"""Helpers shared by the tests/firmware/drivers/test_drivers_*.py suites: the firmware host library
with the device simulators plugged into its sim I2C HAL."""
from __future__ import annotations

import pytest

from aerohook.fw.sensors import FwSensors


@pytest.fixture
def fw(make_target) -> FwSensors:
    make_target("fwlib")
    return FwSensors()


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
