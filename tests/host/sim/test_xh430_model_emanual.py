"""The C++ XH430-W210 model (firmware/hostlib/chips/sim_fast_xh430.cpp) against the ROBOTIS
e-manual: the worked Protocol 2.0 packets (protocol2: PING, READ, WRITE, REG_WRITE/ACTION,
SYNC/BULK READ and WRITE, FACTORY_RESET; every byte below is the e-manual's), the status
packet layout and error numbers, Status Return Level, Return Delay Time, and the XH430-W210
control table's initial values and units. Status packets the e-manual does not print are
framed here from its layout with dynamixel-sdk's CRC."""
from __future__ import annotations

import math

import pytest

from aerohook.sim.devices.fast_xh430 import FastServos
from helpers.chip_board import board  # noqa: F401  (fixture)

sdk = pytest.importorskip("dynamixel_sdk")

H = bytes.fromhex
BYTE_US = 10e6 / 4_000_000  # 8N1 at 4 Mbps
RAD_PER_COUNT = 2 * math.pi / 4096  # e-manual Present Position: 0.088 deg/unit (4096 a turn)


def status(dxl_id: int, err: int, params: bytes = b"") -> bytes:
    """A status packet: FF FF FD 00, ID, LEN (params + 4), 0x55, ERR, params, CRC-16 (dynamixel-sdk)."""
    n = len(params) + 4
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, dxl_id, n & 0xFF, n >> 8, 0x55, err]) + params
    crc = sdk.Protocol2PacketHandler().updateCRC(0, list(body), len(body))
    return body + bytes([crc & 0xFF, crc >> 8])


def answers(chain: FastServos, instruction: bytes) -> list[bytes]:
    return [d for _, d in chain.transmit(instruction, BYTE_US)]


@pytest.fixture()
def one(board) -> FastServos:
    return FastServos((1,))


@pytest.fixture()
def two(board) -> FastServos:
    return FastServos((1, 2))


def test_ping_status_is_the_emanual_packet(one):
    s = one.servos[0]
    s.table[0:2], s.table[6] = (1030).to_bytes(2, "little"), 38  # the e-manual's XM430 (model 1030, FW 38)
    assert answers(one, H("FFFFFD0001030001194E")) == [H("FFFFFD000107005500060426655D")]
    s.table[0:2], s.table[6] = (1010).to_bytes(2, "little"), 48
    assert answers(one, H("FFFFFD0001030001194E")) == [status(1, 0, (1010).to_bytes(2, "little") + b"\x30")]


def test_read_present_position_is_the_emanual_packet(one):
    s = one.servos[0]
    s.set_joint((166 - 2048) * RAD_PER_COUNT, 0.0)  # horn zero at 2048 counts: Present Position 166
    assert answers(one, H("FFFFFD0001070002840004001D15")) == \
        [H("FFFFFD000108005500A60000008CC0")]


def test_write_goal_position_is_the_emanual_packet(one):
    assert answers(one, H("FFFFFD0001090003740000020000CA89")) == [H("FFFFFD000104005500A10C")]
    assert one.servos[0].get("goal_position") == 512


def test_reg_write_waits_for_action(one):
    s = one.servos[0]
    assert answers(one, H("FFFFFD00010900046800C8000000AE8E")) == [status(1, 0)]
    assert s.get("goal_velocity") == 0 and s.get("registered_instruction") == 1
    assert answers(one, H("FFFFFD000103000502CE")) == [status(1, 0)]  # ACTION ID 1
    assert s.get("goal_velocity") == 200 and s.get("registered_instruction") == 0


def test_broadcast_ping_answered_by_every_servo_in_id_order(two):
    got = answers(two, H("FFFFFD00FE0300013142"))
    assert got == [status(i, 0, (1010).to_bytes(2, "little") + b"\x30") for i in (1, 2)]


def test_sync_read_and_sync_write_are_the_emanual_packets(two):
    a, b = two.servos
    a.set_joint(0.3, 0.0)
    b.set_joint(-0.2, 0.0)
    got = answers(two, H("FFFFFD00FE090082840004000102CEFA"))
    want = [status(k + 1, 0, (2048 + round(th / RAD_PER_COUNT)).to_bytes(4, "little", signed=True))
            for k, th in enumerate((0.3, -0.2))]
    assert got == want
    assert answers(two, H("FFFFFD00FE11008374000400019600000002AA0000008287")) == []
    assert (a.get("goal_position"), b.get("goal_position")) == (150, 170)  # no status to a SYNC WRITE


def test_bulk_read_and_bulk_write_are_the_emanual_packets(two):
    got = answers(two, H("FFFFFD00FE0D0092019000020002920001001A05"))
    # XH430-W210 initial values: Present Input Voltage 120 (0.1 V/unit), Present Temperature 30 (1 degC/unit)
    assert got == [status(1, 0, (120).to_bytes(2, "little")), status(2, 0, bytes([30]))]
    a, b = two.servos
    a.table[32:34], b.table[31] = (100).to_bytes(2, "little"), 50  # away from the values written below
    assert answers(two, H("FFFFFD00FE1000930120000200A000021F00010050B768")) == []
    assert (a.get("max_voltage_limit"), b.get("temperature_limit")) == (160, 80)  # no status to a BULK WRITE


def test_factory_reset_keeps_the_id_and_errors_are_reported(one):
    s = one.servos[0]
    s.table[7], s.table[9] = 1, 0
    assert answers(one, H("FFFFFD000104000601A1E6")) == [status(1, 0)]  # all but the ID
    assert (s.get("id"), s.get("return_delay_time"), s.get("baud_rate")) == (1, 250, 1)
    bad = bytearray(H("FFFFFD0001030001194E"))
    bad[-1] ^= 0xFF
    assert answers(one, bytes(bad)) == [status(1, 0x03)]  # CRC Error
    s.table[64] = 1  # Torque Enable: the EEPROM area is locked (Access Error)
    write_id = bytes.fromhex("FFFFFD0001060003070005")  # WRITE ID (7) := 5
    crc = sdk.Protocol2PacketHandler().updateCRC(0, list(write_id), len(write_id))
    assert answers(one, write_id + bytes([crc & 0xFF, crc >> 8])) == [status(1, 0x07)]


def test_initial_table_return_delay_and_status_return_level(one):
    s = one.servos[0]
    # XH430-W210 control table initial values
    for name, want in (("model_number", 1010), ("id", 1), ("baud_rate", 1), ("return_delay_time", 250),
                       ("operating_mode", 3), ("current_limit", 648), ("velocity_limit", 360),
                       ("status_return_level", 2), ("torque_enable", 0), ("shutdown", 52)):
        assert s.get(name) == want, name
    (start, _), = one.transmit(H("FFFFFD0001030001194E"), BYTE_US)
    assert start == pytest.approx(500.0)  # Return Delay Time 250 x 2 us
    s.table[68] = 1  # Status Return Level 1: PING and READ only
    assert answers(one, H("FFFFFD0001090003740000020000CA89")) == []
    assert len(answers(one, H("FFFFFD0001070002840004001D15"))) == 1
    s.table[68] = 0  # 0: PING only
    assert answers(one, H("FFFFFD0001070002840004001D15")) == []
    assert len(answers(one, H("FFFFFD0001030001194E"))) == 1


def test_goal_current_drives_the_armature_current_within_the_limit(one):
    s = one.servos[0]
    s.table[11], s.table[64] = 0, 1  # current control, torque on
    for units, want in ((100, 100), (-300, -300), (700, 648), (-2000, -648)):  # clamped to Current Limit 648
        s.table[102:104] = units.to_bytes(2, "little", signed=True)
        assert s.current_command() == pytest.approx(want * 2.69e-3)  # 2.69 mA per unit
    s.inject_hardware_error(0x20)  # overload: Shutdown drops the torque
    assert s.current_command() == 0.0 and s.get("torque_enable") == 0
    (_, d), = one.transmit(H("FFFFFD0001030001194E"), BYTE_US)
    assert d[8] & 0x80  # the Alert bit of every status packet


def test_byte_stuffing_of_a_status_packet(one):
    """e-manual, Packet Process: FF FF FD inside a packet body is sent as FF FF FD FD (LEN counts it)."""
    s = one.servos[0]
    s.table[224:227] = b"\xff\xff\xfd"  # Indirect Data 1..3
    got, = answers(one, _read(1, 224, 3))
    assert got[7:9] == b"\x55\x00" and got[9:13] == b"\xff\xff\xfd\xfd"
    assert int.from_bytes(got[5:7], "little") == len(got) - 7  # the stuffed byte is counted


def _read(dxl_id: int, addr: int, n: int) -> bytes:
    """READ instruction (0x02) framed from the e-manual layout with dynamixel-sdk's CRC."""
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, dxl_id, 7, 0, 0x02, addr & 0xFF, addr >> 8, n & 0xFF, n >> 8])
    crc = sdk.Protocol2PacketHandler().updateCRC(0, list(body), len(body))
    return body + bytes([crc & 0xFF, crc >> 8])


def test_bad_input_is_refused_and_changes_nothing(two):
    assert _write_torque(1) == H("FFFFFD0001060003400001DB66")
    two.transmit(_write_torque(1), BYTE_US)  # torque on, so the current loop matters
    before = [bytes(s.table) for s in two.servos]
    for th, thd, t_s in ((math.nan, 0.0, None), (0.0, math.inf, None), (0.0, 0.0, math.nan), (1e300, 0.0, None),
                         (2.0 ** 31 * RAD_PER_COUNT, 0.0, None)):
        with pytest.raises(ValueError):
            two.servos[0].set_joint(th, thd, time_s=t_s)
        with pytest.raises(ValueError):
            two.exchange([th, 0.0], [thd, 0.0], 0.0 if t_s is None else t_s)
    with pytest.raises(ValueError):
        two.transmit(bytes(8193), BYTE_US)
    with pytest.raises(ValueError):
        two.transmit(H("FFFFFD0001030001194E"), math.nan)
    with pytest.raises(IndexError):
        two.poke(0, 660, b"\x00\x00\x00")
    assert [bytes(s.table) for s in two.servos] == before
    ping = H("FFFFFD0002030001")  # a PING to ID 2 split around a refusal still arrives whole
    ping += bytes(_crc(ping))
    assert two.transmit(ping[:5], BYTE_US) == []
    with pytest.raises(ValueError):
        two.transmit(bytes(9000), BYTE_US)
    assert len(two.transmit(ping[5:], BYTE_US)) == 1
    with pytest.raises(ValueError):
        FastServos((1, 253))  # IDs 0..252
    with pytest.raises(ValueError):
        FastServos((1, 2), voltage=math.nan)
    with pytest.raises(ValueError):
        two.servos[0].set_supply(6553.6, 20.0)  # 65536 does not fit Present Input Voltage


def _crc(body: bytes) -> bytes:
    crc = sdk.Protocol2PacketHandler().updateCRC(0, list(body), len(body))
    return bytes([crc & 0xFF, crc >> 8])


def _write_torque(dxl_id: int) -> bytes:
    """WRITE Torque Enable (64) = 1 (the e-manual's computed example for ID 1)."""
    body = bytes([0xFF, 0xFF, 0xFD, 0x00, dxl_id, 6, 0, 0x03, 64, 0, 1])
    return body + _crc(body)
