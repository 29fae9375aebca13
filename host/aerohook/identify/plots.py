"""The figures of thesis ch. 4 for each identification (matplotlib, Agg backend).

rotor: Fig 4.1 (omega over throttle, eq 3.24), Fig 4.2 (thrust, eq 3.23 / 3.24),
Fig 4.3 (torque, eq 3.27) and the residuals over the throttle; servo: Fig 4.4 / 4.5
(eq 3.39 and the deadband of eq 4.5) with residuals; IMU: Fig 4.6 (rest data, z
accelerometer offset by g), Fig 4.7 (corrected: mean removed) and the Allan
deviation; magnetometer: samples and field norm before / after; inertia: each part's
share of the body's inertia.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["rotor", "servo", "imu", "mag", "inertia"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, name: str) -> Path:
    plt = _plt()
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / name
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def rotor(res, out: Path) -> list[Path]:
    plt = _plt()
    u, w, f = res.throttle, res.omega, res.thrust
    uu = np.linspace(0.0, float(u.max()), 200)
    n = 3 if res.torque is not None else 2
    fig, ax = plt.subplots(2, n, figsize=(5 * n, 7), squeeze=False)
    ax[0, 0].plot(u, w, ".", label="measured")
    ax[0, 0].plot(uu, res.k_r * uu, "r-", label=f"omega = k_r u, k_r = {res.k_r:.4g}")
    ax[0, 0].set(title="Fig 4.1: rotor speed (eq 3.24)", xlabel="throttle [%]", ylabel="omega [rad/s]")
    ax[0, 1].plot(u, f, ".", label="measured")
    ax[0, 1].plot(uu, res.k_t * (res.k_r * uu) ** 2, "r-", label=f"f = k_t (k_r u)^2, k_t = {res.k_t:.4g}")
    ax[0, 1].set(title="Fig 4.2: thrust (eq 3.23, 3.24)", xlabel="throttle [%]", ylabel="thrust [N]")
    ax[1, 0].plot(u, res.fit_kr.residuals, ".")
    ax[1, 0].set(title=f"k_r residuals (RMSE {res.fit_kr.rmse:.3g} rad/s)", xlabel="throttle [%]",
                 ylabel="omega - k_r u [rad/s]")
    ax[1, 1].plot(u, res.fit_kt.residuals, ".")
    ax[1, 1].set(title=f"k_t residuals (RMSE {res.fit_kt.rmse:.3g} N)", xlabel="throttle [%]",
                 ylabel="f - k_t omega^2 [N]")
    if res.torque is not None:
        ax[0, 2].plot(u, res.torque, ".", label="measured")
        ax[0, 2].plot(uu, res.k_tau * (res.k_r * uu) ** 2, "r-", label=f"k_tau = {res.k_tau:.4g}")
        ax[0, 2].set(title="Fig 4.3: rotor torque (eq 3.27)", xlabel="throttle [%]", ylabel="torque [N m]")
        ax[1, 2].plot(u, res.fit_ktau.residuals, ".")
        ax[1, 2].set(title=f"k_tau residuals (RMSE {res.fit_ktau.rmse:.3g} N m)", xlabel="throttle [%]",
                     ylabel="tau - k_tau omega^2 [N m]")
    for row in ax:
        for a in row:
            a.axhline(0.0, color="k", lw=0.5)
    return [_save(fig, out, "rotor_fit.png")]


def servo(res, out: Path) -> list[Path]:
    from .servo import clipped

    plt = _plt()
    i, t = res.current, res.torque
    ii = np.linspace(0.0, float(i.max()), 300)
    fig, ax = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    ax[0].plot(i, t, ".", label="data")
    ax[0].plot(ii, res.linear.params[0] * ii, "g--", label=f"eq 3.39: k_m = {res.linear.params[0]:.4g}")
    ax[0].plot(ii, clipped(res.k_m, res.iota, ii), "r-",
               label=f"eq 4.5: k_m = {res.k_m:.4g}, iota = {res.iota:+.3g} N m")
    ax[0].set(title="Fig 4.4 / 4.5: servo torque", ylabel="torque [N m]")
    ax[1].plot(i, t - res.linear.params[0] * i, "g.", label="eq 3.39")
    ax[1].plot(i, t - clipped(res.k_m, res.iota, i), "r.", label="eq 4.5")
    ax[1].axhline(0.0, color="k", lw=0.5)
    ax[1].set(title="residuals", xlabel="current [A]", ylabel="torque residual [N m]")
    return [_save(fig, out, "servo_fit.png")]


def imu(res, t, gyro, accel, out: Path) -> list[Path]:
    plt = _plt()
    paths = []
    a_off = accel - np.array([0.0, 0.0, res.gravity])
    for name, title, g, a in (
            ("imu_rest.png", "Fig 4.6: IMU at rest (accelerometer z offset by g)", gyro, a_off),
            ("imu_corrected.png", "Fig 4.7: IMU corrected (sample mean removed)", gyro - res.gyro_bias,
             accel - accel.mean(axis=0))):
        fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
        for k, lab in enumerate("xyz"):
            ax[0].plot(t, a[:, k], lw=0.5, label=f"a{lab}")
            ax[1].plot(t, g[:, k], lw=0.5, label=f"g{lab}")
        ax[0].set(title=title, ylabel="accel [m/s^2]")
        ax[1].set(xlabel="time [s]", ylabel="gyro [rad/s]")
        paths.append(_save(fig, out, name))
    if res.allan is not None:
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
        for a, key, unit in ((ax[0], "gyro", "rad/s"), (ax[1], "accel", "m/s^2")):
            al = res.allan[key]
            for k, lab in enumerate("xyz"):
                a.loglog(al["taus"][k], al["adev"][k], ".-", label=f"{key} {lab}")
            a.set(title=f"Allan deviation, {key}", xlabel="tau [s]", ylabel=f"sigma(tau) [{unit}]")
        paths.append(_save(fig, out, "imu_allan.png"))
    return paths


def mag(res, out: Path) -> list[Path]:
    plt = _plt()
    fig, ax = plt.subplots(2, 3, figsize=(13, 8))
    for row, (x, title) in enumerate(((res.raw, "raw"), (res.calibrated, "calibrated"))):
        for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
            ax[row, k].plot(x[:, i] * 1e6, x[:, j] * 1e6, ".", ms=2)
            ax[row, k].set(title=f"{title}: {'xyz'[i]}-{'xyz'[j]}", xlabel=f"m{'xyz'[i]} [uT]",
                           ylabel=f"m{'xyz'[j]} [uT]")
            ax[row, k].set_aspect("equal", adjustable="datalim")
    paths = [_save(fig, out, "mag_before_after.png")]
    fig, ax = plt.subplots(1, 1, figsize=(8, 4))
    ax.hist(np.linalg.norm(res.raw, axis=1) * 1e6, bins=40, alpha=0.6, label=f"raw, spread {res.spread(res.raw) * 100:.2f} %")
    ax.hist(np.linalg.norm(res.calibrated, axis=1) * 1e6, bins=40, alpha=0.6,
            label=f"calibrated, spread {res.spread(res.calibrated) * 100:.3f} %")
    ax.set(title="field norm", xlabel="|m| [uT]", ylabel="samples")
    paths.append(_save(fig, out, "mag_norm.png"))
    return paths


def inertia(res, out: Path) -> list[Path]:
    from .inertia import rpy_matrix

    plt = _plt()
    names, share = [], []
    for p in res.parts:
        d = p.com - res.com
        R = rpy_matrix(p.rpy)
        J = R @ p.inertia @ R.T + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))  # eq 4.1, 4.2
        names.append(p.name)
        share.append(np.diag(J))
    share = np.asarray(share)
    fig, ax = plt.subplots(1, 1, figsize=(max(6, 0.6 * len(names) + 3), 4.5))
    x = np.arange(len(names))
    for k, lab in enumerate(("Ixx", "Iyy", "Izz")):
        ax.bar(x + (k - 1) * 0.27, share[:, k], 0.27, label=lab)
    ax.set_xticks(x, names, rotation=45, ha="right")
    ax.set(title=f"{res.body or 'body'}: each part's share of the inertia about the CoM (eq 4.1-4.3)",
           ylabel="kg m^2")
    return [_save(fig, out, "inertia_parts.png")]
