"""``aerohook bench sitl``: how fast the lockstep SITL runs, and where a 1 ms step goes.

Two kinds of run of the default flight (``sitl_flight.fly``, 1 kHz, estimator in the
loop, no tlog):

- clean runs (nothing instrumented): simulated seconds per wall second, the median
  of ``runs`` flights of ``duration`` s each;
- one instrumented run: the same flight with wall-clock timers wrapped around the
  phases of ``Sitl.step`` (the wrappers cost a little themselves, so its total is
  somewhat above a clean step). The firmware's share is the time inside
  ``ah_app_advance`` minus the device simulators it calls back into (the sim I2C
  callback's bus transfers); the cffi crossings of those callbacks stay in it.
"""
from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import Any, Callable

from .sitl import Sitl, SitlConfig
from .sitl_flight import FlightPlan, fly

__all__ = ["BenchResult", "run", "format_result"]


@dataclass
class BenchResult:
    duration_s: float
    runs: list[float]                      # simulated s per wall s, one per clean run
    median: float
    cpu_median: float                      # simulated s per CPU s of this process (less disturbed by a busy machine)
    steps: int                             # steps of the instrumented run
    us_per_step: dict[str, float] = field(default_factory=dict)   # phase -> wall us per step
    # the reference in the same run: the SITL's own World stepped alone (no firmware, no devices)
    plant_only: dict[str, float] = field(default_factory=dict)    # loop -> simulated s per wall s


class _Timer:
    """Accumulated wall time of the calls of one wrapped callable."""

    def __init__(self) -> None:
        self.total = 0.0

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        clock = time.perf_counter

        def timed(*args: Any, **kw: Any) -> Any:
            t0 = clock()
            try:
                return fn(*args, **kw)
            finally:
                self.total += clock() - t0
        return timed


class _TimedLib:
    """The firmware library with ah_app_advance timed (every other symbol passes through)."""

    def __init__(self, lib: Any, timer: _Timer) -> None:
        self._lib = lib
        self.ah_app_advance = timer.wrap(lib.ah_app_advance)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._lib, name)


def _instrumented(duration: float, seed: int) -> tuple[int, dict[str, float]]:
    sitl = Sitl(SitlConfig(seed=seed))
    t = {k: _Timer() for k in ("step", "advance", "i2c", "chips", "xh430", "esc", "world", "links")}
    sitl.step = t["step"].wrap(sitl.step)  # type: ignore[method-assign]
    sitl.lib = _TimedLib(sitl.lib, t["advance"])
    sitl.bus.transfer = t["i2c"].wrap(sitl.bus.transfer)  # type: ignore[method-assign]
    sitl._set_chips = t["chips"].wrap(sitl._set_chips)  # type: ignore[method-assign]
    if sitl._exchange_raw is not None:  # the C++ chain: one call per step does all of the exchange
        sitl._exchange_raw = t["xh430"].wrap(sitl._exchange_raw)
    else:
        sitl.servos.transmit = t["xh430"].wrap(sitl.servos.transmit)  # type: ignore[method-assign]
    sitl.world.step = t["world"].wrap(sitl.world.step)  # type: ignore[method-assign]
    if sitl._fast_esc is not None:  # the C++ decoders: one call per step
        sitl._fast_esc.step = t["esc"].wrap(sitl._fast_esc.step)  # type: ignore[method-assign]
    else:
        for esc in sitl.escs:
            esc.pulse = t["esc"].wrap(esc.pulse)  # type: ignore[method-assign]
    for name in ("_camera", "_gcs", "_drain_links"):
        setattr(sitl, name, t["links"].wrap(getattr(sitl, name)))
    wall0 = time.perf_counter()
    fly(sitl, duration, FlightPlan())
    wall = time.perf_counter() - wall0
    n = sitl._steps
    us = {k: v.total / n * 1e6 for k, v in t.items()}
    devices = us["chips"] + us["i2c"] + us["xh430"] + us["esc"]
    out = {
        "world (ah_world_step + Truth)": us["world"],
        "firmware pass (C, with the I2C callback crossings)": us["advance"] - us["i2c"],
        "device simulators": devices,
        "  chips <- truth (noise, set_truth)": us["chips"],
        # with the fast chips and barometers (C++) nothing answers here: their time is in the pass
        "  I2C register files (Python bus transfers)": us["i2c"],
        "  XH430 chain (Protocol 2.0)": us["xh430"],
        "  ESC pulse decoders": us["esc"],
        "MAVLink links (camera, GCS, drain)": us["links"],
    }
    out["rest of Sitl.step (glue)"] = us["step"] - sum(out[k] for k in (
        "world (ah_world_step + Truth)", "firmware pass (C, with the I2C callback crossings)", "device simulators",
        "MAVLink links (camera, GCS, drain)"))
    out["flight plan loop (setpoints, diag, figures)"] = wall / n * 1e6 - us["step"]
    out["total per step (instrumented)"] = wall / n * 1e6
    return n, out


def _plant_only(duration: float, seed: int, runs: int) -> dict[str, float]:
    """Simulated s per wall s of the SITL's World alone, median of ``runs``: stepped
    1 ms at a time from Python (what Sitl.step calls) and as one C loop
    (ah_world_run over all steps, the bare plant). The World starts where the SITL's
    does (on the ground, its pallet placed) with the rotors at the hover command."""
    import numpy as np

    n = int(round(duration * 1e3))
    throttle, current = np.full(4, 50.0), np.zeros(2)
    rates: dict[str, list[float]] = {}

    def timed(name: str, body: Callable[[Any], None]) -> None:
        w = Sitl(SitlConfig(seed=seed)).world
        t0, c0 = time.perf_counter(), time.process_time()
        body(w)
        rates.setdefault(name, []).append(duration / (time.perf_counter() - t0))
        rates.setdefault(name + " [per CPU s]", []).append(duration / max(time.process_time() - c0, 1e-9))

    def python_loop(w: Any) -> None:
        for _k in range(n):
            w.step(1e-3, throttle, current, battery_v=16.0)

    for _ in range(runs):
        timed("plant, one Python World.step per 1 ms", python_loop)
        timed("bare plant, one C loop (ah_world_run)", lambda w: w.step(1e-3, throttle, current, n=n, battery_v=16.0))
    return {k: statistics.median(v) for k, v in rates.items()}


def run(duration: float = 10.0, runs: int = 3, seed: int = 0, breakdown: bool = True) -> BenchResult:
    rates, cpu = [], []
    for _ in range(runs):
        sitl = Sitl(SitlConfig(seed=seed))
        c0 = time.process_time()
        s = fly(sitl, duration, FlightPlan())
        cpu.append(duration / max(time.process_time() - c0, 1e-9))
        rates.append(float(s["realtime_factor"]))
    steps, us = _instrumented(duration, seed) if breakdown else (0, {})
    plant = _plant_only(duration, seed, runs)
    return BenchResult(duration, rates, statistics.median(rates), statistics.median(cpu), steps, us, plant)


def format_result(r: BenchResult) -> str:
    lines = [f"lockstep SITL at 1 kHz: {r.median:.2f} simulated s per wall s "
             f"(median of {len(r.runs)} runs of {r.duration_s:g} s: " + ", ".join(f"{v:.2f}" for v in r.runs) + ")",
             f"  = {1e3 / r.median:.1f} us of wall time per 1 ms step; {r.cpu_median:.2f} simulated s per CPU s "
             "of this process (the machine's other load left out)"]
    for k, v in r.plant_only.items():
        if k.endswith("[per CPU s]"):
            continue
        cpu = r.plant_only[k + " [per CPU s]"]
        lines.append(f"  reference, {k:<40s} {v:8.1f} sim s per wall s ({1e3 / v:6.1f} us per step; "
                     f"{cpu:8.1f} per CPU s): the SITL step costs {v / r.median:5.1f}x it")
    if r.us_per_step:
        lines.append(f"per-step cost, one instrumented run ({r.steps} steps; timers add their own overhead):")
        for k, v in r.us_per_step.items():
            lines.append(f"  {k:<52s} {v:8.1f} us")
    return "\n".join(lines)
