"""The C++ fast paths of the LSM6DSOX and MPU6050 simulators (firmware/hostlib/
sim_fast_chips.cpp): register models that answer the sim I2C bus of the firmware host
library directly, so the lockstep SITL pays no Python callback per transfer.

The Python simulators (``lsm6dsox.py``, ``mpu6050.py``) remain the reference;
tests/test_sitl_fast_chips.py drives both with the same truth and register traffic and
compares every byte. The library holds one instance of each chip (process-wide).
"""
from __future__ import annotations

import math
from pathlib import Path

from ... import fwlib
from .i2c_bus import finite_vector

__all__ = ["CDEF", "FastImuChips", "FastChipView", "FastMagView", "LSM", "MPU", "LIS", "HMC"]

# the C surface, read from the header the library is compiled with
CDEF = fwlib.header_cdef("sim_fast_chips.h")

LSM, MPU, LIS, HMC = 0, 1, 2, 3
_NO_ADDR = 0xFF


class FastChipView:
    """One C++ chip seen like its Python simulator: ``regs``, ``ptr``, ``transfer``, ``set_truth``."""

    def __init__(self, owner: "FastImuChips", which: int, address: int) -> None:
        self._o, self.which, self.address = owner, which, address
        self.temp_c = 25.0

    @property
    def regs(self) -> bytes:
        return self._o.regs(self.which)[0]

    @property
    def ptr(self) -> int:
        return self._o.regs(self.which)[1]

    @property
    def bypass(self) -> bool:  # MPU6050 only
        return bool(self._o.lib.ah_fast_mpu_bypass())

    def set_truth(self, specific_force, rate, temp_c: float | None = None) -> None:
        f, w = finite_vector(specific_force, "specific_force"), finite_vector(rate, "rate")
        t = self.temp_c if temp_c is None else float(temp_c)
        if not math.isfinite(t):
            raise ValueError(f"temp_c must be finite, got {temp_c!r}")
        if self._o.lib.ah_fast_chip_set_truth(self.which, f, w, t) != 0:
            raise ValueError("chip truth must be finite")
        self.temp_c = t

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        """The reference's RegisterDevice.transfer; RuntimeError where the reference raises."""
        o = self._o
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        rx = o.ffi.new("uint8_t[]", max(nrx, 1))
        r = o.lib.ah_fast_chip_transfer(self.which, now_us, tx, len(tx), rx, nrx)
        if r != 0:
            raise RuntimeError(f"fast chip refused the transfer ({r}): a register setting without a scale")
        return bytes(o.ffi.buffer(rx, nrx))


class FastMagView:
    """The C++ LIS3MDL (which=LIS) or HMC5883L (which=HMC) seen like its Python simulator."""

    def __init__(self, owner: "FastImuChips", which: int, address: int) -> None:
        self._o, self.which, self.address = owner, which, address
        self.temp_c = 25.0

    @property
    def regs(self) -> bytes:
        return self._o.regs(self.which)[0]

    @property
    def ptr(self) -> int:
        return self._o.regs(self.which)[1]

    def set_truth(self, field, temp_c: float | None = None) -> None:
        x, y, z = finite_vector(field, "field")
        t = self.temp_c if temp_c is None else float(temp_c)
        if self._o.lib.ah_fast_mag_set_truth(self.which, x, y, z, t) != 0:
            raise ValueError(f"temp_c must be finite, got {temp_c!r}")
        self.temp_c = t

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        o = self._o
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        rx = o.ffi.new("uint8_t[]", max(nrx, 1))
        if o.lib.ah_fast_mag_transfer(self.which, now_us, tx, len(tx), rx, nrx) != 0:
            raise ValueError("bad transfer arguments")
        return bytes(o.ffi.buffer(rx, nrx))


class FastImuChips:
    """Both C++ IMU models; ``enable`` puts them at power-on and on the firmware's Wire bus."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._regs = self.ffi.new("uint8_t[256]")
        self.lsm = FastChipView(self, LSM, 0x6A)
        self.mpu = FastChipView(self, MPU, 0x68)
        self.lis = FastMagView(self, LIS, 0x1C)
        self.hmc = FastMagView(self, HMC, 0x1E)
        self.set_field_raw = self.lib.ah_fast_mags_set_field
        # the SITL's per-step call, bound once (scalar arguments: cffi's cheapest crossing)
        self.set_truth_raw = self.lib.ah_fast_imu_set_truth

    def enable(self, lsm_addr: int | None = 0x6A, mpu_addr: int | None = 0x68) -> None:
        """Power-on both chips; answer Wire (port 0) at these addresses (None: that chip stays off the bus).
        The firmware library's ah_sim_i2c_set_callback turns them off again."""
        for a in (lsm_addr, mpu_addr):
            if a is not None and not 0 <= a <= 0x7F:
                raise ValueError(f"7-bit I2C address expected, got {a:#x}")
        if lsm_addr is not None and lsm_addr == mpu_addr:
            raise ValueError("the two chips need different addresses")
        self.lib.ah_fast_chips_enable(_NO_ADDR if lsm_addr is None else lsm_addr,
                                      _NO_ADDR if mpu_addr is None else mpu_addr)
        self.lsm.address = lsm_addr if lsm_addr is not None else -1
        self.mpu.address = mpu_addr if mpu_addr is not None else -1
        self.lsm.temp_c = self.mpu.temp_c = 25.0

    def enable_mags(self, lis_addr: int | None = 0x1C, hmc_addr: int | None = 0x1E) -> None:
        """Power-on the LIS3MDL and the HMC5883L (reachable only through the fast MPU6050's bypass)
        on Wire; after ``enable``, which takes them off the bus."""
        taken = {self.lsm.address, self.mpu.address}
        for a in (lis_addr, hmc_addr):
            if a is not None and (not 0 <= a <= 0x7F or a in taken):
                raise ValueError(f"free 7-bit I2C address expected, got {a:#x}")
        if lis_addr is not None and lis_addr == hmc_addr:
            raise ValueError("the two chips need different addresses")
        self.lib.ah_fast_mags_enable(_NO_ADDR if lis_addr is None else lis_addr,
                                     _NO_ADDR if hmc_addr is None else hmc_addr)
        self.lis.temp_c = 25.0

    def set_field(self, field) -> None:
        """The same field [T] into both magnetometers, one C call."""
        if self.set_field_raw(*finite_vector(field, "field")) != 0:
            raise ValueError("field must be finite")

    def disable(self) -> None:
        self.lib.ah_fast_chips_disable()

    def set_truth(self, specific_force, rate) -> None:
        """The same specific force [m/s^2] and rate [rad/s] into both chips, one C call."""
        f, w = finite_vector(specific_force, "specific_force"), finite_vector(rate, "rate")
        if self.set_truth_raw(*f, *w) != 0:
            raise ValueError("chip truth must be finite")

    def regs(self, which: int) -> tuple[bytes, int]:
        ptr = self.lib.ah_fast_chip_regs(which, self._regs)
        if ptr < 0:
            raise ValueError(f"no fast chip {which!r}")
        return bytes(self.ffi.buffer(self._regs, 256)), ptr

    def refusals(self) -> int:
        return int(self.lib.ah_fast_chips_refusals())
