"""The firmware's boot report on its Dynamixel bus, in the lockstep SITL: servos that
answer only at their own rate (the C++ XH430 model's line mode), started at factory settings (both ID 1 at 57,600 bps) the
firmware cannot set up at 4 Mbps: it must find them at 57,600 and say so in
STATUSTEXT and AH_JOINT_STATE.bus_status / found_baud / found_id, not fail silently;
set up (IDs 1 and 2 at 4 Mbps) it reports nothing and runs."""
from __future__ import annotations

import pytest

from aerohook.servo.bringup import firmware_settings
from aerohook.sim.sitl import Sitl, SitlConfig

RUNNING, NOT_FOUND, WRONG_SETTINGS, SETUP_FAILED = 0, 2, 3, 4  # AH_SERVO_BUS_STATUS (firmware/mavlink/aerohook.xml)


@pytest.fixture(scope="module", autouse=True)
def _fwlib(make_target):
    make_target("fwlib")


def heard(sitl: Sitl) -> tuple[list[str], list]:
    """The STATUSTEXTs and AH_JOINT_STATEs the firmware sent on USB so far."""
    texts = [m.text for m in sitl.received if m.get_type() == "STATUSTEXT"]
    return texts, [m for m in sitl.received if m.get_type() == "AH_JOINT_STATE"]


def boot(seconds: float, **cfg) -> tuple[Sitl, list[str], list]:
    sitl = Sitl(SitlConfig(**cfg))
    sitl.keep_messages = True
    sitl.run_for(seconds)
    return (sitl, *heard(sitl))


def test_factory_servos_found_and_reported() -> None:
    ids, bus_baud = firmware_settings()
    sitl, texts, joints = boot(0.6, servo_start="factory")
    assert sitl.lib.ah_app_dxl_baud() == bus_baud  # the UART is back at the bus rate after the probe
    assert "Servo ID 1 at 57600 bps, bus 4000000" in texts
    assert "Servos: run aerohook servo setup" in texts
    assert "Servo ID 2 not found at any rate" in texts  # both answer as ID 1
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
    texts, joints = heard(sitl)
    assert "Servos: none answers at any rate (12 V? A/B?)" in texts
    assert (joints[-1].bus_status, joints[-1].found_baud) == (NOT_FOUND, 0)


def test_setup_at_runtime_is_picked_up() -> None:
    """The user fixes the servos while the firmware runs (the chain retries its set-up)."""
    sitl, _, _ = boot(0.5, servo_start="factory")
    for k, s in enumerate(sitl.servos.servos):  # what `aerohook servo setup --id k+1` leaves
        s.table[7], s.table[8] = k + 1, 6
    sitl.received.clear()
    sitl.run_for(0.5)
    texts, joints = heard(sitl)
    assert "Servos: set up and running" in texts
    assert (joints[-1].bus_status, joints[-1].health) == (RUNNING, 0b11)


def _crc_ok(pkt: bytes) -> bool:
    """The status packet's CRC-16 (Protocol 2.0, polynomial 0x8005) checked by dynamixel-sdk."""
    from dynamixel_sdk.protocol2_packet_handler import Protocol2PacketHandler
    return Protocol2PacketHandler().updateCRC(0, list(pkt[:-2]), len(pkt) - 2) == pkt[-2] | pkt[-1] << 8


def _instruction(dxl_id: int, instr: int, params: bytes = b"") -> bytes:
    """A Protocol 2.0 instruction packet (header FF FF FD 00, ID, LEN_L LEN_H, INST, params, CRC),
    framed here from the e-manual's layout with dynamixel-sdk's CRC."""
    from dynamixel_sdk.protocol2_packet_handler import Protocol2PacketHandler
    n = len(params) + 3
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, dxl_id, n & 0xFF, n >> 8, instr]) + params
    crc = Protocol2PacketHandler().updateCRC(0, list(body), len(body))
    return body + bytes([crc & 0xFF, crc >> 8])


def test_line_model_with_factory_servos_collides_as_on_the_wire() -> None:
    """Two factory servos (both ID 1, 57,600 bps) on the line: they hear only the probe's
    57,600 bps instructions; a PING both answer with identical bytes passes intact, a READ of
    Present Position (two horns at different angles) collides into a broken CRC."""
    from aerohook.sim.devices.fast_xh430 import FastServos
    from aerohook.sim.sitl import LINK_USB

    sitl = Sitl(SitlConfig(servo_start="factory"))
    fast = FastServos((1, 1), zero_counts=[2048, 2300])  # a chain of its own: horns at different angles
    for s in fast.servos:
        assert (s.get("id"), s.get("baud_rate")) == (1, 1)  # e-manual: factory ID 1, Baud Rate code 1
    lib, seen = sitl.lib, {"exchanges": 0, "merged": 0, "intact": 0, "bauds": set()}

    def exchange() -> None:
        tr = sitl.truth
        fast.exchange((float(tr.xi[7]), float(tr.xi[8])), (float(tr.nu[6]), float(tr.nu[7])), sitl.t_us * 1e-6)
        if not fast.last_wire():
            return
        seen["exchanges"] += 1
        replies = fast.last_replies()
        if replies:
            seen["bauds"].add(int(lib.ah_app_dxl_baud()))
        for _, _, d in replies:
            if len(d) > 14:  # longer than a PING status: the READ both servos answered at once
                assert not _crc_ok(d)  # the collision broke it
                seen["merged"] += 1
            else:
                assert _crc_ok(d)  # identical PING replies pass intact
                seen["intact"] += 1

    sitl._exchange_dxl = exchange
    sitl.servos = fast
    sitl.run_for(0.3)  # boot, failed set-up at 4 Mbps, probe at every rate
    for pkt in (_instruction(1, 0x01), _instruction(1, 0x02, bytes([132, 0, 4, 0]))):  # PING, READ Present Position
        m = sitl.gcs.serial_control_encode(101, 4 | 2 | 16, 5, 57600, len(pkt), list(pkt.ljust(70, b"\0")))
        sitl.send(LINK_USB, m.pack(sitl.gcs))
        sitl.run_for(0.05)
    assert seen["exchanges"] > 20 and seen["merged"] == 1 and seen["intact"] >= 2
    assert seen["bauds"] == {57600}  # only instructions at the servos' own rate were answered


def test_one_servo_missing() -> None:
    sitl = Sitl(SitlConfig())
    sitl.servos.servos[1].table[8] = 9  # the joint-2 servo unplugged
    sitl.keep_messages = True
    sitl.run_for(0.5)
    texts, joints = heard(sitl)
    assert "Servo ID 2 not found at any rate" in texts
    assert not [t for t in texts if t.startswith("Servos answer") or "run aerohook" in t]
    assert (joints[-1].bus_status, joints[-1].found_baud) == (SETUP_FAILED, 0)
