"""A simulated I2C bus and the register-file device model the chip simulators share.

A transfer is what the master does between START and STOP: write ``tx`` (the first
byte sets the register pointer, the rest are written from there on), then, after a
repeated START, read ``nrx`` bytes from the pointer on. How the pointer advances
(always, only with a flag, wrapping) is each chip's business (``next_pointer``).
Reads see the register file as it was when the transfer began; side effects of
reading (clearing data-ready flags) apply after the transfer.
"""
from __future__ import annotations

from collections import deque
from typing import Callable

import numpy as np

__all__ = ["I2cBus", "RegisterDevice", "quantize", "finite_vector", "finite_scalar"]


def quantize(value: float, lsb: float, lo: int = -32768, hi: int = 32767) -> int:
    """Round a physical value to the nearest code of step ``lsb`` and saturate to [lo, hi]."""
    if not np.isfinite(value):
        raise ValueError(f"non-finite sensor truth {value!r}")
    return int(min(max(round(value / lsb), lo), hi))


def finite_vector(value, name: str) -> np.ndarray:
    """A finite 3-vector as float64, or a ValueError naming the bad truth."""
    v = np.asarray(value, dtype=np.float64)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be 3 finite numbers, got {value!r}")
    return v


def finite_scalar(value, name: str) -> float:
    v = float(value)
    if not np.isfinite(v):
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
        out = bytearray()
        touched: list[int] = []
        for _ in range(nrx):
            out.append(self.read_register(self.ptr) & 0xFF)
            touched.append(self.ptr)
            self.ptr = self.next_pointer(self.ptr)
        if touched:
            self.after_read(touched)
        return bytes(out)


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
