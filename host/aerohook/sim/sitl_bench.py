"""``aerohook bench sitl``: how fast the lockstep SITL runs, and where a 1 ms step goes.

Runs of the default flight (``sitl_flight.fly``, 1 kHz, estimator in the loop, no tlog),
all in one process, one after the other:

- one warm-up flight, not counted (the first flight of a process pays one-time work:
  cffi type caches, the MAVLink dialect, cold caches);
- ``runs`` (at least 5) clean flights of ``duration`` s in compiled spans
  (``sitl_lockstep``), each paired with a bare-plant run in the same moment: the SITL's
  own World stepped alone as one C loop (ah_world_run, started where the SITL's starts),
  flight then plant, plant then flight, alternating. The host's vCPU speed can swing
  1.8x from one minute to the next; both halves of a pair see the same speed, so their
  ratio (the SITL step's cost in bare-plant steps) is a machine-independent figure. The
  real-time factor (simulated s per wall s) and the CPU-time factor (per CPU s of this
  process) are reported as medians too;
- the same flight with one Python ``Sitl.step`` per 1 ms (the stepping of before, kept
  for the configurations the compiled stepper does not cover): the same-run reference
  of what compiling the loop gained; and the World stepped once per 1 ms from Python;
- one timed run: the compiled span's own wall-clock timers around each phase of a step
  (firmware passes, the I2C register models they read, the other device models, the
  links, the world step, the per-step sample) and the sensor noise drawn between spans
  (numpy); what is left of the wall time is Python around the spans (flight plan,
  figures, delivery of the link bytes).

Nothing here gates on time: the figures are printed, never compared with a limit.
"""
from __future__ import annotations

import os
import statistics
import time
from dataclasses import asdict, dataclass, field

from .sitl import Sitl, SitlConfig
from .sitl_flight import FlightPlan, fly

__all__ = ["BenchResult", "run", "format_result", "as_json", "MIN_RUNS"]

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
    warmup_s: float = 0.0                  # the uncounted first flight [simulated s]
    cpu_runs: list[float] = field(default_factory=list)          # simulated s per CPU s, per clean run
    plant_runs: list[float] = field(default_factory=list)        # bare plant (C loop), sim s per wall s, per pair
    pair_ratios: list[float] = field(default_factory=list)       # SITL step / bare-plant step, per pair (wall)
    pair_ratio_median: float = 0.0


MIN_RUNS = 5  # timed runs at least: the median of fewer moves with the host's speed


def _flight(duration: float, seed: int, compiled: bool = True, timing: bool = False) -> tuple[Sitl, dict, float]:
    sitl = Sitl(SitlConfig(seed=seed))
    sitl.force_python = not compiled
    sitl._lockstep.span.timing = int(timing)
    sitl._lockstep.timing = timing
    c0 = time.process_time()
    s = fly(sitl, duration, FlightPlan())
    return sitl, s, duration / max(time.process_time() - c0, 1e-9)


_NOISE = "sensor noise drawn between spans (numpy)"
_GLUE = "Python between spans (plan, figures, link delivery)"


def _timed(duration: float, seed: int) -> tuple[int, dict[str, float], dict[str, float]]:
    sitl, s, _ = _flight(duration, seed, timing=True)
    n = sitl._steps
    sp = sitl._lockstep.span
    us = {name: sp.phase_ns[i] / n * 1e-3 for i, name in enumerate(_PHASES)}
    us[_NOISE] = sitl._lockstep.noise_ns / n * 1e-3
    total = s["wall_s"] / n * 1e6
    inside = sum(us.values())
    us[_GLUE] = total - inside
    us["total per step (timed run)"] = total
    groups = {"firmware": us[_PHASES[2]],
              "devices": us[_PHASES[0]] + us[_PHASES[3]] + us[_PHASES[4]] + us[_PHASES[6]] + us[_NOISE],
              "plant": us[_PHASES[7]],
              "links": us[_PHASES[1]] + us[_PHASES[5]],
              "logging (samples)": us[_PHASES[8]],
              "glue (Python)": total - inside}
    return n, us, groups


_BARE = "bare plant, one C loop (ah_world_run)"
_PY_PLANT = "plant, one Python World.step per 1 ms"
_HOVER = 50.0  # the rotors' command of the bare plant [%]


def _bare_plant(duration: float, seed: int) -> tuple[float, float]:
    """Simulated s per wall s and per CPU s of the SITL's World alone as one C loop
    (ah_world_run over all steps): the World starts where the SITL's does (on the ground,
    its pallet placed), the rotors at the hover command."""
    import numpy as np

    w = Sitl(SitlConfig(seed=seed)).world
    n = int(round(duration * 1e3))
    t0, c0 = time.perf_counter(), time.process_time()
    w.step(1e-3, np.full(4, _HOVER), np.zeros(2), n=n, battery_v=16.0)
    return duration / (time.perf_counter() - t0), duration / max(time.process_time() - c0, 1e-9)


def _python_plant(duration: float, seed: int) -> tuple[float, float]:
    """The same World stepped 1 ms at a time from Python: (per wall s, per CPU s)."""
    import numpy as np

    w = Sitl(SitlConfig(seed=seed)).world
    throttle, current = np.full(4, _HOVER), np.zeros(2)
    t0, c0 = time.perf_counter(), time.process_time()
    for _k in range(int(round(duration * 1e3))):
        w.step(1e-3, throttle, current, battery_v=16.0)
    return duration / (time.perf_counter() - t0), duration / max(time.process_time() - c0, 1e-9)


def _pairs(duration: float, seed: int, runs: int) -> tuple[list[float], list[float], list[tuple[float, float]]]:
    """``runs`` clean flights, each next to a bare-plant run (alternating which goes
    first): flight sim s per wall s, per CPU s, and the bare plant's (wall, CPU), per pair."""
    rates, cpu, plant = [], [], []
    for i in range(runs):
        if i % 2:
            plant.append(_bare_plant(duration, seed))
        _, s, c = _flight(duration, seed)
        rates.append(float(s["realtime_factor"]))
        cpu.append(c)
        if not i % 2:
            plant.append(_bare_plant(duration, seed))
    return rates, cpu, plant


def run(duration: float = 10.0, runs: int = MIN_RUNS, seed: int = 0, breakdown: bool = True,
        warmup: float | None = None) -> BenchResult:
    """The bench (see the module text). ``warmup``: the uncounted first flight's length
    (default: ``duration`` up to 2 s)."""
    load = list(os.getloadavg())
    warm = min(duration, 2.0) if warmup is None else warmup
    if warm > 0:
        _flight(warm, seed)
        _bare_plant(warm, seed)
    rates, cpu, plant = _pairs(duration, seed, runs)
    ratios = [p[0] / r for p, r in zip(plant, rates)]
    # the stepping of before, in the same run (shorter: it is several times slower)
    py_s = max(1.0, duration / 4) if duration >= 1.0 else duration
    _, s, c = _flight(py_s, seed, compiled=False)
    python_step = {"duration_s": py_s, "wall": float(s["realtime_factor"]), "cpu": c}
    steps, us, groups = _timed(duration, seed) if breakdown else (0, {}, {})
    py_wall, py_cpu = _python_plant(py_s, seed)
    plant_only = {_PY_PLANT: py_wall, _PY_PLANT + " [per CPU s]": py_cpu,
                  _BARE: statistics.median(p[0] for p in plant), _BARE + " [per CPU s]": statistics.median(p[1] for p in plant)}
    load += list(os.getloadavg())
    return BenchResult(duration, rates, statistics.median(rates), statistics.median(cpu), python_step, steps, us,
                       groups, plant_only, load, warm, cpu, [p[0] for p in plant], ratios, statistics.median(ratios))


def as_json(r: BenchResult) -> dict:
    return asdict(r)


def format_result(r: BenchResult) -> str:
    la = r.load_average
    lines = [f"lockstep SITL at 1 kHz, compiled spans: {r.median:.2f} simulated s per wall s "
             f"(median of {len(r.runs)} runs of {r.duration_s:g} s: " + ", ".join(f"{v:.2f}" for v in r.runs) + ")",
             f"  = {1e3 / r.median:.1f} us of wall time per 1 ms step; {r.cpu_median:.2f} simulated s per CPU s "
             "of this process (the machine's other load left out)",
             f"  machine load average {la[0]:.2f} at the start, {la[3]:.2f} at the end" if len(la) >= 4 else ""]
    if r.pair_ratios:
        lines += [f"  after one warm-up flight of {r.warmup_s:g} s, not counted; each run paired with a bare-plant "
                  "run (one C loop) in the same moment:",
                  f"  SITL step = {r.pair_ratio_median:.2f} bare-plant steps (median; per pair: "
                  + ", ".join(f"{v:.2f}" for v in r.pair_ratios) + f"), next to the real-time factor's median "
                  f"{r.median:.2f}x: the ratio leaves the host's speed out",
                  f"  CPU-time factor: {r.cpu_median:.2f} simulated s per CPU s (median; per run: "
                  + ", ".join(f"{v:.2f}" for v in r.cpu_runs) + ")"]
    if r.python_step:
        p = r.python_step
        lines.append(f"  reference, one Python Sitl.step per 1 ms ({p['duration_s']:g} s): {p['wall']:.2f} sim s per "
                     f"wall s, {p['cpu']:.2f} per CPU s: the compiled spans run {r.median / p['wall']:.1f}x "
                     f"(wall), {r.cpu_median / p['cpu']:.1f}x (CPU) faster")
    for k, v in r.plant_only.items():
        if k.endswith("[per CPU s]"):
            continue
        cpu = r.plant_only[k + " [per CPU s]"]
        what = " (median of the pairs)" if k == _BARE and r.pair_ratios else ""
        lines.append(f"  reference, {k + what:<40s} {v:8.1f} sim s per wall s ({1e3 / v:6.1f} us per step; "
                     f"{cpu:8.1f} per CPU s): the SITL step costs {v / r.median:5.1f}x it")
    if r.us_per_step:
        lines.append(f"per-step cost, one timed run ({r.steps} steps; wall clock, the timers cost a little):")
        for k, v in r.us_per_step.items():
            lines.append(f"  {k:<52s} {v:8.2f} us")
        lines.append("by kind: " + ", ".join(f"{k} {v:.2f} us" for k, v in r.groups.items()))
    return "\n".join(x for x in lines if x)
