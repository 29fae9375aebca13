"""Plot and CSV output of a scenario run (layout of thesis figures 6.3-6.10).

Rows: base position r_W; quaternion q; attitude as ZYX angles with omega_B; the
joints. Columns: the quantity, its first and its second time derivative.
"""
from __future__ import annotations

import csv
import textwrap
from pathlib import Path

import numpy as np

from .. import rotation
from .scenarios import ScenarioResult

__all__ = ["plot", "write_csv", "quaternion_derivatives"]


def quaternion_derivatives(q: np.ndarray, w: np.ndarray, w_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q_dot = 1/2 q (x) [0, w] (eq 3.15) and q_ddot = 1/2 (q_dot (x) [0, w] + q (x) [0, w_dot])."""
    z = np.zeros((len(q), 1))
    pw, pwd = np.hstack([z, w]), np.hstack([z, w_dot])
    qd = 0.5 * rotation.mul(q, pw)
    qdd = 0.5 * (rotation.mul(qd, pw) + rotation.mul(q, pwd))
    return qd, qdd


def write_csv(res: ScenarioResult, path: str | Path) -> None:
    cols = res.columns()
    names = list(cols)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in np.column_stack([cols[n] for n in names]):
            w.writerow([f"{v:.10g}" for v in row])


def plot(res: ScenarioResult, path: str | Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = res.t
    q = res.xi[:, 3:7]
    qd, qdd = quaternion_derivatives(q, res.nu[:, 3:6], res.nu_dot[:, 3:6])
    ang = np.degrees(res.euler())
    xyz = ["x", "y", "z"]
    wxyz = ["w", "x", "y", "z"]
    rows = [
        ("base position", [(res.xi[:, 0:3], xyz, "r_W [m]"), (res.nu[:, 0:3], xyz, "v_W [m/s]"),
                           (res.nu_dot[:, 0:3], xyz, "a_W [m/s²]")]),
        ("quaternion", [(q, wxyz, "q"), (qd, wxyz, "q̇ [1/s]"), (qdd, wxyz, "q̈ [1/s²]")]),
        ("attitude", [(ang, ["roll", "pitch", "yaw"], "ZYX angles [deg]"), (res.nu[:, 3:6], xyz, "ω_B [rad/s]"),
                      (res.nu_dot[:, 3:6], xyz, "ω̇_B [rad/s²]")]),
        ("joints", [(res.xi[:, 7:9], ["θ1", "θ2"], "θ [rad]"), (res.nu[:, 6:8], ["θ̇1", "θ̇2"], "θ̇ [rad/s]"),
                    (res.nu_dot[:, 6:8], ["θ̈1", "θ̈2"], "θ̈ [rad/s²]")]),
    ]
    fig, axes = plt.subplots(len(rows), 3, figsize=(15, 3.2 * len(rows)), sharex=True, constrained_layout=True)
    for r, (group, panels) in enumerate(rows):
        for c, (data, labels, ylabel) in enumerate(panels):
            ax = axes[r, c]
            for j, lab in enumerate(labels):
                ax.plot(t, data[:, j], label=lab, lw=1.4)
            if np.max(np.abs(data)) < 1e-9:  # exactly-zero motion: do not blow up round-off
                ax.set_ylim(-1.0, 1.0)
            ax.set_ylabel(ylabel)
            ax.grid(True, alpha=0.3)
            ax.legend(loc="best", fontsize=8, ncol=len(labels))
            if c == 0:
                ax.set_title(group, loc="left", fontsize=10, fontweight="bold")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    outcome = textwrap.fill(", ".join(f"{k} = {v:.3g}" for k, v in res.outcome.items()), width=150)
    fig.suptitle(f"scenario {res.title}\n{outcome}", fontsize=10)
    from ..outputs import savefig_atomic

    savefig_atomic(fig, path, dpi=90)  # whole or not at all
    plt.close(fig)
