"""Dynamixel Protocol 2.0 packets built by the firmware (firmware/src/dynamixel/) are
byte-identical to what dynamixel-sdk builds for the same request and to the
e-manual's worked packets (HARDWARE.md 5.5); the firmware parser reads the e-manual's
status packets; the transaction layer puts the same bytes on the wire."""
from __future__ import annotations

import random

import pytest

dxl_sdk = pytest.importorskip("dynamixel_sdk")

from helpers.dxl_sdk_port import CapturePort  # noqa: E402


@pytest.fixture(scope="module")
def fw(make_target):
    make_target("fwlib")
    from aerohook.fw import dynamixel as fw_dynamixel
    return fw_dynamixel


@pytest.fixture()
def sdk():
    return dxl_sdk.PacketHandler(2.0), CapturePort()


def h(s: str) -> bytes:
    return bytes.fromhex(s)


# HARDWARE.md 5.5: instruction packets from the e-manual
EMANUAL = {
    "ping1": h("FF FF FD 00 01 03 00 01 19 4E"),
    "ping_bcast": h("FF FF FD 00 FE 03 00 01 31 42"),
    "read_pos": h("FF FF FD 00 01 07 00 02 84 00 04 00 1D 15"),
    "write_goal": h("FF FF FD 00 01 09 00 03 74 00 00 02 00 00 CA 89"),
    "reg_write": h("FF FF FD 00 01 09 00 04 68 00 C8 00 00 00 AE 8E"),
    "action": h("FF FF FD 00 01 03 00 05 02 CE"),
    "factory_reset": h("FF FF FD 00 01 04 00 06 01 A1 E6"),
    "reboot": h("FF FF FD 00 01 03 00 08 2F 4E"),
    "clear": h("FF FF FD 00 01 08 00 10 01 44 58 4C 22 B1 DC"),
    "sync_read": h("FF FF FD 00 FE 09 00 82 84 00 04 00 01 02 CE FA"),
    "sync_write": h("FF FF FD 00 FE 11 00 83 74 00 04 00 01 96 00 00 00 02 AA 00 00 00 82 87"),
    "bulk_read": h("FF FF FD 00 FE 0D 00 92 01 90 00 02 00 02 92 00 01 00 1A 05"),
    "bulk_write": h("FF FF FD 00 FE 10 00 93 01 20 00 02 00 A0 00 02 1F 00 01 00 50 B7 68"),
}


def test_crc_check_value(fw):
    # CRC-16/UMTS (BUYPASS) catalogue check value, and the CRC field of an e-manual packet
    assert fw.crc16(b"123456789") == 0xFEE8
    p = EMANUAL["read_pos"]
    assert fw.crc16(p[:-2]) == p[-2] | p[-1] << 8
    assert dxl_sdk.PacketHandler(2.0).updateCRC(0, list(p[:-2]), len(p) - 2) == fw.crc16(p[:-2])


def test_emanual_instruction_packets(fw, sdk):
    ph, port = sdk
    le4 = lambda v: list(int(v).to_bytes(4, "little", signed=True))  # noqa: E731
    cases = [
        ("ping1", fw.build_ping(1), lambda: ph.ping(port.release(), 1)),
        ("ping_bcast", fw.build_ping(0xFE), lambda: ph.broadcastPing(port.release())),
        ("read_pos", fw.build_read(1, 132, 4), lambda: ph.readTx(port.release(), 1, 132, 4)),
        ("write_goal", fw.build_write(1, 116, bytes(le4(512))), lambda: ph.writeTxOnly(port.release(), 1, 116, 4, le4(512))),
        ("reg_write", fw.build_packet(1, 0x04, bytes([104, 0] + le4(200))),
         lambda: ph.regWriteTxOnly(port.release(), 1, 104, 4, le4(200))),
        ("action", fw.build_packet(1, 0x05), lambda: ph.action(port.release(), 1)),
        ("factory_reset", fw.build_packet(1, 0x06, b"\x01"), lambda: ph.factoryReset(port.release(), 1, 0x01)),
        ("reboot", fw.build_packet(1, 0x08), lambda: ph.reboot(port.release(), 1)),
        ("clear", fw.build_packet(1, 0x10, h("01 44 58 4C 22")), lambda: ph.clearMultiTurn(port.release(), 1)),
        ("sync_read", fw.build_sync_read(132, 4, [1, 2]), lambda: ph.syncReadTx(port.release(), 132, 4, [1, 2], 2, False)),
        ("sync_write", fw.build_sync_write(116, 4, [1, 2], [bytes(le4(150)), bytes(le4(170))]),
         lambda: ph.syncWriteTxOnly(port.release(), 116, 4, [1] + le4(150) + [2] + le4(170), 10)),
        ("bulk_read", fw.build_packet(0xFE, 0x92, h("01 90 00 02 00 02 92 00 01 00")),
         lambda: ph.bulkReadTx(port.release(), list(h("01 90 00 02 00 02 92 00 01 00")), 10, False)),
        ("bulk_write", fw.build_packet(0xFE, 0x93, h("01 20 00 02 00 A0 00 02 1F 00 01 00 50")),
         lambda: ph.bulkWriteTxOnly(port.release(), list(h("01 20 00 02 00 A0 00 02 1F 00 01 00 50")), 13)),
    ]
    for name, ours, sdk_call in cases:
        sdk_call()
        assert ours == EMANUAL[name], name
        assert port.written[-1] == EMANUAL[name], name


def _sdk_stuffed(ph, dxl_id: int, inst: int, params: bytes) -> bytes:
    """The SDK's own stuffing + CRC (addStuffing / updateCRC).

    Its txPacket() ignores addStuffing's result when the length changes, so for
    packets that need stuffing we assemble them from the SDK's primitives.
    """
    n = len(params) + 3
    raw = [0xFF, 0xFF, 0xFD, 0x00, dxl_id, n & 0xFF, n >> 8, inst, *params, 0, 0]
    pkt = ph.addStuffing(raw)
    total = (pkt[5] | pkt[6] << 8) + 7
    pkt = pkt[:total]
    crc = ph.updateCRC(0, pkt, total - 2)
    pkt[total - 2], pkt[total - 1] = crc & 0xFF, crc >> 8
    return bytes(pkt)


def test_stuffing(fw):
    ph = dxl_sdk.PacketHandler(2.0)
    # HARDWARE.md 5.4 computed example: WRITE ID 1, addr 116, data FF FF FD 00
    want = h("FF FF FD 00 01 0A 00 03 74 00 FF FF FD FD 00 21 E7")
    assert fw.build_write(1, 116, h("FF FF FD 00")) == want
    assert _sdk_stuffed(ph, 1, 0x03, h("74 00 FF FF FD 00")) == want
    # several patterns, at the end and back to back
    for data in (h("FF FF FD"), h("FF FF FD FF FF FD"), h("00 FF FF FD FD FF FF FD 00")):
        params = bytes([116, 0]) + data
        assert fw.build_write(1, 116, data) == _sdk_stuffed(ph, 1, 0x03, params)


def test_random_requests_match_sdk(fw, sdk):
    ph, port = sdk
    rng = random.Random(5)
    for _ in range(300):
        dxl_id = rng.randrange(0, 253)
        addr = rng.randrange(0, 662)
        length = rng.randrange(1, 9)
        data = bytes(rng.randrange(256) for _ in range(length))
        ph.readTx(port.release(), dxl_id, addr, length)
        assert fw.build_read(dxl_id, addr, length) == port.written[-1]
        ours = fw.build_write(dxl_id, addr, data)
        if b"\xff\xff\xfd" in bytes([addr & 0xFF, addr >> 8]) + data:
            assert ours == _sdk_stuffed(ph, dxl_id, 0x03, bytes([addr & 0xFF, addr >> 8]) + data)
        else:
            ph.writeTxOnly(port.release(), dxl_id, addr, length, list(data))
            assert ours == port.written[-1]
        ids = rng.sample(range(0, 253), rng.randrange(1, 6))
        ph.syncReadTx(port.release(), addr, length, ids, len(ids), False)
        assert fw.build_sync_read(addr, length, ids) == port.written[-1]
        blocks = [bytes(rng.randrange(256) for _ in range(length)) for _ in ids]
        param = b"".join(bytes([i]) + b for i, b in zip(ids, blocks))
        ours = fw.build_sync_write(addr, length, ids, blocks)
        if b"\xff\xff\xfd" in bytes([addr & 0xFF, addr >> 8, length, 0]) + param:
            assert ours == _sdk_stuffed(ph, 0xFE, 0x83, bytes([addr & 0xFF, addr >> 8, length, 0]) + param)
        else:
            ph.syncWriteTxOnly(port.release(), addr, length, list(param), len(param))
            assert ours == port.written[-1]


def test_transactions_put_sdk_bytes_on_the_wire(fw, sdk):
    """The transaction layer (what the chain driver uses) sends the same bytes."""
    ph, port = sdk
    bus = fw.Bus(baud=4_000_000)
    t = 0

    def sent(start) -> bytes:
        nonlocal t
        assert start(t)
        for _ in range(200):  # let the bytes leave, then the attempt time out quietly
            t += 10
            bus.poll(t)
        bus.acknowledge()
        return bus.take_wire()[: 256]

    w = sent(lambda now: bus.ping(7, now))
    ph.ping(port.release(), 7)
    assert w.startswith(port.written[-1])
    w = sent(lambda now: bus.read(3, 126, 21, now))
    ph.readTx(port.release(), 3, 126, 21)
    assert w.startswith(port.written[-1])
    w = sent(lambda now: bus.write(1, 102, h("2C 01"), now))
    ph.writeTxOnly(port.release(), 1, 102, 2, [0x2C, 0x01])
    assert w.startswith(port.written[-1])
    w = sent(lambda now: bus.sync_read(126, 21, [1, 2], now))
    ph.syncReadTx(port.release(), 126, 21, [1, 2], 2, False)
    assert w.startswith(port.written[-1])
    w = sent(lambda now: bus.sync_write(102, 2, [1, 2], [h("10 00"), h("F0 FF")], now))
    ph.syncWriteTxOnly(port.release(), 102, 2, [1, 0x10, 0x00, 2, 0xF0, 0xFF], 6)
    assert w == port.written[-1]  # no reply expected: exactly one packet, no retry


def test_parser_reads_emanual_status_packets(fw):
    parser = fw.StatusParser()
    stream = (b"\x00\x13\xff" + h("FF FF FD 00 01 07 00 55 00 06 04 26 65 5D")
              + h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0") + h("FF FF FD 00 01 04 00 55 00 A1 0C"))
    got = parser.feed(stream)
    assert [(s.dxl_id, s.error, s.params) for s in got] == [
        (1, 0, h("06 04 26")),           # model 1030 = 0x0406, firmware 38
        (1, 0, h("A6 00 00 00")),        # Present Position 166
        (1, 0, b""),
    ]
    assert int.from_bytes(got[0].params[:2], "little") == 1030
    # the same stream one byte at a time gives the same packets
    p2 = fw.StatusParser()
    one = [s for b in stream for s in p2.feed(bytes([b]))]
    assert [(s.dxl_id, s.params) for s in one] == [(s.dxl_id, s.params) for s in got]


def test_parser_rejects_bad_crc_and_resyncs(fw):
    good = h("FF FF FD 00 01 08 00 55 00 A6 00 00 00 8C C0")
    bad = bytearray(good)
    bad[9] ^= 0x01  # value 167 with the CRC of 166
    parser = fw.StatusParser()
    got = parser.feed(bytes(bad) + b"\xff\xff\xfd" + good)
    assert [s.params for s in got] == [h("A6 00 00 00")]
    assert parser.stats()["crc_errors"] == 1


def test_parser_destuffs_like_sdk(fw):
    ph = dxl_sdk.PacketHandler(2.0)
    # a status packet whose data contains FF FF FD, stuffed by the SDK's addStuffing
    pkt = _sdk_stuffed(ph, 2, 0x55, h("00 FF FF FD 07"))
    assert h("FF FF FD FD") in pkt
    got = fw.StatusParser().feed(pkt)
    assert len(got) == 1 and got[0].params == h("FF FF FD 07")
    rx = ph.removeStuffing(list(pkt))
    assert bytes(rx[9:9 + 4]) == got[0].params
