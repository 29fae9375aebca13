"""The default SITL flight and its figures: take off from the ground, hover at 1 m,
a short arm motion, hover again, with the firmware in the loop (``Sitl``).

Timeline (seconds of simulated time; a shorter run stops wherever it is):

- 0 .. ``arm_at``: on the ground, disarmed: the estimator converges on the camera,
  the ESCs see the minimum pulse (their arming sequence);
- ``arm_at``: COMPONENT_ARM_DISARM over the USB link (the firmware's pre-arm checks);
- then a climb at ``climb_speed`` to ``hover_z``; hover;
- ``arm_move_at`` .. + ``arm_move_s``: joint targets ``arm_pose``, then back to 0.

Errors are measured against the setpoint in the hover phases (from ``settle_s`` after
the climb ends), attitude against the firmware's own attitude setpoint.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from .sitl import Sitl

__all__ = ["FlightPlan", "fly"]


@dataclass
class FlightPlan:
    arm_at: float = 1.0
    hover_z: float = 1.0
    climb_speed: float = 0.5
    settle_s: float = 1.5
    arm_move_at: float = 5.5
    arm_move_s: float = 2.0
    arm_pose: tuple[float, float] = (0.6, 0.5)
    faults: list[tuple[float, str, int]] = field(default_factory=list)  # (t, chip, aerohook.fw.sensors.Fault)
    # whole-vehicle faults (aerohook.sim.sitl_faults: imu_lost, i2c_stuck, camera_lost, ...)
    fault_kinds: list = field(default_factory=list)  # [FaultSpec]
    # False: no scripted arming, setpoints or arm motion; the vehicle waits on the ground
    # for its ground stations' commands (`aerohook sim --idle --gcs ...`)
    scripted: bool = True


# AH_FAILSAFE bits (aerohook.xml) -> the summary's reason names
FAILSAFE_REASONS = {1: "gcs_hold", 2: "gcs_lost", 4: "battery_low", 8: "estimator", 16: "imu_lost",
                    32: "sensor_stuck", 64: "attitude_limit", 128: "camera_lost", 256: "servo_lost",
                    512: "geofence"}
# AH_FAILSAFE_ACTION (aerohook.xml) -> the summary's action names
FAILSAFE_ACTIONS = {0: "none", 1: "hold", 2: "land", 3: "disarm", 4: "level_descent"}


def _angle(qa, qb) -> float:
    """Rotation angle between two quaternions [w, x, y, z] (normalised here) [rad]."""
    aw, ax, ay, az = (float(v) for v in qa)
    bw, bx, by, bz = (float(v) for v in qb)
    na = math.sqrt(aw * aw + ax * ax + ay * ay + az * az)
    nb = math.sqrt(bw * bw + bx * bx + by * by + bz * bz)
    d = abs(aw * bw + ax * bx + ay * by + az * bz) / (na * nb)
    return 2.0 * math.acos(min(1.0, d))


def _tilt_deg(q) -> float:
    """Angle between the body z axis and the world's up [deg] (R[2, 2] of the normalised quaternion)."""
    w, x, y, z = (float(v) for v in q)
    r22 = (w * w - x * x - y * y + z * z) / (w * w + x * x + y * y + z * z)
    return math.degrees(math.acos(max(-1.0, min(1.0, r22))))


def fly(sitl: Sitl, duration: float, plan: FlightPlan | None = None, progress: bool = False,
        realtime: bool | float = False, each_step: Callable[[Sitl], None] | None = None) -> dict:
    """Fly the plan for ``duration`` simulated seconds; returns the summary figures.
    ``realtime``: pace to the wall clock (a number: that many times real time)."""
    plan = plan or FlightPlan()
    speed = float(realtime)
    n = int(round(duration * 1e6 / sitl.cfg.dt_us))
    dt = sitl.cfg.dt_us * 1e-6
    z0 = float(sitl.truth.xi[2])
    x0, y0 = float(sitl.truth.xi[0]), float(sitl.truth.xi[1])
    climb_s = max(0.0, plan.hover_z - z0) / plan.climb_speed
    hover_from = plan.arm_at + climb_s + plan.settle_s
    faults = sorted(plan.faults)
    kinds = sorted(plan.fault_kinds)
    first_fault = kinds[0].t_s if kinds else (faults[0][0] if faults else None)
    touchdown_speed = None
    fs_seen, fs_events = 0, []
    fs_last_reason, fs_last_action = "", 0
    pos_err, att_err, est_pos_err, est_att_err, joint_err = [], [], [], [], []
    max_tilt = 0.0
    armed_at = None
    if plan.scripted:
        sitl.set_setpoint([x0, y0, z0])
    last_z_sp, last_moving = z0, None
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n, unit="ms", desc="sitl", mininterval=0.5, leave=False)
    wall0 = time.perf_counter()
    # the compiled spans fly the script at 1x pace or unpaced; --idle and other paces step here
    if each_step is None and plan.scripted and speed in (0.0, 1.0) and sitl._lockstep.usable():
        from .sitl_flight_spans import fly_spans
        figures = fly_spans(sitl, n, plan, faults, kinds, (x0, y0, z0), hover_from, first_fault, realtime, bar)
        wall = time.perf_counter() - wall0
        if bar is not None:
            bar.close()
        return _summary(sitl, plan, duration, wall, figures)
    for k in range(n):
        t = k * dt
        if faults or kinds:
            from .sitl_faults import apply_due_faults
            apply_due_faults(sitl, t, faults, kinds)
        if plan.scripted and abs(t - plan.arm_at) < 0.5 * dt:
            sitl.arm(True)
        # the firmware holds what it was given: only changes are sent (as a ground station would)
        if plan.scripted and t >= plan.arm_at:
            z_sp = min(plan.hover_z, z0 + plan.climb_speed * (t - plan.arm_at))
            if z_sp != last_z_sp:
                sitl.set_setpoint([x0, y0, z_sp])
                last_z_sp = z_sp
        moving = plan.arm_move_at <= t < plan.arm_move_at + plan.arm_move_s
        if plan.scripted and moving != last_moving:
            sitl.set_joint_target(plan.arm_pose if moving else (0.0, 0.0))
            last_moving = moving
        if each_step is not None:
            each_step(sitl)
        tr = sitl.step()
        if (touchdown_speed is None and first_fault is not None and t >= first_fault
                and (tr.hook_contact or bool(tr.foot_contact.any()))):
            touchdown_speed = float(np.linalg.norm(tr.nu[0:3]))  # speed at the first ground contact
        if realtime:
            lag = (k + 1) * dt / speed - (time.perf_counter() - wall0)
            if lag > 0:
                time.sleep(lag)
        if bar is not None and k % 100 == 99:
            bar.update(100)
        if k % 10 != 9:
            continue  # figures at 100 Hz
        d = sitl.diag_brief()
        if d["armed"] and armed_at is None:
            armed_at = (k + 1) * dt
        max_tilt = max(max_tilt, _tilt_deg(tr.xi[3:7]))
        fs, fs_act = int(d.get("failsafe", 0)), int(d.get("fs_action", 0))
        action_name = FAILSAFE_ACTIONS.get(fs_act, "unknown")
        for bit, reason in FAILSAFE_REASONS.items():
            if fs & bit and not fs_seen & bit:
                fs_events.append({"t_s": round((k + 1) * dt, 3), "reason": reason,
                                  "action": "arm_safe" if bit == 256 else action_name})
                fs_last_reason, fs_last_action = reason, fs_act
        if fs and fs_act != fs_last_action and fs_act != 0 and d["armed"]:
            # the same cause escalating (camera lost: HOLD, then LAND)
            fs_events.append({"t_s": round((k + 1) * dt, 3), "reason": fs_last_reason, "action": action_name})
            fs_last_action = fs_act
        fs_seen = fs
        if (k + 1) * dt >= hover_from and d["armed"]:
            pos_err.append(tr.xi[0:3] - np.array([x0, y0, plan.hover_z]))
            if any(d["q_des"]):  # all zero: no attitude set-point yet (armed on the ground by a station)
                att_err.append(_angle(tr.xi[3:7], d["q_des"]))
            joint_err.append(tr.xi[7:9] - d["joint_ref"])  # tracking of the firmware's arm trajectory
        est_pos_err.append(d["xi"][0:3] - tr.xi[0:3])
        est_att_err.append(_angle(d["xi"][3:7], tr.xi[3:7]))
    if bar is not None:
        bar.close()
    wall = time.perf_counter() - wall0
    figures = {"pos_err": pos_err, "att_err": att_err, "joint_err": joint_err, "est_pos_err": est_pos_err,
               "est_att_err": est_att_err, "max_tilt": max_tilt, "armed_at": armed_at,
               "touchdown_speed": touchdown_speed, "fs_events": fs_events, "hover_from": hover_from}
    return _summary(sitl, plan, duration, wall, figures)


def _summary(sitl: Sitl, plan: FlightPlan, duration: float, wall: float, f: dict) -> dict:
    """The summary figures of a flight from what its loop gathered."""
    pos_err, att_err, joint_err = f["pos_err"], f["att_err"], f["joint_err"]
    est_pos_err, est_att_err = f["est_pos_err"], f["est_att_err"]
    max_tilt, armed_at, touchdown_speed = f["max_tilt"], f["armed_at"], f["touchdown_speed"]
    fs_events, hover_from = f["fs_events"], f["hover_from"]
    d = sitl.diag()

    def rms(a) -> float | None:
        return float(np.sqrt(np.mean(np.square(a)))) if len(a) else None

    def peak(a) -> float | None:
        return float(np.max(np.abs(a))) if len(a) else None

    pe = np.array(pos_err).reshape(-1, 3)
    pe_norm = np.linalg.norm(pe, axis=1) if len(pe) else np.array([])
    ep = np.array(est_pos_err).reshape(-1, 3)
    return {
        "duration_s": duration,
        "wall_s": wall,
        "realtime_factor": duration / wall if wall > 0 else None,
        "seed": sitl.cfg.seed,
        "state_source": sitl.cfg.state_source,
        "armed_at_s": armed_at,
        "hover_from_s": hover_from,
        "hover_samples": int(len(pe)),
        "position_rms_m": rms(pe_norm),
        "position_max_m": peak(pe_norm),
        "position_rms_xyz_m": [rms(pe[:, i]) for i in range(3)] if len(pe) else None,
        "attitude_rms_deg": None if not len(att_err) else math.degrees(rms(att_err)),
        "attitude_max_deg": None if not len(att_err) else math.degrees(peak(att_err)),
        "max_tilt_deg": max_tilt,
        "touchdown_speed_mps": touchdown_speed,
        "disarmed": not d["armed"],
        "failsafes": fs_events,
        "joint_tracking_rms_rad": [rms(np.array(joint_err)[:, i]) for i in range(2)] if len(joint_err) else None,
        "estimator_position_rms_m": rms(np.linalg.norm(ep, axis=1)) if len(ep) else None,
        "estimator_attitude_rms_deg": None if not len(est_att_err) else math.degrees(rms(est_att_err)),
        "final_position_m": sitl.truth.xi[0:3].tolist(),
        "final_joints_rad": sitl.truth.xi[7:9].tolist(),
        "armed": d["armed"],
        "mode": d["mode"],
        "failsafe": d["failsafe"],
        "sensor_failovers": {"imu": d["imu_failovers"], "mag": d["mag_failovers"], "baro": d["baro_failovers"]},
        "active_sources": {"imu": d["imu_source"], "mag": d["mag_source"], "baro": d["baro_source"]},
        "estimator_rejections": d["est_gated"] + d["est_invalid"],
        "estimator_gated": d["est_gated"],
        "estimator_invalid": d["est_invalid"],
        "estimator_faults": d["est_faults"],
        "counters": {name: d[name] for name in ("passes", "imu_samples", "predicts", "predict_rejected",
                                                "control_steps", "control_errors", "mag_updates", "baro_updates",
                                                "camera_updates", "encoder_updates", "late_passes", "dxl_cycles",
                                                "dxl_timeouts")},
    }
