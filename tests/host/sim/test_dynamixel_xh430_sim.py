"""The C++ XH430 servo model (firmware/hostlib/chips/sim_fast_xh430.cpp) driven by dynamixel-sdk, an
independent Protocol 2.0 master: access rules, status return level, return delay,
REG_WRITE/ACTION, FACTORY_RESET, hardware-error alerts; and the firmware's
transaction layer reports the servo's error byte."""
from __future__ import annotations

import pytest

from aerohook.sim.devices.fast_xh430 import FastServos
from helpers.chip_board import board  # noqa: F401  (fixture)

dxl_sdk = pytest.importorskip("dynamixel_sdk")

from helpers.dxl_sdk_port import CapturePort  # noqa: E402

OK = dxl_sdk.COMM_SUCCESS


@pytest.fixture()
def rig(board):
    bus = FastServos((3,))
    servo = bus.servos[0]
    return servo, CapturePort(bus), dxl_sdk.PacketHandler(2.0), bus


def test_factory_table(rig):
    servo, port, ph, _ = rig
    for addr, size, want in ((0, 2, 1010), (7, 1, 3), (8, 1, 1), (9, 1, 250), (11, 1, 3), (38, 2, 648),
                             (44, 4, 360), (64, 1, 0), (68, 1, 2), (84, 2, 900)):
        data, res, err = ph.readTxRx(port, 3, addr, size)
        assert (res, err) == (OK, 0) and int.from_bytes(bytes(data), "little") == want, addr
    assert servo.return_delay_us == 500.0
    _, res, _ = ph.ping(port, 4)  # nobody there
    assert res == dxl_sdk.COMM_RX_TIMEOUT


def test_write_rules(rig):
    servo, port, ph, _ = rig
    assert ph.write1ByteTxRx(port, 3, 9, 0) == (OK, 0)        # EEPROM with torque off: fine
    assert ph.write1ByteTxRx(port, 3, 64, 1) == (OK, 0)
    assert ph.write1ByteTxRx(port, 3, 9, 10) == (OK, 7)       # EEPROM locked by torque: access error
    assert servo.get("return_delay_time") == 0
    assert ph.write2ByteTxRx(port, 3, 102, 700) == (OK, 6)    # beyond Current Limit 648: limit error
    assert ph.write1ByteTxRx(port, 3, 102, 5) == (OK, 5)      # half of a 2-byte item: length error
    assert ph.write4ByteTxRx(port, 3, 132, 0) == (OK, 7)      # read-only
    assert ph.write1ByteTxRx(port, 3, 65, 2) == (OK, 4)       # LED 0..1: range error
    assert ph.write2ByteTxRx(port, 3, 102, (-100) & 0xFFFF) == (OK, 0)
    assert servo.get("goal_current") == -100


def test_status_return_level_and_delay(rig):
    servo, port, ph, bus = rig
    assert ph.write1ByteTxRx(port, 3, 68, 0) == (OK, 0)       # answered at the level it arrived with
    # level 0: only PING answers
    assert ph.ping(port, 3)[1] == OK
    assert ph.read1ByteTxRx(port, 3, 68)[1] == dxl_sdk.COMM_RX_TIMEOUT
    servo.table[68] = 1                                        # level 1: PING and READ
    assert ph.read1ByteTxRx(port, 3, 68) == (1, OK, 0)
    assert ph.write1ByteTxRx(port, 3, 65, 1)[0] == dxl_sdk.COMM_RX_TIMEOUT
    assert servo.get("led") == 1
    servo.table[68] = 2
    ping = _ping(3)
    assert bus.transmit(ping[:6], 2.5) == []                   # incomplete packet: nothing yet
    servo.table[9] = 20
    [(start, reply)] = bus.transmit(ping[6:], 2.5)
    assert start == pytest.approx(40.0)                        # Return Delay Time 20 x 2 us
    assert reply[4] == 3 and reply[7] == 0x55


def _ping(dxl_id: int) -> bytes:
    port = CapturePort()
    dxl_sdk.PacketHandler(2.0).ping(port, dxl_id)
    return port.written[-1]


def test_reg_write_action_reboot_factory_reset(rig):
    servo, port, ph, _ = rig
    assert ph.regWriteTxRx(port, 3, 65, 1, [1]) == (OK, 0)
    assert servo.get("led") == 0 and servo.get("registered_instruction") == 1
    ph.action(port, 3)
    assert servo.get("led") == 1 and servo.get("registered_instruction") == 0
    ph.write1ByteTxRx(port, 3, 64, 1)
    assert ph.factoryReset(port, 3, 0x02) == (OK, 7)           # refused with torque on
    assert ph.reboot(port, 3) == (OK, 0) and servo.get("torque_enable") == 0 and servo.get("led") == 0
    ph.write1ByteTxRx(port, 3, 9, 7)
    assert ph.factoryReset(port, 3, 0x02) == (OK, 0)
    assert servo.id == 3 and servo.get("return_delay_time") == 250   # 0x02 keeps ID and baud


def test_hardware_error_alert(rig):
    servo, port, ph, _ = rig
    ph.write1ByteTxRx(port, 3, 11, 0)
    ph.write1ByteTxRx(port, 3, 64, 1)
    ph.write2ByteTxRx(port, 3, 102, 200)
    assert servo.current_command() == pytest.approx(200 * 2.69e-3)
    servo.inject_hardware_error(0x20)  # overload
    assert servo.current_command() == 0.0 and servo.torque() == 0.0
    data, res, err = ph.read1ByteTxRx(port, 3, 70)
    assert res == OK and data == 0x20 and err & 0x80
    assert ph.write1ByteTxRx(port, 3, 64, 1)[1] & 0x7F == 1    # only a reboot re-enables torque
    ph.reboot(port, 3)
    assert ph.read1ByteTxRx(port, 3, 70)[0] == 0 and ph.write1ByteTxRx(port, 3, 64, 1) == (OK, 0)


def test_deadband_torque(board):
    s = FastServos((1,), k_m=1.402, iota=-0.05).servos[0]
    s.table[11] = 0
    s.table[64] = 1
    for units in (0, 5, 13, 14, 100, -100, 648):
        s.table[102:104] = units.to_bytes(2, "little", signed=True)
        i = units * 2.69e-3
        tau = 1.402 * abs(i) - 0.05                              # eqs 4.4, 4.5
        assert s.torque() == pytest.approx((tau if tau > 0 else 0.0) * (1 if units >= 0 else -1))


def test_bus_reports_refusal(board):
    from aerohook.fw import dynamixel as fw
    bus = FastServos((1,))
    servo = bus.servos[0]
    servo.table[64] = 1                                        # torque on: EEPROM locked
    master = fw.Bus(baud=1_000_000, return_delay_us=500)
    t = 0
    assert master.write(1, 11, b"\x00", t)
    state = 1
    while state == 1 and t < 20_000:
        t += 20
        state = master.poll(t)
        fw.exchange(master, bus, t)
    assert state == 2
    r = master.reply(0)
    assert r is not None and r.error == 7 and r.params == b""
    assert servo.get("operating_mode") == 3
