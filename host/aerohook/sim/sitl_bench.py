"""``aerohook bench sitl``: how fast the lockstep SITL runs, and where a 1 ms step goes.

Runs of the default flight (``sitl_flight.fly``, 1 kHz, estimator in the loop, no tlog),
all in one process, one after the other:

- clean runs in compiled spans (``sitl_lockstep``): simulated seconds per wall second,
  the median of ``runs`` flights of ``duration`` s, and per CPU second of this process
  (less disturbed by other load on the machine);
- the same flight with one Python ``Sitl.step`` per 1 ms (the stepping of before, kept
  for the configurations the compiled stepper does not cover): the same-run reference
  of what compiling the loop gained;
- one timed run: the compiled span's own wall-clock timers around each phase of a step
  (firmware passes, the I2C register models they read, the other device models, the
  links, the world step, the per-step sample); what is left of the wall time is Python
  around the spans (flight plan, figures, delivery of the link bytes);
- the bare plant: the SITL's World stepped alone, 1 ms at a time from Python and as one C
  loop (ah_world_run), started where the SITL's starts.
"""
from __future__ import annotations

import os
import statistics
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable

from .sitl import Sitl, SitlConfig
from .sitl_flight import FlightPlan, fly

__all__ = ["BenchResult", "run", "format_result", "as_json"]

_PHASES = ("sensor models <- truth (noise)", "links in (camera frame, GCS heartbeat)",
           "firmware passes (FlightApp)", "I2C register models (inside the passes)", "XH430 chain exchange",
           "links out (bytes taken)", "ESC decoders, servo currents", "world (ah_world_step)",
           "per-step sample (diag, truth)")


@dataclass
class BenchResult:
    duration_s: float
    runs: list[float]                      # simulated s per wall s, one per clean compiled run
    median: float
    cpu_median: float                      # simulated s per CPU s of this process
    python_step: dict[str, float] = field(default_factory=dict)  # the per-step Python loop: wall, cpu
    steps: int = 0                         # steps of the timed run
    us_per_step: dict[str, float] = field(default_factory=dict)  # phase -> wall us per step
    groups: dict[str, float] = field(default_factory=dict)       # firmware / devices / plant / links / glue
    plant_only: dict[str, float] = field(default_factory=dict)   # loop -> simulated s per wall s
    load_average: list[float] = field(default_factory=list)      # 1, 5, 15 min at the start and the end


def _flight(duration: float, seed: int, compiled: bool = True, timing: bool = False) -> tuple[Sitl, dict, float]:
    sitl = Sitl(SitlConfig(seed=seed))
    sitl.force_python = not compiled
    sitl._lockstep.span.timing = int(timing)
    c0 = time.process_time()
    s = fly(sitl, duration, FlightPlan())
    return sitl, s, duration / max(time.process_time() - c0, 1e-9)


def _timed(duration: float, seed: int) -> tuple[int, dict[str, float], dict[str, float]]:
    sitl, s, _ = _flight(duration, seed, timing=True)
    n = sitl._steps
    sp = sitl._lockstep.span
    us = {name: sp.phase_ns[i] / n * 1e-3 for i, name in enumerate(_PHASES)}
    total = s["wall_s"] / n * 1e6
    inside = sum(us.values())
    us["Python between spans (plan, figures, link delivery)"] = total - inside
    us["total per step (timed run)"] = total
    groups = {"firmware": us[_PHASES[2]],
              "devices": us[_PHASES[0]] + us[_PHASES[3]] + us[_PHASES[4]] + us[_PHASES[6]],
              "plant": us[_PHASES[7]],
              "links": us[_PHASES[1]] + us[_PHASES[5]],
              "logging (samples)": us[_PHASES[8]],
              "glue (Python)": total - inside}
    return n, us, groups


def _plant_only(duration: float, seed: int, runs: int) -> dict[str, float]:
    """Simulated s per wall s of the SITL's World alone, median of ``runs``: stepped
    1 ms at a time from Python and as one C loop (ah_world_run over all steps, the bare
    plant). The World starts where the SITL's does (on the ground, its pallet placed)
    with the rotors at the hover command."""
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
    load = list(os.getloadavg())
    rates, cpu = [], []
    for _ in range(runs):
        _, s, c = _flight(duration, seed)
        cpu.append(c)
        rates.append(float(s["realtime_factor"]))
    # the stepping of before, in the same run (shorter: it is several times slower)
    py_s = max(1.0, duration / 4)
    _, s, c = _flight(py_s, seed, compiled=False)
    python_step = {"duration_s": py_s, "wall": float(s["realtime_factor"]), "cpu": c}
    steps, us, groups = _timed(duration, seed) if breakdown else (0, {}, {})
    plant = _plant_only(duration, seed, runs)
    load += list(os.getloadavg())
    return BenchResult(duration, rates, statistics.median(rates), statistics.median(cpu), python_step, steps, us,
                       groups, plant, load)


def as_json(r: BenchResult) -> dict:
    return asdict(r)


def format_result(r: BenchResult) -> str:
    la = r.load_average
    lines = [f"lockstep SITL at 1 kHz, compiled spans: {r.median:.2f} simulated s per wall s "
             f"(median of {len(r.runs)} runs of {r.duration_s:g} s: " + ", ".join(f"{v:.2f}" for v in r.runs) + ")",
             f"  = {1e3 / r.median:.1f} us of wall time per 1 ms step; {r.cpu_median:.2f} simulated s per CPU s "
             "of this process (the machine's other load left out)",
             f"  machine load average {la[0]:.2f} at the start, {la[3]:.2f} at the end" if len(la) >= 4 else ""]
    if r.python_step:
        p = r.python_step
        lines.append(f"  reference, one Python Sitl.step per 1 ms ({p['duration_s']:g} s): {p['wall']:.2f} sim s per "
                     f"wall s, {p['cpu']:.2f} per CPU s: the compiled spans run {r.median / p['wall']:.1f}x "
                     f"(wall), {r.cpu_median / p['cpu']:.1f}x (CPU) faster")
    for k, v in r.plant_only.items():
        if k.endswith("[per CPU s]"):
            continue
        cpu = r.plant_only[k + " [per CPU s]"]
        lines.append(f"  reference, {k:<40s} {v:8.1f} sim s per wall s ({1e3 / v:6.1f} us per step; "
                     f"{cpu:8.1f} per CPU s): the SITL step costs {v / r.median:5.1f}x it")
    if r.us_per_step:
        lines.append(f"per-step cost, one timed run ({r.steps} steps; wall clock, the timers cost a little):")
        for k, v in r.us_per_step.items():
            lines.append(f"  {k:<52s} {v:8.2f} us")
        lines.append("by kind: " + ", ".join(f"{k} {v:.2f} us" for k, v in r.groups.items()))
    return "\n".join(x for x in lines if x)
