"""HMC5883L register-level simulator (Honeywell HMC5883L datasheet, register map): identification 'H43',
Config A (rate), Config B (gain), Mode (continuous / single / idle), data X Z Y
big-endian with -4096 on overflow, status RDY, and the pointer that wraps from
0x08 back to 0x03 and from 0x0C to 0x00."""
from __future__ import annotations

import numpy as np

from ._odr import OdrClock
from .i2c_bus import RegisterDevice, finite_vector

CONFIG_A, CONFIG_B, MODE, DATA, STATUS = 0x00, 0x01, 0x02, 0x03, 0x09
LSB_PER_GAUSS = (1370.0, 1090.0, 820.0, 660.0, 440.0, 390.0, 330.0, 230.0)
DO_HZ = (0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0, 0.0)
SINGLE_US = 6000


class Hmc5883l(RegisterDevice):
    read_only = frozenset(range(0x03, 0x0D))

    def __init__(self, address: int = 0x1E) -> None:
        super().__init__(address)
        self.field = np.array([2e-5, 0.0, -4e-5])
        self._clock = OdrClock()
        self._single_at: int | None = None
        self.regs[CONFIG_A], self.regs[CONFIG_B], self.regs[MODE] = 0x10, 0x20, 0x01
        self.regs[0x0A:0x0D] = b"H43"

    def set_truth(self, field=None) -> None:
        if field is not None:
            self.field = finite_vector(field, "field")

    @property
    def lsb_tesla(self) -> float:
        return 1e-4 / LSB_PER_GAUSS[self.regs[CONFIG_B] >> 5]

    def _measure(self) -> None:
        out = []
        for i in (0, 2, 1):  # register order X, Z, Y
            v = round(self.field[i] / self.lsb_tesla)
            out.append(-4096 if not -2048 <= v <= 2047 else v)
        for k, v in enumerate(out):
            self.regs[DATA + 2 * k] = (v >> 8) & 0xFF
            self.regs[DATA + 2 * k + 1] = v & 0xFF
        self.regs[STATUS] |= 0x01

    def tick(self, now_us: int) -> None:
        mode = self.regs[MODE] & 3
        if mode == 0:
            if self._clock.due(now_us, DO_HZ[(self.regs[CONFIG_A] >> 2) & 7]):
                self._measure()
        else:
            self._clock.next_us = None
        if self._single_at is not None and now_us >= self._single_at:
            self._single_at = None
            self._measure()
            self.regs[MODE] = (self.regs[MODE] & ~3 & 0xFF) | 0x02  # back to idle

    def write_register(self, reg: int, value: int) -> None:
        super().write_register(reg, value)
        if reg == MODE and value & 3 == 1:
            self._single_at = self.now_us + SINGLE_US

    def next_pointer(self, reg: int) -> int:
        if reg == 0x08:
            return 0x03
        return 0x00 if reg >= 0x0C else reg + 1

    def after_read(self, regs: list[int]) -> None:
        if set(regs) & set(range(0x03, 0x09)):
            self.regs[STATUS] &= ~0x01 & 0xFF
