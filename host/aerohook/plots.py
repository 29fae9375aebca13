"""PNG figures of a flight from any .tlog: attitude, position, velocity, joints,
motor outputs and estimator health/innovations. Values are shown in aerohook's
ENU/FLU frames (converted from MAVLink's NED/FRD at read time)."""
from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from . import frames, rotation
from .mavlink.tlog import read_messages

__all__ = ["load_series", "render"]

_TYPES = ["ATTITUDE_QUATERNION", "LOCAL_POSITION_NED", "SERVO_OUTPUT_RAW", "AH_JOINT_STATE",
          "AH_ESTIMATOR_HEALTH", "HIGHRES_IMU", "SCALED_PRESSURE"]


def load_series(tlog: str | Path) -> dict[str, dict[str, np.ndarray]]:
    """Per message type, arrays of its fields (plus 't', seconds from the first record)."""
    rows: dict[str, list] = defaultdict(list)
    for m in read_messages(tlog, types=_TYPES):
        rows[m.get_type()].append(m)
    if not rows:
        return {}
    t0 = min(ms[0]._timestamp for ms in rows.values())
    out: dict[str, dict[str, np.ndarray]] = {}
    for typ, ms in rows.items():
        d: dict[str, np.ndarray] = {"t": np.array([m._timestamp - t0 for m in ms])}
        for name in ms[0].get_fieldnames():
            vals = [getattr(m, name) for m in ms]
            try:
                d[name] = np.asarray(vals, dtype=float)
            except (TypeError, ValueError):
                continue
        out[typ] = d
    return out


def _fig(n: int, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(n, 1, figsize=(10, 2.6 * n), sharex=True, squeeze=False)
    fig.suptitle(title)
    return fig, axes[:, 0]


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    fig.axes[-1].set_xlabel("time [s]")
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    from .outputs import savefig_atomic

    savefig_atomic(fig, path, dpi=110)  # whole or not at all
    plt.close(fig)
    return path


def render(tlog: str | Path, out_dir: str | Path) -> list[Path]:
    """Write one PNG per kind of data the log holds; returns the files written."""
    s = load_series(tlog)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if "ATTITUDE_QUATERNION" in s:
        a = s["ATTITUDE_QUATERNION"]
        q = frames.quat_ned_frd_to_enu_flu(np.stack([a["q1"], a["q2"], a["q3"], a["q4"]], axis=-1))
        eul = np.degrees(rotation.to_euler(q))
        rate = np.stack([a["rollspeed"], -a["pitchspeed"], -a["yawspeed"]], axis=-1)  # FRD -> FLU
        fig, ax = _fig(2, "Attitude (FLU body, ENU world)")
        for i, n in enumerate(("roll", "pitch", "yaw")):
            ax[0].plot(a["t"], eul[:, i], label=n)
            ax[1].plot(a["t"], rate[:, i], label=f"omega_{'xyz'[i]}")
        ax[0].set_ylabel("angle [deg]")
        ax[1].set_ylabel("body rate [rad/s]")
        written.append(_save(fig, out / "attitude.png"))
    if "LOCAL_POSITION_NED" in s:
        lp = s["LOCAL_POSITION_NED"]
        p = frames.ned_to_enu(np.stack([lp["x"], lp["y"], lp["z"]], axis=-1))
        v = frames.ned_to_enu(np.stack([lp["vx"], lp["vy"], lp["vz"]], axis=-1))
        for name, arr, unit in (("position", p, "m"), ("velocity", v, "m/s")):
            fig, ax = _fig(1, f"{name.capitalize()} (ENU)")
            for i, c in enumerate("xyz"):
                ax[0].plot(lp["t"], arr[:, i], label=f"{c}")
            ax[0].set_ylabel(f"{name} [{unit}]")
            written.append(_save(fig, out / f"{name}.png"))
    if "AH_JOINT_STATE" in s:
        j = s["AH_JOINT_STATE"]
        fig, ax = _fig(2, "Arm joints")
        _plot_joint(ax, j)
        written.append(_save(fig, out / "joints.png"))
    if "SERVO_OUTPUT_RAW" in s:
        so = s["SERVO_OUTPUT_RAW"]
        fig, ax = _fig(1, "Motor outputs")
        for i in range(1, 5):
            ax[0].plot(so["t"], so[f"servo{i}_raw"], label=f"motor {i}")
        ax[0].set_ylabel("ESC pulse [us]")
        written.append(_save(fig, out / "motors.png"))
    if "AH_ESTIMATOR_HEALTH" in s:
        e = s["AH_ESTIMATOR_HEALTH"]
        fig, ax = _fig(3, "Estimator health")
        ax[0].plot(e["t"], e["innovation_ratio"], label="largest innovation test ratio")
        ax[0].axhline(1.0, color="r", lw=0.8, ls="--", label="gate")
        for k, (key, lab, sc) in enumerate((("pos_std", "position std [m]", 1.0), ("att_std", "attitude std [deg]",
                                                                                    np.degrees(1.0)))):
            arr = np.atleast_2d(e[key])
            for i in range(arr.shape[-1]):
                ax[k + 1].plot(e["t"], arr[:, i] * sc, label="xyz"[i])
            ax[k + 1].set_ylabel(lab)
        ax[0].set_ylabel("ratio")
        written.append(_save(fig, out / "estimator.png"))
    return written


def _plot_joint(ax, j) -> None:
    """Joint angles/targets and rates (array fields come back as (n, 2))."""
    pos, vel, tgt = (np.atleast_2d(j[k]) for k in ("position", "velocity", "target"))
    for i in range(2):
        ax[0].plot(j["t"], np.degrees(pos[:, i]), label=f"theta_{i + 1}")
        ax[0].plot(j["t"], np.degrees(tgt[:, i]), ls="--", label=f"target {i + 1}")
        ax[1].plot(j["t"], vel[:, i], label=f"theta_dot_{i + 1}")
    ax[0].set_ylabel("angle [deg]")
    ax[1].set_ylabel("rate [rad/s]")
