"""QMC5883L register-level simulator (QST QMC5883L datasheet, register map): chip ID 0x0D = 0xFF,
CTRL1 (mode, ODR, range, OSR), CTRL2 soft reset, SET/RESET period, data X Y Z
little-endian, status DRDY / OVL, temperature (100 LSB/degC, relative)."""
from __future__ import annotations

import numpy as np

from ._odr import OdrClock
from .i2c_bus import RegisterDevice, finite_scalar, finite_vector

DATA, STATUS, TEMP_L, CTRL1, CTRL2, SET_RESET, CHIP_ID = 0x00, 0x06, 0x07, 0x09, 0x0A, 0x0B, 0x0D
ODR_HZ = (10.0, 50.0, 100.0, 200.0)
LSB_PER_GAUSS = (12000.0, 3000.0)


class Qmc5883l(RegisterDevice):
    read_only = frozenset({*range(0x00, 0x09), 0x0C, CHIP_ID})

    def __init__(self, address: int = 0x0D) -> None:
        super().__init__(address)
        self.field = np.array([2e-5, 0.0, -4e-5])
        self.temp_c = 25.0
        self._clock = OdrClock()
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[0x0C] = 0x01
        self.regs[CHIP_ID] = 0xFF

    def set_truth(self, field=None, temp_c: float | None = None) -> None:
        if field is not None:
            self.field = finite_vector(field, "field")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    @property
    def lsb_tesla(self) -> float:
        rng = (self.regs[CTRL1] >> 4) & 3
        return 1e-4 / LSB_PER_GAUSS[min(rng, 1)]

    def tick(self, now_us: int) -> None:
        c = self.regs[CTRL1]
        odr = ODR_HZ[(c >> 2) & 3] if c & 3 == 1 else 0.0
        if not self._clock.due(now_us, odr):
            return
        ovl = False
        for i in range(3):
            v = round(self.field[i] / self.lsb_tesla)
            if not -32768 <= v <= 32767:
                ovl = True
                v = max(min(v, 32767), -32768)
            self.regs[DATA + 2 * i] = v & 0xFF
            self.regs[DATA + 2 * i + 1] = (v >> 8) & 0xFF
        t = round((self.temp_c - 25.0) * 100)
        self.regs[TEMP_L], self.regs[TEMP_L + 1] = t & 0xFF, (t >> 8) & 0xFF
        dor = 0x04 if self.regs[STATUS] & 0x01 else 0
        self.regs[STATUS] = 0x01 | (0x02 if ovl else 0) | dor

    def write_register(self, reg: int, value: int) -> None:
        if reg == CTRL2 and value & 0x80:
            self._power_on()
            return
        super().write_register(reg, value)

    def after_read(self, regs: list[int]) -> None:
        if set(regs) & set(range(0x00, 0x06)):
            self.regs[STATUS] &= 0x02
