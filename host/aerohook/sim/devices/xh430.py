"""Register-level simulator of a DYNAMIXEL XH430-W210-R on an RS485 bus (Protocol 2.0).

The servo keeps the real control table (XH430-W350 e-Manual, control table: EEPROM and RAM areas,
access rights, value ranges), answers PING / READ / WRITE / REG_WRITE / ACTION /
SYNC_READ / SYNC_WRITE / BULK_READ / BULK_WRITE / REBOOT / FACTORY_RESET with status
packets carrying the error byte (alert bit when Hardware Error Status is non-zero),
honours Status Return Level and Return Delay Time, and refuses EEPROM writes while
torque is enabled.

Physics in, physics out: ``set_joint(theta, theta_dot)`` feeds the joint truth
(rad, rad/s) into Present Position / Velocity; ``current_command()`` is the armature
current [A] the servo's current loop drives (Goal Current in current-control mode
with torque on; perfect current tracking as in eq 3.39), and ``torque()`` the
resulting joint torque through the deadband model (eqs 4.4, 4.5).

``Rs485Bus`` joins several servos: one instruction in, the status packets out in the
order the servos would send them, each with its start delay.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field

from .dxl_packet import BROADCAST_ID, Frame, FrameParser, status_packet

__all__ = ["XH430", "Rs485Bus", "Reply", "MODEL_NUMBER"]

MODEL_NUMBER = 1010
AMP_PER_UNIT = 2.69e-3
RAD_PER_COUNT = 2.0 * math.pi / 4096.0
RAD_S_PER_UNIT = 0.229 * 2.0 * math.pi / 60.0

# instruction codes (Dynamixel Protocol 2.0, instruction packet)
PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x10
SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE = 0x82, 0x83, 0x92, 0x93
# error numbers (Dynamixel Protocol 2.0, status packet)
ERR_RESULT, ERR_INSTRUCTION, ERR_CRC, ERR_RANGE, ERR_LENGTH, ERR_LIMIT, ERR_ACCESS = 1, 2, 3, 4, 5, 6, 7
ALERT = 0x80

TABLE_SIZE = 662  # through the indirect data block at 578-661


@dataclass(frozen=True)
class Item:
    addr: int
    size: int
    name: str
    writable: bool
    eeprom: bool
    default: int
    lo: int
    hi: int
    signed: bool = False


def _items() -> list[Item]:
    E, R = True, False
    big = 2**31 - 1
    return [
        Item(0, 2, "model_number", False, E, MODEL_NUMBER, 0, 65535),
        Item(2, 4, "model_information", False, E, 0, 0, 2**32 - 1),
        Item(6, 1, "firmware_version", False, E, 48, 0, 255),
        Item(7, 1, "id", True, E, 1, 0, 252),
        Item(8, 1, "baud_rate", True, E, 1, 0, 7),
        Item(9, 1, "return_delay_time", True, E, 250, 0, 254),
        Item(10, 1, "drive_mode", True, E, 0, 0, 13),
        Item(11, 1, "operating_mode", True, E, 3, 0, 16),
        Item(12, 1, "secondary_id", True, E, 255, 0, 255),
        Item(13, 1, "protocol_type", True, E, 2, 1, 2),
        Item(20, 4, "homing_offset", True, E, 0, -1044479, 1044479, True),
        Item(24, 4, "moving_threshold", True, E, 10, 0, 1023),
        Item(31, 1, "temperature_limit", True, E, 80, 0, 100),
        Item(32, 2, "max_voltage_limit", True, E, 160, 95, 160),
        Item(34, 2, "min_voltage_limit", True, E, 95, 95, 160),
        Item(36, 2, "pwm_limit", True, E, 885, 0, 885),
        Item(38, 2, "current_limit", True, E, 648, 0, 648),
        Item(40, 4, "acceleration_limit", True, E, 32767, 0, 32767),
        Item(44, 4, "velocity_limit", True, E, 360, 0, 1023),
        Item(48, 4, "max_position_limit", True, E, 4095, 0, 4095),
        Item(52, 4, "min_position_limit", True, E, 0, 0, 4095),
        Item(63, 1, "shutdown", True, E, 52, 0, 255),
        Item(64, 1, "torque_enable", True, R, 0, 0, 1),
        Item(65, 1, "led", True, R, 0, 0, 1),
        Item(68, 1, "status_return_level", True, R, 2, 0, 2),
        Item(69, 1, "registered_instruction", False, R, 0, 0, 1),
        Item(70, 1, "hardware_error_status", False, R, 0, 0, 255),
        Item(76, 2, "velocity_i_gain", True, R, 1920, 0, 16383),
        Item(78, 2, "velocity_p_gain", True, R, 100, 0, 16383),
        Item(80, 2, "position_d_gain", True, R, 0, 0, 16383),
        Item(82, 2, "position_i_gain", True, R, 0, 0, 16383),
        Item(84, 2, "position_p_gain", True, R, 900, 0, 16383),
        Item(88, 2, "feedforward_2nd_gain", True, R, 0, 0, 16383),
        Item(90, 2, "feedforward_1st_gain", True, R, 0, 0, 16383),
        Item(98, 1, "bus_watchdog", True, R, 0, 0, 127),
        Item(100, 2, "goal_pwm", True, R, 0, -885, 885, True),
        Item(102, 2, "goal_current", True, R, 0, -32768, 32767, True),  # within +-Current Limit, checked apart
        Item(104, 4, "goal_velocity", True, R, 0, -360, 360, True),
        Item(108, 4, "profile_acceleration", True, R, 0, 0, 32767),
        Item(112, 4, "profile_velocity", True, R, 0, 0, 32767),
        Item(116, 4, "goal_position", True, R, 0, 0, 4095),
        Item(120, 2, "realtime_tick", False, R, 0, 0, 32767),
        Item(122, 1, "moving", False, R, 0, 0, 1),
        Item(123, 1, "moving_status", False, R, 0, 0, 255),
        Item(124, 2, "present_pwm", False, R, 0, -885, 885, True),
        Item(126, 2, "present_current", False, R, 0, -32768, 32767, True),
        Item(128, 4, "present_velocity", False, R, 0, -big - 1, big, True),
        Item(132, 4, "present_position", False, R, 0, -big - 1, big, True),
        Item(136, 4, "velocity_trajectory", False, R, 0, -big - 1, big, True),
        Item(140, 4, "position_trajectory", False, R, 0, -big - 1, big, True),
        Item(144, 2, "present_input_voltage", False, R, 120, 0, 65535),
        Item(146, 1, "present_temperature", False, R, 30, 0, 255),
    ]


ITEMS = {it.name: it for it in _items()}
# little-endian packers by item, for the hot paths (present values every cycle, goal current every step)
_CODEC = {it.name: (struct.Struct("<" + {1: "b", 2: "h", 4: "i"}[it.size] if it.signed
                                  else "<" + {1: "B", 2: "H", 4: "I"}[it.size]), it.addr) for it in ITEMS.values()}
_CUR_LIMIT, _GOAL_CUR = _CODEC["current_limit"], _CODEC["goal_current"]
# adjacent items written together by set_joint (addresses asserted against the table below)
_PRESENT, _SUPPLY, _TICK = struct.Struct("<hii"), struct.Struct("<HB"), struct.Struct("<H")
if not (ITEMS["present_current"].addr == 126 and ITEMS["present_velocity"].addr == 128
        and ITEMS["present_position"].addr == 132 and ITEMS["present_input_voltage"].addr == 144
        and ITEMS["present_temperature"].addr == 146 and ITEMS["realtime_tick"].addr == 120):
    raise ImportError("XH430 control table layout changed: update set_joint's packers")
_BY_ADDR = {it.addr: it for it in ITEMS.values()}
_OWNER: dict[int, Item] = {}
for _it in ITEMS.values():
    for _a in range(_it.addr, _it.addr + _it.size):
        _OWNER[_a] = _it
# Indirect Address (168-223, 2 bytes each) / Data (224-251) and the second block
# (578-633 / 634-661) are RAM and writable; modelled as plain bytes.
_INDIRECT = set(range(168, 252)) | set(range(578, 662))


@dataclass
class Reply:
    """A status packet and when the servo starts sending it, relative to the end of
    the instruction (or of the previous servo's reply for SYNC/BULK READ)."""
    data: bytes
    delay_us: float
    order: int = 0


class XH430:
    """One XH430-W210-R; the control table is a bytearray of the real layout."""

    def __init__(self, dxl_id: int = 1, *, zero_counts: int = 2048, k_m: float = 1.402, iota: float = -0.05,
                 voltage: float = 12.0, temperature: float = 30.0) -> None:
        if not 0 <= dxl_id <= 252:
            raise ValueError(f"Dynamixel ID must be 0..252, got {dxl_id}")
        self.zero_counts = int(zero_counts)
        self.k_m = float(k_m)
        self.iota = float(iota)
        self.table = bytearray(TABLE_SIZE)
        self._factory(keep_id=False)
        self._put(ITEMS["id"], dxl_id)
        self._parser = FrameParser()
        self._registered: tuple[int, bytes] | None = None
        self.voltage = voltage
        self.temperature = temperature
        self.instructions = 0   # instruction packets addressed to this servo
        self.crc_errors = 0
        self.set_joint(0.0, 0.0)

    # ------------------------------------------------------------ control table
    def _factory(self, keep_id: bool, keep_baud: bool = False) -> None:
        dxl_id, baud = self.id if keep_id else 1, self.get("baud_rate") if keep_baud else 1
        self.table[:] = bytes(TABLE_SIZE)
        for it in ITEMS.values():
            self._put(it, it.default)
        self._put(ITEMS["id"], dxl_id)
        self._put(ITEMS["baud_rate"], baud)

    def _put(self, it: Item, value: int) -> None:
        codec, addr = _CODEC[it.name]
        try:
            codec.pack_into(self.table, addr, int(value))
        except struct.error as exc:
            raise OverflowError(f"{it.name}: {value} does not fit in {it.size} bytes") from exc

    def get(self, name: str) -> int:
        codec, addr = _CODEC[name]
        return codec.unpack_from(self.table, addr)[0]

    @property
    def id(self) -> int:
        return self.table[7]

    @property
    def torque_enabled(self) -> bool:
        return self.table[64] == 1

    @property
    def return_delay_us(self) -> float:
        return 2.0 * self.table[9]

    # ------------------------------------------------------------ physics
    def set_joint(self, theta: float, theta_dot: float, *, time_s: float | None = None) -> None:
        """Joint truth [rad, rad/s] -> Present Position / Velocity / Current / Voltage / Temperature."""
        if not (math.isfinite(theta) and math.isfinite(theta_dot)):
            raise ValueError("joint state must be finite")
        vel = round(theta_dot / RAD_S_PER_UNIT)
        try:  # the common case in three packs: current+velocity+position, voltage+temperature, tick
            t = self.table
            _PRESENT.pack_into(t, 126, self._drive_units(), max(-2**31, min(2**31 - 1, vel)),
                               self.zero_counts + round(theta / RAD_PER_COUNT))
            _SUPPLY.pack_into(t, 144, max(0, round(self.voltage * 10.0)), max(0, min(255, round(self.temperature))))
            if time_s is not None:
                _TICK.pack_into(t, 120, int(time_s * 1000.0) % 32768)
            return
        except struct.error:
            pass  # out of range somewhere: the item by item path says which
        self._put(ITEMS["present_position"], self.zero_counts + round(theta / RAD_PER_COUNT))
        vel = round(theta_dot / RAD_S_PER_UNIT)
        self._put(ITEMS["present_velocity"], max(-2**31, min(2**31 - 1, vel)))
        self._put(ITEMS["present_current"], self._drive_units())
        self._put(ITEMS["present_input_voltage"], max(0, round(self.voltage * 10.0)))
        self._put(ITEMS["present_temperature"], max(0, min(255, round(self.temperature))))
        if time_s is not None:
            self._put(ITEMS["realtime_tick"], int(time_s * 1000.0) % 32768)

    def _drive_units(self) -> int:
        """Current the current loop produces, in Goal Current units (0 with torque off)."""
        t = self.table
        if t[64] != 1 or t[11] != 0 or t[70]:  # torque off, not current control, or a hardware error
            return 0
        lim = _CUR_LIMIT[0].unpack_from(t, _CUR_LIMIT[1])[0]
        goal = _GOAL_CUR[0].unpack_from(t, _GOAL_CUR[1])[0]
        return -lim if goal < -lim else lim if goal > lim else goal

    def current_command(self) -> float:
        """Armature current [A] the servo drives into the motor."""
        return self._drive_units() * AMP_PER_UNIT

    def torque(self) -> float:
        """Joint torque [N m] from the current through the deadband model (eqs 4.4, 4.5)."""
        i = self.current_command()
        mag = self.k_m * abs(i) + self.iota
        return math.copysign(mag, i) if (i != 0.0 and mag > 0.0) else 0.0

    def inject_hardware_error(self, bits: int) -> None:
        """Sets Hardware Error Status (e.g. 0x04 overheating); torque drops, like a shutdown."""
        self.table[70] = bits & 0xFF
        if bits:
            self.table[64] = 0

    # ------------------------------------------------------------ protocol
    def _error_byte(self, number: int) -> int:
        return number | (ALERT if self.table[70] else 0)

    def _status(self, error: int, params: bytes = b"", order: int = 0) -> Reply:
        return Reply(status_packet(self.id, self._error_byte(error), params), self.return_delay_us, order)

    def _may_reply(self, inst: int) -> bool:
        level = self.table[68]
        return inst == PING or level == 2 or (level == 1 and inst in (READ, SYNC_READ, BULK_READ))

    def _read(self, addr: int, length: int) -> tuple[int, bytes]:
        if length <= 0 or addr < 0 or addr + length > TABLE_SIZE:
            return ERR_ACCESS, b""
        self._put(ITEMS["present_current"], self._drive_units())  # the current loop runs continuously
        return 0, bytes(self.table[addr: addr + length])

    def _write(self, addr: int, data: bytes, check_only: bool = False) -> int:
        """Writes data at addr with the servo's rules; returns the error number (0 = ok)."""
        end = addr + len(data)
        if not data or addr < 0 or end > TABLE_SIZE:
            return ERR_ACCESS
        touched: list[Item] = []
        a = addr
        while a < end:
            if a in _INDIRECT:
                a += 1
                continue
            it = _OWNER.get(a)
            if it is None or not it.writable:
                return ERR_ACCESS
            if it.addr < addr or it.addr + it.size > end:
                return ERR_LENGTH  # an item may only be written whole
            if it.eeprom and self.torque_enabled:
                return ERR_ACCESS  # EEPROM is locked while torque is on
            touched.append(it)
            a = it.addr + it.size
        values = {}
        for it in touched:
            raw = data[it.addr - addr: it.addr - addr + it.size]
            v = int.from_bytes(raw, "little", signed=it.signed)
            if not it.lo <= v <= it.hi:
                return ERR_RANGE
            values[it.name] = v
        # limits that depend on other items (Goal Current within Current Limit)
        if "goal_current" in values and abs(values["goal_current"]) > self.get("current_limit"):
            return ERR_LIMIT
        if "torque_enable" in values and values["torque_enable"] == 1 and self.table[70]:
            return ERR_RESULT  # after a shutdown only REBOOT re-enables torque
        if check_only:
            return 0
        self.table[addr:end] = data
        return 0

    def receive(self, data: bytes) -> list[Reply]:
        """Bytes seen on the bus -> the status packets this servo sends (maybe none)."""
        replies: list[Reply] = []
        for frame in self._parser.feed(data):
            r = self._handle(frame)
            if r is not None:
                replies.append(r)
        return replies

    def _handle(self, f: Frame) -> Reply | None:
        me = self.id
        if not f.crc_ok:
            if f.dxl_id == me:
                self.crc_errors += 1
                return self._status(ERR_CRC) if self._may_reply(READ) else None
            return None
        p = f.params
        if f.inst in (SYNC_READ, SYNC_WRITE, BULK_READ, BULK_WRITE):
            if f.dxl_id != BROADCAST_ID:
                return None
            return self._handle_group(f.inst, p)
        if f.dxl_id not in (me, BROADCAST_ID):
            return None
        self.instructions += 1
        broadcast = f.dxl_id == BROADCAST_ID
        replies = self._may_reply(f.inst)  # decided on receipt: a write to level 68 answers at the old level
        err, out = 0, b""
        if f.inst == PING:
            out = self.table[0:2] + self.table[6:7]
            # broadcast ping: every servo answers, spaced by ID so they do not collide
            if broadcast:
                return Reply(status_packet(me, self._error_byte(0), bytes(out)), self.return_delay_us, me)
        elif f.inst == READ:
            if len(p) != 4:
                err = ERR_LENGTH
            else:
                err, out = self._read(p[0] | p[1] << 8, p[2] | p[3] << 8)
        elif f.inst == WRITE:
            err = ERR_LENGTH if len(p) < 3 else self._write(p[0] | p[1] << 8, p[2:])
        elif f.inst == REG_WRITE:
            err = ERR_LENGTH if len(p) < 3 else self._write(p[0] | p[1] << 8, p[2:], check_only=True)
            if not err:
                self._registered = (p[0] | p[1] << 8, bytes(p[2:]))
                self.table[69] = 1
        elif f.inst == ACTION:
            if self._registered is not None:
                err = self._write(*self._registered)
                self._registered = None
                self.table[69] = 0
        elif f.inst == REBOOT:
            reply = None if broadcast else self._status(0)
            self._reboot()
            return reply
        elif f.inst == FACTORY_RESET:
            opt = p[0] if p else 0xFF
            if self.torque_enabled:
                err = ERR_ACCESS
            else:
                reply = None if broadcast else self._status(0)
                self._factory(keep_id=opt in (0x01, 0x02), keep_baud=opt == 0x02)
                return reply
        elif f.inst == CLEAR:
            err = 0 if p[:5] == bytes([0x01, 0x44, 0x58, 0x4C, 0x22]) else ERR_RANGE
        else:
            err = ERR_INSTRUCTION
        if broadcast or not replies:
            return None
        return self._status(err, bytes(out) if not err else b"")

    def _handle_group(self, inst: int, p: bytes) -> Reply | None:
        me = self.id
        if inst in (SYNC_READ, SYNC_WRITE):
            if len(p) < 4:
                return None
            addr, length = p[0] | p[1] << 8, p[2] | p[3] << 8
            if inst == SYNC_READ:
                ids = list(p[4:])
                if me not in ids:
                    return None
                self.instructions += 1
                err, out = self._read(addr, length)
                return self._status(err, out, ids.index(me)) if self._may_reply(inst) else None
            blocks = p[4:]
            for k in range(0, len(blocks) - length, length + 1):
                if blocks[k] == me:
                    self.instructions += 1
                    self._write(addr, blocks[k + 1: k + 1 + length])  # no status: errors are silent
            return None
        if inst == BULK_READ:
            for order, k in enumerate(range(0, len(p) - 4, 5)):
                if p[k] == me:
                    self.instructions += 1
                    err, out = self._read(p[k + 1] | p[k + 2] << 8, p[k + 3] | p[k + 4] << 8)
                    return self._status(err, out, order) if self._may_reply(inst) else None
            return None
        k = 0
        while k + 5 <= len(p):  # BULK_WRITE: {id, addr(2), len(2), data}
            length = p[k + 3] | p[k + 4] << 8
            if p[k] == me:
                self.instructions += 1
                self._write(p[k + 1] | p[k + 2] << 8, p[k + 5: k + 5 + length])
            k += 5 + length
        return None

    def _reboot(self) -> None:
        eeprom = bytes(self.table[:64])
        for it in ITEMS.values():
            if not it.eeprom:
                self._put(it, it.default)
        self.table[:64] = eeprom
        self._registered = None
        self.set_joint(0.0, 0.0)


@dataclass
class Rs485Bus:
    """Several servos on one half-duplex bus."""
    servos: list[XH430] = field(default_factory=list)

    def transmit(self, data: bytes, byte_time_us: float) -> list[tuple[float, bytes]]:
        """Instruction bytes from the master -> [(start delay after the instruction [us], status bytes)].

        Replies to a SYNC/BULK READ follow one another in the order of the request:
        each servo waits for the previous reply to end, then its return delay.
        """
        replies = []
        first = self.servos[0]._parser if self.servos else None
        if first is not None and all(s._parser.same_state(first) for s in self.servos[1:]):
            # every servo sees the same bytes from the same parser state: frame them once
            frames = first.feed(data)
            for s in self.servos[1:]:
                s._parser.copy_state(first)
            for s in self.servos:
                for f in frames:
                    r = s._handle(f)
                    if r is not None:
                        replies.append(r)
        else:
            for s in self.servos:
                replies.extend(s.receive(data))
        replies.sort(key=lambda r: r.order)
        out, t = [], 0.0
        for r in replies:
            start = t + r.delay_us
            out.append((start, r.data))
            t = start + len(r.data) * byte_time_us
        return out
