"""A Python I2C bus in front of the C++ chip models (the views of fast_chips.py,
fast_baro.py, fast_qmc.py), for the driver tests: chips attached by address on any port,
unplugged (``detach``), gated (the MPU6050's bypass in front of the GY-87 magnetometer)
or replaced by a broken ``transfer``.

A transfer is what the master does between START and STOP: write ``tx`` (the first byte
sets the register pointer, the rest are written from there on), then, after a repeated
START, read ``nrx`` bytes from the pointer on; each chip model does the rest.
"""
from __future__ import annotations

import math
from typing import Callable, Protocol, Sequence

import numpy as np

__all__ = ["I2cBus", "HalCallback", "I2cDevice", "finite_vector", "finite_scalar"]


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


class I2cDevice(Protocol):
    """What a bus needs of a chip: its 7-bit address and one transfer at a time."""
    address: int

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes: ...


class I2cBus:
    """Devices by 7-bit address. A device may be gated (only reachable while the gate
    is open), which is how the MPU6050's bypass exposes the GY-87 magnetometer."""

    def __init__(self) -> None:
        self._devices: dict[int, tuple[I2cDevice, Callable[[], bool] | None]] = {}

    def attach(self, device: I2cDevice, gate: Callable[[], bool] | None = None) -> I2cDevice:
        if device.address in self._devices:
            raise ValueError(f"address {device.address:#04x} already taken on this bus")
        self._devices[device.address] = (device, gate)
        return device

    def detach(self, address: int) -> I2cDevice:
        return self._devices.pop(address)[0]

    def device(self, address: int) -> I2cDevice | None:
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
