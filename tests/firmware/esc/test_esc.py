"""ESC outputs (firmware/src/esc/) on the host PWM model, decoded by the ESC simulator:
pulse = 1000 + 10 u us (SPEC) at 400 Hz on four pins of one timer, OneShot125, and
the forced minimum when disarmed, after a watchdog reset and on command timeout."""
from __future__ import annotations

import numpy as np
import pytest

from aerohook import params
from aerohook.sim.devices.fast_esc import EscConfig, FastEscs

FRAME_US = 2500  # 400 Hz

# Teensy 4.0 pin -> timer (i.MX RT1062 FlexPWM/QuadTimer, PJRC pin table) (frequency-sharing group)
TIMER_OF_PIN = {
    1: "FlexPWM1", 36: "FlexPWM1", 37: "FlexPWM1", 0: "FlexPWM1", 34: "FlexPWM1", 35: "FlexPWM1", 24: "FlexPWM1",
    38: "FlexPWM1", 39: "FlexPWM1", 7: "FlexPWM1", 8: "FlexPWM1", 25: "FlexPWM1",
    4: "FlexPWM2", 33: "FlexPWM2", 5: "FlexPWM2", 6: "FlexPWM2", 9: "FlexPWM2",
    28: "FlexPWM3", 29: "FlexPWM3", 22: "FlexPWM4", 23: "FlexPWM4", 2: "FlexPWM4", 3: "FlexPWM4",
    10: "QuadTimer1", 12: "QuadTimer1", 11: "QuadTimer1", 13: "QuadTimer2",
    19: "QuadTimer3", 18: "QuadTimer3", 14: "QuadTimer3", 15: "QuadTimer3",
}
USED_ELSEWHERE = {0, 1, 7, 8, 16, 17, 18, 19, 10, 11, 12, 13}  # Serial1/2, Wire, Wire1, SPI (Teensy 4.0 pinout)


@pytest.fixture(scope="module")
def fw_esc(make_target):
    make_target("fwlib")
    from aerohook.fw import esc as fw_esc
    return fw_esc


@pytest.fixture(scope="module")
def pulse_range():
    r = params.default().to_dict()["rotors"]
    return r["esc_pulse_min_us"], r["esc_pulse_max_us"]


def spec_pulse(u: float, lo: float, hi: float) -> float:
    return lo + (hi - lo) * u / 100.0  # SPEC: 1000 + 10 u us


def tick_us(freq_hz: float) -> float:
    return 1e6 / freq_hz / 2**15  # one count of the 15-bit duty value


def fly(esc, sims, t0: int, t1: int, throttle=None, command=True):
    """Runs frames from t0 to t1: optional commands, update, ESCs decode the pins."""
    t = t0
    while t < t1:
        if throttle is not None and command:
            esc.set_throttle(throttle, t)
        esc.update(t)
        for sim, p in zip(sims, esc.pulses_us()):
            sim.pulse(p, t * 1e-6)
        t += FRAME_US
    return t


def test_firmware_pulse_range_is_the_parameter_file(fw_esc, pulse_range):
    assert fw_esc.vehicle_pulse_range() == pytest.approx(pulse_range)


def test_pins_share_one_timer(fw_esc):
    esc = fw_esc.EscOutputs()
    assert esc.configured
    pins = esc.pins()
    assert len({TIMER_OF_PIN[p] for p in pins}) == 1
    assert not set(pins) & USED_ELSEWHERE
    np.testing.assert_array_equal(esc.frequencies_hz(), [400.0] * 4)
    assert not fw_esc.EscOutputs(pins=(4, 5, 6, 16)).configured  # pin 16 cannot make PWM


def test_throttle_to_pulse_0_51_100(fw_esc, pulse_range):
    lo, hi = pulse_range
    esc = fw_esc.EscOutputs(pulse_min_us=lo, pulse_max_us=hi)
    sims = FastEscs([EscConfig(lo, hi)] * 4).escs
    t = fly(esc, sims, 0, 600_000)  # disarmed: minimum pulse, the ESCs arm on it
    assert all(s.armed for s in sims)
    assert esc.arm(True, t)
    for u in (0.0, 51.0, 100.0):
        t = fly(esc, sims, t, t + 20 * FRAME_US, throttle=[u] * 4)
        np.testing.assert_allclose(esc.pulses_us(), spec_pulse(u, lo, hi), atol=tick_us(400.0))
        np.testing.assert_allclose([s.throttle() for s in sims], u, atol=100 * tick_us(400.0) / (hi - lo))
    # different motors, different throttles; clamping and NaN
    t = fly(esc, sims, t, t + 4 * FRAME_US, throttle=[10.0, 33.3, -5.0, 140.0])
    np.testing.assert_allclose(esc.pulses_us(), [spec_pulse(u, lo, hi) for u in (10.0, 33.3, 0.0, 100.0)],
                               atol=tick_us(400.0))
    t = fly(esc, sims, t, t + 4 * FRAME_US, throttle=[float("nan"), 50.0, 50.0, 50.0])
    assert esc.pulses_us()[0] == pytest.approx(lo, abs=tick_us(400.0)) and esc.rejected > 0


def test_minimum_when_disarmed(fw_esc):
    esc = fw_esc.EscOutputs()
    sims = FastEscs().escs
    t = fly(esc, sims, 0, 600_000)
    assert esc.arm(True, t)
    t = fly(esc, sims, t, t + 10 * FRAME_US, throttle=[60.0] * 4)
    assert [s.throttle() for s in sims] == pytest.approx([60.0] * 4, abs=0.01)
    esc.arm(False, t)
    t = fly(esc, sims, t, t + 10 * FRAME_US, throttle=[60.0] * 4)
    np.testing.assert_allclose(esc.pulses_us(), 1000.0, atol=tick_us(400.0))
    assert esc.forced_min == "disarmed" and all(s.throttle() == 0.0 for s in sims)


def test_minimum_on_command_timeout(fw_esc):
    esc = fw_esc.EscOutputs(command_timeout_us=100_000)
    sims = FastEscs().escs
    t = fly(esc, sims, 0, 600_000)
    esc.arm(True, t)
    t = fly(esc, sims, t, t + 10 * FRAME_US, throttle=[40.0] * 4)
    assert esc.forced_min == "none"
    t_last = t - FRAME_US
    # commands stop: the output holds up to the timeout, then falls to the minimum
    t = fly(esc, sims, t, t_last + 100_000, throttle=[40.0] * 4, command=False)
    assert esc.pulses_us()[0] == pytest.approx(1400.0, abs=tick_us(400.0))
    t = fly(esc, sims, t, t + 2 * FRAME_US, throttle=[40.0] * 4, command=False)
    assert esc.forced_min == "command_timeout"
    np.testing.assert_allclose(esc.pulses_us(), 1000.0, atol=tick_us(400.0))
    assert all(s.throttle() == 0.0 for s in sims)
    t = fly(esc, sims, t, t + 2 * FRAME_US, throttle=[40.0] * 4)  # commands resume
    assert esc.pulses_us()[0] == pytest.approx(1400.0, abs=tick_us(400.0))


def test_minimum_after_watchdog_reset(fw_esc):
    esc = fw_esc.EscOutputs(reset_cause="watchdog")
    sims = FastEscs().escs
    t = fly(esc, sims, 0, 600_000)
    assert not esc.arm(True, t)  # refused until the operator clears the lockout
    t = fly(esc, sims, t, t + 10 * FRAME_US, throttle=[70.0] * 4)
    assert esc.forced_min == "watchdog_reset"
    np.testing.assert_allclose(esc.pulses_us(), 1000.0, atol=tick_us(400.0))
    assert all(s.throttle() == 0.0 for s in sims)
    esc.clear_reset_lockout()
    assert esc.arm(True, t)
    t = fly(esc, sims, t, t + 4 * FRAME_US, throttle=[70.0] * 4)
    assert esc.pulses_us()[0] == pytest.approx(1700.0, abs=tick_us(400.0))
    # a power-on or software reset does not lock out
    assert fw_esc.EscOutputs(reset_cause="software").arm(True, 0)


def test_oneshot125(fw_esc):
    esc = fw_esc.EscOutputs(oneshot125=True)
    np.testing.assert_array_equal(esc.frequencies_hz(), [2000.0] * 4)
    sims = FastEscs([EscConfig(oneshot125=True)] * 4).escs
    t = 0
    while t < 600_000:
        esc.update(t)
        for s, p in zip(sims, esc.pulses_us()):
            s.pulse(p, t * 1e-6)
        t += 500
    esc.arm(True, t)
    for u in (0.0, 51.0, 100.0):
        esc.set_throttle([u] * 4, t)
        np.testing.assert_allclose(esc.pulses_us(), spec_pulse(u, 1000, 2000) / 8, atol=tick_us(2000.0))
        for s, p in zip(sims, esc.pulses_us()):
            s.pulse(p, t * 1e-6)
        assert [s.throttle() for s in sims] == pytest.approx([u] * 4, abs=0.05)
        t += 500


def test_esc_model_arming_and_rejection(fw_esc):
    esc = FastEscs().escs[0]
    for k in range(100):  # high throttle at power-up never arms
        esc.pulse(1500.0, k * 0.0025)
    assert not esc.armed and esc.throttle() == 0.0
    for k in range(100, 400):
        esc.pulse(1000.0, k * 0.0025)
    assert esc.armed
    esc.pulse(1500.0, 1.0)
    assert esc.throttle() == pytest.approx(50.0)
    for k, w in enumerate((500.0, 2600.0, float("nan"))):  # out of range: rejected, throttle held briefly
        esc.pulse(w, 1.0 + 0.0025 * (k + 1))
    assert esc.rejected == 3 and esc.armed
    for k in range(60):  # only garbage for > 100 ms: signal lost, disarmed
        esc.pulse(3000.0, 1.01 + 0.0025 * k)
    assert not esc.armed and esc.throttle() == 0.0
    with pytest.raises(ValueError):
        FastEscs([EscConfig(2000.0, 1000.0)] * 4)


def test_end_point_calibration_drives_max_then_min_and_never_while_armed(fw_esc):
    """Throttle-range calibration of PWM ESCs (props off): every pin at the maximum pulse
    while the battery is connected and the ESCs learn it, then the minimum, then normal
    output; refused while armed, and arming is refused while it runs."""
    esc_mod = fw_esc
    lo, hi = esc_mod.vehicle_pulse_range()
    e = esc_mod.EscOutputs(pulse_min_us=lo, pulse_max_us=hi, now=0)
    e.arm(True, 0)
    assert not e.start_calibration(1000, 5_000_000, 3_000_000)  # armed: refused
    e.arm(False, 2000)
    assert e.start_calibration(10_000, 5_000_000, 3_000_000)
    e.update(20_000)
    assert e.calibration_phase == "high" and np.allclose(e.pulses_us(), hi, atol=0.1)
    assert not e.arm(True, 30_000) and not e.armed
    e.update(10_000 + 5_000_000 + 1)
    assert e.calibration_phase == "low" and np.allclose(e.pulses_us(), lo, atol=0.1)
    e.update(10_000 + 8_000_000 + 1)
    assert e.calibration_phase == "idle" and np.allclose(e.pulses_us(), lo, atol=0.1)
    e.set_throttle([50.0] * 4, 8_100_000)
    assert e.arm(True, 8_100_000)  # normal again
    e.set_throttle([50.0] * 4, 8_100_100)
    assert np.allclose(e.pulses_us(), lo + 0.5 * (hi - lo), atol=0.1)
    # a watchdog-locked output never calibrates
    w = esc_mod.EscOutputs(now=0, reset_cause="watchdog")
    assert not w.start_calibration(0, 1, 1)
