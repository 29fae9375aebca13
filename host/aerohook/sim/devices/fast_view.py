"""What the C++ register-chip fast paths (firmware/hostlib/chips/sim_fast_chips.cpp,
sim_fast_baro.cpp) have in common on the Python side: a set of chips in the firmware
host library that answer Wire at addresses ``enable`` gives them, each seen like its
Python simulator (``regs``, ``ptr``, ``transfer``), so the tests can hold one against
the other and the SITL can put one in the other's place.

The C surfaces follow one pattern: ``regs(which, out[256]) -> ptr or -1``,
``transfer(which, now_us, tx, ntx, rx, nrx) -> 0 or a refusal code``, a refusal counter
and an enable call taking two addresses (0xFF: off the bus).
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterable

from ...fw import fwlib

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
    ``C_REFUSALS`` (bus transfers refused where the reference raises) and ``WHAT`` (the
    chip kind, for error messages)."""

    C_REGS: str
    C_REFUSALS: str
    WHAT: str

    def __init__(self, cdef: str, path: str | Path | None = None) -> None:
        self.ffi, self.lib = fwlib.load(cdef, path)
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
        """Bus transfers refused where the reference raises."""
        return int(self._c_refusals())


class FastRegisterView:
    """One C++ register chip seen like its Python simulator (an i2c_bus.RegisterDevice):
    ``regs``, ``ptr``, ``address``, ``transfer``. A subclass adds the truth its chip takes
    and sets ``C_TRANSFER`` (the C call of one transfer straight to chip which) and
    ``REFUSED_BECAUSE`` (or overrides ``refusal``)."""

    C_TRANSFER: str
    REFUSED_BECAUSE: str

    def __init__(self, owner: FastChipSet, which: int, address: int) -> None:
        self._o, self.which, self.address = owner, which, address
        self._c_transfer: Callable = getattr(owner.lib, self.C_TRANSFER)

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
        """The exception for a non-zero return ``code`` of the C transfer: where the
        reference raises, the C chip refuses (``REFUSED_BECAUSE`` says when)."""
        return RuntimeError(f"{self._o.WHAT} refused the transfer ({code}): {self.REFUSED_BECAUSE}")

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        """The reference's RegisterDevice.transfer; ``refusal(code)`` where the C chip refuses."""
        o = self._o
        tx = bytes(tx)
        if not (0 <= nrx <= 0xFFFF and len(tx) <= 0xFFFF and 0 <= now_us <= 0xFFFFFFFF):
            raise ValueError("transfer: ntx, nrx must fit 16 bits and now_us 32 bits")
        rx = o.ffi.new("uint8_t[]", max(nrx, 1))
        r = self._c_transfer(self.which, now_us, tx, len(tx), rx, nrx)
        if r != 0:
            raise self.refusal(r)
        return bytes(o.ffi.buffer(rx, nrx))
