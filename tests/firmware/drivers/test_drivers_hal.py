"""The sim HAL's GPIO and watchdog, through the firmware-facing hal calls."""
from __future__ import annotations

from helpers.drivers_sim import fw  # noqa: F401  (fixture)

INPUT_PULLUP, OUTPUT = 1, 2


def test_watchdog_bites_only_without_kicks(fw):
    lib = fw.lib
    lib.ah_sim_watchdog_start(500)
    fw.advance_us(400_000)
    assert lib.ah_sim_watchdog_expired() == 0
    lib.ah_sim_watchdog_kick()
    fw.advance_us(499_000)
    assert lib.ah_sim_watchdog_expired() == 0
    fw.advance_us(2_000)
    assert lib.ah_sim_watchdog_expired() == 1
    lib.ah_sim_watchdog_set_reset_cause(1)
    assert lib.ah_sim_watchdog_caused_reset() == 1
    lib.ah_sim_watchdog_set_reset_cause(0)
    assert lib.ah_sim_watchdog_caused_reset() == 0


def test_gpio_levels(fw):
    lib = fw.lib
    lib.ah_sim_gpio_mode(7, INPUT_PULLUP)
    assert lib.ah_sim_gpio_read(7) == 1
    lib.ah_sim_gpio_mode(9, OUTPUT)
    lib.ah_sim_gpio_write(9, 1)
    assert lib.ah_sim_gpio_read(9) == 1
    lib.ah_sim_gpio_write(9, 0)
    assert lib.ah_sim_gpio_read(9) == 0
    assert lib.ah_sim_gpio_read(200) == 0  # beyond the pins: low, no crash
