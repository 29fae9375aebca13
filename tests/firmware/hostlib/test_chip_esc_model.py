"""The C++ ESC input model (firmware/hostlib/chips/sim_fast_esc.cpp) against what a hobby ESC
does with its input: standard PWM 1000-2000 us maps linearly onto 0-100 % throttle (OneShot125:
125-250 us), it arms only after a continuous low-throttle signal, rejects pulses outside its
acceptance window and disarms when the signal is lost. Expected throttles are computed here
from the pulse widths, never taken from the model."""
from __future__ import annotations

import pytest

from aerohook.sim.devices.fast_esc import EscConfig, FastEscs
from helpers.chip_board import board  # noqa: F401  (fixture)

FRAME_S = 1 / 400  # a 400 Hz PWM frame


def _escs(cfg: EscConfig | None = None) -> FastEscs:
    return FastEscs([cfg or EscConfig()] * 4)


def _feed(esc, width_us: float, t0: float, seconds: float) -> float:
    n = int(round(seconds / FRAME_S))
    for i in range(n):
        esc.pulse(width_us, t0 + i * FRAME_S)
    return t0 + n * FRAME_S


def test_pwm_pulse_width_maps_linearly_onto_throttle(board):
    esc = _escs().escs[0]
    t = _feed(esc, 1000.0, 0.0, 0.6)  # armed by half a second at minimum
    assert esc.armed
    for width in (1000.0, 1100.0, 1250.0, 1500.0, 1730.0, 2000.0, 2150.0, 900.0):
        esc.pulse(width, t)
        t += FRAME_S
        want = min(100.0, max(0.0, (width - 1000.0) / 10.0))  # 1000 + 10 u us, clamped to 0..100 %
        assert esc.throttle() == pytest.approx(want, abs=1e-9), width


def test_oneshot125_is_the_same_at_one_eighth_of_the_width(board):
    esc = _escs(EscConfig(oneshot125=True)).escs[0]
    t = _feed(esc, 125.0, 0.0, 0.6)
    assert esc.armed
    for width in (125.0, 156.25, 187.5, 250.0):
        esc.pulse(width, t)
        t += FRAME_S
        assert esc.throttle() == pytest.approx((8 * width - 1000.0) / 10.0, abs=1e-9)


def test_arming_needs_a_continuous_low_throttle_signal(board):
    esc = _escs().escs[0]
    t = _feed(esc, 1500.0, 0.0, 1.0)  # a high pulse at power-up never spins the motor
    assert not esc.armed and esc.throttle() == 0.0
    t = _feed(esc, 1000.0, t, 0.3)
    t = _feed(esc, 1400.0, t, 0.05)  # the low stretch broken before 0.5 s
    t = _feed(esc, 1000.0, t, 0.45)
    assert not esc.armed
    t = _feed(esc, 1000.0, t, 0.1)  # 0.55 s of continuous minimum
    assert esc.armed
    esc.pulse(1600.0, t)
    assert esc.throttle() == pytest.approx(60.0)


def test_noise_pulses_are_rejected_and_a_lost_signal_disarms(board):
    esc = _escs().escs[0]
    t = _feed(esc, 1000.0, 0.0, 0.6)
    esc.pulse(1500.0, t)
    for k, width in enumerate((700.0, 2300.0, float("nan"))):  # outside 800..2200 us: noise
        esc.pulse(width, t + (k + 1) * 0.01)
    assert esc.rejected == 3 and esc.armed and esc.throttle() == pytest.approx(50.0)
    esc.pulse(700.0, t + 0.2)  # 0.2 s without a valid pulse: beyond the 0.1 s signal timeout
    assert not esc.armed and esc.throttle() == 0.0


def test_a_custom_range_and_arming_time(board):
    cfg = EscConfig(pulse_min_us=1100.0, pulse_max_us=1900.0, arm_time_s=0.2)
    escs = _escs(cfg)
    esc = escs.escs[1]
    t = _feed(esc, 1100.0, 0.0, 0.25)
    assert esc.armed and not escs.escs[0].armed  # each ESC decodes its own input
    esc.pulse(1500.0, t)
    assert esc.throttle() == pytest.approx((1500.0 - 1100.0) / 800.0 * 100.0)
    with pytest.raises(ValueError):
        FastEscs([EscConfig(pulse_min_us=2000.0, pulse_max_us=1000.0)] * 4)
