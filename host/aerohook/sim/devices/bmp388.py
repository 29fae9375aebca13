"""BMP388 register-level simulator (Bosch BMP388 datasheet, section 4 memory map): CHIP_ID, calibration NVM
0x31..0x45, PWR_CTRL (sleep / forced / normal), OSR, ODR, CONFIG, STATUS drdy
flags, 24-bit data, ERR_REG (CONF_ERR when normal mode cannot keep its ODR), CMD
soft reset. Truth (pressure, temperature) becomes the raw ADC codes by inverting
Bosch's float compensation for the NVM coefficients."""
from __future__ import annotations

from dataclasses import dataclass

from .i2c_bus import RegisterDevice, finite_scalar

CHIP_ID, ERR_REG, STATUS, DATA_0 = 0x00, 0x02, 0x03, 0x04
PWR_CTRL, OSR, ODR, CONFIG, NVM, CMD = 0x1B, 0x1C, 0x1D, 0x1F, 0x31, 0x7E
#: test-vector NVM (elixir-sensors/bmp3xx calibration_test.exs)
TEST_VECTOR_NVM = bytes.fromhex("236B5849F65CFFCEF42300EA636E79F3F6AA4312C4")


@dataclass(frozen=True)
class Bmp388Calib:
    t1: float; t2: float; t3: float
    p1: float; p2: float; p3: float; p4: float; p5: float; p6: float
    p7: float; p8: float; p9: float; p10: float; p11: float

    @classmethod
    def from_nvm(cls, n: bytes) -> "Bmp388Calib":
        if len(n) != 21:
            raise ValueError("21 NVM bytes expected")
        u16 = lambda i: n[i] | n[i + 1] << 8
        s16 = lambda i: u16(i) - 65536 if u16(i) & 0x8000 else u16(i)
        s8 = lambda i: n[i] - 256 if n[i] & 0x80 else n[i]
        return cls(u16(0) * 2.0**8, u16(2) / 2.0**30, s8(4) / 2.0**48,
                   (s16(5) - 2**14) / 2.0**20, (s16(7) - 2**14) / 2.0**29, s8(9) / 2.0**32, s8(10) / 2.0**37,
                   u16(11) * 2.0**3, u16(13) / 2.0**6, s8(15) / 2.0**8, s8(16) / 2.0**15,
                   s16(17) / 2.0**48, s8(19) / 2.0**48, s8(20) / 2.0**65)

    def temperature(self, ut: float) -> float:
        pd1 = ut - self.t1
        return pd1 * self.t2 + pd1 * pd1 * self.t3

    def pressure(self, up: float, t: float) -> float:
        out1 = self.p5 + self.p6 * t + self.p7 * t**2 + self.p8 * t**3
        out2 = up * (self.p1 + self.p2 * t + self.p3 * t**2 + self.p4 * t**3)
        out3 = up**2 * (self.p9 + self.p10 * t) + up**3 * self.p11
        return out1 + out2 + out3

    def raw_temperature(self, t_c: float) -> int:
        """The 24-bit code whose compensated temperature is nearest t_c."""
        pd1 = t_c / self.t2
        for _ in range(20):  # Newton on pd1 t2 + pd1^2 t3 = t
            f = pd1 * self.t2 + pd1 * pd1 * self.t3 - t_c
            pd1 -= f / (self.t2 + 2 * pd1 * self.t3)
        base = round(self.t1 + pd1)
        return _clip24(min((base - 1, base, base + 1), key=lambda u: abs(self.temperature(u) - t_c)))

    def raw_pressure(self, p_pa: float, t_c: float) -> int:
        up = 8e6
        for _ in range(50):
            h = 1.0
            d = (self.pressure(up + h, t_c) - self.pressure(up - h, t_c)) / (2 * h)
            step = (self.pressure(up, t_c) - p_pa) / d
            up -= step
            if abs(step) < 1e-6:
                break
        base = round(up)
        return _clip24(min((base - 1, base, base + 1), key=lambda u: abs(self.pressure(u, t_c) - p_pa)))


def _clip24(v: int) -> int:
    return max(0, min(int(v), 0xFFFFFF))


class Bmp388(RegisterDevice):
    read_only = frozenset({CHIP_ID, ERR_REG, STATUS, *range(0x04, 0x0A), *range(NVM, NVM + 21)})

    def __init__(self, address: int = 0x76, nvm: bytes = TEST_VECTOR_NVM) -> None:
        super().__init__(address)
        self.nvm = bytes(nvm)
        self.calib = Bmp388Calib.from_nvm(self.nvm)
        self.pressure_pa = 101325.0
        self.temp_c = 20.0
        self.raw_override: tuple[int, int] | None = None  # (up, ut)
        self._done_at: int | None = None
        self._next_normal: int | None = None
        self._power_on()

    def _power_on(self) -> None:
        self.regs[:] = bytes(256)
        self.regs[CHIP_ID] = 0x50
        self.regs[STATUS] = 0x10  # CMD_RDY
        self.regs[OSR] = 0x02
        self.regs[NVM:NVM + 21] = self.nvm
        self._done_at = self._next_normal = None

    def set_truth(self, pressure_pa: float | None = None, temp_c: float | None = None) -> None:
        if pressure_pa is not None:
            self.pressure_pa = finite_scalar(pressure_pa, "pressure_pa")
        if temp_c is not None:
            self.temp_c = finite_scalar(temp_c, "temp_c")

    def raw_codes(self) -> tuple[int, int]:
        """(up, ut) the ADC produces for the current truth."""
        if self.raw_override is not None:
            return self.raw_override
        ut = self.calib.raw_temperature(self.temp_c)
        t_lin = self.calib.temperature(ut)
        return self.calib.raw_pressure(self.pressure_pa, t_lin), ut

    def measurement_us(self) -> int:
        osr = self.regs[OSR]
        pwr = self.regs[PWR_CTRL]
        t = 234
        if pwr & 0x01:
            t += 392 + (2 ** (osr & 7)) * 2000
        if pwr & 0x02:
            t += 313 + (2 ** ((osr >> 3) & 7)) * 2000
        return t

    def _latch(self) -> None:
        up, ut = self.raw_codes()
        pwr = self.regs[PWR_CTRL]
        if pwr & 0x01:
            self.regs[0x04:0x07] = bytes((up & 0xFF, (up >> 8) & 0xFF, (up >> 16) & 0xFF))
            self.regs[STATUS] |= 0x20
        if pwr & 0x02:
            self.regs[0x07:0x0A] = bytes((ut & 0xFF, (ut >> 8) & 0xFF, (ut >> 16) & 0xFF))
            self.regs[STATUS] |= 0x40

    def tick(self, now_us: int) -> None:
        if self._done_at is not None and now_us >= self._done_at:
            self._done_at = None
            self._latch()
            self.regs[PWR_CTRL] &= 0x0F  # forced -> sleep
        mode = (self.regs[PWR_CTRL] >> 4) & 3
        if mode == 3:
            period = 5000 * 2 ** (self.regs[ODR] & 0x1F)
            if self._next_normal is None:
                self._next_normal = now_us + period
            elif now_us >= self._next_normal:
                self._latch()
                self._next_normal += period * ((now_us - self._next_normal) // period + 1)
        else:
            self._next_normal = None

    def write_register(self, reg: int, value: int) -> None:
        if reg == CMD:
            if value == 0xB6:
                self._power_on()
            elif value not in (0xB0,):
                self.regs[ERR_REG] |= 0x02  # CMD_ERR
            return
        super().write_register(reg, value)
        if reg == PWR_CTRL:
            mode = (value >> 4) & 3
            if mode in (1, 2) and value & 0x03:
                self._done_at = self.now_us + self.measurement_us()
            elif mode == 3 and self.measurement_us() > 5000 * 2 ** (self.regs[ODR] & 0x1F):
                self.regs[ERR_REG] |= 0x04  # CONF_ERR
                self.regs[PWR_CTRL] &= 0x0F

    def after_read(self, regs: list[int]) -> None:
        touched = set(regs)
        if ERR_REG in touched:
            self.regs[ERR_REG] = 0  # clear on read
        if touched & {0x04, 0x05, 0x06}:
            self.regs[STATUS] &= ~0x20 & 0xFF
        if touched & {0x07, 0x08, 0x09}:
            self.regs[STATUS] &= ~0x40 & 0xFF
