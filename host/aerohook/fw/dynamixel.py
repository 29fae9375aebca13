"""The firmware's Dynamixel Protocol 2.0 master (firmware/src/dynamixel/), run on the
host through build/host/libah_fw.so (`make fwlib`) with a simulated UART.

- packet builders and the CRC: ``build_ping`` ... ``build_sync_write``, ``crc16``;
- ``StatusParser``: the firmware's streaming status-packet parser;
- ``Bus``: one transaction at a time (PING / READ / WRITE / SYNC_READ / SYNC_WRITE);
- ``Chain``: the XH430 set-up and 200 Hz cycle (SYNC_WRITE Goal Current + SYNC_READ
  present state), commanded in joint torque [N m], read back in SI.

``Bus`` and ``Chain`` talk to the far side through ``take_wire()`` (bytes that have
left the transmitter) and ``push_rx(data, start_us)``; ``connect()`` wires them to an
the C++ servo chain (``aerohook.sim.devices.fast_xh430.FastServos``) in simulated time.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from . import fwlib

# the C surface, read from the header the library is compiled with
_CDEF = fwlib.header_cdef("dynamixel_api.h")

_lib_cache: tuple | None = None
_CAP = 256


def _lib():
    global _lib_cache
    if _lib_cache is None:
        _lib_cache = fwlib.load(_CDEF)
    return _lib_cache


def _bytes_in(ffi, data: bytes | Sequence[int]):
    b = bytes(data)
    return ffi.new("uint8_t[]", b if b else b"\x00"), len(b)


def _build(fn, *args) -> bytes:
    ffi, _ = _lib()
    out = ffi.new("uint8_t[]", _CAP)
    n = fn(out, _CAP, *args)
    if n == 0:
        raise ValueError("packet does not fit")
    return bytes(ffi.buffer(out, n))


def crc16(data: bytes) -> int:
    ffi, lib = _lib()
    buf, n = _bytes_in(ffi, data)
    return int(lib.ahdxl_crc16(buf, n))


def build_packet(dxl_id: int, inst: int, params: bytes = b"") -> bytes:
    ffi, lib = _lib()
    p, n = _bytes_in(ffi, params)
    return _build(lib.ahdxl_build_packet, dxl_id, inst, p, n)


def build_ping(dxl_id: int) -> bytes:
    return _build(_lib()[1].ahdxl_build_ping, dxl_id)


def build_read(dxl_id: int, addr: int, length: int) -> bytes:
    return _build(_lib()[1].ahdxl_build_read, dxl_id, addr, length)


def build_write(dxl_id: int, addr: int, data: bytes) -> bytes:
    ffi, lib = _lib()
    d, n = _bytes_in(ffi, data)
    return _build(lib.ahdxl_build_write, dxl_id, addr, d, n)


def build_sync_read(addr: int, length: int, ids: Sequence[int]) -> bytes:
    ffi, lib = _lib()
    i, n = _bytes_in(ffi, ids)
    return _build(lib.ahdxl_build_sync_read, addr, length, i, n)


def build_sync_write(addr: int, length: int, ids: Sequence[int], blocks: Sequence[bytes]) -> bytes:
    ffi, lib = _lib()
    if len(ids) != len(blocks) or any(len(b) != length for b in blocks):
        raise ValueError("one block of `length` bytes per id")
    i, n = _bytes_in(ffi, ids)
    d, _ = _bytes_in(ffi, b"".join(blocks))
    return _build(lib.ahdxl_build_sync_write, addr, length, i, d, n)


def torque_from_current(current_a: float, k_m: float, iota: float) -> float:
    return float(_lib()[1].ahdxl_torque_from_current(current_a, k_m, iota))


def current_for_torque(torque_nm: float, k_m: float, iota: float) -> float:
    return float(_lib()[1].ahdxl_current_for_torque(torque_nm, k_m, iota))


def vehicle_servo_model() -> tuple[float, float]:
    """(k_m, iota) compiled into the firmware from params.toml."""
    ffi, lib = _lib()
    out = ffi.new("double[2]")
    lib.ahdxl_vehicle_servo_model(out)
    return float(out[0]), float(out[1])


def goal_current_raw(current_a: float, limit_raw: int = 648) -> int:
    return int(_lib()[1].ahdxl_goal_current_raw(current_a, limit_raw))


@dataclass
class Status:
    dxl_id: int
    error: int
    params: bytes


class StatusParser:
    """The firmware's streaming parser; ``feed(data)`` returns the good status packets."""

    def __init__(self, max_params: int = 181) -> None:
        ffi, lib = _lib()
        self._mem = ffi.new("uint8_t[]", int(lib.ahdxl_parser_size()))
        lib.ahdxl_parser_init(self._mem, max_params)

    def feed(self, data: bytes) -> list[Status]:
        ffi, lib = _lib()
        buf, n = _bytes_in(ffi, data)
        consumed = ffi.new("size_t *")
        out: list[Status] = []
        idb, errb, params = ffi.new("uint8_t *"), ffi.new("uint8_t *"), ffi.new("uint8_t[]", _CAP)
        off = 0
        while True:
            got = lib.ahdxl_parser_feed(self._mem, buf + off, n - off, consumed)
            off += consumed[0]
            if not got:
                break
            k = lib.ahdxl_parser_packet(self._mem, idb, errb, params, _CAP)
            out.append(Status(idb[0], errb[0], bytes(ffi.buffer(params, k))))
        return out

    def stats(self) -> dict[str, int]:
        ffi, lib = _lib()
        s = ffi.new("uint32_t[4]")
        lib.ahdxl_parser_stats(self._mem, s)
        return dict(zip(("packets", "crc_errors", "bad_frames", "bytes_skipped"), list(s)))


BUS_STATS = ("transactions", "completed", "timeouts", "retries", "tx_overflow", "unexpected", "wrong_length",
             "packets", "crc_errors", "bad_frames", "bytes_skipped")
BUS_IDLE, BUS_BUSY, BUS_DONE, BUS_TIMEOUT = 0, 1, 2, 3


class _Wire:
    """Shared far-side plumbing of Bus and Chain."""
    _take: Callable
    _push: Callable
    baud: int

    _wire_buf = None

    def take_wire(self) -> bytes:
        ffi, _ = _lib()
        if self._wire_buf is None:
            self._wire_buf = ffi.new("uint8_t[]", 1024)
        out = self._wire_buf
        chunks = []
        while True:
            n = self._take(self._mem, out, 1024)
            if n == 0:
                break
            chunks.append(bytes(ffi.buffer(out, n)))
        return b"".join(chunks)

    def push_rx(self, data: bytes, start_us: int) -> int:
        ffi, _ = _lib()
        buf, n = _bytes_in(ffi, data)
        return int(self._push(self._mem, buf, n, start_us & 0xFFFFFFFF))

    @property
    def byte_time_us(self) -> float:
        return 10e6 / self.baud


class Bus(_Wire):
    """The firmware's transaction layer on a simulated UART."""

    def __init__(self, baud: int = 4_000_000, return_delay_us: int = 0, margin_us: int = 300, retries: int = 1):
        ffi, lib = _lib()
        self.baud = baud
        self._mem = ffi.new("uint8_t[]", int(lib.ahdxl_bus_size()))
        if not lib.ahdxl_bus_init(self._mem, baud, return_delay_us, margin_us, retries):
            raise ValueError(f"baud rate {baud} cannot be made by the Teensy 4 LPUART")
        self._take, self._push = lib.ahdxl_bus_take_wire, lib.ahdxl_bus_push_rx

    def ping(self, dxl_id: int, now: int) -> bool:
        return bool(_lib()[1].ahdxl_bus_ping(self._mem, dxl_id, now))

    def read(self, dxl_id: int, addr: int, length: int, now: int) -> bool:
        return bool(_lib()[1].ahdxl_bus_read(self._mem, dxl_id, addr, length, now))

    def write(self, dxl_id: int, addr: int, data: bytes, now: int) -> bool:
        ffi, lib = _lib()
        d, n = _bytes_in(ffi, data)
        return bool(lib.ahdxl_bus_write(self._mem, dxl_id, addr, d, n, now))

    def sync_read(self, addr: int, length: int, ids: Sequence[int], now: int) -> bool:
        ffi, lib = _lib()
        i, n = _bytes_in(ffi, ids)
        return bool(lib.ahdxl_bus_sync_read(self._mem, addr, length, i, n, now))

    def sync_write(self, addr: int, length: int, ids: Sequence[int], blocks: Sequence[bytes], now: int) -> bool:
        ffi, lib = _lib()
        i, n = _bytes_in(ffi, ids)
        d, _ = _bytes_in(ffi, b"".join(blocks))
        return bool(lib.ahdxl_bus_sync_write(self._mem, addr, length, i, d, n, now))

    def poll(self, now: int) -> int:
        return int(_lib()[1].ahdxl_bus_poll(self._mem, now & 0xFFFFFFFF))

    def acknowledge(self) -> None:
        _lib()[1].ahdxl_bus_acknowledge(self._mem)

    def reply(self, k: int) -> Status | None:
        ffi, lib = _lib()
        idb, errb, data = ffi.new("uint8_t *"), ffi.new("uint8_t *"), ffi.new("uint8_t[]", _CAP)
        n = lib.ahdxl_bus_reply(self._mem, k, idb, errb, data, _CAP)
        return None if n < 0 else Status(idb[0], errb[0], bytes(ffi.buffer(data, n)))

    def stats(self) -> dict[str, int]:
        ffi, lib = _lib()
        s = ffi.new("uint32_t[11]")
        lib.ahdxl_bus_stats(self._mem, s)
        return dict(zip(BUS_STATS, list(s)))

    def tx_complete(self) -> bool:
        return bool(_lib()[1].ahdxl_bus_tx_complete(self._mem))

    def step(self, now: int) -> int:
        return self.poll(now)


PHASES = ("setup", "running", "setup_failed")


class Chain(_Wire):
    """The XH430 chain driver (set-up + fixed-rate cycle) on a simulated UART."""

    def __init__(self, ids: Sequence[int] = (1, 2), *, baud: int = 4_000_000, zero_counts: Sequence[int] | None = None,
                 k_m: float = 1.402, iota: float = -0.05, period_us: int = 5000, return_delay_code: int = 0,
                 current_limit_raw: int = 648, command_timeout_us: int = 50_000, margin_us: int = 300,
                 retries: int = 1, now: int = 0) -> None:
        ffi, lib = _lib()
        self.baud = baud
        self.n = len(ids)
        zc = list(zero_counts) if zero_counts is not None else [2048] * self.n
        self._mem = ffi.new("uint8_t[]", int(lib.ahdxl_chain_size()))
        ok = lib.ahdxl_chain_init(self._mem, baud, self.n, ffi.new("uint8_t[]", list(ids)),
                                  ffi.new("int32_t[]", zc), k_m, iota, period_us, return_delay_code,
                                  current_limit_raw, command_timeout_us, margin_us, retries, now)
        if not ok:
            raise ValueError("chain configuration refused (baud rate or servo count)")
        self._take, self._push = lib.ahdxl_chain_take_wire, lib.ahdxl_chain_push_rx

    def step(self, now: int) -> None:
        _lib()[1].ahdxl_chain_step(self._mem, now & 0xFFFFFFFF)

    def set_torque(self, k: int, torque_nm: float, now: int) -> None:
        _lib()[1].ahdxl_chain_set_torque(self._mem, k, torque_nm, now & 0xFFFFFFFF)

    @property
    def phase(self) -> str:
        return PHASES[_lib()[1].ahdxl_chain_phase(self._mem)]

    def joint(self, k: int) -> dict[str, float]:
        ffi, lib = _lib()
        o = ffi.new("double[6]")
        lib.ahdxl_chain_joint(self._mem, k, o)
        return dict(zip(("position", "velocity", "current", "torque", "voltage", "temperature"), list(o)))

    def joint_raw(self, k: int) -> dict[str, int]:
        ffi, lib = _lib()
        o = ffi.new("int64_t[12]")
        lib.ahdxl_chain_joint_raw(self._mem, k, o)
        keys = ("position", "velocity", "current", "error", "hardware_error", "stamp_us", "good", "missed",
                "consecutive_missed", "healthy", "goal_current", "model_number")
        return dict(zip(keys, [int(v) for v in o]))

    def stats(self) -> dict[str, int]:
        ffi, lib = _lib()
        s = ffi.new("uint32_t[13]")
        lib.ahdxl_chain_stats(self._mem, s)
        return dict(zip(("cycles", "overruns") + BUS_STATS, list(s)))

    def positions(self) -> np.ndarray:
        return np.array([self.joint(k)["position"] for k in range(self.n)], dtype=np.float64)


def exchange(master: Bus | Chain, bus, now: int) -> int:
    """Moves the bytes the master has sent to the servos on ``bus`` (a FastServos chain) and
    schedules their replies on the master's receiver. Returns the bytes sent."""
    sent = master.take_wire()
    if sent:
        for start, data in bus.transmit(sent, master.byte_time_us):
            master.push_rx(data, int(now + start))
    return len(sent)
