"""The C++ fast paths of the BMP388 and BMP180 simulators (firmware/hostlib/sim_fast_baro.cpp):
register models that answer the sim I2C bus of the firmware host library directly, so the
lockstep SITL pays no Python callback per barometer transfer.

The Python simulators (``bmp388.py``, ``bmp180.py``) remain the reference;
tests/test_sitl_fast_baro.py drives both with the same truth and register traffic and
compares every byte. The library holds one instance of each chip (process-wide).
"""
from __future__ import annotations

from pathlib import Path

from ... import fwlib
from .i2c_bus import finite_scalar

__all__ = ["CDEF", "FastBaros", "FastBaroView", "BMP388", "BMP180"]

CDEF = fwlib.header_cdef("sim_fast_baro.h")

BMP388, BMP180 = 0, 1  # AH_FAST_BMP388, AH_FAST_BMP180
_NO_ADDR = 0xFF


class FastBaroView:
    """One C++ barometer seen like its Python simulator: ``regs``, ``ptr``, ``pressure_pa``,
    ``temp_c``, ``set_truth(pressure_pa=, temp_c=)``, ``transfer``."""

    def __init__(self, owner: "FastBaros", which: int, address: int) -> None:
        self._o, self.which, self.address = owner, which, address

    @property
    def regs(self) -> bytes:
        return self._o.regs(self.which)[0]

    @property
    def ptr(self) -> int:
        return self._o.regs(self.which)[1]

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

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        """The reference's RegisterDevice.transfer; RuntimeError where the reference raises
        (truth the compensation cannot invert: a division by zero, an overflow)."""
        o = self._o
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        rx = o.ffi.new("uint8_t[]", max(nrx, 1))
        r = o.lib.ah_fast_baro_transfer(self.which, now_us, tx, len(tx), rx, nrx)
        if r != 0:
            raise RuntimeError(f"fast barometer refused the transfer ({r}): truth it cannot turn into ADC codes")
        return bytes(o.ffi.buffer(rx, nrx))


class FastBaros:
    """Both C++ barometers; ``enable`` puts them at power-on and on the firmware's Wire bus."""

    def __init__(self, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._regs = self.ffi.new("uint8_t[256]")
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
        for a in (addr388, addr180):
            if a is not None and not 0 <= a <= 0x7F:
                raise ValueError(f"7-bit I2C address expected, got {a:#x}")
        if addr388 is not None and addr388 == addr180:
            raise ValueError("the two chips need different addresses")
        self.lib.ah_fast_baros_enable(_NO_ADDR if addr388 is None else addr388,
                                      _NO_ADDR if addr180 is None else addr180)
        self.bmp388.address = addr388 if addr388 is not None else -1
        self.bmp180.address = addr180 if addr180 is not None else -1

    def disable(self) -> None:
        self.lib.ah_fast_baros_disable()

    def set_truth(self, pressure_pa: float, temp_c: float) -> None:
        """The same pressure [Pa] and temperature [degC] into both chips, one C call."""
        if self.set_truth_raw(finite_scalar(pressure_pa, "pressure_pa"), finite_scalar(temp_c, "temp_c")) != 0:
            raise ValueError("barometer truth must be finite")

    def regs(self, which: int) -> tuple[bytes, int]:
        ptr = self.lib.ah_fast_baro_regs(which, self._regs)
        if ptr < 0:
            raise ValueError(f"no fast barometer {which!r}")
        return bytes(self.ffi.buffer(self._regs, 256)), ptr

    def refusals(self) -> int:
        """Bus transfers refused where the reference raises."""
        return int(self.lib.ah_fast_baros_refusals())
