"""The C++ fast paths of the BMP388 and BMP180 simulators (firmware/hostlib/chips/sim_fast_baro.cpp):
register models that answer the sim I2C bus of the firmware host library directly, so the
lockstep SITL pays no Python callback per barometer transfer.

The Python simulators (``bmp388.py``, ``bmp180.py``) remain the reference;
tests/test_sitl_fast_baro.py drives both with the same truth and register traffic and
compares every byte. The library holds one instance of each chip (process-wide).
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
    """One C++ barometer seen like its Python simulator: ``regs``, ``ptr``, ``pressure_pa``,
    ``temp_c``, ``set_truth(pressure_pa=, temp_c=)``, ``transfer`` (RuntimeError where the
    reference raises: truth the compensation cannot invert, a division by zero, an overflow)."""

    C_TRANSFER = "ah_fast_baro_transfer"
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

    def set_truth(self, pressure_pa: float | None = None, temp_c: float | None = None) -> None:
        """As the reference: None keeps that value; ValueError (nothing changed) when not finite."""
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
        """Power-on both chips (the references' default truth); answer Wire (port 0) at these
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
