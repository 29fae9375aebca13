"""The firmware's boot report on its Dynamixel bus, in the lockstep SITL: servos that
answer only at their own rate (devices/xh430_line.py, the C++ fast path and the Python
reference agreeing), started at factory settings (both ID 1 at 57,600 bps) the
firmware cannot set up at 4 Mbps: it must find them at 57,600 and say so in
STATUSTEXT and AH_JOINT_STATE.bus_status / found_baud / found_id, not fail silently;
set up (IDs 1 and 2 at 4 Mbps) it reports nothing and runs."""
from __future__ import annotations

import pytest

from aerohook.servo.bringup import firmware_settings
from aerohook.sim.sitl import Sitl, SitlConfig

RUNNING, NOT_FOUND, WRONG_SETTINGS = 0, 2, 3  # AH_SERVO_BUS_STATUS (firmware/mavlink/aerohook.xml)


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def boot(seconds: float, **cfg) -> tuple[Sitl, list[str], list]:
    sitl = Sitl(SitlConfig(**cfg))
    sitl.keep_messages = True
    sitl.run_for(seconds)
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    joints = [m for m in sitl.received if m.get_type() == "AH_JOINT_STATE"]
    return sitl, texts, joints


@pytest.mark.parametrize("fast", [True, False])
def test_factory_servos_found_and_reported(fast: bool) -> None:
    ids, bus_baud = firmware_settings()
    sitl, texts, joints = boot(0.6, servo_start="factory", fast_servos=fast)
    assert sitl.lib.ah_app_dxl_baud() == bus_baud  # the UART is back at the bus rate after the probe
    assert "Servo ID 1 at 57600 bps, bus 4000000" in texts
    assert "Servos: run aerohook servo setup" in texts
    assert texts.count("Servo ID 1 at 57600 bps, bus 4000000") == 1  # once, not every retry
    last = joints[-1]
    assert (last.bus_status, last.found_baud, last.found_id) == (WRONG_SETTINGS, 57600, 1)
    assert last.health == 0 and last.torque_enabled == 0
    # nothing was written to the servos: still factory
    assert [(s.id, s.get("baud_rate"), s.torque_enabled) for s in sitl.servos.servos] == [(1, 1, False)] * 2
    d = sitl.diag()
    assert d["chain_phase"] != 1  # ChainPhase::Running


def test_configured_servos_run_without_report() -> None:
    sitl, texts, joints = boot(0.5)
    assert not [t for t in texts if t.startswith("Servo")]
    last = joints[-1]
    assert (last.bus_status, last.found_baud, last.found_id, last.health) == (RUNNING, 0, 0, 0b11)


def test_no_servo_at_any_rate() -> None:
    sitl = Sitl(SitlConfig(servo_start="factory"))
    for s in sitl.servos.servos:
        s.table[8] = 9  # a code no rate answers to: as good as unpowered
    sitl.keep_messages = True
    sitl.run_for(0.8)
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    assert "Servos: none answers at any rate (12 V? A/B?)" in texts
    last = [m for m in sitl.received if m.get_type() == "AH_JOINT_STATE"][-1]
    assert (last.bus_status, last.found_baud) == (NOT_FOUND, 0)


def test_setup_at_runtime_is_picked_up() -> None:
    """The user fixes the servos while the firmware runs (the chain retries its set-up)."""
    sitl, texts, _ = boot(0.5, servo_start="factory")
    for k, s in enumerate(sitl.servos.servos):  # what `aerohook servo setup --id k+1` leaves
        s.table[7], s.table[8] = k + 1, 6
    sitl.received.clear()
    sitl.run_for(0.5)
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    assert "Servos: set up and running" in texts
    last = [m for m in sitl.received if m.get_type() == "AH_JOINT_STATE"][-1]
    assert (last.bus_status, last.health) == (RUNNING, 0b11)
