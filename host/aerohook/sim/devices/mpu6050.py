"""MPU6050 register-level simulator (InvenSense MPU-6000/6050 register map): WHO_AM_I, sleep/clock,
sample rate (SMPLRT_DIV, DLPF_CFG), FS_SEL/AFS_SEL, DATA_RDY in INT_STATUS
(cleared by reading it), big-endian outputs, and the I2C bypass that puts the
GY-87 magnetometer on the host bus (INT_PIN_CFG.I2C_BYPASS_EN and not
USER_CTRL.I2C_MST_EN)."""
from __future__ import annotations

import math
import struct

import numpy as np

from ._odr import OdrClock
from .i2c_bus import RegisterDevice, finite_scalar, finite_vector, quantize, quantize3

G0 = 9.80665
SMPLRT_DIV, CONFIG, GYRO_CONFIG, ACCEL_CONFIG = 0x19, 0x1A, 0x1B, 0x1C
INT_PIN_CFG, INT_ENABLE, INT_STATUS, ACCEL_XOUT_H, TEMP_OUT_H, GYRO_XOUT_H = 0x37, 0x38, 0x3A, 0x3B, 0x41, 0x43
USER_CTRL, PWR_MGMT_1, WHO_AM_I = 0x6A, 0x6B, 0x75
GYRO_LSB_PER_DPS = (131.0, 65.5, 32.8, 16.4)
_OUT7 = struct.Struct(">7h")


class Mpu6050(RegisterDevice):
    read_only = frozenset({WHO_AM_I, INT_STATUS, *range(0x3B, 0x49)})

    def __init__(self, address: int = 0x68) -> None:
        super().__init__(address)
        self.specific_force = np.array([0.0, 0.0, G0])
        self.rate = np.zeros(3)
        self.temp_c = 25.0
        self._clock = OdrClock()
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[WHO_AM_I] = 0x68
        self.regs[PWR_MGMT_1] = 0x40  # SLEEP after power-up

    def set_truth(self, specific_force=None, rate=None, temp_c: float | None = None) -> None:
        if specific_force is not None:
            self.specific_force = finite_vector(specific_force, "specific_force")
        if rate is not None:
            self.rate = finite_vector(rate, "rate")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    @property
    def bypass(self) -> bool:
        return bool(self.regs[INT_PIN_CFG] & 0x02) and not self.regs[USER_CTRL] & 0x20

    @property
    def accel_lsb(self) -> float:
        return G0 / (16384 >> ((self.regs[ACCEL_CONFIG] >> 3) & 3))

    @property
    def gyro_lsb(self) -> float:
        return math.pi / 180.0 / GYRO_LSB_PER_DPS[(self.regs[GYRO_CONFIG] >> 3) & 3]

    @property
    def sample_rate_hz(self) -> float:
        if self.regs[PWR_MGMT_1] & 0x40:
            return 0.0
        dlpf = self.regs[CONFIG] & 7
        gyro_rate = 8000.0 if dlpf in (0, 7) else 1000.0
        return gyro_rate / (1 + self.regs[SMPLRT_DIV])

    def tick(self, now_us: int) -> None:
        if not self._clock.due(now_us, self.sample_rate_hz):
            return
        a, g = self.accel_lsb, self.gyro_lsb
        f, w = self.specific_force, self.rate
        # ACCEL_XOUT_H .. GYRO_ZOUT_L: ax ay az temp gx gy gz, big-endian 16-bit
        _OUT7.pack_into(self.regs, ACCEL_XOUT_H, *quantize3(f, a), quantize(self.temp_c - 36.53, 1 / 340),
                        *quantize3(w, g))
        if self.regs[INT_ENABLE] & 0x01:
            self.regs[INT_STATUS] |= 0x01

    def write_register(self, reg: int, value: int) -> None:
        if reg == PWR_MGMT_1 and value & 0x80:  # DEVICE_RESET
            self._power_on()
            return
        super().write_register(reg, value)

    def after_read(self, regs: list[int]) -> None:
        if INT_STATUS in regs:
            self.regs[INT_STATUS] = 0
