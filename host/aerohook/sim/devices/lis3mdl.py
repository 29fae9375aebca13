"""LIS3MDL register-level simulator (ST LIS3MDL datasheet, section 7 register description): WHO_AM_I, CTRL_REG1..5
(ODR with FAST_ODR, performance mode, full scale, operating mode, BDU), soft reset,
STATUS_REG data-ready/overrun, auto-increment only with sub-address bit 7."""
from __future__ import annotations

import numpy as np

from ._odr import OdrClock
from .i2c_bus import RegisterDevice, finite_scalar, finite_vector, quantize

WHO_AM_I, CTRL_REG1, CTRL_REG2, CTRL_REG3, CTRL_REG4, CTRL_REG5 = 0x0F, 0x20, 0x21, 0x22, 0x23, 0x24
STATUS_REG, OUT_X_L, TEMP_OUT_L = 0x27, 0x28, 0x2E
LSB_PER_GAUSS = (6842.0, 3421.0, 2281.0, 1711.0)
DO_HZ = (0.625, 1.25, 2.5, 5.0, 10.0, 20.0, 40.0, 80.0)
FAST_ODR_HZ = (1000.0, 560.0, 300.0, 155.0)


class Lis3mdl(RegisterDevice):
    read_only = frozenset({WHO_AM_I, STATUS_REG, *range(0x28, 0x30)})

    def __init__(self, address: int = 0x1C) -> None:
        super().__init__(address)
        self.field = np.array([2e-5, 0.0, -4e-5])  # T, chip frame
        self.temp_c = 25.0
        self._clock = OdrClock()
        self._inc = False
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[WHO_AM_I] = 0x3D
        self.regs[CTRL_REG1] = 0x10
        self.regs[CTRL_REG3] = 0x03  # power-down

    def set_truth(self, field=None, temp_c: float | None = None) -> None:
        if field is not None:
            self.field = finite_vector(field, "field")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    @property
    def lsb_tesla(self) -> float:
        return 1e-4 / LSB_PER_GAUSS[(self.regs[CTRL_REG2] >> 5) & 3]

    @property
    def odr_hz(self) -> float:
        if self.regs[CTRL_REG3] & 0x03 != 0:  # single or power-down
            return 0.0
        r1 = self.regs[CTRL_REG1]
        return FAST_ODR_HZ[(r1 >> 5) & 3] if r1 & 0x02 else DO_HZ[(r1 >> 2) & 7]

    def tick(self, now_us: int) -> None:
        if not self._clock.due(now_us, self.odr_hz):
            return
        for i in range(3):
            v = quantize(self.field[i], self.lsb_tesla)
            self.regs[OUT_X_L + 2 * i] = v & 0xFF
            self.regs[OUT_X_L + 2 * i + 1] = (v >> 8) & 0xFF
        if self.regs[CTRL_REG1] & 0x80:
            t = quantize(self.temp_c - 25.0, 1 / 8)
            self.regs[TEMP_OUT_L], self.regs[TEMP_OUT_L + 1] = t & 0xFF, (t >> 8) & 0xFF
        st = self.regs[STATUS_REG]
        overrun = 0xF0 if st & 0x08 else 0x00
        self.regs[STATUS_REG] = st | 0x0F | overrun

    def set_pointer(self, sub_address: int) -> None:
        self._inc = bool(sub_address & 0x80)
        self.ptr = sub_address & 0x7F

    def next_pointer(self, reg: int) -> int:
        return (reg + 1) & 0x7F if self._inc else reg

    def write_register(self, reg: int, value: int) -> None:
        if reg == CTRL_REG2 and value & 0x04:  # SOFT_RST: registers to defaults, bit self-clears
            self._power_on()
            return
        super().write_register(reg, value)

    def after_read(self, regs: list[int]) -> None:
        if set(regs) & set(range(OUT_X_L, OUT_X_L + 6)):
            self.regs[STATUS_REG] = 0
