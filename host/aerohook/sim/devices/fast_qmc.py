"""The QMC5883L register model (firmware/hostlib/chips/sim_fast_qmc.cpp), driven from Python:
the GY-87 clones' magnetometer, one per simulation instance, reached through a Python bus
(i2c_bus.I2cBus) like the other chips' views."""
from __future__ import annotations

from collections import deque
from pathlib import Path

from ...fw import boards, fwlib
from .i2c_bus import finite_scalar, finite_vector

__all__ = ["CDEF", "FastQmc"]

CDEF = fwlib.header_cdef("sim_fast_qmc.h")
_POWER_ON_FIELD = (2e-5, 0.0, -4e-5)  # [T]


class FastQmc:
    """The C++ QMC5883L at power-on: ``regs``, ``ptr``, ``transfer``, ``poke``, ``power_on``,
    ``set_truth``, ``write_log`` (the master's register writes through ``transfer``)."""

    def __init__(self, address: int = 0x0D, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(CDEF, path)
        self._board = boards.hold(path)  # the chip lives on the board selected now: keep it
        self.address = address
        self._regs = self.ffi.new("uint8_t[256]")
        self.write_log: deque[tuple[int, int, int]] = deque(maxlen=4096)
        self.power_on()

    def power_on(self) -> None:
        self.lib.ah_fast_qmc_power_on()
        self.field, self.temp_c = _POWER_ON_FIELD, 25.0
        self.write_log.clear()

    @property
    def regs(self) -> bytes:
        self.lib.ah_fast_qmc_regs(self._regs)
        return bytes(self.ffi.buffer(self._regs, 256))

    @property
    def ptr(self) -> int:
        return int(self.lib.ah_fast_qmc_regs(self._regs))

    def poke(self, reg: int, data: bytes) -> None:
        data = bytes(data)
        if not 0 <= reg <= 0xFF or self.lib.ah_fast_qmc_poke(reg, data, len(data)) != 0:
            raise IndexError(f"{len(data)} bytes at {reg:#x} are outside the register file")

    def set_truth(self, field=None, temp_c: float | None = None) -> None:
        """Field [T] (chip frame), temperature [degC]; what is not given is kept."""
        f = self.field if field is None else finite_vector(field, "field")
        t = self.temp_c if temp_c is None else finite_scalar(temp_c, "temp_c")
        if self.lib.ah_fast_qmc_set_truth(*f, t) != 0:
            raise ValueError("QMC5883L truth must be finite")
        self.field, self.temp_c = f, t

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        for i, b in enumerate(tx[1:]):
            self.write_log.append((now_us, (tx[0] + i) & 0xFF, b))
        rx = self.ffi.new("uint8_t[]", max(nrx, 1))
        if self.lib.ah_fast_qmc_transfer(now_us, tx, len(tx), rx, nrx) != 0:
            raise ValueError("bad transfer arguments")
        return bytes(self.ffi.buffer(rx, nrx))
