"""Holding a C++ fast-path register chip (aerohook.sim.devices.fast_view) against its Python
simulator, the reference: the same transfer must read the same bytes and leave the same
register file and pointer; the reference raising must be the C++ chip refusing. Shared by
tests/host/sim/test_sitl_fast_chips.py and tests/host/sim/test_sitl_fast_baro.py."""
from __future__ import annotations

from typing import Callable

import pytest

from aerohook.fw.sensors import FwSensors


def assert_same_state(ref, fast, what: str) -> None:
    """The whole register file and the pointer."""
    regs, ptr = fast.regs, fast.ptr
    if bytes(ref.regs) != regs:
        diff = [(hex(i), ref.regs[i], regs[i]) for i in range(256) if ref.regs[i] != regs[i]]
        raise AssertionError(f"{what}: register files differ (reg, python, c++): {diff[:8]}")
    assert ref.ptr == ptr, what


def same_transfer(ref, fast, tx: bytes, nrx: int, now_us: int, what: str,
                  ref_errors: tuple[type[Exception], ...], refused=None):
    """One transfer on both: the bytes read, or ``refused`` when the reference raised one of
    ``ref_errors`` (then the C++ chip must have refused, with the same state left)."""
    try:
        want = ref.transfer(tx, nrx, now_us)
    except ref_errors:
        with pytest.raises(RuntimeError):
            fast.transfer(tx, nrx, now_us)
        assert_same_state(ref, fast, what)
        return refused
    got = fast.transfer(tx, nrx, now_us)
    assert got == want, f"{what}: read {got.hex()} != reference {want.hex()}"
    assert_same_state(ref, fast, what)
    return got


class Recorder:
    """Wraps a reference chip's transfer and set_truth: keeps the events in order,
    ("x", tx, nrx, now_us, bytes read) and ("t", *truth_of(chip)) with the truth as the
    chip holds it after the call (what ``set_truth`` of the C++ chip takes, positionally)."""

    def __init__(self, chip, events: list, truth_of: Callable[[object], tuple]) -> None:
        self.chip, self.events, self.truth_of = chip, events, truth_of
        self._transfer, self._set_truth = chip.transfer, chip.set_truth
        chip.transfer, chip.set_truth = self.transfer, self.set_truth

    def transfer(self, tx: bytes, nrx: int, now_us: int) -> bytes:
        out = self._transfer(tx, nrx, now_us)
        self.events.append(("x", bytes(tx), nrx, now_us, out))
        return out

    def set_truth(self, *args, **kw) -> None:
        self._set_truth(*args, **kw)
        self.events.append(("t", *self.truth_of(self.chip)))


def recorded_driver(reference, kind, addr: int, cfg: dict, truth_of: Callable[[object], tuple]):
    """A firmware driver, probed and begun, on ``reference`` alone (a new FwSensors' callback
    turns the fast chips off) whose traffic is recorded from here on: (fw, reference, driver,
    events)."""
    fw = FwSensors()
    ref = fw.buses[0].attach(reference)
    events: list = []
    Recorder(ref, events, truth_of)
    drv = fw.driver(kind, 0, addr, **cfg)
    assert drv.probe() and drv.begin()
    return fw, ref, drv, events


def replay(power_on_ref, end_ref, fast, events: list, what: str) -> None:
    """The recorded truth and transfers into ``fast`` (just enabled): its power-on state is
    ``power_on_ref``'s, every read is what the reference read, and it ends as ``end_ref``."""
    assert_same_state(power_on_ref, fast, "power-on")
    for i, e in enumerate(events):
        if e[0] == "t":
            fast.set_truth(*e[1:])
            continue
        _, tx, nrx, now_us, want = e
        got = fast.transfer(tx, nrx, now_us)
        assert got == want, f"{what}, event {i}: tx {tx.hex()} read {got.hex()} != {want.hex()}"
    assert_same_state(end_ref, fast, f"{what} end")


def driver_on(reference, kind, addr: int, cfg: dict, enable_fast: Callable[[], None] | None):
    """A firmware driver, probed and begun, reading ``reference`` (enable_fast None) or the C++
    chip ``enable_fast`` puts on the bus in its place (the Python chip is then never asked):
    (fw, the reference, driver, bus counters before)."""
    fw = FwSensors()
    ref = fw.buses[0].attach(reference)
    if enable_fast is not None:
        enable_fast()  # answers before the callback
        ref.transfer = None
    stats0 = fw.bus_stats(0)  # (the library's counters run on across FwSensors instances)
    drv = fw.driver(kind, 0, addr, **cfg)
    assert drv.probe() and drv.begin()
    return fw, ref, drv, stats0


def bus_stats_since(fw: FwSensors, stats0: dict) -> dict:
    return {k: v - stats0[k] for k, v in fw.bus_stats(0).items()}
