"""ESC end-point calibration through MAVLink (MAV_CMD_PREFLIGHT_CALIBRATION param7 = 1)
with the whole firmware in the SITL: the pins carry the maximum pulse for 10 s, then the
minimum for 4 s, then normal output; the ground station is told each step; arming is
refused while it runs; all-zero parameters cancel it; an armed vehicle refuses it."""
from __future__ import annotations

import numpy as np
import pytest

CAL = 241  # MAV_CMD_PREFLIGHT_CALIBRATION


@pytest.fixture(scope="module")
def sim(make_target):
    make_target("fwlib")
    from aerohook import params
    from aerohook.sim.sitl import Sitl, SitlConfig
    v = params.default()["rotors"]
    # PROPS OFF, as the calibration tells the user: the simulated rotors make (next to) no
    # thrust, so the maximum pulse does not throw the vehicle and it can arm afterwards
    props_off = params.apply_overlay(params.default(), {"rotors": {"k_t": 1e-12, "k_tau": 1e-14}})

    def config(**kw):
        return SitlConfig(plant_params=props_off, **kw)
    return Sitl, config, (v["esc_pulse_min_us"], v["esc_pulse_max_us"])


def command(sitl, cmd, *p):
    p = list(p) + [0.0] * (7 - len(p))
    start = len(sitl.received)
    sitl.send(0, sitl.gcs.command_long_encode(1, 1, cmd, 0, *p).pack(sitl.gcs))
    sitl.run_for(0.2)
    msgs = sitl.received[start:]
    acks = [m.result for m in msgs if m.get_type() == "COMMAND_ACK" and m.command == cmd]
    return (acks[0] if acks else None), [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


def pulses(sitl):
    return np.array(sitl.diag()["pulse_us"])


def test_max_then_min_then_normal_and_no_arming_meanwhile(sim):
    Sitl, SitlConfig, (lo, hi) = sim
    sitl = Sitl(SitlConfig(seed=4))
    sitl.keep_messages = True
    sitl.run_for(1.0)
    assert np.allclose(pulses(sitl), lo, atol=1.0)
    ack, texts = command(sitl, CAL, 0, 0, 0, 0, 0, 0, 1)
    assert ack == 0 and any("PROPS OFF" in t for t in texts), texts
    assert np.allclose(pulses(sitl), hi, atol=1.0)
    ack, texts = command(sitl, 400, 1.0)                   # arm: refused while calibrating
    assert ack != 0 and not sitl.diag()["armed"]
    sitl.run_for(9.8)                                      # 10 s after the start: the minimum
    assert np.allclose(pulses(sitl), lo, atol=1.0)
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    assert any("min pulse" in t for t in texts)
    sitl.run_for(4.2)
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    assert any("ESC calibration done" in t for t in texts)
    ack, _ = command(sitl, 400, 1.0)                       # normal again: arming works
    assert ack == 0 and sitl.diag()["armed"]


def test_cancel_and_refusal_when_armed(sim):
    Sitl, SitlConfig, (lo, hi) = sim
    sitl = Sitl(SitlConfig(seed=5))
    sitl.keep_messages = True
    sitl.run_for(1.0)
    assert command(sitl, 400, 1.0)[0] == 0 and sitl.diag()["armed"]
    ack, texts = command(sitl, CAL, 0, 0, 0, 0, 0, 0, 1)   # armed: refused, the motors untouched
    assert ack == 2 and any("armed" in t for t in texts)
    # a fresh vehicle (the simulated rotors spin at the maximum pulse: the real ESCs would
    # have no battery yet): every parameter 0 cancels at once
    sitl = Sitl(SitlConfig(seed=6))
    sitl.keep_messages = True
    sitl.run_for(1.0)
    assert command(sitl, CAL, 0, 0, 0, 0, 0, 0, 1)[0] == 0
    ack, texts = command(sitl, CAL)
    assert ack == 0 and any("cancelled" in t for t in texts)
    assert np.allclose(pulses(sitl), lo, atol=1.0)
