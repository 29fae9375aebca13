"""Replay of a recorded flight (tlog) through the estimator, and its plot: the
library behind ``aerohook estimate`` (see that command for the message list).
NED/FRD messages are converted to ENU/FLU here, at the boundary.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

_TYPES = ["HIGHRES_IMU", "VISION_POSITION_ESTIMATE", "AH_JOINT_STATE", "SCALED_PRESSURE"]
_FRD = np.array([1.0, -1.0, -1.0])  # FRD <-> FLU
# start-up uncertainty of a replay: only the pose is known (from the first camera
# fix); joints, velocity and biases are what the first measurements say
_P0_SIGMA = np.r_[[0.1] * 3, [0.1] * 3, [1.0] * 3, [np.pi] * 2, [3.0] * 2, [0.3] * 3, [0.02] * 3]


def _pressure_altitude(hpa: float) -> float:
    """International standard atmosphere altitude [m] of an absolute pressure."""
    return 44330.0 * (1.0 - (hpa / 1013.25) ** 0.190284)


def replay(log: str | Path, gating: bool = True, use_baro: bool = True, use_mag: bool = True) -> dict[str, Any]:
    """Runs the estimator over the log; returns time series and counts."""
    from . import frames, rotation
    from .mavlink import tlog
    from .estimator import Estimator

    est: Estimator | None = None
    # start from the first camera fix when the log has one (a filter started at the
    # origin would see the first frames as outliers); else at the first IMU sample
    has_vision = any(True for _ in tlog.read_messages(log, ["VISION_POSITION_ESTIMATE"]))
    last_us: int | None = None
    series: dict[str, list] = {k: [] for k in ("t", "p", "q", "theta", "cam_t", "cam_p", "cam_q", "enc_t", "enc_theta")}
    counts = {k: 0 for k in _TYPES}
    t0: float | None = None
    for msg in tlog.read_messages(log, _TYPES):
        kind = msg.get_type()
        counts[kind] += 1
        stamp = getattr(msg, "time_usec", None) or getattr(msg, "usec", None)
        if t0 is None and stamp:
            t0 = stamp * 1e-6
        if kind == "VISION_POSITION_ESTIMATE" and est is None:
            p = frames.ned_to_enu([msg.x, msg.y, msg.z])
            q = frames.quat_ned_frd_to_enu_flu(rotation.from_euler([msg.roll, msg.pitch, msg.yaw]))
            x0 = np.zeros(19)
            x0[3:6] = p
            est = Estimator(gating=gating, q0=q, x0=x0, P0=_P0_SIGMA ** 2)
        if kind == "HIGHRES_IMU":
            if est is None and has_vision:
                continue
            gyro = _FRD * np.array([msg.xgyro, msg.ygyro, msg.zgyro])
            accel = _FRD * np.array([msg.xacc, msg.yacc, msg.zacc])
            if est is None:
                est = Estimator(gating=gating, P0=_P0_SIGMA ** 2)
            if last_us is not None and msg.time_usec > last_us:
                est.predict(gyro, accel, (msg.time_usec - last_us) * 1e-6)
            last_us = msg.time_usec
            t = msg.time_usec * 1e-6
            if use_mag and (msg.fields_updated & 0x1C0 or msg.fields_updated == 0):
                m = _FRD * np.array([msg.xmag, msg.ymag, msg.zmag])
                if np.linalg.norm(m) > 0:
                    est.update_mag(m)
            s = est.state
            series["t"].append(t - (t0 or t))
            series["p"].append(s["p"])
            series["q"].append(s["q"])
            series["theta"].append(s["theta"])
        elif est is None:
            continue
        elif kind == "VISION_POSITION_ESTIMATE":
            p = frames.ned_to_enu([msg.x, msg.y, msg.z])
            q = frames.quat_ned_frd_to_enu_flu(rotation.from_euler([msg.roll, msg.pitch, msg.yaw]))
            est.update_camera(p, q)
            series["cam_t"].append(msg.usec * 1e-6 - (t0 or 0.0))
            series["cam_p"].append(p)
            series["cam_q"].append(q)
        elif kind == "AH_JOINT_STATE":
            th = np.array(msg.position[:2], dtype=float)
            est.update_encoders(th, np.array(msg.velocity[:2], dtype=float))
            series["enc_t"].append(msg.time_usec * 1e-6 - (t0 or 0.0))
            series["enc_theta"].append(th)
        elif kind == "SCALED_PRESSURE" and use_baro and msg.press_abs > 0:
            est.update_baro(_pressure_altitude(msg.press_abs))
    if est is None or counts["HIGHRES_IMU"] == 0:
        raise ValueError(f"{log}: no HIGHRES_IMU messages, nothing to replay")
    out = {k: np.array(v) for k, v in series.items()}
    out["counts"] = counts
    out["stats"] = est.stats
    out["faults"] = sorted(est.faults)
    out["final"] = {k: v.tolist() for k, v in est.state.items()}
    return out


def plot(res: dict[str, Any], path: str | Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import rotation

    fig, ax = plt.subplots(3, 1, figsize=(10, 10), sharex=True)
    t = res["t"]
    for i, name in enumerate("xyz"):
        ax[0].plot(t, res["p"][:, i], label=f"{name} estimate")
        if len(res["cam_t"]):
            ax[0].plot(res["cam_t"], res["cam_p"][:, i], ".", ms=3, label=f"{name} camera")
    ax[0].set_ylabel("position ENU [m]")
    eul = np.degrees(rotation.to_euler(res["q"]))
    for i, name in enumerate(("roll", "pitch", "yaw")):
        ax[1].plot(t, eul[:, i], label=f"{name} estimate")
        if len(res["cam_t"]):
            ax[1].plot(res["cam_t"], np.degrees(rotation.to_euler(res["cam_q"]))[:, i], ".", ms=3, label=f"{name} camera")
    ax[1].set_ylabel("attitude [deg]")
    for i in range(2):
        ax[2].plot(t, res["theta"][:, i], label=f"joint {i + 1} estimate")
        if len(res["enc_t"]):
            ax[2].plot(res["enc_t"], res["enc_theta"][:, i], ".", ms=2, label=f"joint {i + 1} encoder")
    ax[2].set_ylabel("joint angle [rad]")
    ax[2].set_xlabel("time [s]")
    for a in ax:
        a.grid(True)
        a.legend(fontsize=7, ncol=3)
    fig.tight_layout()
    from .outputs import savefig_atomic

    savefig_atomic(fig, path, dpi=100)  # whole or not at all
    plt.close(fig)
