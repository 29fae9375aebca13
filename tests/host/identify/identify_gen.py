"""Test-data generators with known constants for the identification tests.

Written for the tests, independent of aerohook.identify: each draws the measurements
a bench would produce from the models of thesis ch. 4 with seeded noise and writes
them in the file formats the commands read.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

G0 = 9.80665
# thesis ch. 4 (k_t in newtons: the printed 1.095e-6 is kgf)
THESIS = {"k_r": 11.783, "k_t": 1.095e-6 * G0, "k_t_kgf": 1.095e-6, "k_tau": 1.579e-7, "k_m": 1.402}


def write_csv(path: Path, header: list[str], rows) -> Path:
    with open(path, "w") as fh:
        fh.write(",".join(header) + "\n")
        for r in rows:
            fh.write(",".join("" if (isinstance(v, float) and math.isnan(v)) else repr(float(v)) for v in r) + "\n")
    return path


def stand(path: Path, k_r: float, k_t: float, k_tau: float | None, seed: int = 0, repeats: int = 5,
          throttles=None, omega_sigma: float = 5.0, thrust_sigma: float = 0.02, torque_sigma: float = 2e-4,
          speed: str = "omega_rad_s", thrust: str = "thrust_N", nan_rows: int = 0) -> Path:
    """Thrust-stand rows: omega = k_r u + noise (tachometer), thrust = k_t omega_true^2 + noise (scale)."""
    rng = np.random.default_rng(seed)
    u = np.repeat(np.asarray(throttles if throttles is not None else np.arange(10, 101, 5), float), repeats)
    w_true = k_r * u
    w = w_true + omega_sigma * rng.standard_normal(u.size)
    f = k_t * w_true ** 2 + thrust_sigma * rng.standard_normal(u.size)
    cols = {"throttle_pct": u}
    cols[speed] = w * (60.0 / (2 * math.pi) if speed == "rpm" else 1.0)
    cols[thrust] = f / {"thrust_N": 1.0, "thrust_g": G0 * 1e-3, "thrust_kgf": G0}[thrust]
    if k_tau is not None:
        cols["torque_Nm"] = k_tau * w_true ** 2 + torque_sigma * rng.standard_normal(u.size)
    rows = np.column_stack(list(cols.values())).tolist()
    for k in range(nan_rows):
        rows.insert(3 * k + 1, [rows[0][0]] + [math.nan] * (len(cols) - 1))
    return write_csv(path, list(cols), rows)


def servo(path: Path, k_m: float, iota: float, seed: int = 0, n: int = 60, i_max: float = 1.5,
          sigma: float = 0.01) -> Path:
    """A sampled performance curve: torque = max(0, k_m i + iota) + noise, currents 0..i_max."""
    rng = np.random.default_rng(seed)
    i = np.linspace(0.0, i_max, n)
    t = np.maximum(0.0, k_m * i + iota) + sigma * rng.standard_normal(n)
    return write_csv(path, ["current_A", "torque_Nm"], np.column_stack([i, t]).tolist())


def rest(path: Path, gyro_bias, accel_bias, gyro_std, accel_std, seed: int = 0, rate: float = 200.0,
         seconds: float = 60.0, gravity: float = G0, spin=None, nan_rows: int = 0) -> Path:
    """IMU at rest, level, FLU: gyro = bias + white noise; accel = [0, 0, g] + bias + white noise.
    ``spin``: (t0, t1, rate_z) adds a rotation about z between t0 and t1 (not at rest)."""
    rng = np.random.default_rng(seed)
    n = int(seconds * rate)
    t = np.arange(n) / rate
    g = np.asarray(gyro_bias) + np.asarray(gyro_std) * rng.standard_normal((n, 3))
    a = np.array([0.0, 0.0, gravity]) + np.asarray(accel_bias) + np.asarray(accel_std) * rng.standard_normal((n, 3))
    if spin is not None:
        t0, t1, wz = spin
        m = (t >= t0) & (t < t1)
        g[m, 2] += wz
    rows = np.column_stack([t, g, a]).tolist()
    for k in range(nan_rows):
        rows[5 + 7 * k][3] = math.nan
    return write_csv(path, ["t_s", "gx", "gy", "gz", "ax", "ay", "az"], rows)


def random_rotation(rng) -> np.ndarray:
    q = rng.standard_normal(4)
    q /= np.linalg.norm(q)
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def mag_samples(offset, D, field: float, n: int = 800, sigma: float = 0.05e-6, seed: int = 0,
                band_deg: float | None = None) -> np.ndarray:
    """raw = D b + offset + noise, b of norm ``field`` over uniform directions (or, with
    ``band_deg``, only within band_deg of the horizontal plane: a vehicle turned about z)."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    if band_deg is not None:
        el = np.radians(band_deg) * (2 * rng.random(n) - 1)
        az = 2 * np.pi * rng.random(n)
        u = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    b = field * u
    return b @ np.asarray(D).T + np.asarray(offset) + sigma * rng.standard_normal((n, 3))


def mag_csv(path: Path, x: np.ndarray, scale: float = 1.0) -> Path:
    t = np.arange(x.shape[0]) * 0.01
    return write_csv(path, ["t_s", "mx", "my", "mz"], np.column_stack([t, x / scale]).tolist())


def rpy_to_matrix(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def point_cloud_parts(seed: int = 0, n_parts: int = 5, n_points: int = 40):
    """Parts made of point masses: each part's own CoM, inertia (part frame) and rpy, plus the
    whole cloud in the assembly frame (the reference: sum of m |r|^2 I - r r^T directly)."""
    rng = np.random.default_rng(seed)
    parts, cloud_m, cloud_r = [], [], []
    for k in range(n_parts):
        m = rng.uniform(0.001, 0.05, n_points)
        local = rng.normal(0.0, rng.uniform(0.005, 0.05), (n_points, 3)) * rng.uniform(0.3, 1.5, 3)
        rpy = rng.uniform(-math.pi, math.pi, 3) * np.array([1.0, 0.5, 1.0])
        R = rpy_to_matrix(*rpy)
        pos = rng.uniform(-0.2, 0.2, 3)
        c_local = (m[:, None] * local).sum(0) / m.sum()
        d = local - c_local
        J = sum(mi * (float(di @ di) * np.eye(3) - np.outer(di, di)) for mi, di in zip(m, d))
        world = pos + local @ R.T
        com_world = pos + R @ c_local
        parts.append({"name": f"p{k}", "mass": float(m.sum()), "com": com_world.tolist(), "inertia": J.tolist(),
                      "rpy": rpy.tolist()})
        cloud_m.append(m)
        cloud_r.append(world)
    m = np.concatenate(cloud_m)
    r = np.concatenate(cloud_r)
    c = (m[:, None] * r).sum(0) / m.sum()
    d = r - c
    J = sum(mi * (float(di @ di) * np.eye(3) - np.outer(di, di)) for mi, di in zip(m, d))
    return parts, float(m.sum()), c, J


def parts_toml(path: Path, parts: list[dict], body: str | None = None) -> Path:
    fmt = lambda v: "[" + ", ".join(fmt(x) if isinstance(x, list) else repr(float(x)) for x in v) + "]"
    lines = [f'body = "{body}"'] if body else []
    for p in parts:
        lines += ["", "[[parts]]", f'name = "{p["name"]}"', f"mass = {p['mass']!r}", f"com = {fmt(p['com'])}",
                  f"inertia = {fmt(p['inertia'])}"]
        if "rpy" in p:
            lines.append(f"rpy = {fmt(p['rpy'])}")
    path.write_text("\n".join(lines) + "\n")
    return path
