"""LSM6DSOX register-level simulator (ST LSM6DSOX datasheet, section 9 register description): WHO_AM_I, CTRL1_XL/CTRL2_G
ODR and full scale, BDU/IF_INC, SW_RESET, STATUS_REG data-ready flags, 16-bit
little-endian outputs (temperature, gyro, accel)."""
from __future__ import annotations

import math
import struct

import numpy as np

from ._odr import OdrClock
from .i2c_bus import RegisterDevice, finite_scalar, finite_vector, quantize, quantize3

G0 = 9.80665
WHO_AM_I, CTRL1_XL, CTRL2_G, CTRL3_C, CTRL9_XL, STATUS_REG, OUT_TEMP_L = 0x0F, 0x10, 0x11, 0x12, 0x18, 0x1E, 0x20
ODR_HZ = {1: 12.5, 2: 26.0, 3: 52.0, 4: 104.0, 5: 208.0, 6: 416.0, 7: 833.0, 8: 1666.0, 9: 3333.0, 10: 6666.0}
ACCEL_MG = {0: 0.061, 2: 0.122, 3: 0.244, 1: 0.488}         # FS_XL code -> mg/LSB
GYRO_MDPS = {0: 8.75, 1: 4.375, 2: 17.5, 4: 35.0, 6: 70.0}   # bits 3:1 -> mdps/LSB
RESET_US = 50
_OUT3, _OUT1 = struct.Struct("<3h"), struct.Struct("<h")  # little-endian 16-bit output registers
_XL_REGS, _G_REGS, _TEMP_REGS = frozenset(range(0x28, 0x2E)), frozenset(range(0x22, 0x28)), frozenset({0x20, 0x21})


class Lsm6dsox(RegisterDevice):
    read_only = frozenset({WHO_AM_I, STATUS_REG, *range(0x20, 0x2E)})

    def __init__(self, address: int = 0x6A) -> None:
        super().__init__(address)
        self.specific_force = np.array([0.0, 0.0, G0])  # m/s^2, chip frame
        self.rate = np.zeros(3)                          # rad/s
        self.temp_c = 25.0
        self._reset_until = -1
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[WHO_AM_I] = 0x6C
        self.regs[CTRL3_C] = 0x04   # IF_INC
        self.regs[CTRL9_XL] = 0xE0
        self._xl_clock, self._g_clock = OdrClock(), OdrClock()

    def set_truth(self, specific_force=None, rate=None, temp_c: float | None = None) -> None:
        if specific_force is not None:
            self.specific_force = finite_vector(specific_force, "specific_force")
        if rate is not None:
            self.rate = finite_vector(rate, "rate")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    # scales in SI per LSB for the current configuration
    @property
    def accel_lsb(self) -> float:
        return ACCEL_MG[(self.regs[CTRL1_XL] >> 2) & 3] * 1e-3 * G0

    @property
    def gyro_lsb(self) -> float:
        return GYRO_MDPS[(self.regs[CTRL2_G] >> 1) & 7] * 1e-3 * math.pi / 180.0

    def _odr(self, reg: int) -> float:
        return ODR_HZ.get(self.regs[reg] >> 4, 0.0)

    def tick(self, now_us: int) -> None:
        if 0 <= self._reset_until <= now_us:
            self._reset_until = -1
            self._power_on()
        odr_xl, odr_g = self._odr(CTRL1_XL), self._odr(CTRL2_G)
        if odr_xl == odr_g:  # one internal clock: both outputs update together
            if self._xl_clock.due(now_us, odr_xl):
                self._latch(0x01)
                self._latch(0x02)
            return
        if self._xl_clock.due(now_us, odr_xl):
            self._latch(0x01)
        if self._g_clock.due(now_us, odr_g):
            self._latch(0x02)

    def _latch(self, flag: int) -> None:
        regs = self.regs
        if flag == 0x01:
            lsb = self.accel_lsb
            f = self.specific_force
            _OUT3.pack_into(regs, 0x28, *quantize3(f, lsb))
            _OUT1.pack_into(regs, OUT_TEMP_L, quantize(self.temp_c - 25.0, 1 / 256))
            regs[STATUS_REG] |= 0x05
        else:
            lsb = self.gyro_lsb
            w = self.rate
            _OUT3.pack_into(regs, 0x22, *quantize3(w, lsb))
            regs[STATUS_REG] |= 0x02

    def read_register(self, reg: int) -> int:
        if reg == CTRL3_C and self._reset_until >= 0:
            return self.regs[CTRL3_C] | 0x01
        return self.regs[reg]

    def write_register(self, reg: int, value: int) -> None:
        if reg == CTRL3_C and value & 0x01:
            self._reset_until = self.now_us + RESET_US
            return
        super().write_register(reg, value)

    def _linear_read(self) -> bool:
        # IF_INC set and no software reset pending (which shows in CTRL3_C while it runs)
        return bool(self.regs[CTRL3_C] & 0x04) and self._reset_until < 0

    def next_pointer(self, reg: int) -> int:
        return (reg + 1) & 0xFF if self.regs[CTRL3_C] & 0x04 else reg

    def after_read(self, regs: list[int]) -> None:
        touched = set(regs)
        if not touched.isdisjoint(_XL_REGS):
            self.regs[STATUS_REG] &= ~0x01 & 0xFF
        if not touched.isdisjoint(_G_REGS):
            self.regs[STATUS_REG] &= ~0x02 & 0xFF
        if not touched.isdisjoint(_TEMP_REGS):
            self.regs[STATUS_REG] &= ~0x04 & 0xFF
