"""The XH430-W210 servo chain (firmware/hostlib/chips/sim_fast_xh430.cpp), driven from
Python: the control table, the Protocol 2.0 instructions and status packets of the ROBOTIS
e-manual, Status Return Level and Return Delay Time, the current loop into the joint. The
SITL has the servos answer the firmware's RS485 wire in one call per lockstep step
(``exchange``); tests and tools reach them with ``transmit`` (an ideal bus) or
``transmit_line`` (a real line at one baud rate). One chain per simulation instance: a new
``FastServos`` powers it on afresh. tests/host/sim/test_xh430_model_emanual.py holds it to the
e-manual's packets and table.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

from ...fw import boards, fwlib
from .xh430_table import CODEC, TABLE_SIZE

__all__ = ["CDEF", "FastServos", "FastServoView", "FastTable"]

# the C surface, read from the header the library is compiled with
CDEF = fwlib.header_cdef("sim_fast_xh430.h")


class FastTable:
    """A C++ servo's control table seen like a bytearray: indexing and slicing read it, item
    and slice assignment poke raw bytes (a different part, a servo set up by hand),
    ``bytes(view)`` copies the whole of it."""

    def __init__(self, owner: "FastServos", k: int) -> None:
        self._o, self._k = owner, k

    def __len__(self) -> int:
        return TABLE_SIZE

    def __bytes__(self) -> bytes:
        return self._o.table_bytes(self._k)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (bytes, bytearray, memoryview, FastTable)):
            return bytes(self) == bytes(other)
        return NotImplemented

    def __getitem__(self, key: int | slice) -> int | bytes:
        return bytes(self)[key]

    def __setitem__(self, key: int | slice, value) -> None:
        if isinstance(key, slice):
            start, stop, step = key.indices(TABLE_SIZE)
            data = bytes(value)
            if step != 1 or len(data) != stop - start:
                raise ValueError("only contiguous, same-length slice assignment is supported")
            self._o.poke(self._k, start, data)
        else:
            addr = key + TABLE_SIZE if key < 0 else key
            if not 0 <= addr < TABLE_SIZE:
                raise IndexError("control table index out of range")
            if not 0 <= int(value) <= 255:
                raise ValueError("byte must be in range(0, 256)")
            self._o.poke(self._k, addr, bytes([int(value)]))


class FastServoView:
    """One C++ servo: its table, items by name (``get``), joint truth in, current out."""

    def __init__(self, owner: "FastServos", k: int) -> None:
        self._o, self.k = owner, k
        self.chain = owner
        self._lib = owner.lib
        self.table = FastTable(owner, k)

    @property
    def id(self) -> int:
        return bytes(self.table)[7]

    @property
    def torque_enabled(self) -> bool:
        return bytes(self.table)[64] == 1

    @property
    def return_delay_us(self) -> float:
        return 2.0 * bytes(self.table)[9]

    @property
    def instructions(self) -> int:
        return int(self._lib.ah_fast_dxl_counter(self.k, self._lib.AH_FAST_DXL_COUNT_INSTRUCTIONS))

    @property
    def crc_errors(self) -> int:
        return int(self._lib.ah_fast_dxl_counter(self.k, self._lib.AH_FAST_DXL_COUNT_CRC_ERRORS))

    def get(self, name: str) -> int:
        codec, addr = CODEC[name]
        return codec.unpack_from(bytes(self.table), addr)[0]

    def set_joint(self, theta: float, theta_dot: float, *, time_s: float | None = None) -> None:
        """Joint truth [rad, rad/s] -> Present Position / Velocity / Current / Voltage / Temperature
        (and Realtime Tick with time_s). ValueError, nothing written, for non-finite truth or a
        position beyond the table's range."""
        th, thd = float(theta), float(theta_dot)
        r = (self._lib.ah_fast_dxl_set_joint_untimed(self.k, th, thd) if time_s is None
             else self._lib.ah_fast_dxl_set_joint(self.k, th, thd, float(time_s)))
        if r != 0:
            raise ValueError(f"joint state must be finite and within the position range: {theta!r}, "
                             f"{theta_dot!r}, time_s={time_s!r}")

    def set_supply(self, voltage: float, temperature: float) -> None:
        """Supply voltage [V] and temperature [degC] (Present Input Voltage / Temperature from the
        next set_joint on)."""
        if self._lib.ah_fast_dxl_set_supply(self.k, float(voltage), float(temperature)) != 0:
            raise ValueError(f"supply must be finite and fit the table: {voltage!r} V, {temperature!r} C")

    def current_command(self) -> float:
        """Armature current [A] the servo drives into the motor."""
        return float(self._lib.ah_fast_dxl_current(self.k))

    def torque(self) -> float:
        """Joint torque [N m] through the deadband model (eqs 4.4, 4.5)."""
        return float(self._lib.ah_fast_dxl_torque(self.k))

    def inject_hardware_error(self, bits: int) -> None:
        """Hardware Error Status = bits & 0xFF; any non-zero bits drop torque (e-manual: Shutdown)."""
        bits = int(bits)
        b = bits & 0xFF or (0x100 if bits else 0)  # the status byte, and whether any bit was set
        self._lib.ah_fast_dxl_inject_hardware_error(self.k, b)


class FastServos:
    """The C++ chain at power-on: servos with these IDs, factory settings otherwise.

    ``exchange(theta, theta_dot, time_s)`` is the SITL's per-step call: it does all of
    ``Sitl._exchange_dxl`` (wire bytes of the firmware's dxl UART -> set_joint -> transmit
    -> replies pushed back at their start times) in C++."""

    def __init__(self, ids: Sequence[int] = (1, 2), *, zero_counts: Sequence[int] | int = 2048,
                 k_m: Sequence[float] | float = 1.402, iota: Sequence[float] | float = -0.05,
                 voltage: float = 12.0, temperature: float = 30.0, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._board = boards.hold(path)  # the chain lives on the board selected now: keep it
        n = len(ids)
        if not 1 <= n <= self.lib.AH_FAST_DXL_MAX_SERVOS:
            raise ValueError(f"1..{self.lib.AH_FAST_DXL_MAX_SERVOS} servos expected, got {n}")
        for i in ids:
            if not 0 <= int(i) <= 252:
                raise ValueError(f"Dynamixel ID must be 0..252, got {i}")

        def per_servo(v, name: str) -> list:
            vals = list(v) if isinstance(v, (list, tuple)) else [v] * n
            if len(vals) != n:
                raise ValueError(f"{name}: one value per servo expected")
            return vals

        zc = [int(z) for z in per_servo(zero_counts, "zero_counts")]
        km = [float(x) for x in per_servo(k_m, "k_m")]
        io = [float(x) for x in per_servo(iota, "iota")]
        if not all(-2**31 <= z < 2**31 for z in zc):
            raise ValueError(f"zero_counts must fit 32 bits: {zc}")
        r = self.lib.ah_fast_dxl_reset(n, [int(i) for i in ids], zc, km, io, float(voltage), float(temperature))
        if r != 0:
            raise ValueError(f"servo configuration refused (non-finite k_m / iota / supply, or a zero count "
                             f"beyond 32 bits): {km}, {io}, {voltage!r} V, {temperature!r} C")
        self.n = n
        self.servos = [FastServoView(self, k) for k in range(n)]
        self._tab = self.ffi.new(f"uint8_t[{TABLE_SIZE}]")
        self._rx = self.ffi.new("uint8_t[]", 4096)
        self._start = self.ffi.new("double *")
        self._theta = self.ffi.new(f"double[{n}]")
        self._theta_dot = self.ffi.new(f"double[{n}]")
        # the per-step crossing, bound once: scalars for the SITL's chain of two. exchange_raw(theta0,
        # theta1, theta_dot0, theta_dot1, time_s) is it unchecked (< 0: refused, see exchange)
        self._exchange2 = self.lib.ah_fast_dxl_exchange2 if n == 2 else None
        self.exchange_raw = self._exchange2
        self._exchange = self.lib.ah_fast_dxl_exchange

    # ------------------------------------------------------------ the SITL step
    def exchange(self, theta: Sequence[float], theta_dot: Sequence[float], time_s: float) -> int:
        """Sitl._exchange_dxl in one C++ call; the reply bytes the firmware's UART accepted.
        ValueError (nothing taken off the wire, no servo touched) for non-finite truth or time."""
        if self._exchange2 is not None:
            r = self._exchange2(theta[0], theta[1], theta_dot[0], theta_dot[1], time_s)
        else:
            if len(theta) != self.n or len(theta_dot) != self.n:
                raise ValueError(f"{self.n} joint angles and rates expected")
            self._theta[0:self.n] = [float(x) for x in theta]
            self._theta_dot[0:self.n] = [float(x) for x in theta_dot]
            r = self._exchange(self._theta, self._theta_dot, float(time_s))
        if r < 0:
            raise self._error(r, f"theta={list(theta)!r}, theta_dot={list(theta_dot)!r}, time_s={time_s!r}")
        return r

    def _error(self, r: int, what: str) -> Exception:
        lib = self.lib
        if r == lib.AH_FAST_DXL_ENOBAUD:
            return RuntimeError("the firmware's Dynamixel UART has no baud rate (not begun): nothing exchanged")
        if r == lib.AH_FAST_DXL_EOVERFLOW:
            return RuntimeError("XH430 chain: reply store overflow")
        if r == lib.AH_FAST_DXL_ETOOLONG:
            return ValueError(f"more than {lib.AH_FAST_DXL_MAX_INPUT} bytes in one transmit")
        return ValueError(f"joint truth must be finite and within the position range: {what}")

    # ------------------------------------------------------------ bus access
    def transmit(self, data: bytes, byte_time_us: float) -> list[tuple[float, bytes]]:
        """Instruction bytes on an ideal bus (every servo listens, IDs unique) -> [(start delay
        after the instruction [us], status bytes)] in the order the servos send them."""
        data = bytes(data)
        bt = float(byte_time_us)
        if not (math.isfinite(bt) and bt >= 0.0):
            raise ValueError(f"byte time must be finite and >= 0, got {byte_time_us!r}")
        return self._replies(self.lib.ah_fast_dxl_transmit(data, len(data), bt))

    def transmit_line(self, data: bytes, baud: float) -> list[tuple[float, bytes]]:
        """Instruction bytes on a real line at ``baud``: only the servos at that rate (within
        3 %) hear them; replies that overlap in time are merged byte slot by byte slot."""
        data = bytes(data)
        if not (math.isfinite(float(baud)) and float(baud) > 0.0):
            raise ValueError(f"baud must be finite and > 0, got {baud!r}")
        return self._replies(self.lib.ah_fast_dxl_transmit_line(data, len(data), float(baud)))

    def _replies(self, count: int) -> list[tuple[float, bytes]]:
        if count < 0:
            raise self._error(count, "transmit")
        out = []
        for i in range(count):
            n = self.lib.ah_fast_dxl_reply(i, self._rx, 4096, self._start)
            out.append((float(self._start[0]), bytes(self.ffi.buffer(self._rx, n))))
        return out

    def last_wire(self) -> bytes:
        """The wire bytes the last ``exchange`` took from the firmware (b"" when it found none)."""
        buf = self.ffi.new("uint8_t[]", self.lib.AH_FAST_DXL_MAX_INPUT)
        n = self.lib.ah_fast_dxl_last_wire(buf, self.lib.AH_FAST_DXL_MAX_INPUT)
        return bytes(self.ffi.buffer(buf, n))

    def last_replies(self) -> list[tuple[float, int, bytes]]:
        """The status packets of the last transmit / exchange: (start delay [us], the sim time [us]
        an exchange pushed it to start at, bytes)."""
        out = []
        k = 0
        while True:
            n = self.lib.ah_fast_dxl_reply(k, self._rx, 4096, self._start)
            if n < 0:
                return out
            out.append((float(self._start[0]), int(self.lib.ah_fast_dxl_reply_at(k)),
                        bytes(self.ffi.buffer(self._rx, n))))
            k += 1

    def table_bytes(self, k: int) -> bytes:
        if self.lib.ah_fast_dxl_table(k, self._tab) < 0:
            raise IndexError(f"no servo {k}")
        return bytes(self.ffi.buffer(self._tab, TABLE_SIZE))

    def poke(self, k: int, addr: int, data: bytes) -> None:
        if self.lib.ah_fast_dxl_poke(k, addr, data, len(data)) != 0:
            raise IndexError(f"servo {k}: {len(data)} bytes at {addr} are outside the control table")

    def currents(self) -> list[float]:
        """current_command() of every servo [A]: what the SITL drives the joints with."""
        cur = self.lib.ah_fast_dxl_current
        return [cur(k) for k in range(self.n)]
