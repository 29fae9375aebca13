"""``sitl_flight.fly`` in compiled spans: the flight plan's setpoint ramp and arm motion go
into the span as events at their steps, the figures come from the per-step samples the
span records (``sitl_lockstep``), and Python runs only at the plan's own edges (arming,
faults) and every ``_SPAN`` steps while a progress bar or real-time pacing needs it
(``_SPAN_UNPACED`` otherwise: each span's edge costs Python time).

The figures are those of the step-by-step loop in ``sitl_flight.fly``: taken at 100 Hz
(after steps 9, 19, ...), the same failsafe-event rules, the same touchdown rule.
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from .sitl_lockstep import EVENT_DTYPE, JOINT_TARGET, SAMPLE_DTYPE, SETPOINT

__all__ = ["fly_spans", "fly_commands"]

_SPAN = 1000  # steps between Python's looks at the flight (progress, real time)
_SPAN_UNPACED = 5000  # the same with nothing to look at


def _plan_events(n: int, dt: float, plan: Any, x0: float, y0: float, z0: float, step0: int) -> np.ndarray:
    """Setpoint and joint-target changes of the plan over steps 0..n-1, as the loop sends
    them (only when they change), numbered from the Sitl's step ``step0``."""
    t = np.arange(n) * dt
    z = np.where(t >= plan.arm_at, np.minimum(plan.hover_z, z0 + plan.climb_speed * (t - plan.arm_at)), np.nan)
    prev = np.concatenate(([z0], z[:-1]))
    # the loop keeps the last z sent: before arming nothing is sent, so compare with the last finite one
    last = prev.copy()
    finite = ~np.isnan(last)
    idx = np.where(finite, np.arange(n), 0)
    np.maximum.accumulate(idx, out=idx)
    last = np.where(np.isnan(last), z0, last)[idx] if n else last
    sp_steps = np.flatnonzero(~np.isnan(z) & (z != last))
    moving = (plan.arm_move_at <= t) & (t < plan.arm_move_at + plan.arm_move_s)
    jt_steps = np.concatenate(([0], np.flatnonzero(moving[1:] != moving[:-1]) + 1)) if n else np.array([], int)
    ev = np.zeros(len(sp_steps) + len(jt_steps), dtype=EVENT_DTYPE)
    a = len(sp_steps)
    ev["step"][:a] = sp_steps + step0
    ev["kind"][:a] = SETPOINT
    ev["v"][:a, 0], ev["v"][:a, 1], ev["v"][:a, 2] = x0, y0, z[sp_steps]
    ev["step"][a:] = jt_steps + step0
    ev["kind"][a:] = JOINT_TARGET
    pose = np.asarray(plan.arm_pose, dtype=np.float64)
    ev["v"][a:, 0:2] = np.where(moving[jt_steps][:, None], pose[None, :], 0.0)
    return ev[np.lexsort((ev["kind"], ev["step"]))]


def _angles(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """Rotation angles between rows of quaternions [w, x, y, z] (sitl_flight._angle)."""
    na = np.sqrt(np.sum(qa * qa, axis=1))
    nb = np.sqrt(np.sum(qb * qb, axis=1))
    d = np.abs(np.sum(qa * qb, axis=1)) / (na * nb)
    return 2.0 * np.arccos(np.minimum(1.0, d))


def _tilts_deg(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
    return np.degrees(np.arccos(np.clip(r22, -1.0, 1.0)))


def fly_spans(sitl: Any, n: int, plan: Any, faults: list, kinds: list, start: tuple[float, float, float],
              hover_from: float, first_fault: float | None, realtime: bool, bar: Any) -> dict:
    from .sitl_flight import FAILSAFE_ACTIONS, FAILSAFE_REASONS
    from .sitl_faults import apply_due_faults

    x0, y0, z0 = start
    dt = sitl.cfg.dt_us * 1e-6
    step0 = sitl._steps
    events = _plan_events(n, dt, plan, x0, y0, z0, step0)
    samples = np.zeros(n, dtype=SAMPLE_DTYPE)
    arm_k = next((k for k in range(max(0, int(plan.arm_at / dt) - 1), min(n, int(plan.arm_at / dt) + 2))
                  if abs(k * dt - plan.arm_at) < 0.5 * dt), None)
    wall0 = time.perf_counter()
    span = _SPAN if realtime or bar is not None else _SPAN_UNPACED
    k = 0
    while k < n:
        t = k * dt
        apply_due_faults(sitl, t, faults, kinds)
        if k == arm_k:
            sitl.arm(True)
        # the next step where Python has something to do
        end = min(n, k + span)
        if arm_k is not None and k < arm_k < end:
            end = arm_k
        for when in ([f[0] for f in faults[:1]] + [s.t_s for s in kinds[:1]]):
            kf = max(k + 1, math.ceil(when / dt - 1e-9))
            while (kf - 1) * dt >= when and kf - 1 > k:
                kf -= 1
            while kf * dt < when:
                kf += 1
            end = min(end, kf)
        if sitl._lockstep.usable():
            sitl.run_steps(end - k, events, samples[k:end])
        else:  # the configuration needs the Python step (a signing ground station, a replaced method)
            _python_steps(sitl, k, end, events, samples)
        if realtime:
            lag = end * dt - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)
        if bar is not None:
            bar.update(end - k)
        k = end
    return _figures(samples, dt, hover_from, first_fault, (x0, y0, plan.hover_z), FAILSAFE_REASONS, FAILSAFE_ACTIONS)


def _python_steps(sitl: Any, k0: int, k1: int, events: np.ndarray, samples: np.ndarray) -> None:
    """Steps k0..k1-1 one Python step at a time, with the same events and samples."""
    base = sitl._steps - k0
    for k in range(k0, k1):
        for e in events[events["step"] == base + k]:
            if e["kind"] == SETPOINT:
                sitl.set_setpoint(e["v"][0:3].tolist(), float(e["v"][3]))
            else:
                sitl.set_joint_target(e["v"][0:2].tolist())
        tr = sitl.step()
        d = sitl.diag_brief()
        s = samples[k]
        s["xi"], s["nu"], s["est_xi"] = tr.xi, tr.nu, d["xi"]
        s["q_des"], s["joint_ref"] = d["q_des"], d["joint_ref"]
        s["armed"], s["failsafe"], s["fs_action"] = d["armed"], d["failsafe"], d["fs_action"]
        s["contact"] = bool(tr.hook_contact or tr.foot_contact.any())
        s["pallet_contact"], s["pallet_carried"] = tr.pallet_contact, tr.pallet_carried
        s["pallet_z"] = tr.pallet_pos_W[2]


def _figures(samples: np.ndarray, dt: float, hover_from: float, first_fault: float | None,
             target: tuple[float, float, float], reasons: dict, actions: dict) -> dict:
    n = len(samples)
    ks = np.arange(9, n, 10)  # the loop's 100 Hz figures
    s = samples[ks]
    t_after = (ks + 1) * dt
    armed = s["armed"] != 0
    armed_at = float(t_after[np.argmax(armed)]) if armed.any() else None
    max_tilt = float(np.max(_tilts_deg(s["xi"][:, 3:7]))) if len(s) else 0.0
    max_tilt = max(0.0, max_tilt)
    # failsafe events: the loop's rules, run over the samples where anything they read changes
    fs_events: list[dict] = []
    fs_seen, fs_last_reason, fs_last_action = 0, "", 0
    key = np.stack([s["failsafe"], s["fs_action"], s["armed"]], axis=1) if len(s) else np.zeros((0, 3), int)
    change = np.flatnonzero(np.any(key[1:] != key[:-1], axis=1)) + 1 if len(s) > 1 else np.array([], int)
    for i in np.concatenate(([0], change)).astype(int) if len(s) else []:
        fs, fs_act, arm = int(s["failsafe"][i]), int(s["fs_action"][i]), bool(s["armed"][i])
        tk = round(float(t_after[i]), 3)
        action_name = actions.get(fs_act, "unknown")
        for bit, reason in reasons.items():
            if fs & bit and not fs_seen & bit:
                fs_events.append({"t_s": tk, "reason": reason, "action": "arm_safe" if bit == 256 else action_name})
                fs_last_reason, fs_last_action = reason, fs_act
        if fs and fs_act != fs_last_action and fs_act != 0 and arm:
            fs_events.append({"t_s": tk, "reason": fs_last_reason, "action": action_name})
            fs_last_action = fs_act
        fs_seen = fs
    hover = (t_after >= hover_from) & armed
    xi_h = s["xi"][hover]
    pos_err = xi_h[:, 0:3] - np.array(target)
    att_err = _angles(xi_h[:, 3:7], s["q_des"][hover])
    joint_err = xi_h[:, 7:9] - s["joint_ref"][hover]
    est_pos_err = s["est_xi"][:, 0:3] - s["xi"][:, 0:3]
    est_att_err = _angles(s["est_xi"][:, 3:7], s["xi"][:, 3:7])
    touchdown = None
    if first_fault is not None:
        t_all = np.arange(n) * dt
        hit = np.flatnonzero((t_all >= first_fault) & (samples["contact"] != 0))
        if len(hit):
            touchdown = float(np.linalg.norm(samples["nu"][hit[0], 0:3]))
    return {"pos_err": pos_err, "att_err": att_err, "joint_err": joint_err, "est_pos_err": est_pos_err,
            "est_att_err": est_att_err, "max_tilt": max_tilt, "armed_at": armed_at, "touchdown_speed": touchdown,
            "fs_events": fs_events, "hover_from": hover_from}


def fly_commands(sitl: Any, n: int, command: Any, first_sp: tuple, arm_k: int | None) -> np.ndarray:
    """n steps flying ``command(k) -> ((position or None, yaw), joints)`` (None: keep the
    last setpoint), sent as a ground station would: only the changes, as events before
    their step; arming before step ``arm_k``. Returns the per-step samples."""
    last_sp, last_joints, rows = first_sp, None, []
    for k in range(n):
        (p, yaw), joints = command(k)
        sp = (last_sp[0] if p is None else p, yaw)
        if sp != last_sp:
            rows.append((k, SETPOINT, (*sp[0], sp[1])))
            last_sp = sp
        if joints != last_joints:
            rows.append((k, JOINT_TARGET, (*joints, 0.0, 0.0)))
            last_joints = joints
    step0 = sitl._steps
    ev = np.zeros(len(rows), dtype=EVENT_DTYPE)
    for i, (k, kind, v) in enumerate(rows):
        ev[i]["step"], ev[i]["kind"], ev[i]["v"] = step0 + k, kind, v
    samples = np.zeros(n, dtype=SAMPLE_DTYPE)
    cut = arm_k if arm_k is not None and 0 <= arm_k < n else n
    sitl.run_steps(cut, ev, samples[:cut])
    if cut < n:
        sitl.arm(True)
        sitl.run_steps(n - cut, ev, samples[cut:])
    return samples
