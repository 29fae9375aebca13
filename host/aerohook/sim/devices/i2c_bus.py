"""A simulated I2C bus and the register-file device model the chip simulators share.

A transfer is what the master does between START and STOP: write ``tx`` (the first
byte sets the register pointer, the rest are written from there on), then, after a
repeated START, read ``nrx`` bytes from the pointer on. How the pointer advances
(always, only with a flag, wrapping) is each chip's business (``next_pointer``).
Reads see the register file as it was when the transfer began; side effects of
reading (clearing data-ready flags) apply after the transfer.
"""
from __future__ import annotations

import math
from collections import deque
from typing import Callable, Sequence

import numpy as np

__all__ = ["I2cBus", "HalCallback", "RegisterDevice", "quantize", "quantize3", "finite_vector", "finite_scalar"]


def quantize(value: float, lsb: float, lo: int = -32768, hi: int = 32767) -> int:
    """Round a physical value to the nearest code of step ``lsb`` and saturate to [lo, hi]."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite sensor truth {value!r}")
    q = round(value / lsb)
    return lo if q < lo else hi if q > hi else q


def quantize3(v, lsb: float) -> tuple[int, int, int]:
    """``quantize`` of the three components of v (16-bit signed codes), in one call."""
    x, y, z = v[0] / lsb, v[1] / lsb, v[2] / lsb
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise ValueError(f"non-finite sensor truth {tuple(v)!r}")
    x, y, z = round(x), round(y), round(z)
    return (-32768 if x < -32768 else 32767 if x > 32767 else x, -32768 if y < -32768 else 32767 if y > 32767 else y,
            -32768 if z < -32768 else 32767 if z > 32767 else z)


def finite_vector(value, name: str) -> tuple[float, float, float]:
    """A finite 3-vector as a tuple of floats (cheap to index in the latches), or a
    ValueError naming the bad truth."""
    if isinstance(value, np.ndarray) and value.shape != (3,):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    try:
        x, y, z = value
        v = (float(x), float(y), float(z))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}") from None
    if not (math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2])):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return v


def finite_scalar(value, name: str) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


class RegisterDevice:
    """An I2C slave with a 256-byte register file and a register pointer."""

    #: registers the master cannot write
    read_only: frozenset[int] = frozenset()

    def __init__(self, address: int) -> None:
        if not 0 <= address <= 0x7F:
            raise ValueError(f"7-bit I2C address expected, got {address:#x}")
        self.address = address
        self.regs = bytearray(256)
        self.ptr = 0
        self.now_us = 0
        #: (time, register, value) of the most recent register writes by the master
        self.write_log: deque[tuple[int, int, int]] = deque(maxlen=4096)

    # ---- chip-specific hooks
    def tick(self, now_us: int) -> None:
        """Advance internal state (conversions, output data rate) to ``now_us``."""

    def set_pointer(self, sub_address: int) -> None:
        self.ptr = sub_address & 0xFF

    def next_pointer(self, reg: int) -> int:
        return (reg + 1) & 0xFF

    def read_register(self, reg: int) -> int:
        return self.regs[reg]

    def write_register(self, reg: int, value: int) -> None:
        if reg not in self.read_only:
            self.regs[reg] = value

    def after_read(self, regs: list[int]) -> None:
        """Side effects of having read ``regs`` (data-ready flags, ...)."""

    # ---- the I2C protocol
    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        self.now_us = now_us
        self.tick(now_us)
        if tx:
            self.set_pointer(tx[0])
            for b in tx[1:]:
                self.write_log.append((now_us, self.ptr, b))
                self.write_register(self.ptr, b)
                self.ptr = self.next_pointer(self.ptr)
        if not nrx:
            return b""
        out, touched, self.ptr = self.read_block(self.ptr, nrx)
        self.after_read(touched)
        return out

    def read_block(self, ptr: int, n: int) -> tuple[bytes, Sequence[int], int]:
        """(bytes read, registers touched, pointer after) for a read of n bytes from ptr.

        Byte by byte through ``read_register`` / ``next_pointer``; a chip that reads
        its plain register file with a linearly advancing pointer may take the slice
        (``_linear_read``), which gives the same bytes without the per-byte calls.
        """
        if self._linear_read() and ptr + n <= 256:
            return bytes(self.regs[ptr:ptr + n]), range(ptr, ptr + n), (ptr + n) & 0xFF
        out = bytearray(n)
        touched = [0] * n
        read, advance = self.read_register, self.next_pointer
        for i in range(n):
            out[i] = read(ptr) & 0xFF
            touched[i] = ptr
            ptr = advance(ptr)
        return bytes(out), touched, ptr

    def _linear_read(self) -> bool:
        """True when reads see ``regs`` unchanged and the pointer advances by one (mod 256)."""
        cls = type(self)
        return cls.read_register is RegisterDevice.read_register and cls.next_pointer is RegisterDevice.next_pointer


class I2cBus:
    """Devices by 7-bit address. A device may be gated (only reachable while the gate
    is open), which is how the MPU6050's bypass exposes the GY-87 magnetometer."""

    def __init__(self) -> None:
        self._devices: dict[int, tuple[RegisterDevice, Callable[[], bool] | None]] = {}

    def attach(self, device: RegisterDevice, gate: Callable[[], bool] | None = None) -> RegisterDevice:
        if device.address in self._devices:
            raise ValueError(f"address {device.address:#04x} already taken on this bus")
        self._devices[device.address] = (device, gate)
        return device

    def detach(self, address: int) -> RegisterDevice:
        return self._devices.pop(address)[0]

    def device(self, address: int) -> RegisterDevice | None:
        entry = self._devices.get(address)
        return entry[0] if entry else None

    def transfer(self, address: int, tx: bytes, nrx: int, now_us: int) -> bytes | None:
        """The bytes read, or None when no device acknowledges the address."""
        entry = self._devices.get(address)
        if entry is None:
            return None
        device, gate = entry
        if gate is not None and not gate():
            return None
        return device.transfer(bytes(tx), nrx, now_us)


class HalCallback:
    """The firmware host library's sim I2C HAL calling back into Python buses (one per
    port, ``ah_sim_i2c_set_callback``): a transfer goes to ``buses[port]`` (looked up
    per call, so a wrapped ``transfer`` is seen); an exception a simulator raises cannot
    cross the C frames, so the transfer fails (NAK) and ``raise_pending`` re-raises it
    once the C call has returned."""

    def __init__(self, ffi, lib, buses: Sequence["I2cBus"]) -> None:
        self.ffi, self.buses = ffi, list(buses)
        self.pending: BaseException | None = None
        self._cb = ffi.callback("ah_sim_i2c_cb", self._on_transfer, onerror=self._on_error)
        lib.ah_sim_i2c_set_callback(self._cb)  # also hands every address back from the C++ fast chips

    def _on_transfer(self, port, addr, now_us, tx, ntx, rx, nrx) -> int:
        if port >= len(self.buses):
            return 1
        data = self.buses[port].transfer(addr, bytes(self.ffi.buffer(tx, ntx)) if ntx else b"", nrx, now_us)
        if data is None:
            return 1  # address not acknowledged
        if nrx:
            self.ffi.memmove(rx, data, nrx)
        return 0

    def _on_error(self, exc_type, exc, tb) -> int:
        if self.pending is None:
            self.pending = exc
        return 1

    def raise_pending(self) -> None:
        """Re-raise the first exception a device simulator raised inside the callback."""
        if self.pending is not None:
            exc, self.pending = self.pending, None
            raise exc
