"""The BMP388 and BMP180 register models (firmware/hostlib/chips/sim_fast_baro.cpp), driven
from Python: they answer the sim I2C bus of the firmware host library directly (``enable``),
so the lockstep SITL pays no Python callback per barometer transfer, or through a Python
bus (their views, for the driver tests). One of each per simulation instance; their
calibration is the datasheets' worked examples (BMP180 datasheet 3.5; the BMP388 test
vector of tests/firmware/hostlib/test_chip_baro_datasheet.py).
"""
from __future__ import annotations

from pathlib import Path

from ...fw import fwlib
from .fast_view import FastChipSet, FastRegisterView, bus_addresses
from .i2c_bus import finite_scalar

__all__ = ["CDEF", "FastBaros", "FastBaroView", "BMP388", "BMP180"]

CDEF = fwlib.header_cdef("sim_fast_baro.h")

BMP388, BMP180 = 0, 1  # AH_FAST_BMP388, AH_FAST_BMP180


class FastBaroView(FastRegisterView):
    """One C++ barometer: ``regs``, ``ptr``, ``pressure_pa``, ``temp_c``,
    ``set_truth(pressure_pa=, temp_c=)``, ``transfer`` (RuntimeError where the chip refuses:
    truth the compensation cannot invert, a division by zero, an overflow)."""

    C_TRANSFER, C_POKE, C_POWER_ON = "ah_fast_baro_transfer", "ah_fast_baro_poke", "ah_fast_baro_power_on"
    REFUSED_BECAUSE = "truth it cannot turn into ADC codes"

    def _truth(self) -> tuple[float, float]:
        o = self._o
        if o.lib.ah_fast_baro_truth(self.which, o._truth) != 0:
            raise ValueError(f"no fast barometer {self.which!r}")
        return float(o._truth[0]), float(o._truth[1])

    @property
    def pressure_pa(self) -> float:
        return self._truth()[0]

    @property
    def temp_c(self) -> float:
        return self._truth()[1]

    def raw_override(self, ut: int | None, up: int | None) -> None:
        """BMP180 only: its conversions give these raw codes (UT, UP at the conversion's oss)
        instead of the truth's, as in a datasheet example; None goes back to the truth."""
        if self.which != BMP180:
            raise ValueError("raw codes can be set on the BMP180 only")
        if self._o.lib.ah_fast_bmp180_raw_override(-1 if ut is None else int(ut), -1 if up is None else int(up)):
            raise ValueError(f"UT must fit 16 bits and UP 19: {ut!r}, {up!r}")

    def set_truth(self, pressure_pa: float | None = None, temp_c: float | None = None) -> None:
        """None keeps that value; ValueError (nothing changed) when not finite."""
        p, t = self._truth()
        if pressure_pa is not None:
            p = finite_scalar(pressure_pa, "pressure_pa")
        if temp_c is not None:
            t = finite_scalar(temp_c, "temp_c")
        if self._o.lib.ah_fast_baro_set_truth(self.which, p, t) != 0:
            raise ValueError("barometer truth must be finite")


class FastBaros(FastChipSet):
    """Both C++ barometers; ``enable`` puts them at power-on and on the firmware's Wire bus."""

    C_REGS, C_REFUSALS, WHAT = "ah_fast_baro_regs", "ah_fast_baros_refusals", "fast barometer"

    def __init__(self, path: str | Path | None = None) -> None:
        super().__init__(CDEF, path)
        self._truth = self.ffi.new("double[2]")
        self.bmp388 = FastBaroView(self, BMP388, 0x76)
        self.bmp180 = FastBaroView(self, BMP180, 0x77)
        # the SITL's per-update call, bound once (scalar arguments: cffi's cheapest crossing);
        # non-zero and nothing changed when pressure or temperature is not finite
        self.set_truth_raw = self.lib.ah_fast_baros_set_truth

    def enable(self, addr388: int | None = 0x76, addr180: int | None = 0x77) -> None:
        """Power-on both chips (default truth); answer Wire (port 0) at these
        addresses (None: that chip stays off the bus). The IMU and magnetometer fast chips are
        asked first; the firmware library's ah_sim_i2c_set_callback turns these off again."""
        self.lib.ah_fast_baros_enable(*bus_addresses(addr388, addr180))
        self.bmp388.placed(addr388)
        self.bmp180.placed(addr180)

    def disable(self) -> None:
        self.lib.ah_fast_baros_disable()

    def set_truth(self, pressure_pa: float, temp_c: float) -> None:
        """The same pressure [Pa] and temperature [degC] into both chips, one C call."""
        if self.set_truth_raw(finite_scalar(pressure_pa, "pressure_pa"), finite_scalar(temp_c, "temp_c")) != 0:
            raise ValueError("barometer truth must be finite")
