"""`aerohook servo scan / setup` against the C++ XH430 model behind a real pty: pyserial on
one end, the simulated line on the other, answering only at the baud rate the master set
on the port (read back from the pty). Factory servos (ID 1, 57,600 bps) are brought to
the firmware's settings (params.toml [servo]: IDs 1 and 2, 4 Mbps), checked afterwards
with ROBOTIS's dynamixel-sdk as an independent master; every instruction packet the
tool sent is compared with the SDK's encoding of the same instruction."""
from __future__ import annotations

import json

import pytest

from helpers.dxl_sdk_port import CapturePort

from aerohook.cli import main
from aerohook.servo.bringup import firmware_settings
from aerohook.servo.client import DxlClient, NoReply  # noqa: E402
from aerohook.servo.transport import SerialTransport  # noqa: E402
from aerohook.servo.dxl_packet import status_packet  # noqa: E402
from aerohook.sim.devices.fast_xh430 import FastServos, FastServoView  # noqa: E402
from aerohook.sim.devices.servo_pty import PtyServoLine  # noqa: E402
from aerohook.sim.devices.xh430_table import BAUD_BY_CODE  # noqa: E402

sdk = pytest.importorskip("dynamixel_sdk")

FAST = ["--max-id", "4"]  # the broadcast PING window for IDs 0..4 (the simulator answers at once)


@pytest.fixture(autouse=True)
def _board(make_target):
    """A simulation instance of its own (the servo chain lives in it)."""
    from aerohook.fw import fwlib
    make_target("fwlib")
    _, lib = fwlib.load(fwlib.header_cdef("instance_api.h"))
    h = lib.ah_sim_instance_new()
    prev = lib.ah_sim_instance_select(h)
    yield
    lib.ah_sim_instance_select(prev)
    lib.ah_sim_instance_free(h)


def factory(*thetas: float) -> list[FastServoView]:
    """Servos out of the box on one line: each ID 1 at 57,600 bps, its horn at some angle."""
    servos = FastServos([1] * len(thetas)).servos
    for s, theta in zip(servos, thetas):
        s.set_joint(theta, 0.0)
        assert (s.id, BAUD_BY_CODE[s.get("baud_rate")]) == (1, 57600)
    return servos


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def sdk_packets(build) -> bytes:
    """The bytes dynamixel-sdk writes for one instruction (its own CRC / stuffing)."""
    port = CapturePort(baud=57600)
    build(sdk.Protocol2PacketHandler(), port)
    return port.written[-1]


def sdk_encoding(stream: bytes) -> bytes:
    """Every instruction in a byte stream re-encoded by the dynamixel-sdk from its ID,
    instruction and parameters (the SDK does its own stuffing, length and CRC)."""
    from aerohook.servo.dxl_packet import FrameParser

    out = b""
    for f in FrameParser().feed(stream):
        assert f.crc_ok
        n = len(f.params) + 3
        out += sdk_packets(lambda p, port: p.txPacket(port, [0] * 4 + [f.dxl_id, n & 0xFF, n >> 8, f.inst]
                                                      + list(f.params) + [0, 0]))
    return out


def test_firmware_settings_are_ids_1_2_at_4m() -> None:
    assert firmware_settings() == ((1, 2), 4_000_000)


def test_two_factory_servos_to_firmware_settings(capsys, monkeypatch) -> None:
    # the SDK waits two 16 ms USB latency periods; the simulator thread on a busy shared
    # machine can take longer than that to answer
    monkeypatch.setattr(sdk.port_handler, "LATENCY_TIMER", 100)
    ids, fw_baud = firmware_settings()
    tables = []
    # one at a time, as Dynamixel Wizard users do
    for theta, new_id in zip((0.4, -0.7), ids):
        servos = factory(theta)
        servo = servos[0]
        with PtyServoLine(servos) as line:
            rc, out, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", str(new_id), *FAST)
            assert rc == 0, err
            assert f"-> ID {new_id} at {fw_baud} bps" in out
        # every packet of the scan and the set-up is what the SDK would have sent
        stream = b"".join(d for _, d in line.chunks)
        assert len(line.chunks) >= 13 and sdk_encoding(stream) == stream
        assert (servo.id, BAUD_BY_CODE[servo.get("baud_rate")], servo.torque_enabled) == (new_id, fw_baud, False)
        tables.append(bytes(servo.table))
    # both on the bus (the two set-up servos, their control tables as the set-up left them):
    # the scan sees them at the firmware's rate only
    servos = factory(0.4, -0.7)
    for s_, table in zip(servos, tables):
        s_.table[0:len(table)] = table
    with PtyServoLine(servos) as line:
        rc, out, err = cli(capsys, "servo", "scan", "--port", line.port, "--json", *FAST)
        assert rc == 0, err
        found = json.loads(out)["servos"]
        assert [(f["dxl_id"], f["baud"], f["model"], f["collision"]) for f in found] == \
            [(1, fw_baud, 1010, False), (2, fw_baud, 1010, False)]
        # the SDK (its own port handler on the pty, its own framing) agrees
        ph = sdk.PortHandler(line.port)
        assert ph.openPort() and ph.setBaudRate(fw_baud)
        pk = sdk.Protocol2PacketHandler()
        try:
            for want in ids:
                model, res, err_b = pk.ping(ph, want)
                assert (model, res, err_b) == (1010, sdk.COMM_SUCCESS, 0)
                val, res, _ = pk.read1ByteTxRx(ph, want, 8)
                assert (res, val) == (sdk.COMM_SUCCESS, 6)  # Baud Rate code 6 = 4 Mbps
            ph.setBaudRate(57600)
            assert pk.ping(ph, 1)[1] != sdk.COMM_SUCCESS  # nothing is left at the factory rate
        finally:
            ph.closePort()


def test_every_packet_matches_dynamixel_sdk() -> None:
    servo, = factory(0.1)
    with PtyServoLine([servo]) as line:
        t = SerialTransport(line.port, 57600)
        c = DxlClient(t)
        try:
            c.ping(1)
            c.read(1, 0, 9)
            c.broadcast_ping(max_id=2)
            c.write(1, 64, b"\x00")
            c.write(1, 7, b"\x02", {1, 2})
            c.write(2, 8, b"\x06")
        finally:
            t.close()
    want = [
        sdk_packets(lambda p, port: p.txPacket(port, [0] * 4 + [1, 3, 0, 1, 0, 0])),  # the SDK's ping() packet
        sdk_packets(lambda p, port: p.readTx(port, 1, 0, 9)),
        sdk_packets(lambda p, port: p.txPacket(port, [0] * 4 + [0xFE, 3, 0, 1, 0, 0])),  # broadcastPing's
        sdk_packets(lambda p, port: p.write1ByteTxOnly(port, 1, 64, 0)),
        sdk_packets(lambda p, port: p.write1ByteTxOnly(port, 1, 7, 2)),
        sdk_packets(lambda p, port: p.write1ByteTxOnly(port, 2, 8, 6)),
    ]
    assert c.sent == want
    # and that is what went down the line, each at 57,600 bps as the pty reports it
    assert b"".join(d for _, d in line.chunks) == b"".join(want)
    assert {b for b, _ in line.chunks} == {57600}


@pytest.mark.parametrize("code", sorted(BAUD_BY_CODE))
def test_scan_finds_a_servo_at_each_standard_rate(capsys, code: int) -> None:
    s, = factory(0.2)
    s.table[8] = code
    s.table[7] = 3
    with PtyServoLine([s]) as line:
        rc, out, err = cli(capsys, "servo", "scan", "--port", line.port, "--json", *FAST)
    assert rc == 0, err
    found = json.loads(out)["servos"]
    assert [(f["dxl_id"], f["baud"], f["baud_code"]) for f in found] == [(3, BAUD_BY_CODE[code], code)]
    assert set(json.loads(out)["seconds_per_baud"]) == {str(b) for b in BAUD_BY_CODE.values()}


def test_wrong_baud_gets_no_answer() -> None:
    s, = factory(0.0)
    with PtyServoLine([s]) as line:
        t = SerialTransport(line.port, 115200)
        try:
            with pytest.raises(NoReply):
                DxlClient(t).ping(1)
            t.set_baud(57600)
            assert DxlClient(t).ping(1).params == bytes([0xF2, 0x03, 48])  # model 1010, firmware 48
        finally:
            t.close()
    assert [b for b, _ in line.chunks] == [115200, 115200, 57600]  # asked twice, then heard


def test_baud_change_applies_after_the_status_packet() -> None:
    from aerohook.servo.dxl_packet import packet

    s, = factory(0.0)
    line = s.chain
    reply = line.transmit_line(packet(1, 0x03, bytes([8, 0, 3])), 57600)  # Baud Rate := 1 Mbps
    assert [d for _, d in reply] == [status_packet(1, 0)]                # answered at the old rate
    assert line.transmit_line(packet(1, 0x01), 57600) == []              # then deaf to it
    assert [d[:5] for _, d in line.transmit_line(packet(1, 0x01), 1_000_000)] == [b"\xff\xff\xfd\x00\x01"]


def test_collision_is_refused_and_nothing_written(capsys) -> None:
    servos = factory(0.3, -0.3)
    before = [bytes(s.table) for s in servos]
    with PtyServoLine(servos) as line:
        rc, out, err = cli(capsys, "servo", "scan", "--port", line.port, *FAST)
        assert "ID 1 at 57600 bps: COLLISION" in out
        rc, out, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", *FAST)
    assert rc == 2
    assert err.count("\n") == 1 and "connect one servo at a time" in err and "nothing written" in err
    assert [bytes(s.table) for s in servos] == before


def test_two_servos_at_different_ids_need_a_choice(capsys) -> None:
    a, b = factory(0.3, -0.3)
    b.table[7] = 5
    with PtyServoLine([a, b]) as line:
        rc, _, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", *FAST)
        assert rc == 2 and "2 servos answer" in err
        rc, out, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", "--from-id", "5", *FAST)
        assert rc == 0, err
    assert (a.id, a.get("baud_rate"), b.id, b.get("baud_rate")) == (1, 1, 2, 6)


def test_target_id_already_taken_is_refused(capsys) -> None:
    a, b = factory(0.3, -0.3)
    a.table[7], a.table[8] = 2, 6  # already set up as joint 2
    before = bytes(b.table)
    with PtyServoLine([a, b]) as line:
        rc, _, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", "--from-id", "1", *FAST)
    assert rc == 2 and "already taken" in err
    assert bytes(b.table) == before


def test_servo_that_never_answers(capsys) -> None:
    s, = factory(0.0)
    before = bytes(s.table)
    with PtyServoLine([s]) as line:
        line.dead = True
        rc, out, err = cli(capsys, "servo", "scan", "--port", line.port, *FAST)
        assert rc == 1 and err.count("\n") == 1 and "no servo answered" in err
        rc, out, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", *FAST)
        assert rc == 2 and err.count("\n") == 1 and "no servo answers" in err
        assert len(line.chunks) >= 16  # it did ask, at every rate, twice
    assert bytes(s.table) == before


@pytest.mark.parametrize("action", [["scan"], ["setup", "--id", "2"]])
def test_missing_port(capsys, tmp_path, action) -> None:
    rc, out, err = cli(capsys, "servo", *action, "--port", str(tmp_path / "ttyUSB9"))
    assert rc == 2 and out == ""
    assert err.count("\n") == 1 and "unplugged?" in err


def test_bad_rate_is_refused_before_opening(capsys, tmp_path) -> None:
    with pytest.raises(SystemExit) as e:
        main(["servo", "scan", "--port", str(tmp_path / "x"), "--bauds", "38400"])
    assert e.value.code == 2
    rc, _, err = cli(capsys, "servo", "setup", "--port", str(tmp_path / "x"), "--id", "1", "--baud", "38400")
    assert rc == 2 and "--baud must be one of" in err


def test_adapter_unplugged_during_setup(capsys) -> None:
    s, = factory(0.0)
    with PtyServoLine([s]) as line:
        line.unplug_after = 3  # broadcast PING, identity READ, position READ; then gone
        rc, out, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", "--bauds", "57600", *FAST)
    assert rc == 2 and err.count("\n") == 1 and "unplugged?" in err
    assert (s.id, s.get("baud_rate")) == (1, 1)  # the torque-off write never reached it


def test_other_model_is_refused(capsys) -> None:
    s, = factory(0.0)
    s.table[0:2] = (1030).to_bytes(2, "little")  # an XM430 answers (model 1030, the e-manual PING example)
    before = bytes(s.table)
    with PtyServoLine([s]) as line:
        rc, _, err = cli(capsys, "servo", "setup", "--port", line.port, "--id", "2", "--bauds", "57600", *FAST)
    assert rc == 2 and "model 1030" in err and "XH430-W210 (model 1010) only" in err
    assert bytes(s.table) == before


def test_via_teensy_on_a_port_without_mavlink(capsys) -> None:
    """An adapter (or anything else) given as the Teensy: no HEARTBEAT, a clear refusal."""
    with PtyServoLine(factory(0.0)) as line:
        rc, out, err = cli(capsys, "servo", "scan", "--port", line.port, "--via-teensy")
    assert rc == 2 and out == "" and err.count("\n") == 1 and "no MAVLink HEARTBEAT" in err
