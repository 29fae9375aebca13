"""What the C++ register-chip models (firmware/hostlib/chips/sim_fast_chips.cpp,
sim_fast_baro.cpp, sim_fast_qmc.cpp) have in common on the Python side: chips in the
selected simulation instance of the firmware host library that answer Wire at the
addresses ``enable`` gives them, or, seen through a view (``regs``, ``ptr``, ``transfer``,
``poke``, ``power_on``, ``write_log``), a Python bus (i2c_bus.I2cBus) on any port: the
driver tests unplug them, gate them and break them there.

The C surfaces follow one pattern: ``regs(which, out[256]) -> ptr or -1``,
``transfer(which, now_us, tx, ntx, rx, nrx) -> 0 or a refusal code``, ``poke(which, reg,
data, n)``, ``power_on(which)``, a refusal counter and an enable call taking two
addresses (0xFF: off the bus).
"""
from __future__ import annotations

from collections import deque
from pathlib import Path
from typing import Callable, Iterable

from ...fw import boards, fwlib

__all__ = ["NO_ADDR", "FastChipSet", "FastRegisterView", "bus_addresses"]

NO_ADDR = 0xFF  # what the C enable calls take for "this chip stays off the bus"


def bus_addresses(first: int | None, second: int | None, taken: Iterable[int] = ()) -> tuple[int, int]:
    """The two addresses for a C enable call (None: ``NO_ADDR``). ValueError for anything
    that is not a 7-bit address, one ``taken`` by chips already on the bus, or the same
    address twice: the C side would quietly leave such a chip off the bus."""
    taken = frozenset(taken)
    for a in (first, second):
        if a is not None and (not 0 <= a <= 0x7F or a in taken):
            raise ValueError(f"{'free ' if taken else ''}7-bit I2C address expected, got {a:#x}")
    if first is not None and first == second:
        raise ValueError("the two chips need different addresses")
    return (NO_ADDR if first is None else first, NO_ADDR if second is None else second)


class FastChipSet:
    """The chips of one C++ fast-path file, in the firmware host library (process-wide).

    A subclass names its C calls: ``C_REGS`` (register file and pointer of chip which),
    ``C_REFUSALS`` (bus transfers the chips refused) and ``WHAT`` (the
    chip kind, for error messages)."""

    C_REGS: str
    C_REFUSALS: str
    WHAT: str

    def __init__(self, cdef: str, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(cdef, path)
        self._board = boards.hold(path)  # the chips live on the board selected now: keep it
        self._regs = self.ffi.new("uint8_t[256]")
        self._c_regs = getattr(self.lib, self.C_REGS)
        self._c_refusals = getattr(self.lib, self.C_REFUSALS)

    def regs(self, which: int) -> tuple[bytes, int]:
        """(register file, register pointer) of chip ``which``."""
        ptr = self._c_regs(which, self._regs)
        if ptr < 0:
            raise ValueError(f"no {self.WHAT} {which!r}")
        return bytes(self.ffi.buffer(self._regs, 256)), ptr

    def refusals(self) -> int:
        """Bus transfers the chips refused (NAK on data)."""
        return int(self._c_refusals())


class FastRegisterView:
    """One C++ register chip: ``regs``, ``ptr``, ``address``, ``transfer`` (what a bus
    does), ``poke`` (raw register bytes), ``power_on`` and ``write_log`` (the bytes the
    master wrote through this view). A subclass adds the truth its chip takes and sets
    ``C_TRANSFER``, ``C_POKE`` and ``C_POWER_ON`` (the C calls for chip which) and
    ``REFUSED_BECAUSE`` (or overrides ``refusal``)."""

    C_TRANSFER: str
    C_POKE: str
    C_POWER_ON: str
    REFUSED_BECAUSE: str

    def __init__(self, owner: FastChipSet, which: int, address: int) -> None:
        self._o, self.which, self.address = owner, which, address
        self._c_transfer: Callable = getattr(owner.lib, self.C_TRANSFER)
        #: (time [us], sub-address + offset, byte) of the master's register writes through transfer()
        self.write_log: deque[tuple[int, int, int]] = deque(maxlen=4096)

    def poke(self, reg: int, data: bytes) -> None:
        """Raw bytes into the register file from reg on (a different part, a corrupted register)."""
        data = bytes(data)
        if not 0 <= reg <= 0xFF or getattr(self._o.lib, self.C_POKE)(self.which, reg, data, len(data)) != 0:
            raise IndexError(f"{len(data)} bytes at {reg:#x} are outside the register file")

    def power_on(self) -> None:
        """The chip at power-on again (registers at their reset values, default truth)."""
        getattr(self._o.lib, self.C_POWER_ON)(self.which)
        self.write_log.clear()
        self._powered_on()

    def _powered_on(self) -> None:
        """What a subclass keeps on the Python side that power-on resets."""

    @property
    def regs(self) -> bytes:
        return self._o.regs(self.which)[0]

    @property
    def ptr(self) -> int:
        return self._o.regs(self.which)[1]

    def placed(self, address: int | None) -> None:
        """Where ``enable`` put the chip (None: off the bus, -1)."""
        self.address = address if address is not None else -1

    def refusal(self, code: int) -> Exception:
        """The exception for a non-zero return ``code`` of the C transfer (``REFUSED_BECAUSE``
        says when the chip refuses)."""
        return RuntimeError(f"{self._o.WHAT} refused the transfer ({code}): {self.REFUSED_BECAUSE}")

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        """One I2C transfer at now_us: tx[0] sets the register pointer, the rest of tx is
        written from there on, then nrx bytes are read; ``refusal(code)`` where the chip refuses."""
        o = self._o
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        rx = o.ffi.new("uint8_t[]", max(nrx, 1))
        for i, b in enumerate(tx[1:]):
            self.write_log.append((now_us, (tx[0] + i) & 0xFF, b))
        r = self._c_transfer(self.which, now_us, tx, len(tx), rx, nrx)
        if r != 0:
            raise self.refusal(r)
        return bytes(o.ffi.buffer(rx, nrx))
