"""BMP180 register-level simulator (Bosch BMP180 datasheet, section 3.4): chip ID 0xD0 = 0x55, the
calibration EEPROM 0xAA..0xBF (MSB first), control 0xF4 (temperature 0x2E,
pressure 0x34 + oss<<6, SCO bit 5 while converting), results 0xF6..0xF8, soft
reset 0xE0 = 0xB6, datasheet conversion times. Truth becomes UT/UP by searching
the datasheet's integer compensation (C integer semantics) for the nearest code."""
from __future__ import annotations

from dataclasses import dataclass

from .i2c_bus import RegisterDevice, finite_scalar

CALIB, CHIP_ID, VERSION, SOFT_RESET, CTRL_MEAS, OUT_MSB = 0xAA, 0xD0, 0xD1, 0xE0, 0xF4, 0xF6
CONVERSION_US = {"t": 4500, 0: 4500, 1: 7500, 2: 13500, 3: 25500}


def _cdiv(a: int, b: int) -> int:
    """C integer division (truncates toward zero)."""
    q = abs(a) // abs(b)
    return q if (a >= 0) == (b >= 0) else -q


def _i32(v: int) -> int:
    v &= 0xFFFFFFFF
    return v - (1 << 32) if v & 0x80000000 else v


@dataclass(frozen=True)
class Bmp180Calib:
    ac1: int; ac2: int; ac3: int; ac4: int; ac5: int; ac6: int
    b1: int; b2: int; mb: int; mc: int; md: int

    #: the datasheet's worked example
    @classmethod
    def datasheet(cls) -> "Bmp180Calib":
        return cls(408, -72, -14383, 32741, 32757, 23153, 6190, 4, -32768, -8711, 2868)

    def eeprom(self) -> bytes:
        out = bytearray()
        for v in (self.ac1, self.ac2, self.ac3, self.ac4, self.ac5, self.ac6, self.b1, self.b2, self.mb, self.mc,
                  self.md):
            out += (v & 0xFFFF).to_bytes(2, "big")
        return bytes(out)

    def _b5(self, ut: int) -> int:
        x1 = ((ut - self.ac6) * self.ac5) >> 15
        d = x1 + self.md
        x2 = _cdiv(self.mc * 2048, d) if d else 0  # the driver guards the same pole
        return x1 + x2

    def _ut_min(self) -> int:
        # the smallest UT above the pole X1 + MD = 0 (below it B5 is not monotonic)
        lo, hi = 0, 0xFFFF
        while lo < hi:
            mid = (lo + hi) // 2
            if ((mid - self.ac6) * self.ac5 >> 15) + self.md > 0:
                hi = mid
            else:
                lo = mid + 1
        return lo

    def _b3(self, ut: int, oss: int) -> int:
        b6 = self._b5(ut) - 4000
        x3 = ((self.b2 * ((b6 * b6) >> 12)) >> 11) + ((self.ac2 * b6) >> 11)
        return _cdiv((self.ac1 * 4 + x3) * (1 << oss) + 2, 4)

    def temperature_01c(self, ut: int) -> int:
        return (self._b5(ut) + 8) >> 4

    def pressure_pa(self, ut: int, up: int, oss: int) -> int:
        b6 = self._b5(ut) - 4000
        x1 = (self.b2 * ((b6 * b6) >> 12)) >> 11
        x2 = (self.ac2 * b6) >> 11
        x3 = x1 + x2
        b3 = _cdiv((self.ac1 * 4 + x3) * (1 << oss) + 2, 4)
        x1 = (self.ac3 * b6) >> 13
        x2 = (self.b1 * ((b6 * b6) >> 12)) >> 16
        x3 = (x1 + x2 + 2) >> 2
        b4 = ((self.ac4 * ((x3 + 32768) & 0xFFFFFFFF)) & 0xFFFFFFFF) >> 15
        b7 = (((up - b3) & 0xFFFFFFFF) * (50000 >> oss)) & 0xFFFFFFFF
        p = _i32((b7 * 2) // b4) if b7 < 0x80000000 else _i32((b7 // b4) * 2)
        x1 = (p >> 8) * (p >> 8)
        x1 = (x1 * 3038) >> 16
        x2 = (-7357 * p) >> 16
        return p + ((x1 + x2 + 3791) >> 4)

    def raw_temperature(self, t_c: float) -> int:
        target = t_c * 10.0
        lo, hi = self._ut_min(), 0xFFFF  # temperature rises with UT
        while lo < hi:
            mid = (lo + hi) // 2
            if self.temperature_01c(mid) < target:
                lo = mid + 1
            else:
                hi = mid
        return min((max(lo - 1, self._ut_min()), lo), key=lambda u: abs(self.temperature_01c(u) - target))

    def raw_pressure(self, p_pa: float, ut: int, oss: int) -> int:
        lo, hi = max(self._b3(ut, oss), 0), (1 << (16 + oss)) - 1  # pressure rises with UP above B3
        while lo < hi:
            mid = (lo + hi) // 2
            if self.pressure_pa(ut, mid, oss) < p_pa:
                lo = mid + 1
            else:
                hi = mid
        return min((max(lo - 1, 0), lo), key=lambda u: abs(self.pressure_pa(ut, u, oss) - p_pa))


class Bmp180(RegisterDevice):
    read_only = frozenset({*range(CALIB, CALIB + 22), CHIP_ID, VERSION, OUT_MSB, OUT_MSB + 1, OUT_MSB + 2})

    def __init__(self, address: int = 0x77, calib: Bmp180Calib | None = None) -> None:
        super().__init__(address)
        self.calib = calib or Bmp180Calib.datasheet()
        self.pressure_pa = 101325.0
        self.temp_c = 20.0
        self.raw_override: tuple[int, int] | None = None  # (ut, up) as the datasheet gives them
        self._conv: tuple[str, int, int] | None = None     # (kind, oss, done_at)
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[CALIB:CALIB + 22] = self.calib.eeprom()
        self.regs[CHIP_ID], self.regs[VERSION] = 0x55, 0x02
        self._conv = None

    def set_truth(self, pressure_pa: float | None = None, temp_c: float | None = None) -> None:
        if pressure_pa is not None:
            self.pressure_pa = finite_scalar(pressure_pa, "pressure_pa")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    def raw_ut(self) -> int:
        return self.raw_override[0] if self.raw_override else self.calib.raw_temperature(self.temp_c)

    def raw_up(self, oss: int) -> int:
        if self.raw_override:
            return self.raw_override[1]
        return self.calib.raw_pressure(self.pressure_pa, self.raw_ut(), oss)

    def tick(self, now_us: int) -> None:
        if self._conv is None or now_us < self._conv[2]:
            return
        kind, oss, _ = self._conv
        self._conv = None
        self.regs[CTRL_MEAS] &= ~0x20 & 0xFF  # SCO back to 0
        if kind == "t":
            ut = self.raw_ut()
            self.regs[OUT_MSB], self.regs[OUT_MSB + 1] = ut >> 8, ut & 0xFF
        else:
            v = self.raw_up(oss) << (8 - oss)
            self.regs[OUT_MSB:OUT_MSB + 3] = bytes(((v >> 16) & 0xFF, (v >> 8) & 0xFF, v & 0xFF))

    def write_register(self, reg: int, value: int) -> None:
        if reg == SOFT_RESET:
            if value == 0xB6:
                self._power_on()
            return
        if reg == CTRL_MEAS:
            if value == 0x2E:
                self._conv = ("t", 0, self.now_us + CONVERSION_US["t"])
            elif value & 0x3F == 0x34:
                oss = value >> 6
                self._conv = ("p", oss, self.now_us + CONVERSION_US[oss])
            self.regs[CTRL_MEAS] = (value | 0x20) if self._conv else value
            return
        super().write_register(reg, value)
