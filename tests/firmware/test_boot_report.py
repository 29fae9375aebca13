"""The power-on report of the flight application, as a user on the bench sees it
(STATUSTEXT to the ground station, the same lines on the USB console): which
sensors answered, where the parameters came from, the radio and companion line
rates (the SITL has USB and companion links, no radio). Flown with the whole
firmware in the SITL; a chip taken off the bus before
power-on must be reported missing, and sensor-bus errors show in SYS_STATUS."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def sim(make_target):
    make_target("fwlib")
    from aerohook.fw.sensors import Fault
    from aerohook.sim.sitl import Sitl, SitlConfig
    return Sitl, SitlConfig, Fault


def boot_lines(sitl, seconds: float = 1.5) -> list[str]:
    sitl.keep_messages = True
    sitl.run_for(seconds)
    return [m.text for m in sitl.received if m.get_type() == "STATUSTEXT" and m.text.startswith("boot:")]


def test_every_chip_and_the_line_rates_are_reported_once(sim):
    Sitl, SitlConfig, _ = sim
    lines = boot_lines(Sitl(SitlConfig(seed=1)))
    assert lines == ["boot: IMU LSM6DSOX + MPU6050", "boot: mag LIS3MDL + HMC5883L", "boot: baro BMP388 + BMP180",
                     "boot: params: defaults (EEPROM blank)", "boot: radio none, Pi 921600 bit/s"], lines


def test_a_chip_missing_at_power_on_is_named_and_bus_errors_are_counted(sim):
    Sitl, SitlConfig, Fault = sim
    sitl = Sitl(SitlConfig(seed=2))
    sitl.inject_i2c_fault("lsm", Fault.VANISH)
    sitl.inject_i2c_fault("bmp388", Fault.VANISH)
    lines = boot_lines(sitl)
    assert "boot: IMU MPU6050" in lines and "boot: baro BMP180" in lines, lines
    status = [m for m in sitl.received if m.get_type() == "SYS_STATUS"]
    assert status and status[-1].errors_count2 > 0          # the probes NAKed
    assert status[-1].errors_count3 == 0                     # SDA was never stuck


def test_a_stored_line_rate_is_what_the_report_says_after_a_reboot(sim):
    Sitl, SitlConfig, _ = sim
    sitl = Sitl(SitlConfig(seed=3, params={"COMP_BAUD": 115200}))
    boot_lines(sitl)
    start = len(sitl.received)
    sitl.reboot()
    sitl.run_for(1.6)
    lines = [m.text for m in sitl.received[start:] if m.get_type() == "STATUSTEXT" and m.text.startswith("boot:")]
    assert "boot: params loaded from EEPROM" in lines and "boot: radio none, Pi 115200 bit/s" in lines, lines
