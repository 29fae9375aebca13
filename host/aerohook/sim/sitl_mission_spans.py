"""``sitl_mission.fly_mission`` in compiled spans: the ground station's uplink (upload,
arm, start) goes in between spans at its step, the firmware's downlink reaches the
ground station after each span with its steps' times (``sitl_lockstep``), and the
figures come from the per-step samples.

The figures are those of the step-by-step loop: pallet-body touches on every step,
tilt, touchdown speed and carried height at 100 Hz (after steps 9, 19, ...), "done" at
the step whose downlink reported it, and the same last step (``linger_s`` after done:
a span is never longer than that, so it cannot run past it). An abort in a phase and the
perturbations' hooks (``sim.perturb``) act at span edges, at the steps the loop acts.
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from .sitl_lockstep import SAMPLE_DTYPE

__all__ = ["fly_spans", "step_at", "Hook"]

_SPAN = 1000  # steps per run_steps call at most
_FEET_BITS, _HOOK_BIT = 15, 16  # ah_world_truth_t.pallet_contact: feet bits 0-3, AH_WORLD_PALLET_CONTACT_HOOK


def step_at(t_s: float, dt: float) -> int:
    """The first step k whose time k * dt is at or after t_s (the loop's ``t >= t_s``)."""
    k = max(0, math.ceil(t_s / dt - 1e-9))
    while k > 0 and (k - 1) * dt >= t_s:
        k -= 1
    while k * dt < t_s:
        k += 1
    return k


class Hook:
    """An ``on_step(t, sitl, gs)`` hook that acts only at known steps, so the mission still
    flies in compiled spans: ``fn`` runs at the steps of the times ``at_s`` [s of mission
    time], at the steps whose Sitl time is a multiple of ``period_us``, and, with
    ``watch_downlink``, after every step that may have brought the ground station a
    STATUSTEXT (a hook that waits for a mission phase). Between those the loop would call
    it to no effect, so ``fn`` must act only there (it may be called at other edges too)."""

    def __init__(self, fn: Callable[[float, Any, Any], None], at_s: tuple[float, ...] = (), period_us: int = 0,
                 watch_downlink: bool = False) -> None:
        self.fn, self.at_s, self.period_us, self.watch_downlink = fn, tuple(at_s), int(period_us), watch_downlink

    def __call__(self, t: float, sitl: Any, gs: Any) -> None:
        self.fn(t, sitl, gs)

    def due_step(self, k: int, sitl: Any) -> int | None:
        dt_us = sitl.cfg.dt_us
        due = [j for j in (step_at(t, dt_us * 1e-6) for t in self.at_s) if j > k]
        if self.period_us > 0:
            nxt = (sitl.t_us // self.period_us + 1) * self.period_us
            due.append(k + max(1, -(-(nxt - sitl.t_us) // dt_us)))
        return min(due) if due else None


def fly_spans(sitl: Any, gs: Any, events: list[tuple[float, str]], n_max: int, linger_s: float,
              act: Callable[[str], None], tilt: Callable[[Any], float], abort: Callable[[], None] | None = None,
              abort_in: str | None = None, abort_after_s: float = 0.0, on_step: Any = None) -> dict[str, Any]:
    """Steps 0.. of the mission (``events``: (time, what) sorted, ``act(what)`` sends it);
    returns the loop's counters and its last step ``k``.

    ``abort()`` is sent ``abort_after_s`` into the phase ``abort_in`` as the ground station
    sees it: the spans end after every step that may have brought a STATUSTEXT, so a new
    phase is seen at the step the loop sees it. ``on_step(t, sitl, gs)`` runs at the steps
    its ``due_step(k, sitl)`` names (the next step it has something to do at, or None) and,
    with its ``watch_downlink``, at every span edge, the spans ending after each STATUSTEXT."""
    dt = sitl.cfg.dt_us * 1e-6
    t0_us = sitl.t_us
    span = max(1, min(_SPAN, int(linger_s / dt)))
    pending = [(step_at(t, dt), what) for t, what in events]
    out = {"max_tilt": 0.0, "max_touch": 0.0, "carried_z": -math.inf, "pallet_strikes": 0, "hook_touches": 0,
           "done_at": None, "k": 0, "abort_sent_at": None, "pallet_carried_at_abort": False, "vehicle_at_abort": None}
    pallet_was = 0
    n_phases = len(gs.phases)
    stop = None  # the loop's last step, once "done" is known
    last_phase, phase_t0 = "idle", 0.0
    hook_k = 0 if on_step is not None else None
    watch = bool(getattr(on_step, "watch_downlink", False))
    lockstep = sitl._lockstep
    lockstep.stop_on_text = abort_in is not None or watch
    # a pallet camera among the hooks makes its frames inside the spans (the spans then need
    # not end at its ~30 Hz frames)
    if hasattr(on_step, "attach_to") and lockstep.usable():
        on_step.attach_to(lockstep)
    k = 0
    try:
        while k < n_max:
            if lockstep.pallet is not None and not lockstep.usable():  # the Python step from here on
                lockstep.detach_pallet()
                hook_k = k
            t = k * dt
            while pending and pending[0][0] <= k:
                act(pending.pop(0)[1])
            end = min(n_max, k + span, pending[0][0] if pending else n_max)
            if abort_in is not None and out["abort_sent_at"] is None:  # the loop's abort rule
                if gs.phase != last_phase:
                    last_phase, phase_t0 = gs.phase, t
                if last_phase == abort_in:
                    ka = k
                    while ka * dt - phase_t0 < abort_after_s:
                        ka += 1
                    if ka == k:
                        abort()
                        out["abort_sent_at"] = t
                        out["pallet_carried_at_abort"] = bool(sitl.truth.pallet_carried)
                        out["vehicle_at_abort"] = sitl.truth.xi[0:3].copy()
                        lockstep.stop_on_text = watch
                    else:
                        end = min(end, ka)
            if on_step is not None and (watch or (hook_k is not None and hook_k <= k)):
                on_step(t, sitl, gs)
                hook_k = on_step.due_step(k, sitl)
            if hook_k is not None:
                end = min(end, hook_k)
            if stop is not None:
                end = min(end, stop + 1)
            samples = np.zeros(end - k, dtype=SAMPLE_DTYPE)
            end = k + sitl.run_steps(end - k, None, samples)
            samples = samples[:end - k]
            pc = samples["pallet_contact"]
            prev = np.concatenate(([pallet_was], pc[:-1]))
            out["pallet_strikes"] += int(np.count_nonzero((pc & _FEET_BITS != 0) & (prev & _FEET_BITS == 0)))
            out["hook_touches"] += int(np.count_nonzero((pc & _HOOK_BIT != 0) & (prev & _HOOK_BIT == 0)))
            pallet_was = int(pc[-1])
            _hundred_hz_figures(out, samples[np.flatnonzero((np.arange(k, end) % 10) == 9)], tilt)
            if out["done_at"] is None:
                kd = _done_step(gs.phases[n_phases:], t0_us, sitl.cfg.dt_us)
                if kd is not None:
                    out["done_at"] = kd * dt
                    stop = kd
                    while stop < n_max - 1 and not stop * dt - out["done_at"] >= linger_s:
                        stop += 1
                    if stop < end - 1:
                        raise RuntimeError("a mission span ran past the linger time")
            n_phases = len(gs.phases)
            k = end
            if stop is not None and k > stop:
                break
    finally:
        lockstep.stop_on_text = False
        lockstep.detach_pallet()
    out["k"] = k - 1
    return out


def _running_max(m: float, values: np.ndarray) -> float:
    """``m = max(m, v)`` over ``values`` in order, as the loop takes it: only the values equal
    to the largest can change m (the first of them wins a tie, so a signed zero stays)."""
    if len(values):
        for v in values[values == values.max()]:
            m = max(m, float(v))
    return m


def _hundred_hz_figures(out: dict[str, Any], s: np.ndarray, tilt: Callable[[Any], float]) -> None:
    """The loop's figures of its 100 Hz samples: the largest tilt, touchdown speed and carried
    height. The tilt is a non-increasing function of R[2, 2] (the body z axis's up component),
    so the largest is ``tilt`` of the sample with the smallest R[2, 2], computed here with the
    loop's expression (elementwise, the same floating-point result)."""
    if not len(s):
        return
    q = s["xi"][:, 3:7]
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
    touch = -s["nu"][:, 2][s["contact"] != 0]
    carried = s["pallet_z"][s["pallet_carried"] != 0]
    if np.isnan(r22).any() or np.isnan(touch).any() or np.isnan(carried).any():
        for row in s:  # NaN breaks the shortcuts' order: the loop itself
            out["max_tilt"] = max(out["max_tilt"], tilt(row["xi"][3:7]))
            if row["contact"]:
                out["max_touch"] = max(out["max_touch"], -float(row["nu"][2]))
            if row["pallet_carried"]:
                out["carried_z"] = max(out["carried_z"], float(row["pallet_z"]))
        return
    out["max_tilt"] = max(out["max_tilt"], tilt(q[int(np.argmin(r22))]))
    out["max_touch"] = _running_max(out["max_touch"], touch)
    out["carried_z"] = _running_max(out["carried_z"], carried)


def _done_step(new_phases: list[tuple[float, str]], t0_us: int, dt_us: int) -> int | None:
    """The first step after which the ground station's latest phase is "done", of the
    phases it decoded in the last span (each at its step's start time)."""
    last: dict[int, str] = {}
    for t, name in new_phases:
        last[int(round((t * 1e6 - t0_us) / dt_us))] = name
    for k in sorted(last):
        if last[k] == "done":
            return k
    return None
