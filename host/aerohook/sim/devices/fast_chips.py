"""The LSM6DSOX, MPU6050, LIS3MDL and HMC5883L register models (firmware/hostlib/chips/
sim_fast_chips.cpp), driven from Python: they answer the sim I2C bus of the firmware host
library directly (``enable``), so the lockstep SITL pays no Python callback per transfer,
or through a Python bus (their views, for the driver tests). One of each chip per
simulation instance; tests/firmware/hostlib/test_chip_*_datasheet.py hold them to the
datasheets' register tables.
"""
from __future__ import annotations

import math
from pathlib import Path

from ...fw import fwlib
from .fast_view import FastChipSet, FastRegisterView, bus_addresses
from .i2c_bus import finite_vector

__all__ = ["CDEF", "FastImuChips", "FastChipView", "FastMagView", "LSM", "MPU", "LIS", "HMC"]

# the C surface, read from the header the library is compiled with
CDEF = fwlib.header_cdef("sim_fast_chips.h")

LSM, MPU, LIS, HMC = 0, 1, 2, 3


_G0 = 9.80665
_POWER_ON_FORCE = (0.0, 0.0, _G0)  # the models' default truth: level and at rest
_POWER_ON_FIELD = (2e-5, 0.0, -4e-5)  # [T]


class FastChipView(FastRegisterView):
    """One C++ IMU: ``regs``, ``ptr``, ``transfer``, ``set_truth`` (what is not given is kept)."""

    C_TRANSFER, C_POKE, C_POWER_ON = "ah_fast_chip_transfer", "ah_fast_chip_poke", "ah_fast_chip_power_on"
    REFUSED_BECAUSE = "a register setting without a scale"

    def __init__(self, owner: "FastImuChips", which: int, address: int) -> None:
        super().__init__(owner, which, address)
        self._powered_on()

    def _powered_on(self) -> None:
        self.temp_c = 25.0
        self.specific_force, self.rate = _POWER_ON_FORCE, (0.0, 0.0, 0.0)

    @property
    def bypass(self) -> bool:  # MPU6050 only
        return bool(self._o.lib.ah_fast_mpu_bypass())

    def set_truth(self, specific_force=None, rate=None, temp_c: float | None = None) -> None:
        """Specific force [m/s^2], rate [rad/s] (chip frame), temperature [degC]; ValueError,
        nothing changed, for a value that is not finite."""
        f = self.specific_force if specific_force is None else finite_vector(specific_force, "specific_force")
        w = self.rate if rate is None else finite_vector(rate, "rate")
        t = self.temp_c if temp_c is None else float(temp_c)
        if not math.isfinite(t):
            raise ValueError(f"temp_c must be finite, got {temp_c!r}")
        if self._o.lib.ah_fast_chip_set_truth(self.which, f, w, t) != 0:
            raise ValueError("chip truth must be finite")
        self.specific_force, self.rate, self.temp_c = f, w, t


class FastMagView(FastRegisterView):
    """The C++ LIS3MDL (which=LIS) or HMC5883L (which=HMC)."""

    C_TRANSFER, C_POKE, C_POWER_ON = "ah_fast_mag_transfer", "ah_fast_chip_poke", "ah_fast_chip_power_on"

    def __init__(self, owner: "FastImuChips", which: int, address: int) -> None:
        super().__init__(owner, which, address)
        self._powered_on()

    def _powered_on(self) -> None:
        self.temp_c = 25.0
        self.field = _POWER_ON_FIELD

    def refusal(self, code: int) -> Exception:
        return ValueError("bad transfer arguments")  # (the magnetometers never refuse)

    def set_truth(self, field=None, temp_c: float | None = None) -> None:
        """Field [T] (chip frame), temperature [degC]; what is not given is kept."""
        x, y, z = self.field if field is None else finite_vector(field, "field")
        t = self.temp_c if temp_c is None else float(temp_c)
        if self._o.lib.ah_fast_mag_set_truth(self.which, x, y, z, t) != 0:
            raise ValueError(f"temp_c must be finite, got {temp_c!r}")
        self.field, self.temp_c = (x, y, z), t


class FastImuChips(FastChipSet):
    """Both C++ IMU models; ``enable`` puts them at power-on and on the firmware's Wire bus."""

    C_REGS, C_REFUSALS, WHAT = "ah_fast_chip_regs", "ah_fast_chips_refusals", "fast chip"

    def __init__(self, path: str | Path | None = None) -> None:
        super().__init__(CDEF, path)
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
        self.lib.ah_fast_chips_enable(*bus_addresses(lsm_addr, mpu_addr))
        self.lsm.placed(lsm_addr)
        self.mpu.placed(mpu_addr)
        self.lsm._powered_on()
        self.mpu._powered_on()

    def enable_mags(self, lis_addr: int | None = 0x1C, hmc_addr: int | None = 0x1E) -> None:
        """Power-on the LIS3MDL and the HMC5883L (reachable only through the fast MPU6050's bypass)
        on Wire; after ``enable``, which takes them off the bus."""
        taken = (self.lsm.address, self.mpu.address)
        self.lib.ah_fast_mags_enable(*bus_addresses(lis_addr, hmc_addr, taken))
        self.lis.placed(lis_addr)
        self.hmc.placed(hmc_addr)
        self.lis._powered_on()
        self.hmc._powered_on()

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
